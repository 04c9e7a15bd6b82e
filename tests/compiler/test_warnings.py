"""The sources in an FMU compile warning-free with -Wall -Wextra -Wpedantic (C99), so an
importer that builds them with strict flags gets no noise and no undefined-behaviour hints."""

import shutil
import subprocess
import zipfile
from xml.etree import ElementTree

import pytest

MODELS = ["ServoLab.Plants.VoltageDrive", "ServoLab.Plants.PWMDrive", "ServoLab.Plants.GateDrive",
          "ServoLab.Plants.TwoAxisRobotPWM", "WhenSampler", "Assertions"]


@pytest.mark.parametrize("model", MODELS)
def test_sources_compile_without_warnings(fmu, tmp_path, model):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    with zipfile.ZipFile(fmu(model)) as zf:
        zf.extractall(tmp_path)
    sources = tmp_path / "sources"
    root = ElementTree.parse(tmp_path / "modelDescription.xml").getroot()
    listed = [f.get("name") for f in root.find("CoSimulation").iter("File")]
    assert listed == ["fmu.c"]   # one translation unit: it includes the other files
    for c_file in (sources / name for name in listed):
        out = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-c",
                              "-I", str(sources), str(c_file), "-o", str(tmp_path / "unit.o")],
                             capture_output=True, text=True)
        assert out.returncode == 0, f"{model} {c_file.name}:\n{out.stderr[-3000:]}"

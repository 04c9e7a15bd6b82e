"""`servolab build`: manifest builds, incremental rebuilds, deterministic FMUs."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.validation import validate_fmu

import servolab
from servolab.compiler.manifest import build_all, read_manifest

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = ROOT / "modelica" / "ServoLab"


def _build_in_subprocesses(model, builds):
    """Build `model` into each out_dir of `builds` [(out_dir, hash seed)], one process per build,
    side by side; the paths of the FMUs."""
    code = "import sys, servolab; servolab.build_fmu(sys.argv[1], sys.argv[2], sys.argv[3])"
    procs = [subprocess.Popen([sys.executable, "-c", code, str(LIBRARY), model, str(out_dir)],
                              env=dict(os.environ, PYTHONHASHSEED=str(seed))) for out_dir, seed in builds]
    for proc in procs:
        assert proc.wait(timeout=300) == 0, proc.args
    return [out_dir / (model.rsplit(".", 1)[-1] + ".fmu") for out_dir, _ in builds]


@pytest.mark.parametrize("model", ["ServoLab.Plants.VoltageDrive", "ServoLab.Plants.PWMDrive",
                                   "ServoLab.Plants.TwoAxisRobotPWM"])
def test_same_sources_give_identical_fmus(tmp_path, model):
    # different hash seeds change set/dict iteration orders inside Python; TwoAxisRobotPWM, the
    # largest arm plant, adds what only the arms generate: index reduction of the planar chain,
    # the torn linear system for accelerations and constraint forces, the held subexpressions
    a, b = _build_in_subprocesses(model, [(tmp_path / "a", 1), (tmp_path / "b", 2)])
    with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
        assert za.namelist() == zb.namelist()
        for name in za.namelist():
            assert za.read(name) == zb.read(name), name
    assert a.read_bytes() == b.read_bytes()


def test_fmu_layout(tmp_path):
    fmu = servolab.build_fmu(LIBRARY, "ServoLab.Plants.VoltageDrive", tmp_path)
    assert fmu == tmp_path / "VoltageDrive.fmu"
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
    assert {"modelDescription.xml", "binaries/linux64/VoltageDrive.so", "sources/model.c", "sources/config.h",
            "sources/fmi2.c", "sources/fmi2Functions.h"} <= names
    assert validate_fmu(str(fmu)) == []


def test_sources_compile_elsewhere(tmp_path):
    """sources/ alone rebuild a working library, as users on other platforms do (fmpy + CMake)."""
    from fmpy import simulate_fmu
    from fmpy.build import build_platform_binary

    fmu = servolab.build_fmu(ROOT / "tests" / "models" / "Aliases.mo", "Aliases", tmp_path)
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unzipped)
    shutil.rmtree(unzipped / "binaries")
    (tmp_path / "cmake-build").mkdir()
    build_platform_binary(unzipped, build_dir=tmp_path / "cmake-build")
    assert (unzipped / "binaries" / "linux64" / "Aliases.so").is_file()
    result = simulate_fmu(str(unzipped), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.5,
                          output=["y1"])
    reference = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.5,
                             output=["y1"])
    assert (result["y1"] == reference["y1"]).all()


def test_manifest_rebuilds_only_on_change(tmp_path):
    lib = tmp_path / "modelica" / "ServoLab"
    shutil.copytree(LIBRARY, lib)
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    manifest = fmus / "manifest.toml"
    manifest.write_text('[[fmu]]\nmodel = "ServoLab.Plants.VoltageDrive"\npath = "../modelica/ServoLab"\n')
    lines = []
    [fmu] = build_all(manifest, log=lines.append)
    assert fmu == fmus / "VoltageDrive.fmu" and lines[-1].startswith("built")
    first = fmu.read_bytes()
    build_all(manifest, log=lines.append)
    assert lines[-1].endswith("up to date")
    drive = lib / "Drives" / "BaseClasses" / "PartialGearedMotor.mo"
    assert "parameter SI.Resistance R=1.9" in drive.read_text()
    drive.write_text(drive.read_text().replace("parameter SI.Resistance R=1.9", "parameter SI.Resistance R=2.5"))
    build_all(manifest, log=lines.append)
    assert lines[-1].startswith("built")
    assert fmu.read_bytes() != first
    assert validate_fmu(str(fmu)) == []
    from fmpy.model_description import read_model_description
    [r] = [v for v in read_model_description(str(fmu)).modelVariables if v.name == "R"]
    assert float(r.start) == 2.5


def test_cli_build_model(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "servolab", "build", str(LIBRARY), "--model",
                           "ServoLab.Plants.VoltageDrive", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "VoltageDrive.fmu").is_file()
    assert validate_fmu(str(tmp_path / "VoltageDrive.fmu")) == []


@pytest.mark.parametrize("target", read_manifest(ROOT / "fmus" / "manifest.toml"), ids=lambda t: t.model)
def test_every_exported_fmu_validates(tmp_path, target):
    fmu = servolab.build_fmu(target.path, target.model, tmp_path)
    assert validate_fmu(str(fmu)) == []


EXAMPLES = (LIBRARY / "Examples" / "package.order").read_text().split()


@pytest.mark.parametrize("example", EXAMPLES)
def test_library_examples_build_and_run(tmp_path, example):
    """Every example of the library compiles, validates and runs its experiment annotation."""
    import numpy as np
    from fmpy import simulate_fmu

    fmu = servolab.build_fmu(LIBRARY, f"ServoLab.Examples.{example}", tmp_path)
    assert validate_fmu(str(fmu)) == []
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation")
    assert result["time"][-1] > 0 and all(np.isfinite(result[n]).all() for n in result.dtype.names)

"""FMUs do not depend on where the sources live (issue 7, item 6).

The same sources are copied into two checkouts with paths of different
lengths and built from each, in separate processes with different hash
seeds, working directories and temporary directories: the FMUs must be equal
byte for byte, and no file inside them may name the checkout, the temporary
build directory or this repository's own path.  A manifest build and an
``--out`` build of the same model record the same build inputs, so they give
the same FMU too.
"""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# TwoAxisRobotPWM: the largest arm plant (index-reduced planar chain, torn linear system,
# held subexpressions, two switched bridges)
MODELS = ["ServoLab.Plants.VoltageDrive", "ServoLab.Plants.PWMDrive", "ServoLab.Plants.TwoAxisRobotPWM"]
NAMES = [m.rsplit(".", 1)[-1] for m in MODELS]
SINGLE_FILE = "Assertions"   # tests/models/Assertions.mo: error and warning asserts with locations


def _checkout(base):
    """Copy the library and the single-file model into `base` (the layout of this repository)."""
    shutil.copytree(ROOT / "modelica", base / "modelica")
    (base / "tests" / "models").mkdir(parents=True)
    shutil.copy(ROOT / "tests" / "models" / f"{SINGLE_FILE}.mo", base / "tests" / "models")
    return base


def _run(args, cwd, tmpdir, seed):
    env = dict(os.environ, PYTHONHASHSEED=str(seed), TMPDIR=str(tmpdir), TMP=str(tmpdir), TEMP=str(tmpdir))
    tmpdir.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen([sys.executable, "-m", "servolab", "build", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait(procs):
    for proc in procs:
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, out + err


def _members(fmu):
    with zipfile.ZipFile(fmu) as zf:
        return {name: zf.read(name) for name in zf.namelist()}


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """FMUs of every model built in checkout A (manifest + --out) and checkout B (--out only)."""
    top = tmp_path_factory.mktemp("repro")
    a = _checkout(top / "a")
    b = _checkout(top / "checkout_with_a_much_longer_name" / "nested" / "servolab")
    (a / "fmus").mkdir()
    (a / "fmus" / "manifest.toml").write_text(
        "".join(f'[[fmu]]\nmodel = "{m}"\npath = "../modelica/ServoLab"\n\n' for m in MODELS))
    tmp_a, tmp_b = top / "tmp-marker-one", top / "tmp-marker-number-two"
    procs = [_run(["--manifest", str(a / "fmus" / "manifest.toml")], a, tmp_a, 1)]
    procs.append(_run([f"tests/models/{SINGLE_FILE}.mo", "--model", SINGLE_FILE, "--out", str(a / "out")],
                      a, tmp_a, 3))
    for k, model in enumerate(MODELS):
        procs.append(_run([str(b / "modelica" / "ServoLab"), "--model", model, "--out", str(b / "out")],
                          b / "modelica", tmp_b, 10 + k))
    procs.append(_run([str(b / "tests" / "models" / f"{SINGLE_FILE}.mo"), "--model", SINGLE_FILE,
                       "--out", str(b / "out")], top, tmp_b, 20))
    _wait(procs)
    fmus_a = {n: a / "fmus" / f"{n}.fmu" for n in NAMES}
    fmus_a[SINGLE_FILE] = a / "out" / f"{SINGLE_FILE}.fmu"
    fmus_b = {n: b / "out" / f"{n}.fmu" for n in NAMES + [SINGLE_FILE]}
    forbidden = [str(a), str(b), str(top), str(ROOT), tmp_a.name, tmp_b.name, "servolab-"]
    return fmus_a, fmus_b, forbidden


@pytest.mark.parametrize("name", NAMES + [SINGLE_FILE])
def test_fmus_from_two_checkouts_are_identical(builds, name):
    fmus_a, fmus_b, _ = builds
    ma, mb = _members(fmus_a[name]), _members(fmus_b[name])
    assert sorted(ma) == sorted(mb)
    for member in ma:
        assert ma[member] == mb[member], f"{member} differs between the checkouts"
    assert fmus_a[name].read_bytes() == fmus_b[name].read_bytes()


@pytest.mark.parametrize("name", NAMES + [SINGLE_FILE])
def test_no_file_of_the_fmu_names_a_build_location(builds, name):
    fmus_a, fmus_b, forbidden = builds
    for fmu in (fmus_a[name], fmus_b[name]):
        blobs = {"<zip file>": fmu.read_bytes(), **_members(fmu)}
        for member, data in blobs.items():
            for text in forbidden:
                assert text.encode() not in data, f"{fmu.name}:{member} contains {text!r}"


def test_assert_locations_are_relative_to_the_library(builds):
    fmus_a, _, _ = builds
    model_c = _members(fmus_a["PWMDrive"])["sources/model.c"].decode()
    assert "(ServoLab/Machines/DCMotor.mo:25: motor.R >= 0)" in model_c
    line = next(n for n, text in enumerate((ROOT / "modelica/ServoLab/Machines/DCMotor.mo").read_text()
                                           .splitlines(), 1) if "assert(R >= 0" in text)
    assert line == 25
    single = _members(fmus_a[SINGLE_FILE])["sources/model.c"].decode()
    assert f"({SINGLE_FILE}.mo:7: f > 0)" in single


def test_out_build_records_the_manifest_build_inputs(builds):
    fmus_a, fmus_b, _ = builds
    for name in NAMES:
        stamp_manifest = _members(fmus_a[name])["resources/build-inputs.txt"]
        stamp_out = _members(fmus_b[name])["resources/build-inputs.txt"]
        assert len(stamp_manifest) == 64 and stamp_manifest == stamp_out
    assert _members(fmus_a["VoltageDrive"])["resources/build-inputs.txt"] != \
        _members(fmus_a["PWMDrive"])["resources/build-inputs.txt"]

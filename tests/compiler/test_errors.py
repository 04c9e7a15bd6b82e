"""Bad input gives a non-zero exit and a short message naming file:line or the variables."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import servolab

ERRORS = Path(__file__).resolve().parents[1] / "models" / "errors"

# (model file, the message must contain these)
CASES = {
    "SyntaxError": ["SyntaxError.mo:5", "unexpected"],
    "UnknownClass": ["UnknownClass.mo:3", "NoSuchPackage.NoSuchModel"],
    "Unbalanced": ["Unbalanced.mo:1", "unbalanced model", "1 equations, 2 unknowns"],
    "SampleClock": ["SampleClock.mo:6", "sample()", "not supported"],
    "Singular": ["Singular.mo:8", "no equation determines y", "0 = -x"],
    # rumoca 0.10.2 would leave g.k = 1 (its own default) instead of kk: refused, not built wrong
    "ConstrainedDefault": ["ConstrainedDefault.mo:10", "final k = kk", "g.k keeps 1", "redeclare Gain g"],
}


def run_cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "servolab", *args], capture_output=True, text=True,
                          env=env, timeout=300)


@pytest.mark.parametrize("name", sorted(CASES))
def test_cli_error_names_location(name, tmp_path):
    proc = run_cli("build", str(ERRORS / f"{name}.mo"), "--model", name, "--out", str(tmp_path))
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    message = proc.stderr.strip()
    assert message.startswith("servolab: error:")
    assert len(message.splitlines()) == 1, message
    for part in CASES[name]:
        assert part in message, message
    assert not list(tmp_path.iterdir()), "no FMU may be left behind"


@pytest.mark.parametrize("name,kind", [("SyntaxError", servolab.ModelError),
                                       ("SampleClock", servolab.UnsupportedError),
                                       ("Singular", servolab.StructureError)])
def test_api_raises_typed_errors(name, kind, tmp_path):
    with pytest.raises(kind) as info:
        servolab.build_fmu(ERRORS / f"{name}.mo", name, tmp_path)
    assert isinstance(info.value, ValueError)  # model errors are ValueErrors
    assert f"{name}.mo:" in str(info.value)


def test_missing_compiler(tmp_path):
    env = dict(os.environ, CC=str(tmp_path / "no-such-cc"))
    model = Path(__file__).resolve().parents[1] / "models" / "Aliases.mo"
    proc = run_cli("build", str(model), "--model", "Aliases", "--out", str(tmp_path), env=env)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert "no C compiler found" in proc.stderr and "no-such-cc" in proc.stderr
    assert not list(tmp_path.glob("*.fmu"))


def test_missing_file_and_model_name(tmp_path):
    proc = run_cli("build", str(tmp_path / "Nope.mo"), "--model", "Nope", "--out", str(tmp_path))
    assert proc.returncode == 1 and "Nope.mo" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_cli("build", str(ERRORS / "Unbalanced.mo"))
    assert proc.returncode == 1 and "--model" in proc.stderr

"""Bad-input probes of issue 12: each gives a one-line servolab error naming what is wrong.

From the command line: exit status 1, one line ``servolab: error: ...`` on
stderr and no traceback.  From the API: a :class:`servolab.ServoLabError`
subclass (the argument errors are also ``ValueError``\\ s).
"""

import subprocess
import sys
from pathlib import Path

import pytest

import servolab
from servolab.errors import ModelError

MODELS = Path(__file__).resolve().parent / "models"

PACKAGE = """\
package P
  model A
    Real x(start = 1);
  equation
    der(x) = -x;
  end A;
  package Q
    block B
      output Real y;
    equation
      y = 1;
    end B;
  end Q;
end P;
"""


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "servolab", *args], capture_output=True,
                          text=True, timeout=300)


def one_line_error(proc):
    """The single error line of a failed CLI run (asserts exit 1, no traceback)."""
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("servolab: error: "), proc.stderr
    return lines[0]


@pytest.fixture
def package_file(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "P.mo").write_text(PACKAGE)
    return src / "P.mo"


# item 5: --model not in the file, or a package

def test_build_model_not_in_file(package_file, tmp_path):
    message = one_line_error(run_cli("build", str(package_file), "--model", "P.Nope",
                                     "--out", str(tmp_path / "out")))
    assert f"P.Nope not found in {package_file} (models there: P.A, P.Q.B)" in message
    assert not (tmp_path / "out").exists()


def test_build_model_is_a_package(package_file, tmp_path):
    with pytest.raises(ModelError, match=r"P\.Q is a package, not a model") as info:
        servolab.build_fmu(package_file, "P.Q", tmp_path)
    assert str(package_file) in str(info.value)
    message = one_line_error(run_cli("build", str(package_file), "--model", "P",
                                     "--out", str(tmp_path)))
    assert "P is a package, not a model" in message


def test_build_library_model_not_found(tmp_path):
    library = Path(__file__).resolve().parents[1] / "modelica" / "ServoLab"
    message = one_line_error(run_cli("build", str(library), "--model", "ServoLab.Plants.Nope",
                                     "--out", str(tmp_path)))
    assert "ServoLab.Plants.Nope not found in" in message
    assert "ServoLab.Plants.VoltageDrive" in message       # the models of that package

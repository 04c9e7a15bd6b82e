"""Bad-input probes of issue 12: each gives a one-line servolab error naming what is wrong.

From the command line: exit status 1, one line ``servolab: error: ...`` on
stderr and no traceback.  From the API: a :class:`servolab.ServoLabError`
subclass (the argument errors are also ``ValueError``\\ s).
"""

import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

import servolab
from servolab.errors import ConfigurationError, ControllerError, ModelError
from servolab.sensors import QuadratureEncoder
from servolab.sim.cosim import MAX_TRACE_POINTS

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


class _Hold:
    """A controller that commands nothing."""

    def __init__(self, sample_period):
        self.sample_period = sample_period

    def __call__(self, t, y):
        return None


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


# item 6: --out checked before compiling; concurrent builds

def test_build_out_is_a_file(tmp_path):
    out = tmp_path / "out.txt"
    out.write_text("not a directory")
    message = one_line_error(run_cli("build", str(MODELS / "Aliases.mo"), "--model", "Aliases",
                                     "--out", str(out)))
    assert f"{out} is a file, not a directory" in message and "--out" in message
    with pytest.raises(ConfigurationError, match="is a file"):
        servolab.build_fmu(MODELS / "Aliases.mo", "Aliases", out / "sub")
    assert out.read_text() == "not a directory"


def _read_only_dir(tmp_path):
    """A directory this process cannot create files in (root ignores mode bits: /sys)."""
    candidates = [tmp_path / "ro", Path("/sys")]
    candidates[0].mkdir()
    candidates[0].chmod(0o555)
    for d in candidates:
        try:
            tempfile.TemporaryFile(dir=d).close()
        except OSError:
            return d
    pytest.skip("no read-only directory available")


def test_build_out_not_writable(tmp_path, monkeypatch):
    ro = _read_only_dir(tmp_path)
    message = one_line_error(run_cli("build", str(MODELS / "Aliases.mo"), "--model", "Aliases",
                                     "--out", str(ro / "fmus")))
    assert f"cannot write to {ro}" in message and "--out" in message

    def no_compile(*args):          # the check comes before the model is compiled
        raise AssertionError("compiled although --out is not writable")

    monkeypatch.setattr("servolab.compiler.packaging.load_flat_model", no_compile)
    with pytest.raises(ConfigurationError, match="cannot write"):
        servolab.build_fmu(MODELS / "Aliases.mo", "Aliases", ro)


def test_concurrent_builds_into_one_directory(tmp_path):
    out = tmp_path / "out"
    procs = [subprocess.Popen([sys.executable, "-m", "servolab", "build", str(MODELS / "Aliases.mo"),
                               "--model", "Aliases", "--out", str(out)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(4)]
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stdout + stderr
    assert sorted(p.name for p in out.iterdir()) == ["Aliases.fmu"]     # no .part left
    with zipfile.ZipFile(out / "Aliases.fmu") as zf:
        assert zf.testzip() is None and "modelDescription.xml" in zf.namelist()


# item 8: cosimulate arguments, sensors, to_csv

def test_cosimulate_tiny_sample_period(fmu):
    with pytest.raises(ConfigurationError, match=r"sample_period 1e-300 s .*MAX_TRACE_POINTS") as info:
        servolab.cosimulate(fmu("ServoLab.Plants.VoltageDrive"), _Hold(1e-300), stop_time=0.5)
    assert info.value.name == "sample_period"


def test_cosimulate_tiny_output_interval(fmu):
    with pytest.raises(ConfigurationError, match=r"output_interval 1e-12 s gives 5e\+11 trace "
                                                 rf"points.*{MAX_TRACE_POINTS}") as info:
        servolab.cosimulate(fmu("ServoLab.Plants.VoltageDrive"), _Hold(1e-3), stop_time=0.5,
                            output_interval=1e-12)
    assert info.value.name == "output_interval"
    assert MAX_TRACE_POINTS == 10_000_000


def test_quadrature_encoder_cpr_zero():
    with pytest.raises(ConfigurationError, match="cpr must be a positive integer, got 0") as info:
        QuadratureEncoder("phi_m", cpr=0, name="enc")
    assert isinstance(info.value, ValueError) and info.value.name == "cpr"


def test_to_csv_onto_a_file(fmu, tmp_path):
    result = servolab.cosimulate(fmu("ServoLab.Plants.VoltageDrive"), _Hold(1e-3), stop_time=2e-3)
    target = tmp_path / "results"
    target.write_text("keep")
    with pytest.raises(ConfigurationError, match=f"to_csv: {target} is a file") as info:
        result.to_csv(target)
    assert info.value.name == "directory" and target.read_text() == "keep"


# item 7: an Integer command beyond 32 bits

def test_integer_command_beyond_32_bits(fmu):
    class Huge:
        sample_period = 1e-3

        def __call__(self, t, y):
            return {"gates": 2**32 + 1}

    with pytest.raises(ControllerError, match="'gates'") as info:
        servolab.cosimulate(fmu("ServoLab.Plants.GateDrive"), Huge(), stop_time=2e-3)
    assert info.value.name == "gates" and "4294967297" in str(info.value)
    assert "32-bit" in str(info.value)

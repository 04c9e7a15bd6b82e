"""Bad-input probes of issue 12: each gives a one-line servolab error naming what is wrong.

From the command line: exit status 1, one line ``servolab: error: ...`` on
stderr and no traceback.  From the API: a :class:`servolab.ServoLabError`
subclass (the argument errors are also ``ValueError``\\ s).
"""

import os
import re
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

import servolab
from servolab.analysis import linearize
from servolab.compiler.limits import MAX_DEPTH, MAX_NESTING, check_sources, rumoca_sources
from servolab.errors import AnalysisError, ConfigurationError, ControllerError, ModelError
from servolab.sensors import QuadratureEncoder
from servolab.sim.cosim import MAX_TRACE_POINTS

MODELS = Path(__file__).resolve().parent / "models"
LIBRARY = Path(__file__).resolve().parents[1] / "modelica" / "ServoLab"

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
    assert re.search(r"models there: (ServoLab\.Plants\.\w+, )+", message)   # the models of that package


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


# item 3: deep nesting is refused before rumoca reads the file (it segfaulted there)

def _nested_model(path, expression, name="N"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"model {name}\n  Real x(start = 1);\nequation\n  der(x) =\n    -{expression};\nend {name};\n")
    return path


def _nest(opening, levels, inner="x"):
    return opening * levels + inner + ")" * (opening.count("(") * levels)


def test_nesting_at_the_limit_builds_and_beyond_is_one_line(tmp_path):
    assert MAX_NESTING == 200 and MAX_DEPTH == 1000        # the limits the README documents
    # der( is one level closed before: the expression itself may nest 200 deep
    at_limit = _nested_model(tmp_path / "ok" / "N.mo", _nest("abs(", 200))
    proc = run_cli("build", str(at_limit), "--model", "N", "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "N.fmu").is_file()
    beyond = _nested_model(tmp_path / "bad" / "N.mo", _nest("abs(", 201))
    message = one_line_error(run_cli("build", str(beyond), "--model", "N", "--out", str(tmp_path)))
    assert message == f"servolab: error: {beyond}:5: expression nested deeper than 200 levels"


def test_long_operator_chains_at_the_limit_build_and_beyond_are_one_line(tmp_path):
    # -x+x+...: 1000 operators (the unary minus counts) is the limit
    at_limit = _nested_model(tmp_path / "ok" / "N.mo", "+".join(["x"] * 1000))
    proc = run_cli("build", str(at_limit), "--model", "N", "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    beyond = _nested_model(tmp_path / "bad" / "N.mo", "+".join(["x"] * 1001))
    message = one_line_error(run_cli("build", str(beyond), "--model", "N", "--out", str(tmp_path)))
    assert message == (f"servolab: error: {beyond}:5: expression nested deeper than 1000 levels "
                       f"(operators and parentheses)")


@pytest.mark.parametrize("opening,levels", [("(1*(", 500), ("(1*(", 2500), ("abs(", 5000),
                                            ("(", 20000)])
def test_the_crashing_probes_are_one_line_errors(tmp_path, opening, levels):
    """500 (1*(...)) gave a RecursionError traceback, 2500-5000 a segfault in rumoca."""
    path = _nested_model(tmp_path / "N.mo", _nest(opening, levels))
    message = one_line_error(run_cli("build", str(path), "--model", "N", "--out", str(tmp_path)))
    assert message.endswith(f"{path}:5: expression nested deeper than 200 levels")


def test_nesting_is_counted_outside_comments_and_strings_only(tmp_path):
    text = ("model N \"((((\" // " + "(" * 300 + "\n  /* " + "{" * 300 + " */\n"
            "  Real x(start = 1) \"" + "[" * 300 + " \\\" " + "(" * 300 + "\";\n"
            "equation\n  der(x) = -(1.5e-3 + x*(2 - x));\nend N;\n")
    (tmp_path / "N.mo").write_text(text)
    check_sources(tmp_path / "N.mo")                    # no error
    (tmp_path / "N.mo").write_text(text.replace("der(x) = -(", "der(x) = -" + "(" * 200))
    with pytest.raises(ModelError, match=r"N\.mo:5: expression nested deeper than 200 levels"):
        check_sources(tmp_path / "N.mo")


def test_the_library_is_within_the_limits():
    check_sources(LIBRARY)


# item 4: non-UTF-8 sources name the file, the line and the byte

LATIN1 = b"model S\n  Real y;\nequation\n  y = 1; // caf\xe9\nend S;\n"


def test_non_utf8_model_file(tmp_path):
    bad = tmp_path / "S.mo"
    bad.write_bytes(LATIN1)
    message = one_line_error(run_cli("build", str(bad), "--model", "S", "--out", str(tmp_path)))
    offset = LATIN1.index(b"\xe9")
    assert f"{bad}:4: not UTF-8 (byte 0xe9 at offset {offset})" in message
    assert "rumoca reads every .mo file of the folder" in message


def test_non_utf8_sibling_breaks_an_unrelated_build_and_says_which_file(tmp_path):
    good = _nested_model(tmp_path / "N.mo", "x")
    (tmp_path / "S.mo").write_bytes(LATIN1)
    message = one_line_error(run_cli("build", str(good), "--model", "N", "--out", str(tmp_path)))
    assert f"{tmp_path / 'S.mo'}:4: not UTF-8" in message
    # a folder that is not a package inside the library folder is not read by rumoca
    (tmp_path / "S.mo").unlink()
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "S.mo").write_bytes(LATIN1)
    assert run_cli("build", str(good), "--model", "N", "--out", str(tmp_path)).returncode == 0


def test_non_utf8_file_in_a_subpackage(tmp_path):
    root = tmp_path / "P"
    (root / "Sub").mkdir(parents=True)
    (root / "package.mo").write_text("package P\nend P;\n")
    (root / "A.mo").write_text("within P;\nmodel A\n  Real x(start = 1);\nequation\n  der(x) = -x;\nend A;\n")
    (root / "Sub" / "package.mo").write_text("within P;\npackage Sub\nend Sub;\n")
    (root / "Sub" / "S.mo").write_bytes(b"within P.Sub;\n" + LATIN1)
    assert rumoca_sources(root / "A.mo") == sorted([root / "A.mo", root / "package.mo",
                                                    root / "Sub" / "package.mo", root / "Sub" / "S.mo"])
    message = one_line_error(run_cli("build", str(root), "--model", "P.A", "--out", str(tmp_path)))
    assert f"{root / 'Sub' / 'S.mo'}:5: not UTF-8" in message


# item 9: temporary directories

POOL_SCRIPT = """
import multiprocessing, sys, tempfile
from pathlib import Path
from servolab import Plant

def extract(path):
    with Plant(path) as plant:
        plant.initialize({})
    return sorted(str(p) for p in Path(tempfile.gettempdir()).glob("servolab_fmu_*"))

if __name__ == "__main__":
    for method in ("spawn", "fork"):
        with multiprocessing.get_context(method).Pool(1) as pool:   # exit: terminate()
            seen = pool.apply(extract, (sys.argv[1],))
        print(method, len(seen))
"""


def test_terminated_pool_workers_leave_no_extraction(fmu, tmp_path):
    """Pool.terminate (the with-statement's exit) kills workers before their clean-up:
    their directories are removed by the next extraction or exit of a servolab process."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    script = tmp_path / "pool_script.py"      # a file: spawned workers import its functions
    script.write_text(POOL_SCRIPT)
    proc = subprocess.run([sys.executable, str(script), str(fmu("ServoLab.Plants.VoltageDrive"))],
                          capture_output=True, text=True, timeout=120, env={**os.environ, "TMPDIR": str(tmp)},
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["spawn", "1", "fork", "1"]     # each worker extracted one
    # the next servolab process to extract an FMU removes what is left (the script's own exit
    # usually has, unless the last terminated worker had not released its lock yet, or was
    # killed while removing its directory: the lock file goes last, so that is still reaped)
    nxt = subprocess.run([sys.executable, "-c", "import sys; from servolab import Plant; Plant(sys.argv[1]).free()",
                          str(fmu("ServoLab.Plants.VoltageDrive"))], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "TMPDIR": str(tmp)})
    assert nxt.returncode == 0, nxt.stderr
    assert sorted(p.name for p in tmp.iterdir()) == []


def _rewrite_fmu(source, target, edit):
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info, edit(info.filename, zin.read(info.filename)))
    return target


def _no_model_exchange(name, data):
    if name != "modelDescription.xml":
        return data
    return re.sub(rb"<ModelExchange .*?</ModelExchange>", b"", data, flags=re.S)


def _truncated_binary(name, data):
    return data[:100] if name.startswith("binaries/") else data


def _other_guid(name, data):
    return re.sub(rb'guid="\{[0-9a-f]', b'guid="{x', data) if name == "modelDescription.xml" else data


@pytest.mark.parametrize("edit,message", [(_no_model_exchange, "has no ModelExchange interface"),
                                          (_truncated_binary, "cannot load the binary"),
                                          (_other_guid, "fmi2Instantiate")])
def test_linearize_on_a_rejected_fmu_leaves_no_directory(fmu, tmp_path, monkeypatch, edit, message):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    bad = _rewrite_fmu(fmu("ServoLab.Plants.VoltageDrive"), tmp_path / "bad.fmu", edit)
    with pytest.raises(AnalysisError, match=message):
        linearize(bad, ["u"], ["w_l"])
    assert list(tmp.iterdir()) == []


@pytest.mark.parametrize("data", [b"[[fmu]\nmodel = 'x'\n", b"\xff\xfe not text"])
def test_manifest_not_toml_names_the_file(tmp_path, data):
    manifest = tmp_path / "manifest.toml"
    manifest.write_bytes(data)
    with pytest.raises(ModelError, match=r"manifest\.toml: (TOML syntax error in the manifest: .*line 1"
                                          r"|cannot read the manifest: .*utf-8)"):
        servolab.build_all(manifest)


def test_cli_output_into_a_closed_pipe_is_no_traceback():
    """`servolab ... | head`: the reader stops; the command exits 141 without a traceback."""
    script = ("import sys\nfrom servolab import cli\n"
              "class Closed:\n"
              "    def write(self, text): raise BrokenPipeError(32, 'Broken pipe')\n"
              "    def flush(self): pass\n"
              "    def fileno(self): return 1\n"
              "sys.stdout = Closed()\n"
              "sys.exit(cli.main(['regress', '--only', 'TwoLinkArm_free_swing']))\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[1], timeout=120)
    assert run.returncode == 141, run.stderr
    assert "Traceback" not in run.stderr


def test_removal_killed_midway_leaves_a_directory_the_next_reaper_removes(tmp_path, monkeypatch):
    """A pool worker can be terminated while it removes its extraction at exit: the lock file
    goes last, so what is left is still recognised and reaped (CI once kept such a folder)."""
    import shutil

    from servolab.sim import plant as plant_module
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    unzip = tempfile.mkdtemp(prefix=plant_module._PREFIX)
    fd = plant_module._lock(unzip)
    for sub in ("binaries", "sources"):
        os.makedirs(os.path.join(unzip, sub))
        Path(unzip, sub, "f.c").write_text("x")
    real_rmtree = shutil.rmtree

    def killed(path, *args, **kwargs):         # the worker dies in its first sub-folder
        raise SystemExit(15)
    monkeypatch.setattr(shutil, "rmtree", killed)
    with pytest.raises(SystemExit):
        plant_module._remove_extraction(unzip)
    os.close(fd)                                 # the process is gone: its lock is free
    monkeypatch.setattr(shutil, "rmtree", real_rmtree)
    assert os.path.exists(os.path.join(unzip, plant_module._LOCK_NAME))
    plant_module._reap_orphans()
    assert not os.path.exists(unzip)

"""``servolab sweep SPEC.toml``: outputs, resume, Dask local, and one-line errors naming file:line."""

import re

import pandas as pd
import pytest

from servolab.cli import main
from servolab.plotting import sweep_heatmap, sweep_lines

AVG = "ServoLab.Plants.AveragedDrive"

SPEC = """\
[case]
fmu = "{fmu}"
controller = "PI"
stop_time = 0.03

[controller]
kp = 0.02
ki = 0.5
sample_period = 1e-3
setpoint = 10.0
measurement = "w_l"
command = "m"
u_min = -1.0
u_max = 1.0

[axes]
kp = {{ log = [0.005, 0.1], n = 3 }}
L = [2e-5, 2e-4]

[[metrics]]
kind = "rms_error"
signal = "w_l"
reference = 10.0

[[metrics]]
kind = "final"
signal = "w_l"

[sweep]
seed = 3
"""


@pytest.fixture
def spec(fmu, tmp_path):
    def write(text=SPEC, name="spec.toml"):
        path = tmp_path / name
        path.write_text(text.format(fmu=fmu(AVG)))
        return path
    return write


def test_cli_sweep_writes_store_tables_plots_and_summary(spec, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(spec()), "--out", str(out), "--workers", "2"]) == 0
    printed = capsys.readouterr().out
    assert "6 points: 6 ok, 0 failed" in printed and "rms_error" in printed
    table = pd.read_parquet(out / "results.parquet")
    assert list(table.columns) == ["kp", "L", "seed", "rms_error", "final_w_l", "status",
                                   "error", "seconds"]
    assert len(table) == 6 and len(pd.read_csv(out / "results.csv")) == 6
    for png in ("heatmap_rms_error.png", "lines_final_w_l.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # again without --resume: refused; with --resume: nothing left to run, same table
    assert main(["sweep", str(spec()), "--out", str(out)]) == 1
    assert "--resume" in capsys.readouterr().err
    assert main(["sweep", str(spec()), "--out", str(out), "--resume", "--dask-local", "2"]) == 0
    again = pd.read_parquet(out / "results.parquet")
    assert again.drop(columns="seconds").equals(table.drop(columns="seconds"))
    # the same sweep on a fresh LocalCluster store gives the same table
    dask_out = tmp_path / "dask"
    assert main(["sweep", str(spec()), "--out", str(dask_out), "--dask-local", "2"]) == 0
    dask = pd.read_parquet(dask_out / "results.parquet")
    assert dask.drop(columns="seconds").equals(table.drop(columns="seconds"))


@pytest.mark.parametrize("edit,expected", [
    (lambda s: s.replace("L = [2e-5, 2e-4]", "Lx = [2e-5, 2e-4]"),
     r"spec.toml:18: \[axes\] Lx: unknown sweep axis 'Lx'.*did you mean 'L'"),
    (lambda s: s.replace('kind = "final"', 'kind = "finale"'),
     r"spec.toml:\d+: \[metrics\] kind: unknown metric kind 'finale'"),
    (lambda s: s.replace('controller = "PI"', 'controller = "PQ"'),
     r"spec.toml:3: \[case\] controller: unknown name 'PQ'"),
    (lambda s: s.replace("stop_time = 0.03", "stop_time = 0.03\nstoptime = 1"),
     r"spec.toml:5: \[case\] stoptime: unknown key"),
    (lambda s: s.replace("seed = 3", "seed = = 3"), r"spec.toml: TOML syntax error.*line 30"),
    (lambda s: s.replace('fmu = "', 'fmu = "nowhere/'), r"\[case\] fmu: FMU .* not found"),
    (lambda s: s.replace("[axes]", "[axis]"), r"spec.toml:\d+: \[axis\]: unknown table"),
])
def test_cli_sweep_errors_are_one_line_naming_file_line_and_key(spec, tmp_path, capsys, edit,
                                                                expected):
    path = spec(edit(SPEC))
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("servolab: error: ") and "Traceback" not in err
    assert err.count("servolab: error") == 1
    assert re.search(expected, err), err


def test_plots_of_a_table(tmp_path):
    table = pd.DataFrame({"a": [1.0, 1.0, 2.0, 2.0], "b": [10, 20, 10, 20],
                          "m": [0.1, 0.2, 0.3, float("nan")],
                          "status": ["ok", "ok", "ok", "failed"]})
    sweep_lines(table, "a", "m", hue="b", path=tmp_path / "l.png")
    ax = sweep_heatmap(table, "a", "b", "m", path=tmp_path / "h.png", annotate=True)
    assert ax.images[0].get_array().shape == (2, 2)
    assert (tmp_path / "h.png").stat().st_size > 5000
    from servolab.errors import ConfigurationError

    with pytest.raises(ConfigurationError, match="no column"):
        sweep_lines(table, "a", "zz")

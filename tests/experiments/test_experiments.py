"""The experiments in experiments/ run as functions in a quick mode and write their
PNG and CSV files.  Expected values come from the independent loop of
test_analysis (closed-form plant, control.c2d) where numbers are checked."""

import csv
import math

import numpy as np
import pytest

MODEL = "ServoLab.Plants.VoltageDrive"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def check_png(path):
    assert path.exists() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_step_response(fmu, tmp_path, experiment):
    mod = experiment("step_response")
    out = mod.run(tmp_path, fmu=fmu(MODEL), stop_time=0.08)
    check_png(tmp_path / "step_response.png")
    header, rows = read_csv(tmp_path / "step_response.csv")
    assert header[0] == "time" and "PD_cosim" in header and "PD_predicted" in header
    assert len(rows) == 81
    h, metrics = read_csv(tmp_path / "step_response_metrics.csv")
    assert h[:3] == ["controller", "source", "rise_time_s"] and len(metrics) == 6
    for kind, err in out["max_error_pct"].items():
        assert err < 0.5, kind
    pd = {r[1]: r for r in metrics if r[0] == "PD"}
    assert float(pd["co-simulated (samples)"][3]) == pytest.approx(
        float(pd["predicted (samples)"][3]), abs=0.05)


def test_bode(fmu, tmp_path, experiment):
    mod = experiment("bode")
    out = mod.run(tmp_path, fmu=fmu(MODEL), sample_periods=(1e-3, 2e-3), n_frequencies=4,
                  f_min=5.0, periods=3)
    check_png(tmp_path / "bode.png")
    header, rows = read_csv(tmp_path / "bode.csv")
    assert header[:3] == ["sample_period_s", "delay_s", "frequency_hz"] and len(rows) == 8
    assert out["max_db"] < 0.5 and out["max_deg"] < 3.0


def test_sampling_delay(fmu, tmp_path, experiment):
    mod = experiment("sampling_delay")
    out = mod.run(tmp_path, fmu=fmu(MODEL), sample_periods=[1e-3, 4e-3],
                  delay_fractions=(0.0, 1.0), stop_time=0.15, measure_margin=False)
    check_png(tmp_path / "sampling_delay.png")
    header, rows = read_csv(tmp_path / "sampling_delay.csv")
    assert len(rows) == 4 and header[0] == "sample_period_s"
    col = {h: [float(r[i]) for r in rows] for i, h in enumerate(header)}
    # co-simulation and prediction agree on stability, and at every stable point
    assert col["stable_pred"] == col["stable_cosim"]
    # 1 ms is stable for both delays; 4 ms with a full-period delay is not
    stab = {(ts, fr): s for ts, fr, s in zip(col["sample_period_s"], col["delay_fraction"],
                                             col["stable_pred"])}
    assert stab[(1e-3, 0.0)] == stab[(1e-3, 1.0)] == stab[(4e-3, 0.0)] == 1
    assert stab[(4e-3, 1.0)] == 0
    b = out["boundary"][1.0]
    assert b is not None and 1e-3 < b < 4e-3 and out["boundary"][0.0] is None
    assert out["max_error_pct"] < 0.5
    assert all(math.isfinite(v) for v, s in zip(col["overshoot_pct_cosim"], col["stable_cosim"])
               if s)


def test_sampling_delay_measured_phase_margin(fmu, tmp_path, experiment):
    mod = experiment("sampling_delay")
    out = mod.run(tmp_path, fmu=fmu(MODEL), sample_periods=[1e-3], delay_fractions=(0.5,),
                  stop_time=0.1, measure_margin=True)
    row = dict(zip(mod.HEADER, out["rows"][0]))
    # five points around the crossover, linear interpolation: within 0.5 deg
    assert row["phase_margin_deg_cosim"] == pytest.approx(row["phase_margin_deg_pred"], abs=0.5)
    assert np.isfinite(row["crossover_hz_pred"])


def test_voltage_drive_step_example(fmu, tmp_path):
    """``servolab demo``'s example: after 0.2 s (19 mechanical time constants) the joint runs at
    the steady state of u = R i + Kt r w_l, Kt i = b w_l / r (DCMotor defaults, hand-solved)."""
    from servolab.examples import voltage_drive_step

    result = voltage_drive_step(fmu(MODEL), tmp_path, u=12.0, stop_time=0.2)
    check_png(tmp_path / "voltage_drive_step.png")
    header, rows = read_csv(tmp_path / "voltage_drive_step.csv")
    assert header == ["time", "i", "w_m", "w_l", "phi_l", "tau_m"] and len(rows) == 2001
    R, Kt, r, b = 1.9, 0.0134, 66.0, 0.01
    w_l = 12.0 / (R * b / (r * Kt) + Kt * r)
    assert result["w_l"][-1] == pytest.approx(w_l, rel=2e-3)
    assert result["i"][-1] == pytest.approx(b * w_l / (r * Kt), rel=2e-3)

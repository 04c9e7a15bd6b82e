"""The issue-4 experiments run (quick=True) and write their PNG and CSV files."""

import csv

import pytest

PWM, AVG, GATE = ("ServoLab.Plants.PWMDrive", "ServoLab.Plants.AveragedDrive",
                  "ServoLab.Plants.GateDrive")


def _csv_rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def _check_outputs(out, stem, extra_csv=()):
    png = out / f"{stem}.png"
    assert png.is_file() and png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in (f"{stem}.csv",) + tuple(extra_csv):
        rows = _csv_rows(out / name)
        assert len(rows) >= 3, name
        assert all(len(r) == len(rows[0]) for r in rows), name


def test_pwm_ripple_quick(fmu, tmp_path, experiment):
    mod = experiment("pwm_ripple")
    res = mod.run(tmp_path, fmu=fmu(PWM), quick=True)
    _check_outputs(tmp_path, "pwm_ripple", ["pwm_ripple_traces.csv"])
    assert res["max_rel_error"] < 1e-2


def test_freewheeling_quick(fmu, tmp_path, experiment):
    mod = experiment("freewheeling")
    res = mod.run(tmp_path, fmu=fmu(GATE), quick=True)
    _check_outputs(tmp_path, "freewheeling", ["freewheeling_peaks.csv"])
    assert res["clamp_error"] < 0.02            # Ron·i of the conducting diode
    assert abs(res["i_end"]) < 1e-9
    for fw, Goff, _i0, peak, expected, rel, _t_zero in res["peaks"]:
        assert abs(rel) < 1e-3, (fw, Goff, peak, expected)


def test_bridge_modes_quick(fmu, tmp_path, experiment):
    mod = experiment("bridge_modes")
    res = mod.run(tmp_path, fmu=fmu(GATE), quick=True)
    _check_outputs(tmp_path, "bridge_modes")
    measured, analytic = res["decay"][4]             # brake: decays within the quick run
    assert measured == pytest.approx(analytic, rel=1e-2)
    assert abs(res["coast_current_end"]) < 1e-4


def test_switched_vs_averaged_quick(fmu, tmp_path, experiment):
    mod = experiment("switched_vs_averaged")
    res = mod.run(tmp_path, fmu=fmu(PWM), avg_fmu=fmu(AVG), quick=True)
    _check_outputs(tmp_path, "switched_vs_averaged", ["switched_vs_averaged_step.csv"])
    for row in res["step"]:
        assert abs(row[3]) < 1e-2 and abs(row[6]) < 1e-2, row

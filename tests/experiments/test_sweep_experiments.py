"""The sweep-engine experiments ripple_map and stability_map run in their quick settings and
write their PNG and CSV; expected values are closed forms (exact RL ripple) and the
independently predicted loop (python-control), never the engine itself."""

import csv

PWM, VOLT = "ServoLab.Plants.PWMDrive", "ServoLab.Plants.VoltageDrive"


def _check_outputs(out, stem, n_rows):
    png = out / f"{stem}.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    with open(out / f"{stem}.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) == n_rows + 1 and all(len(r) == len(rows[0]) for r in rows)


def test_ripple_map_quick(fmu, tmp_path, experiment):
    res = experiment("ripple_map").run(tmp_path, fmu=fmu(PWM), quick=True)
    table = res["table"]
    _check_outputs(tmp_path, "ripple_map", 18)
    assert set(table.status) == {"ok"} and set(table.rotor) == {"locked", "free"}
    # locked rotor: the exact RL form to 2e-4; free rotor: the speed ripple of the back EMF
    # adds up to ~2 % at 1 kHz with a small L, and vanishes at high frequency
    assert res["max_rel_error"]["locked"] < 2e-4
    assert res["max_rel_error"]["free"] < 3e-2
    fast = table[(table.rotor == "free") & (table.f_pwm > 3e4)]
    assert fast.rel_error_vs_exact.abs().max() < 1e-3


def test_stability_map_quick(fmu, tmp_path, experiment):
    res = experiment("stability_map").run(tmp_path, fmu=fmu(VOLT), sample_periods=[1e-3, 4.5e-3],
                                          delay_fractions=(0.0, 1.0), gains=(200.0, 350.0),
                                          stop_time=0.15)
    table = res["table"]
    _check_outputs(tmp_path, "stability_map", 8)
    assert set(table.status) == {"ok"} and res["agreement"] == 1.0
    # README: with a full-period delay the default PD (kp = 350) goes unstable for Ts > 2.78 ms
    assert 2.77e-3 < res["boundary"][(1.0, 350.0)] < 2.79e-3
    assert res["boundary"][(0.0, 350.0)] is None
    assert res["boundary"][(1.0, 200.0)] > res["boundary"][(1.0, 350.0)]
    assert not table[(table.delay_fraction == 1.0) & (table.sample_period == 4.5e-3)].stable.any()

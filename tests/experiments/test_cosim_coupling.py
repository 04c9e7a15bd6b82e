"""experiments/cosim_coupling.py in quick mode: its files, and the orders and energy errors it
measures against the expectations of the coupling schemes (~1 with ZOH, ~2 with linear)."""

import csv
import math


def test_cosim_coupling_quick(experiment, fmu, tmp_path):
    study = experiment("cosim_coupling")
    out = study.run(tmp_path, quick=True,
                    drive_fmu=fmu("ServoLab.Plants.CompliantVoltageDrive"),
                    arm_fmu=fmu("ServoLab.Plants.SplitTwoLinkArm"),
                    robot_fmu=fmu("ServoLab.Plants.CompliantTwoAxisRobot"))
    assert (tmp_path / "cosim_coupling.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / "cosim_coupling.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 * 3 and all(r["stable"] == "True" for r in rows)
    for (scheme, extrapolation), order in out["orders"].items():
        expected = 1.0 if extrapolation == "zoh" else 2.0
        assert abs(order - expected) < 0.35, (scheme, extrapolation, order)
    for scheme, extrapolation in study.SCHEMES:
        energy = [abs(float(r["energy_error_J"])) for r in rows
                  if (r["scheme"], r["extrapolation"]) == (scheme, extrapolation)]
        if (scheme, extrapolation) == ("iterative", "linear"):
            assert max(energy) < 1e-8       # converged trapezoidal exchange: none created
        else:
            assert energy[-1] < energy[0] and not math.isnan(energy[-1])

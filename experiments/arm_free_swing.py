"""The 2-link arm swinging freely under gravity: TwoLinkArm vs the seed closed form, and energy.

``TwoLinkArm`` (no damping, no torques) is released from rest at several poses
(stretched horizontal, hanging off the vertical, bent at a right angle, folded
near q2 = pi, bent the other way) and run in Co-Simulation.  The reference is
the seed closed form, eq 7.1.11-7.1.13 (H11 from the Lagrangian derivation
7.2), written out in this file and integrated by scipy (DOP853, rtol 1e-12):
it shares nothing with the FMU.  Reported per pose: the largest joint-angle
difference, the tube ratio of q1 and q2 (largest distance outside the
reference's tube, rel 0.002 as the regression tests, over the tube
half-width: <= 1 passes), and the total energy drift relative to the potential-energy scale
``g (m1 lc1 + m2 (l1 + lc2))``.  Writes ``arm_free_swing.png`` (angles, FMU
vs closed form; energy drift) and ``arm_free_swing.csv`` (one row per pose)
and ``arm_free_swing_traces.csv`` (every trace).

    python experiments/arm_free_swing.py [out_dir] [--quick]
"""

import math
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from servolab import Plant, examples
from servolab.plotting import pyplot, save_figure
from servolab.regression import tube_check
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"

#: the plant's default parameters (PartialTwoLinkArm)
ARM = dict(l1=0.3, l2=0.25, lc1=0.15, lc2=0.125, m1=1.0, m2=0.6, I1=0.0075, I2=0.003125, g=9.81)

#: release poses (q1_0, q2_0) [rad] and their names
POSES = {
    "stretched horizontal": (0.0, 0.0),
    "hanging, 0.4 rad off": (-math.pi / 2 + 0.4, 0.0),
    "right-angle elbow": (0.5, math.pi / 2),
    "folded (q2 = pi - 0.05)": (0.3, math.pi - 0.05),
    "bent back (q2 = -2.5)": (math.pi / 4, -2.5),
}
HEADER = ["pose", "q1_0", "q2_0", "max_abs_dq1_rad", "max_abs_dq2_rad", "tube_ratio_q1",
          "tube_ratio_q2", "energy_drift_rel", "tolerance"]


def closed_form_rhs(p):
    """f(t, [q1, q2, w1, w2]) of eq 7.1.11 without torques, written from the seed."""
    l1, lc1, lc2, m1, m2, I1, I2, g = (p[k] for k in ("l1", "lc1", "lc2", "m1", "m2", "I1",
                                                       "I2", "g"))

    def rhs(t, x):
        q1, q2, w1, w2 = x
        c2 = math.cos(q2)
        H11 = m1 * lc1 ** 2 + I1 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * c2) + I2
        H12 = m2 * (lc2 ** 2 + l1 * lc2 * c2) + I2
        H22 = m2 * lc2 ** 2 + I2
        h = m2 * l1 * lc2 * math.sin(q2)
        G1 = m1 * g * lc1 * math.cos(q1) + m2 * g * (l1 * math.cos(q1) + lc2 * math.cos(q1 + q2))
        G2 = m2 * g * lc2 * math.cos(q1 + q2)
        r1 = h * w2 ** 2 + 2 * h * w1 * w2 - G1
        r2 = -h * w1 ** 2 - G2
        det = H11 * H22 - H12 ** 2
        return [w1, w2, (H22 * r1 - H12 * r2) / det, (H11 * r2 - H12 * r1) / det]

    return rhs


def energy(p, q1, q2, w1, w2):
    """Kinetic + potential energy [J] from the seed's H(q) and the centres of mass."""
    c2 = np.cos(q2)
    H11 = p["m1"] * p["lc1"] ** 2 + p["I1"] + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2
                                                          + 2 * p["l1"] * p["lc2"] * c2) + p["I2"]
    H12 = p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"]
    H22 = p["m2"] * p["lc2"] ** 2 + p["I2"]
    T = 0.5 * (H11 * w1 ** 2 + 2 * H12 * w1 * w2 + H22 * w2 ** 2)
    V = p["g"] * (p["m1"] * p["lc1"] * np.sin(q1)
                  + p["m2"] * (p["l1"] * np.sin(q1) + p["lc2"] * np.sin(q1 + q2)))
    return T + V


def energy_scale(p):
    return p["g"] * (p["m1"] * p["lc1"] + p["m2"] * (p["l1"] + p["lc2"]))


def closed_form(p, q0, times):
    sol = solve_ivp(closed_form_rhs(p), (0.0, float(times[-1])), [q0[0], q0[1], 0.0, 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12, t_eval=times)
    return sol.y


def run(out_dir, show=False, quick=False, fmu=None, poses=None, stop_time=None, interval=2e-3,
        tolerance=1e-10):
    """Run the study; returns ``{"rows": rows, "max_angle_error": rad, "max_tube_ratio": ratio,
    "max_energy_drift": rel}`` (worst over the poses)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("TwoLinkArm", MANIFEST, fmu)
    poses = dict(POSES) if poses is None else dict(poses)
    if quick:
        poses = {k: v for k, v in poses.items() if k in list(POSES)[::2]} or poses
    stop = float(stop_time if stop_time is not None else (1.0 if quick else 5.0))
    times = np.arange(0, int(round(stop / interval)) + 1) * interval
    plt = pyplot(show)
    scale = energy_scale(ARM)
    names = ["q1", "q2", "w1", "w2"]

    rows, traces = [], {"time": times}
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
    for j, (label, q0) in enumerate(poses.items()):
        with Plant.open(fmu, {"q1_0": q0[0], "q2_0": q0[1], "b1": 0.0, "b2": 0.0},
                        tolerance=tolerance) as arm:
            y = np.vstack([arm.get(names)[None, :], arm.sample(times[1:], names)]).T
        ref = closed_form(ARM, q0, times)
        dq = np.abs(y[:2] - ref[:2]).max(axis=1)
        tubes = [tube_check(times, ref[i], times, y[i]).max_tube_ratio for i in range(2)]
        E = energy(ARM, *y)
        drift = (E - E[0]) / scale
        rows.append([label, float(q0[0]), float(q0[1]), float(dq[0]), float(dq[1]),
                     float(tubes[0]), float(tubes[1]), float(np.abs(drift).max()), tolerance])
        key = f"pose{j}"
        for i, n in enumerate(names):
            traces[f"{key}_{n}_fmu"] = y[i]
            traces[f"{key}_{n}_closed_form"] = ref[i]
        traces[f"{key}_energy_J"] = E
        c = f"C{j}"
        ax1.plot(times, y[0], color=c, lw=1.2, label=label)
        ax1.plot(times[::25], ref[0][::25], "o", color=c, mfc="none", ms=4)
        ax2.plot(times, y[1], color=c, lw=1.2)
        ax2.plot(times[::25], ref[1][::25], "o", color=c, mfc="none", ms=4)
        ax3.plot(times, drift, color=c, lw=1.2)
    ax1.set_ylabel("q1 [rad]")
    ax2.set_ylabel("q2 [rad]")
    ax3.set_ylabel("(E - E0) / (g (m1 lc1 + m2 (l1 + lc2)))")
    ax3.set_xlabel("time [s]")
    ax1.legend(fontsize=8, loc="upper right", title="lines: FMU, circles: closed form (scipy)")
    for ax in (ax1, ax2, ax3):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"TwoLinkArm released from rest (no damping), tolerance {tolerance:g}: "
                 f"max |dq| = {max(max(r[3], r[4]) for r in rows):.2g} rad, "
                 f"energy drift <= {max(r[7] for r in rows):.2g}")
    save_figure(fig, out_dir / "arm_free_swing.png", show)
    write_csv(out_dir / "arm_free_swing.csv", HEADER, rows)
    cols = list(traces)
    write_csv(out_dir / "arm_free_swing_traces.csv", cols,
              np.column_stack([traces[c] for c in cols]).tolist())
    print_table(["pose", "max|dq1|", "max|dq2|", "tube q1", "tube q2", "E drift"],
                [[r[0], r[3], r[4], r[5], r[6], r[7]] for r in rows])
    return {"rows": rows, "max_angle_error": max(max(r[3], r[4]) for r in rows),
            "max_tube_ratio": max(max(r[5], r[6]) for r in rows),
            "max_energy_drift": max(r[7] for r in rows)}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    run(args[0] if args else "out/arm_free_swing", quick="--quick" in sys.argv)

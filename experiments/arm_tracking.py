"""A quintic joint move of the 2-link arm under three controllers at 1 kHz (TwoLinkArm).

The arm starts hanging 0.2 rad off the vertical and makes a quintic point-to-point
move (``servolab.robot.PointToPoint``) to a raised, bent pose, then holds it.
Three controllers of ``servolab.robot`` drive the joint torques ``tau1, tau2``
at 1 kHz with exact angle and speed feedback:

* independent joint PID (no model; the coupling is a disturbance to each loop),
* PD + gravity compensation,
* computed torque (exact model, ``Kp = w²``, ``Kd = 2 w``, w = 20 rad/s).

For each: the tracking errors, the torques each joint sees from the other
link's motion, from the measured state (the inertial coupling ``H12 q̈2`` /
``H21 q̈1``, the Coriolis/centrifugal ``C(q, q̇) q̇`` and the gravity ``G(q)`` of
``servolab.robot``), the tip path against the desired one, and stick-figure
snapshots of the arm.  Writes ``arm_tracking.png``, ``arm_tracking.csv`` (the
samples of every controller) and ``arm_tracking_metrics.csv``.

    python experiments/arm_tracking.py [out_dir] [--quick]
"""

import math
import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import examples, robot
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
ARM = robot.ArmParameters()          # the plant's defaults
Q_START = (-math.pi / 2 + 0.2, 0.0)
Q_END = (0.4, 1.3)
METRIC_HEADER = ["controller", "max_abs_e1_rad", "max_abs_e2_rad", "rms_e1_rad", "rms_e2_rad",
                 "final_abs_e1_rad", "final_abs_e2_rad", "max_tip_error_m", "max_abs_tau1_Nm",
                 "max_abs_tau2_Nm", "max_coupling_inertial_1_Nm", "max_coupling_inertial_2_Nm",
                 "max_coriolis_1_Nm", "max_coriolis_2_Nm", "max_gravity_1_Nm",
                 "max_gravity_2_Nm", "final_tau1_Nm", "final_tau2_Nm"]


def controllers(sample_period, move, model=ARM):
    """The three controllers of the module docstring, by name."""
    w = 20.0
    return {
        "independent PID": robot.IndependentJointPID(
            [120.0, 40.0], [600.0, 200.0], [8.0, 2.5], sample_period, move,
            derivative_filter=2e-3),
        "PD + gravity": robot.PDGravity([120.0, 40.0], [8.0, 2.5], sample_period, move,
                                        model=model),
        "computed torque": robot.ComputedTorque(w * w, 2 * w, sample_period, move, model=model),
    }


def coupling_torques(arm, q, qd, qdd):
    """Per joint: inertial coupling from the other joint's acceleration, C(q, q̇) q̇, G(q)."""
    H = robot.inertia_matrix(arm, q)
    inertial = np.array([H[0, 1] * qdd[1], H[1, 0] * qdd[0]])
    return inertial, robot.coriolis_vector(arm, q, qd), robot.gravity(arm, q)


def run(out_dir, show=False, quick=False, fmu=None, sample_period=1e-3, duration=None,
        hold=None, q_start=Q_START, q_end=Q_END):
    """Run the experiment; returns ``{"metrics": {controller: {metric: value}}, "rows": rows}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("TwoLinkArm", MANIFEST, fmu)
    duration = float(duration if duration is not None else (0.6 if quick else 1.0))
    hold = float(hold if hold is not None else (0.4 if quick else 1.0))
    stop = duration + hold
    move = robot.PointToPoint(q_start, q_end, duration, profile="quintic")
    plt = pyplot(show)
    start = {"q1_0": q_start[0], "q2_0": q_start[1]}

    fig = plt.figure(figsize=(15, 11))
    gs = fig.add_gridspec(3, 3)
    ax_e1, ax_e2 = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])
    ax_c1, ax_c2 = fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[1, 1])
    ax_tau = fig.add_subplot(gs[2, 0:2])
    ax_tip = fig.add_subplot(gs[0:2, 2])
    ax_stick = fig.add_subplot(gs[2, 2])

    rows, metrics, columns = [], {}, {}
    for j, (name, ctrl) in enumerate(controllers(sample_period, move).items()):
        res = servolab.cosimulate(fmu, ctrl, stop_time=stop, start_values=start,
                                  output_interval=sample_period)
        s = res.samples
        t = s["time"]
        ref = move(t)
        q = np.array([s["q1"], s["q2"]])
        qd = np.array([s["w1"], s["w2"]])
        qdd = np.gradient(qd, t, axis=1)
        e = ref.position - q
        tip = np.array([s["x"], s["y"]])
        tip_ref = robot.tip_position(ARM, ref.position)
        inertial, coriolis, grav = coupling_torques(ARM, q, qd, qdd)
        tau = np.array([s["tau1"], s["tau2"]])
        m = dict(zip(METRIC_HEADER[1:], [
            *np.abs(e).max(axis=1), *np.sqrt(np.mean(e ** 2, axis=1)), *np.abs(e[:, -1]),
            float(np.hypot(*(tip - tip_ref)).max()), *np.abs(tau).max(axis=1),
            *np.abs(inertial).max(axis=1), *np.abs(coriolis).max(axis=1),
            *np.abs(grav).max(axis=1), *tau[:, -1]]))
        metrics[name] = {k: float(v) for k, v in m.items()}
        rows.append([name, *[metrics[name][k] for k in METRIC_HEADER[1:]]])
        key = name.replace(" ", "_").replace("+", "").replace("__", "_")
        columns.setdefault("time", t)
        columns.setdefault("q1_ref", ref.position[0])
        columns.setdefault("q2_ref", ref.position[1])
        for n, v in (("q1", q[0]), ("q2", q[1]), ("e1", e[0]), ("e2", e[1]), ("tau1", tau[0]),
                     ("tau2", tau[1]), ("x", tip[0]), ("y", tip[1]),
                     ("inertial1", inertial[0]), ("inertial2", inertial[1]),
                     ("coriolis1", coriolis[0]), ("coriolis2", coriolis[1]),
                     ("gravity1", grav[0]), ("gravity2", grav[1])):
            columns[f"{key}_{n}"] = v
        c = f"C{j}"
        ax_e1.plot(t, e[0] * 1e3, color=c, label=name)
        ax_e2.plot(t, e[1] * 1e3, color=c, label=name)
        ax_tau.plot(t, tau[0], color=c, label=f"{name}: tau1")
        ax_tau.plot(t, tau[1], color=c, ls="--", label=f"{name}: tau2")
        ax_tip.plot(tip[0], tip[1], color=c, label=name)
        if j == len(controllers(sample_period, move)) - 1:
            for ax, k in ((ax_c1, 0), (ax_c2, 1)):
                ax.plot(t, inertial[k], label=f"inertial H{k + 1}{2 - k} q''{2 - k}")
                ax.plot(t, coriolis[k], label="Coriolis/centrifugal (C q')" + f"{k + 1}")
                ax.plot(t, grav[k], label=f"gravity G{k + 1}")
                ax.set_title(f"torques joint {k + 1} sees ({name} run)", fontsize=9)
            snaps = np.linspace(0, duration, 7)
            for k, ts in enumerate(snaps):
                i = int(np.argmin(np.abs(t - ts)))
                elbow, tp = robot.forward_kinematics(ARM, q[:, i])
                shade = 0.25 + 0.75 * k / (len(snaps) - 1)
                ax_stick.plot([0, elbow[0], tp[0]], [0, elbow[1], tp[1]], "-o",
                              color=(0.1, 0.2, shade), ms=3, lw=2)
                ax_stick.annotate(f"{ts:.2f}s", tp, fontsize=7, xytext=(3, 3),
                                  textcoords="offset points")
    ax_tip.plot(tip_ref[0], tip_ref[1], "k:", lw=1.5, label="desired (FK of the reference)")
    for ax, lab in ((ax_e1, "e1 = q1_ref - q1 [mrad]"), (ax_e2, "e2 = q2_ref - q2 [mrad]"),
                    (ax_c1, "joint 1 [N m]"), (ax_c2, "joint 2 [N m]"),
                    (ax_tau, "commanded torque [N m]")):
        ax.set_ylabel(lab)
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
        ax.axvline(duration, color="0.6", ls=":", lw=1)
        ax.legend(fontsize=7)
    ax_tip.set_aspect("equal")
    ax_tip.set_xlabel("x [m]")
    ax_tip.set_ylabel("y [m]")
    ax_tip.set_title("tip path", fontsize=9)
    ax_tip.legend(fontsize=7)
    ax_tip.grid(True, alpha=0.3)
    ax_stick.set_aspect("equal")
    ax_stick.plot(0, 0, "ks", ms=6)
    ax_stick.set_title("computed torque: the arm during the move", fontsize=9)
    ax_stick.grid(True, alpha=0.3)
    fig.suptitle(f"TwoLinkArm, quintic move {tuple(round(v, 3) for v in q_start)} -> "
                 f"{tuple(q_end)} rad in {duration:g} s, controllers at "
                 f"{1 / sample_period:g} Hz")
    save_figure(fig, out_dir / "arm_tracking.png", show)
    cols = list(columns)
    write_csv(out_dir / "arm_tracking.csv", cols,
              np.column_stack([columns[c] for c in cols]).tolist())
    write_csv(out_dir / "arm_tracking_metrics.csv", METRIC_HEADER, rows)
    print_table(["controller", "max|e1|", "max|e2|", "rms e1", "rms e2", "tip err [m]",
                 "max|tau1|", "max|tau2|"],
                [[r[0], r[1], r[2], r[3], r[4], r[7], r[8], r[9]] for r in rows])
    return {"metrics": metrics, "rows": rows, "q_end": tuple(q_end)}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    run(args[0] if args else "out/arm_tracking", quick="--quick" in sys.argv)

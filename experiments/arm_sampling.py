"""Tracking error and stability of the arm's joint loops vs sample period and computation delay.

The arm version of ``sampling_delay.py``: ``TwoLinkArm`` makes the quintic move
of ``arm_tracking.py`` and holds the end pose under two controllers of
``servolab.robot`` -- PD + gravity compensation and computed torque (exact
model) -- for sample periods 0.5-16 ms and computation delays 0, Ts/2 and Ts.
The co-simulations run through the sweep engine (``servolab.sweep`` with a
``CosimCase``).  Per point: the largest tracking error during the move, the
RMS error, the error left at the end and whether the loop is stable in the
co-simulation at the end pose (no failure, the torques off their limits
TAU_MAX over the last quarter of the hold -- an unstable loop ends in a
saturated limit cycle -- and the error there below 0.1 rad and below the
error at the start of the hold).

Prediction: the loop linearized at the end pose, at rest -- the plant from
``servolab.analysis.linearize`` of the FMU (inputs tau1, tau2; states and
outputs q1, q2, w1, w2), discretized exactly with the delay
(``analysis.discretize``), closed by the controller's state feedback at the
sample: PD + gravity ``tau = -Kp dq - Kd dw + dG/dq dq``, computed torque
``tau = H (-Kp dq - Kd dw) + dG/dq dq`` (H, G of the controller's model).  Its
largest |pole| gives the predicted stability at the end pose (compared with
the co-simulated hold); the same at five poses frozen along the path gives
``stable_pred_path`` (the loop's gains relative to the inertia change with the
pose: a loop stable at the end pose can be unstable at the start, which shows
as torque saturation during the move, ``saturated_move``).  The boundary in
Ts per delay (end pose) is found by bisection.  Writes ``arm_sampling.png`` and ``arm_sampling.csv``.

    python experiments/arm_sampling.py [out_dir] [--quick]
"""

import math
import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import analysis, examples, robot
from servolab.plotting import pyplot, save_figure
from servolab.sim.cases import CosimCase
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
ARM = robot.ArmParameters()
Q_START = (-math.pi / 2 + 0.2, 0.0)
Q_END = (0.4, 1.3)
DURATION, HOLD = 0.8, 1.2
TAU_MAX = 15.0          # N m: bounds the unstable runs (the stable moves need < 5)
KINDS = ("PD + gravity", "computed torque")
PD_KP, PD_KD = (120.0, 40.0), (8.0, 2.5)
CT_W = 20.0             # computed torque: Kp = w^2, Kd = 2 w
SAMPLE_PERIODS = np.array([0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0]) * 1e-3
DELAY_FRACTIONS = (0.0, 0.5, 1.0)
HEADER = ["controller", "sample_period_s", "delay_fraction", "delay_s", "stable_pred",
          "stable_cosim", "max_pole_abs", "stable_pred_path", "max_pole_abs_path",
          "saturated_move", "max_abs_error_move_rad", "rms_error_rad", "final_abs_error_rad",
          "status"]
PATH_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)   # poses along the move for the frozen-pose prediction


def make_controller(kind="PD + gravity", sample_period=1e-3, duration=DURATION,
                    q_start=Q_START, q_end=Q_END):
    """The controller `kind` (one of KINDS) tracking the quintic move."""
    move = robot.PointToPoint(q_start, q_end, duration)
    if kind == "PD + gravity":
        return robot.PDGravity(PD_KP, PD_KD, sample_period, move, model=ARM, tau_max=TAU_MAX)
    if kind == "computed torque":
        return robot.ComputedTorque(CT_W ** 2, 2 * CT_W, sample_period, move, model=ARM,
                                    tau_max=TAU_MAX)
    raise ValueError(f"unknown controller {kind!r}: one of {KINDS}")


def linear_plants(fmu, move, fractions=PATH_FRACTIONS):
    """The arm linearized at rest at poses along the move (``analysis.linearize`` of the FMU)."""
    poses = [move(move.t0 + f * move.duration).position for f in fractions]
    return [(q, analysis.linearize(fmu, ["tau1", "tau2"], ["q1", "q2", "w1", "w2"],
                                   start_values={"q1_0": q[0], "q2_0": q[1]})) for q in poses]


def feedback_gain(kind, q):
    """K with tau = -K [dq; dw] (linearized at rest at pose q)."""
    Kg = np.empty((2, 2))
    h = 1e-6
    for j in range(2):
        dq = np.zeros(2)
        dq[j] = h
        Kg[:, j] = (robot.gravity(ARM, np.add(q, dq)) - robot.gravity(ARM, np.subtract(q, dq))) / (2 * h)
    if kind == "PD + gravity":
        kp, kd = np.diag(PD_KP), np.diag(PD_KD)
    else:
        H = robot.inertia_matrix(ARM, q)
        kp, kd = H * CT_W ** 2, H * 2 * CT_W
    return np.hstack([kp - Kg, kd])


def max_pole(plant, K, Ts, delay):
    """Largest |pole| of the sampled, delayed loop tau[k] = -K y[k]."""
    d = analysis.discretize(plant, Ts, delay)
    A, B, C = (np.asarray(M) for M in (d.A, d.B, d.C))
    return float(np.max(np.abs(np.linalg.eigvals(A - B @ K @ C))))


def boundary(plant, K, frac, lo, hi):
    """Smallest Ts in [lo, hi] at which the loop goes unstable (None if it never does)."""
    grid = np.geomspace(lo, hi, 40)
    rho = [max_pole(plant, K, T, frac * T) - 1 for T in grid]
    for a, b, ra, rb in zip(grid[:-1], grid[1:], rho[:-1], rho[1:]):
        if ra < 0 <= rb:
            while b - a > 1e-9:
                mid = 0.5 * (a + b)
                a, b = (mid, b) if max_pole(plant, K, mid, frac * mid) < 1 else (a, mid)
            return 0.5 * (a + b)
    return None


def run(out_dir, show=False, quick=False, fmu=None, sample_periods=None, delay_fractions=None,
        kinds=KINDS, executor="processes", workers=None):
    """Run the study; returns ``{"rows": rows, "boundary": {(kind, frac): Ts or None},
    "agree": bool (prediction and co-simulation agree on every point's stability)}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("TwoLinkArm", MANIFEST, fmu)
    if sample_periods is None:
        sample_periods = [1e-3, 8e-3] if quick else SAMPLE_PERIODS
    if delay_fractions is None:
        delay_fractions = (0.0, 1.0) if quick else DELAY_FRACTIONS
    duration, hold = (0.5, 0.7) if quick else (DURATION, HOLD)
    stop = duration + hold
    sample_periods = [float(t) for t in sample_periods]
    delay_fractions = [float(f) for f in delay_fractions]
    plt = pyplot(show)

    start = {"q1_0": Q_START[0], "q2_0": Q_START[1]}
    move = robot.PointToPoint(Q_START, Q_END, duration)
    plants = linear_plants(fmu, move)
    plant = plants[-1][1]
    case = CosimCase(fmu, make_controller, {"duration": duration}, start_values=start,
                     stop_time=stop, output_interval=4e-3,
                     keep_samples=["q1", "q2", "tau1", "tau2"])
    table = servolab.sweep(case, {"kind": list(kinds), "delay_fraction": delay_fractions,
                                  "sample_period": sample_periods},
                           executor=executor, workers=workers, progress=False)
    kept = table.attrs["arrays"]

    rows = []
    for index, point in table.iterrows():
        kind, frac, Ts = point["kind"], float(point["delay_fraction"]), float(point["sample_period"])
        rho = max_pole(plant, feedback_gain(kind, Q_END), Ts, frac * Ts)
        rho_path = max(max_pole(p, feedback_gain(kind, q), Ts, frac * Ts) for q, p in plants)
        nan = math.nan
        e_move = rms = e_end = nan
        stable_c = saturated = False
        if point["status"] == "ok":
            s = kept[index]["samples"]
            t = s["time"]
            e = np.abs(move(t).position - np.array([s["q1"], s["q2"]])).max(axis=0)
            during = t <= duration
            first = (t > duration) & (t <= duration + hold / 4)
            last = t >= stop - hold / 4
            e_move = float(e[during].max())
            rms = float(np.sqrt(np.mean(e ** 2)))
            e_end = float(e[-1])
            tau = np.abs(np.array([s["tau1"], s["tau2"]])).max(axis=0)
            saturated = bool(tau[during].max() >= TAU_MAX * (1 - 1e-9))
            stable_c = bool(np.all(np.isfinite(e)) and e[last].max() < 0.1
                            and e[last].max() < max(e[first].max(), 1e-9)
                            and tau[last].max() < TAU_MAX * (1 - 1e-9))
        rows.append([kind, Ts, frac, frac * Ts, int(rho < 1), int(stable_c), rho,
                     int(rho_path < 1), rho_path, int(saturated), e_move, rms, e_end,
                     str(point["status"])])
    lo, hi = 0.25e-3, 40e-3
    bounds = {(kind, frac): boundary(plant, feedback_gain(kind, Q_END), frac, lo, hi)
              for kind in kinds for frac in delay_fractions}

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), sharey=True)
    for ax, kind in zip(axes, kinds):
        for j, frac in enumerate(delay_fractions):
            sel = [r for r in rows if r[0] == kind and r[2] == frac]
            ts = np.array([r[1] for r in sel]) * 1e3
            err = np.array([r[10] for r in sel])
            ok = np.array([r[5] for r in sel], bool)
            c = f"C{j}"
            ax.loglog(ts[ok], err[ok], "o-", color=c, label=f"delay {frac:g} Ts")
            if (~ok).any():
                ax.loglog(ts[~ok], np.full((~ok).sum(), 1.0), "X", color=c, mec="red", ms=10,
                          label=f"delay {frac:g} Ts: unstable (co-simulated)")
            b = bounds[(kind, frac)]
            if b is not None:
                ax.axvline(b * 1e3, color=c, ls="--", lw=1)
        ax.set_title(f"{kind}" + (f" (Kp {PD_KP}, Kd {PD_KD})" if kind == "PD + gravity"
                                  else f" (w = {CT_W:g} rad/s)"), fontsize=10)
        ax.set_xlabel("sample period Ts [ms]  (dashed: predicted stability boundary)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("max |q_ref - q| during the move [rad]")
    fig.suptitle(f"TwoLinkArm quintic move in {duration:g} s: tracking error and stability vs "
                 "sampling and computation delay")
    save_figure(fig, out_dir / "arm_sampling.png", show)
    write_csv(out_dir / "arm_sampling.csv", HEADER, rows)
    print_table(["controller", "Ts_ms", "delay/Ts", "stable p/c", "|pole|", "path p/sat",
                 "|pole| path", "max e move", "rms e", "final e"],
                [[r[0], r[1] * 1e3, r[2], f"{r[4]}/{r[5]}", r[6], f"{r[7]}/{r[9]}", r[8],
                  r[10], r[11], r[12]] for r in rows])
    for (kind, frac), b in bounds.items():
        print(f"{kind}, delay {frac:g} Ts: " + (f"unstable for Ts > {b * 1e3:.3f} ms" if b
                                                 else "stable over 0.25-40 ms"))
    return {"rows": rows, "boundary": bounds, "agree": all(r[4] == r[5] for r in rows)}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    run(args[0] if args else "out/arm_sampling", quick="--quick" in sys.argv)

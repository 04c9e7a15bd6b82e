"""Coupling error of the split robot: Jacobi, Gauss–Seidel and iterative schemes vs macro step.

The split robot — two ``CompliantVoltageDrive`` FMUs and the ``SplitTwoLinkArm`` FMU,
coupled by the master (``servolab.sim.system``) at the gears' torsional compliance — and
the monolithic ``CompliantTwoAxisRobot`` (the same equations as one FMU) run the same
quintic joint move under the same PD + gravity controller (``servolab.robot``, through the
voltage adapter) at Ts = 1 ms.  For each coupling scheme and extrapolation, at macro steps
h = Ts/1 … Ts/100:

* the tracking-error difference: max over the samples of ``|q_split − q_mono|`` (both
  joints; the tracking errors differ by exactly this);
* the interface energy error: ``E_B − E_A`` summed over both joints (``τ·ω`` integrated on
  the drive's and on the arm's side), absolute and relative to ``∫|τ·ω| dt``;
* stability: a run whose error exceeds 0.5 rad, turns non-finite or makes an FMU fail is
  unstable; the stability limit is the largest h below which every run was stable;
* the order: the slope of log(error) over log(h) on the three smallest steps.

Writes ``cosim_coupling.png`` (log-log error and energy error vs h) and
``cosim_coupling.csv``; prints the table and the measured orders.

    python experiments/cosim_coupling.py [out_dir] [--quick]
"""

import math
import sys
import time
from pathlib import Path

import numpy as np

import servolab
from servolab import examples, robot
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
TS = 1e-3
SCHEMES = [("jacobi", "zoh"), ("jacobi", "linear"), ("gauss-seidel", "zoh"),
           ("gauss-seidel", "linear"), ("iterative", "zoh"), ("iterative", "linear")]
HEADER = ["scheme", "extrapolation", "divisor", "macro_step_s", "stable", "max_abs_dq_rad",
          "rms_dq_rad", "energy_error_J", "relative_energy_error", "mean_iterations", "seconds"]
UNSTABLE_RAD = 0.5


def controller(split, move):
    """PD + gravity behind the voltage adapter on the split system's or the robot's names."""
    q = ("arm.q1", "arm.q2", "arm.w1", "arm.w2") if split else ("q1", "q2", "w1", "w2")
    u = ("drive1.u", "drive2.u") if split else ("u1", "u2")
    pd = robot.PDGravity([120.0, 40.0], [8.0, 2.5], TS, move,
                         feedback=robot.JointFeedback(q[:2], q[2:]))
    return robot.TorqueToVoltage(pd, inputs=u)


def measure(system, move, reference, stop, scheme, extrapolation, divisor):
    """One split run: the row of HEADER."""
    h = TS / divisor
    t0 = time.perf_counter()
    try:
        res = servolab.cosimulate_system(system, controller(True, move), stop_time=stop,
                                         tolerance=1e-8, macro_step=h, scheme=scheme,
                                         extrapolation=extrapolation)
    except servolab.ServoLabError:
        return [scheme, extrapolation, divisor, h, False] + [math.nan] * 5 + \
            [time.perf_counter() - t0]
    dq = np.concatenate([res.samples[f"arm.q{j}"] - reference.samples[f"q{j}"] for j in (1, 2)])
    err = float(np.max(np.abs(dq)))
    stable = bool(np.isfinite(err) and err < UNSTABLE_RAD)
    energy = sum(res.energy_error.values())
    exchanged = sum(float(np.sum(np.abs(arr["P_a"])) * h) for arr in res.interfaces.values())
    return [scheme, extrapolation, divisor, h, stable, err, float(np.sqrt(np.mean(dq ** 2))),
            energy, energy / exchanged if exchanged else math.nan,
            float(res.iterations.mean()), time.perf_counter() - t0]


def orders(rows):
    """Per scheme/extrapolation, the slope of log(error) over log(h) on the 3 smallest h."""
    out = {}
    for scheme, extrapolation in SCHEMES:
        pts = sorted((r[3], r[5]) for r in rows if r[0] == scheme and r[1] == extrapolation
                     and r[4] and r[5] > 0)[:3]
        if len(pts) >= 2:
            h, e = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
            out[(scheme, extrapolation)] = float(np.polyfit(h, e, 1)[0])
    return out


def stability_limits(rows):
    """Per scheme/extrapolation, the largest h with every smaller h stable (None if none)."""
    out = {}
    for key in SCHEMES:
        limit = None
        for r in sorted((r for r in rows if (r[0], r[1]) == key), key=lambda r: r[3]):
            if not r[4]:
                break
            limit = r[3]
        out[key] = limit
    return out


def plot(rows, path, show):
    plt = pyplot(show)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for scheme, extrapolation in SCHEMES:
        pts = sorted((r[3], r[5], abs(r[7])) for r in rows
                     if r[0] == scheme and r[1] == extrapolation and r[4])
        if not pts:
            continue
        h, e, w = zip(*pts)
        label = f"{scheme} / {extrapolation}"
        axes[0].loglog(h, e, "o-", label=label)
        axes[1].loglog(h, w, "o-", label=label)
    for ax, what in zip(axes, ("max |q_split − q_mono| [rad]", "|interface energy error| [J]")):
        ax.set_xlabel("macro step h [s]")
        ax.set_ylabel(what)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Split robot vs CompliantTwoAxisRobot, Ts = 1 ms")
    save_figure(fig, path, show)


def run(out_dir, show=False, quick=False, drive_fmu=None, arm_fmu=None, robot_fmu=None,
        divisors=None, stop_time=None):
    """Run the study; returns ``{"rows": rows, "orders": {...}, "stability": {...}}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    drive = examples.plant_fmu("CompliantVoltageDrive", MANIFEST, drive_fmu)
    arm = examples.plant_fmu("SplitTwoLinkArm", MANIFEST, arm_fmu)
    mono = examples.plant_fmu("CompliantTwoAxisRobot", MANIFEST, robot_fmu)
    divisors = divisors or ((5, 10, 20) if quick else (1, 2, 5, 10, 20, 50, 100))
    stop = float(stop_time or (0.1 if quick else 0.4))
    move = robot.PointToPoint([0.0, 0.0], [0.5, -0.4], duration=0.75 * stop, profile="quintic")
    reference = servolab.cosimulate(mono, controller(False, move), stop_time=stop,
                                    tolerance=1e-8)
    system = examples.split_robot(drive, arm)
    rows = [measure(system, move, reference, stop, scheme, extrapolation, k)
            for scheme, extrapolation in SCHEMES for k in divisors]
    write_csv(out_dir / "cosim_coupling.csv", HEADER, rows)
    plot(rows, out_dir / "cosim_coupling.png", show)
    print_table(["scheme", "extrap.", "Ts/h", "stable", "max|dq|", "energy err [J]", "rel.",
                 "iter.", "s"], [[r[0], r[1], r[2], r[4], r[5], r[7], r[8], r[9], r[10]]
                                 for r in rows])
    measured, limits = orders(rows), stability_limits(rows)
    for key in SCHEMES:
        limit = limits[key]
        print(f"{key[0]:>12} / {key[1]:<6}: measured order {measured.get(key, math.nan):.2f}, "
              f"stable for h <= {'none' if limit is None else f'{limit:g} s'}")
    return {"rows": rows, "orders": measured, "stability": limits}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    run(args[0] if args else "out/cosim_coupling", quick="--quick" in sys.argv)

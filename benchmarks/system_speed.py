"""Speed of the split robot (issue 13): the system master vs the monolithic FMU.

The same PD + gravity controller at 1 kHz (``servolab.robot``, through the voltage adapter)
and a quintic move, 1 s simulated:

1. the monolithic ``CompliantTwoAxisRobot`` under ``servolab.cosimulate`` (its solver takes
   the steps it needs; the master stops it at every output point, Ts/10);
2. the split robot (two ``CompliantVoltageDrive`` and ``SplitTwoLinkArm``) under
   ``servolab.cosimulate_system`` at h = Ts/10, for each scheme (Jacobi and Gauss–Seidel
   with ZOH and linear extrapolation, iterative with linear): wall time, real-time
   factor and the ratio to the monolithic run;
3. the bare FMUs of the split robot: the three instances stepped to every multiple of
   h with no exchange and inputs at rest (a lower bound of the FMUs' own cost).

Median of ``--repeat`` runs; the ratios are medians of per-repeat ratios, the split and
monolithic runs interleaved so that both see the same machine load.

    python benchmarks/system_speed.py [--repeat 3] [--fmu-dir DIR]

(OPENBLAS_NUM_THREADS=1 is set by the script itself before numpy loads.)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import servolab  # noqa: E402
from servolab import Plant, examples, robot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "fmus" / "manifest.toml"
TS = 1e-3
H = TS / 10
STOP = 1.0
SCHEMES = [("jacobi", "zoh"), ("jacobi", "linear"), ("gauss-seidel", "zoh"),
           ("gauss-seidel", "linear"), ("iterative", "linear")]


def controller(split):
    move = robot.PointToPoint([0.0, 0.0], [0.5, -0.4], duration=0.6, profile="quintic")
    q = ("arm.q1", "arm.q2", "arm.w1", "arm.w2") if split else ("q1", "q2", "w1", "w2")
    u = ("drive1.u", "drive2.u") if split else ("u1", "u2")
    pd = robot.PDGravity([120.0, 40.0], [8.0, 2.5], TS, move,
                         feedback=robot.JointFeedback(q[:2], q[2:]))
    return robot.TorqueToVoltage(pd, inputs=u)


def timed(function, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        function()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bare(drive, arm):
    plants = [Plant.open(drive), Plant.open(drive), Plant.open(arm)]
    try:
        n = int(round(STOP / H))
        for k in range(1, n + 1):
            for p in plants:
                p.step_to(k * H)
    finally:
        for p in plants:
            p.free()


def fmus(directory):
    names = ("CompliantTwoAxisRobot", "CompliantVoltageDrive", "SplitTwoLinkArm")
    if directory:
        return [Path(directory) / f"{n}.fmu" for n in names]
    return [examples.plant_fmu(n, MANIFEST) for n in names]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--fmu-dir", default=None, help="prebuilt FMUs (default: the manifest's)")
    args = parser.parse_args()
    mono, drive, arm = fmus(args.fmu_dir)
    system = examples.split_robot(drive, arm)
    mono_run = lambda: servolab.cosimulate(mono, controller(False), stop_time=STOP)  # noqa: E731
    t_bare = timed(lambda: bare(drive, arm), args.repeat)
    results = {key: [] for key in SCHEMES}
    t_mono, passes = [], {}
    for _ in range(args.repeat):        # interleaved, so that both see the same machine load
        t_mono.append(timed(mono_run, 1))
        for scheme, extrapolation in SCHEMES:
            t0 = time.perf_counter()
            res = servolab.cosimulate_system(system, controller(True), stop_time=STOP,
                                             macro_step=H, scheme=scheme,
                                             extrapolation=extrapolation)
            results[(scheme, extrapolation)].append((time.perf_counter() - t0, t_mono[-1]))
            passes[(scheme, extrapolation)] = float(res.iterations.mean())
    tm = statistics.median(t_mono)
    print(f"monolithic CompliantTwoAxisRobot: {tm:.3f} s for {STOP:g} s "
          f"({STOP / tm:.1f}x real time)")
    print(f"bare split FMUs, inputs at rest, doStep to every h = {H:g} s, no exchange: "
          f"{t_bare:.3f} s")
    for (scheme, extrapolation), runs in results.items():
        t = statistics.median(r[0] for r in runs)
        ratio = statistics.median(r[0] / r[1] for r in runs)
        print(f"split {scheme:>12} / {extrapolation:<6} h = Ts/10: {t:.3f} s "
              f"({STOP / t:.1f}x real time), {ratio:.2f}x the monolithic run"
              + (f", {passes[(scheme, extrapolation)]:.2f} passes per macro step"
                 if scheme == "iterative" else ""))

if __name__ == "__main__":
    main()

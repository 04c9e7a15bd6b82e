"""Speed of the arm plants (issue 8), side by side in one run (median of repeats).

1. TwoLinkArm, Co-Simulation, PD + gravity at 1 kHz (``servolab.cosimulate``,
   output every sample), a 1 s quintic move then holding, 3 s simulated:
   real-time factor (target >= 50x), with ``servolab.robot.PDGravity`` and with
   the same law written in plain Python floats (the controller's own cost is
   printed per call, and each plant's bare doStep loop with the runtime's
   solver statistics: steps, rejected, evaluations, events).  Against scipy ``solve_ivp`` on the seed
   closed form (eq 7.1.11-7.1.13) running the same sampled loop (RK45, rtol
   1e-8 as the FMU, one call per sample period, the same controller object):
   the ratio of wall times.  Also the free swing (no controller) as one call
   each: FMU ``doStep`` to 3 s vs one ``solve_ivp``.
2. TwoAxisRobot (voltages through ``TorqueToVoltage``) and TwoAxisRobotAveraged
   (the same as duties u/Vdc), same loop: real-time factors (target >= 30x).
3. TwoAxisRobotPWM, 20 kHz bipolar PWM per bridge, same loop, 0.2 s simulated:
   real-time factor (target >= 1x).  Also a bare Plant loop (1 ms doSteps with
   constant duties) for the master's share.
4. Build time of each arm plant into a fresh directory, median of 3 (target <= 10 s).

    OPENBLAS_NUM_THREADS=1 python benchmarks/arm_speed.py [--repeat 3] [--no-build]

(OPENBLAS_NUM_THREADS=1 is set by the script itself before numpy loads.)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import servolab  # noqa: E402
from servolab import Plant, examples, robot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "fmus" / "manifest.toml"
LIBRARY = ROOT / "modelica" / "ServoLab"
ARM = robot.ArmParameters()
Q_START, Q_END = (-math.pi / 2 + 0.2, 0.0), (0.4, 1.3)
START = {"q1_0": Q_START[0], "q2_0": Q_START[1]}
PLANTS = ("TwoLinkArm", "TwoAxisRobot", "TwoAxisRobotAveraged", "TwoAxisRobotPWM")


def median_of(repeat, fn):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def pd_gravity(Ts=1e-3):
    move = robot.PointToPoint(Q_START, Q_END, 1.0)
    return robot.PDGravity([30.0, 10.0], [2.0, 0.6], Ts, move, model=ARM)


class Duty:
    """Voltages u1, u2 of a controller as duties duty1, duty2 = u / Vdc."""

    def __init__(self, controller, Vdc=12.0):
        self.controller, self.Vdc = controller, Vdc

    @property
    def sample_period(self):
        return self.controller.sample_period

    def reset(self):
        self.controller.reset()

    def __call__(self, t, y):
        u = self.controller(t, y)
        return {"duty1": u["u1"] / self.Vdc, "duty2": u["u2"] / self.Vdc}


def controller_for(name):
    if name == "TwoLinkArm":
        return pd_gravity()
    volt = robot.TorqueToVoltage(pd_gravity())
    return volt if name == "TwoAxisRobot" else Duty(volt)


class LeanPDGravity:
    """The same law as pd_gravity() (+ TorqueToVoltage, + duties) in plain Python floats."""

    sample_period = 1e-3

    def __init__(self, output="tau", T=1.0, kp=(30.0, 10.0), kd=(2.0, 0.6)):
        self.output, self.T, self.kp, self.kd = output, T, kp, kd
        self.k = (ARM.m1 * ARM.lc1 + ARM.m2 * ARM.l1) * ARM.g
        self.k2 = ARM.m2 * ARM.g * ARM.lc2
        d = robot.DriveParameters()
        self.R, self.Kr = d.R, d.Kt * d.r

    def __call__(self, t, y):
        s = min(max(t / self.T, 0.0), 1.0)
        pos = s ** 3 * (10 - 15 * s + 6 * s * s)
        vel = 30 * s * s * (1 - s) ** 2 / self.T
        q1, q2, w1, w2 = y["q1"], y["q2"], y["w1"], y["w2"]
        g2 = self.k2 * math.cos(q1 + q2)
        tau = []
        for j, (q, w, g) in enumerate(((q1, w1, self.k * math.cos(q1) + g2), (q2, w2, g2))):
            r = Q_START[j] + pos * (Q_END[j] - Q_START[j])
            tau.append(self.kp[j] * (r - q) + self.kd[j] * (vel * (Q_END[j] - Q_START[j]) - w) + g)
        if self.output == "tau":
            return {"tau1": tau[0], "tau2": tau[1]}
        u = [max(-12.0, min(12.0, self.R * tau[j] / self.Kr + self.Kr * w)) for j, w in enumerate((w1, w2))]
        if self.output == "u":
            return {"u1": u[0], "u2": u[1]}
        return {"duty1": u[0] / 12.0, "duty2": u[1] / 12.0}


LEAN = {"TwoLinkArm": "tau", "TwoAxisRobot": "u", "TwoAxisRobotAveraged": "duty",
        "TwoAxisRobotPWM": "duty"}


def controller_cost(make, n=3000):
    """Wall time per call [s] of a controller alone, on fixed measurements."""
    c = make()
    y = {"q1": 0.1, "q2": 0.2, "w1": 0.01, "w2": 0.02}
    t0 = time.perf_counter()
    for k in range(n):
        c(k * 1e-3, y)
    return (time.perf_counter() - t0) / n


def solver_statistics(path, start, stop, controller=None, h=1e-3):
    """Wall time and the runtime's statistics line (steps, rejected, evaluations, events; logged
    by fmi2Terminate under logAll -- through fmpy's setDebugLogging, the Plant has no API for
    it) of a bare 1 ms doStep loop with fixed inputs, or of the closed loop with `controller`."""
    p = Plant(path)
    try:
        p._fmu.setDebugLogging(True, ["logAll"])
        t0 = time.perf_counter()
        if controller is None:
            p.initialize(start)
            for k in range(1, int(round(stop / h)) + 1):
                p.step_to(k * h)
        else:
            servolab.cosimulate(p, controller, stop_time=stop, start_values=start, output_interval=h)
        wall = time.perf_counter() - t0
        p._fmu.terminate()
        p._initialized = False
        line = [m for m in p.log if "solver statistics" in m]
        return wall, (line[-1].split("solver statistics ", 1)[-1] if line else "(no statistics logged)")
    finally:
        p.free()


def closed_form_rhs(p, tau):
    """The seed's eq 7.1.11 with held joint torques tau (a 2-list, changed between calls)."""
    def rhs(t, x):
        q1, q2, w1, w2 = x
        c2 = math.cos(q2)
        H11 = p.m1 * p.lc1 ** 2 + p.I1 + p.m2 * (p.l1 ** 2 + p.lc2 ** 2 + 2 * p.l1 * p.lc2 * c2) + p.I2
        H12 = p.m2 * (p.lc2 ** 2 + p.l1 * p.lc2 * c2) + p.I2
        H22 = p.m2 * p.lc2 ** 2 + p.I2
        h = p.m2 * p.l1 * p.lc2 * math.sin(q2)
        G1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * math.cos(q1) + p.m2 * p.g * p.lc2 * math.cos(q1 + q2)
        G2 = p.m2 * p.g * p.lc2 * math.cos(q1 + q2)
        r1 = tau[0] + h * w2 ** 2 + 2 * h * w1 * w2 - G1
        r2 = tau[1] - h * w1 ** 2 - G2
        det = H11 * H22 - H12 ** 2
        return [w1, w2, (H22 * r1 - H12 * r2) / det, (H11 * r2 - H12 * r1) / det]
    return rhs


def scipy_loop(stop, Ts=1e-3):
    """The sampled PD + gravity loop on the closed form: one solve_ivp per sample period."""
    ctrl = pd_gravity(Ts)
    ctrl.reset()
    tau = [0.0, 0.0]
    rhs = closed_form_rhs(ARM, tau)
    x = np.array([Q_START[0], Q_START[1], 0.0, 0.0])
    n = int(round(stop / Ts))
    x_mid = None
    for k in range(n):
        if k * Ts == 0.5:
            x_mid = x.copy()
        cmd = ctrl(k * Ts, {"q1": x[0], "q2": x[1], "w1": x[2], "w2": x[3]})
        tau[0], tau[1] = cmd["tau1"], cmd["tau2"]
        sol = solve_ivp(rhs, (k * Ts, (k + 1) * Ts), x, method="RK45", rtol=1e-8, atol=1e-10)
        x = sol.y[:, -1]
    return x, x_mid


def fmu_free_swing(path, stop):
    with Plant.open(path, START) as arm:
        arm.step_to(stop)
        return arm.get(["q1", "q2"])


def scipy_free_swing(stop):
    sol = solve_ivp(closed_form_rhs(ARM, [0.0, 0.0]), (0, stop), [*Q_START, 0.0, 0.0],
                    method="RK45", rtol=1e-8, atol=1e-10)
    return sol.y[:2, -1]


def bare_pwm_loop(path, stop, duty=(0.4, 0.1), h=1e-3):
    with Plant.open(path, {**START, "duty1": duty[0], "duty2": duty[1]}) as p:
        for k in range(1, int(round(stop / h)) + 1):
            p.step_to(k * h)
        return p.get(["q1"])


def build_times(repeat=3):
    """Median build time of each arm plant into a fresh directory."""
    out = {}
    for name in PLANTS:
        times = []
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                servolab.build_fmu(LIBRARY, f"ServoLab.Plants.{name}", Path(tmp))
                times.append(time.perf_counter() - t0)
        out[name] = statistics.median(times)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--stop", type=float, default=3.0, help="simulated time of the smooth plants [s]")
    ap.add_argument("--pwm-stop", type=float, default=0.2, help="simulated time of TwoAxisRobotPWM [s]")
    ap.add_argument("--no-build", action="store_true", help="skip the build times")
    args = ap.parse_args(argv)
    fmus = {name: examples.plant_fmu(name, MANIFEST) for name in PLANTS}
    stop, rep = args.stop, args.repeat

    results, lean = {}, {}
    for name in PLANTS[:3]:
        t, res = median_of(rep, lambda n=name: servolab.cosimulate(
            fmus[n], controller_for(n), stop_time=stop, start_values=START, output_interval=1e-3))
        results[name] = (t, res.samples)
        lean[name], _ = median_of(rep, lambda n=name: servolab.cosimulate(
            fmus[n], LeanPDGravity(LEAN[n]), stop_time=stop, start_values=START,
            output_interval=1e-3))
    cost_robot = controller_cost(lambda: controller_for("TwoAxisRobotAveraged"))
    cost_lean = controller_cost(lambda: LeanPDGravity("duty"))
    stats = {}
    for n, sv, st in (("TwoLinkArm", {"tau1": 2.0, "tau2": 0.5}, stop),
                      ("TwoAxisRobot", {"u1": 3.0, "u2": 1.0}, stop),
                      ("TwoAxisRobotPWM", {"duty1": 0.4, "duty2": 0.1, "f_pwm": 20e3}, args.pwm_stop)):
        stats[f"{n} bare 1 ms doStep loop (fixed inputs)"] = solver_statistics(
            fmus[n], {**START, **sv}, st)
        stats[f"{n} closed loop (lean controller)"] = solver_statistics(
            fmus[n], {**START, "f_pwm": 20e3} if n.endswith("PWM") else START, st,
            LeanPDGravity(LEAN[n]))
    t_scipy, x_scipy = median_of(rep, lambda: scipy_loop(stop))
    t_fs_fmu, _ = median_of(rep, lambda: fmu_free_swing(fmus["TwoLinkArm"], stop))
    t_fs_scipy, _ = median_of(rep, lambda: scipy_free_swing(stop))
    t_pwm, res_pwm = median_of(rep, lambda: servolab.cosimulate(
        fmus["TwoAxisRobotPWM"], controller_for("TwoAxisRobotPWM"), stop_time=args.pwm_stop,
        start_values={**START, "f_pwm": 20e3}, output_interval=1e-3))
    t_pwm_lean, _ = median_of(rep, lambda: servolab.cosimulate(
        fmus["TwoAxisRobotPWM"], LeanPDGravity("duty"), stop_time=args.pwm_stop,
        start_values={**START, "f_pwm": 20e3}, output_interval=1e-3))
    t_bare, _ = median_of(rep, lambda: bare_pwm_loop(fmus["TwoAxisRobotPWM"], args.pwm_stop))
    builds = {} if args.no_build else build_times()

    def verdict(ok):
        return "met" if ok else "MISSED"

    print(f"arm plants, median of {rep}, OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, "
          f"PD + gravity at 1 kHz (quintic move 1 s, then hold), output every sample")
    print(f"{'case':58s} {'sim [s]':>8s} {'wall [s]':>9s} {'x real time':>12s}  target")
    targets = {"TwoLinkArm": 50.0, "TwoAxisRobot": 30.0, "TwoAxisRobotAveraged": 30.0}
    for name in PLANTS[:3]:
        t = results[name][0]
        print(f"{name + ' CS + 1 kHz servolab.robot.PDGravity':58s} {stop:8.3g} {t:9.4f} "
              f"{stop / t:12.1f}  >= {targets[name]:g}x {verdict(stop / t >= targets[name])}")
        t = lean[name]
        print(f"{name + ' CS + 1 kHz lean Python PD + gravity':58s} {stop:8.3g} {t:9.4f} "
              f"{stop / t:12.1f}  >= {targets[name]:g}x {verdict(stop / t >= targets[name])}")
    print(f"{'  controller alone per call: PDGravity+TorqueToVoltage+duty':58s} {'':8s} "
          f"{cost_robot * 1e6:7.1f}us   lean: {cost_lean * 1e6:.1f} us")
    for name, (wall, line) in stats.items():
        print(f"  {name}: {wall:.4f} s wall; {line}")
    print(f"{'scipy solve_ivp closed form, same sampled loop (RK45)':58s} {stop:8.3g} {t_scipy:9.4f} "
          f"{stop / t_scipy:12.1f}  ratio scipy/FMU = {t_scipy / results['TwoLinkArm'][0]:.1f}x")
    s_arm = results["TwoLinkArm"][1]
    k_mid = int(np.argmin(np.abs(s_arm["time"] - 0.5)))
    dq = max(abs(x_scipy[1][0] - s_arm["q1"][k_mid]), abs(x_scipy[1][1] - s_arm["q2"][k_mid]))
    print(f"{'  (joint angles FMU vs scipy at t = 0.5 s differ by)':58s} {dq:.2g} rad "
          "(both take one Dormand-Prince step per sample)")
    print(f"{'TwoLinkArm free swing, one doStep to the end':58s} {stop:8.3g} {t_fs_fmu:9.4f} "
          f"{stop / t_fs_fmu:12.1f}")
    print(f"{'scipy solve_ivp free swing, one call (RK45)':58s} {stop:8.3g} {t_fs_scipy:9.4f} "
          f"{stop / t_fs_scipy:12.1f}  ratio scipy/FMU = {t_fs_scipy / t_fs_fmu:.1f}x")
    print(f"{'TwoAxisRobotPWM 20 kHz/bridge + 1 kHz Python controller':58s} {args.pwm_stop:8.3g} "
          f"{t_pwm:9.4f} {args.pwm_stop / t_pwm:12.2f}  >= 1x {verdict(args.pwm_stop / t_pwm >= 1)}")
    print(f"{'TwoAxisRobotPWM 20 kHz/bridge + 1 kHz lean Python PD + gravity':58s} {args.pwm_stop:8.3g} "
          f"{t_pwm_lean:9.4f} {args.pwm_stop / t_pwm_lean:12.2f}  >= 1x {verdict(args.pwm_stop / t_pwm_lean >= 1)}")
    print(f"{'TwoAxisRobotPWM bare Plant loop, 1 ms doSteps, fixed duties':58s} {args.pwm_stop:8.3g} "
          f"{t_bare:9.4f} {args.pwm_stop / t_bare:12.2f}")
    for name, t in builds.items():
        print(f"{'build ' + name:58s} {'':8s} {t:9.2f} {'':12s}  <= 10 s {verdict(t <= 10)}")
    return {"rtf": {n: stop / results[n][0] for n in PLANTS[:3]}, "rtf_lean": {n: stop / lean[n] for n in lean},
            "rtf_pwm": args.pwm_stop / t_pwm,
            "scipy_ratio": t_scipy / results["TwoLinkArm"][0], "free_swing_ratio": t_fs_scipy / t_fs_fmu,
            "builds": builds, "final_pwm_q1": float(res_pwm.samples["q1"][-1])}


if __name__ == "__main__":
    main()

"""Switch-level vs averaged H-bridges on the two-axis robot: current ripple and the tip jitter it causes.

``TwoAxisRobotPWM`` (bipolar sawtooth PWM, switch-level bridges with
free-wheeling diodes) and ``TwoAxisRobotAveraged`` run under the same 1 kHz
controller: PD + gravity compensation (``servolab.robot.PDGravity``) holding
a pose against gravity, its torques mapped to armature voltages by the static
motor model (``servolab.robot.TorqueToVoltage``) and to duties ``u / Vdc``.
For each PWM frequency, over a window in steady state:

* the armature current ripple per joint (peak-to-peak within each PWM
  period, averaged over the window; the trace has 40 points per period, so a
  peak between two of them reads low by up to slope * T/40, ~2 % for a
  duty whose edge falls mid-way) against the exact steady-state ripple of
  the square wave into R + 2 Ron, L (``servolab.analysis.ripple_exact``,
  with the mean duty) -- the averaged bridges have none;
* the tip jitter: the tip position and velocity minus their one-PWM-period
  moving average (what the PWM adds on top of the motion), peak-to-peak of
  its magnitude, and an estimate from the torque ripple ``Kt r Δi``
  (a triangle) acting on the arm's inertia at the pose plus the reflected
  rotor inertias: velocity ripple ``J M⁻¹ Δτ T / 8``;
* the difference of the mean currents and of the mean tip position between
  the two plants (what averaging misses).

Writes ``arm_pwm.png`` (current and tip traces of both plants at one
frequency; ripple and jitter vs f) and ``arm_pwm.csv`` (one row per frequency).

    python experiments/arm_pwm.py [out_dir] [--quick]
"""

import math
import sys
import time as _time
from pathlib import Path

import numpy as np

import servolab
from servolab import analysis, examples, robot
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
ARM = robot.ArmParameters()
DRIVE = robot.DriveParameters()                   # R, Kt, r of both drives (the plants' defaults)
L_ARM, IM, RON, VDC = 65e-6, 5.8e-7, 1e-3, 12.0    # the plants' L1 = L2, Im1 = Im2, Ron, Vdc
M_DRIVE2, I_DRIVE2 = 0.15, 2e-5                    # drive 2's housing at the elbow
Q_HOLD = (-1.0, 0.8)
FREQUENCIES = (5e3, 10e3, 20e3, 40e3, 80e3)
POINTS_PER_PERIOD = 40
HEADER = ["f_pwm_hz", "duty1_mean", "duty2_mean", "ripple_i1_A", "ripple_i2_A",
          "ripple_i1_expected_A", "ripple_i2_expected_A", "ripple_i1_averaged_A",
          "ripple_i2_averaged_A", "tip_jitter_m", "tip_velocity_jitter_m_s",
          "tip_velocity_jitter_estimate_m_s", "mean_i1_diff_A", "mean_i2_diff_A",
          "mean_tip_diff_m", "wall_time_pwm_s"]


class DutyAdapter:
    """A voltage controller (inputs u1, u2) driving duty inputs: duty_j = u_j / Vdc."""

    def __init__(self, controller, Vdc=VDC, inputs=("duty1", "duty2")):
        self.controller, self.Vdc, self.inputs = controller, float(Vdc), tuple(inputs)

    @property
    def sample_period(self):
        return self.controller.sample_period

    def reset(self):
        self.controller.reset()

    def __call__(self, t, y):
        u = self.controller(t, y)
        return {name: u[v] / self.Vdc for name, v in zip(self.inputs, ("u1", "u2"))}


def make_controller(sample_period=1e-3, q=Q_HOLD):
    """PD + gravity holding `q`, through the static motor model, as duties."""
    pd = robot.PDGravity([30.0, 10.0], [1.0, 0.3], sample_period, q, model=ARM)
    return DutyAdapter(robot.TorqueToVoltage(pd, DRIVE, u_max=VDC))


def moving_average(y, n):
    """Centred moving average over n samples (valid part, length len(y) - n + 1)."""
    c = np.cumsum(np.concatenate([[0.0], y]))
    return (c[n:] - c[:-n]) / n


def period_ripple(t, y, T, t0, t1):
    """Mean peak-to-peak of y within each whole period [t0 + kT, t0 + (k+1)T) inside [t0, t1]."""
    k = np.floor((t - t0) / T + 1e-9).astype(int)
    sel = (t >= t0) & (t < t1)
    pp = [np.ptp(y[sel & (k == i)]) for i in np.unique(k[sel])]
    return float(np.mean(pp)) if pp else math.nan


def principal_ptp(a, b):
    """Peak-to-peak of the 2-D residual (a, b) along its principal direction."""
    X = np.vstack([a, b])
    u = np.linalg.svd(X, full_matrices=False)[0][:, 0]
    return float(np.ptp(u @ X))


def velocity_jitter_estimate(ripples, q, f):
    """|J M⁻¹ Δτ| T / 8 with Δτ_j = Kt r Δi_j and M = H(q) + reflected rotor inertias."""
    arm = robot.ArmParameters(m1=ARM.m1, m2=ARM.m2, I1=ARM.I1, I2=ARM.I2)
    H = robot.inertia_matrix(arm, q)
    # drive 2's housing mass at the elbow adds m_d l1^2 + I_d to H11; the rotors r^2 Im
    H = H + np.diag([M_DRIVE2 * ARM.l1 ** 2 + I_DRIVE2, 0.0])
    H = H + np.diag([DRIVE.r ** 2 * IM, DRIVE.r ** 2 * IM])
    dtau = DRIVE.Kt * DRIVE.r * np.asarray(ripples)
    dqd = np.linalg.solve(H, dtau) / (8 * f)
    return float(np.linalg.norm(robot.jacobian(ARM, q) @ dqd))


def run(out_dir, show=False, quick=False, fmu=None, fmu_averaged=None, frequencies=None,
        sample_period=1e-3, settle=None, window=None, tolerance=None):
    """Run the study; returns ``{"rows": rows, "by_f": {f: {column: value}}}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("TwoAxisRobotPWM", MANIFEST, fmu)
    fmu_avg = examples.plant_fmu("TwoAxisRobotAveraged", MANIFEST, fmu_averaged)
    if frequencies is None:
        frequencies = (10e3, 40e3) if quick else FREQUENCIES
    settle = float(settle if settle is not None else (4e-3 if quick else 20e-3))
    window = float(window if window is not None else (4e-3 if quick else 20e-3))
    stop = settle + window
    start = {"q1_0": Q_HOLD[0], "q2_0": Q_HOLD[1]}
    plt = pyplot(show)

    rows, shown = [], None
    for f in frequencies:
        T = 1.0 / f
        dt = T / POINTS_PER_PERIOD
        t0 = _time.perf_counter()
        pwm = servolab.cosimulate(fmu, make_controller(sample_period), stop_time=stop,
                                  start_values={**start, "f_pwm": f}, output_interval=dt,
                                  tolerance=tolerance)
        wall = _time.perf_counter() - t0
        avg = servolab.cosimulate(fmu_avg, make_controller(sample_period), stop_time=stop,
                                  start_values={**start, "f_pwm": f}, output_interval=dt)
        tr, ta = pwm.trace, avg.trace
        _, iu = np.unique(tr["time"], return_index=True)
        tr = tr[iu]
        _, ia = np.unique(ta["time"], return_index=True)
        ta = ta[ia]
        t = tr["time"]
        w_sel = t >= settle - 1e-12
        duty = [float(np.mean(pwm.samples[n][pwm.samples["time"] >= settle]))
                for n in ("duty1", "duty2")]
        rip = [period_ripple(t, tr[n], T, settle, stop) for n in ("i1", "i2")]
        rip_avg = [period_ripple(ta["time"], ta[n], T, settle, stop) for n in ("i1", "i2")]
        expected = [analysis.ripple.ripple_exact(d, 1, 1, VDC, L_ARM, f, DRIVE.R + 2 * RON)
                    for d in duty]
        n = POINTS_PER_PERIOD
        tw = t[w_sel]
        res = {}
        for name in ("x", "y", "vx", "vy"):
            yw = tr[name][w_sel]
            res[name] = yw[n // 2: n // 2 + len(yw) - n + 1] - moving_average(yw, n)
        jit = principal_ptp(res["x"], res["y"])
        vjit = principal_ptp(res["vx"], res["vy"])
        est = velocity_jitter_estimate(rip, Q_HOLD, f)
        mean_i = [float(np.mean(tr[k][w_sel]) - np.mean(ta[k][ta["time"] >= settle - 1e-12]))
                  for k in ("i1", "i2")]
        tip_diff = float(np.hypot(np.mean(tr["x"][w_sel]) - np.mean(ta["x"][ta["time"] >= settle]),
                                  np.mean(tr["y"][w_sel]) - np.mean(ta["y"][ta["time"] >= settle])))
        rows.append([float(f), *duty, *rip, *expected, *rip_avg, jit, vjit, est, *mean_i, tip_diff,
                     wall])
        if shown is None or f == 20e3:
            shown = (f, tr, ta, tw, res)
    by_f = {r[0]: dict(zip(HEADER, r)) for r in rows}

    f_s, tr, ta, tw, res = shown
    fig, axes = plt.subplots(2, 2, figsize=(13, 8.5))
    z = tr["time"] >= stop - 5.0 / f_s
    za = ta["time"] >= stop - 5.0 / f_s
    ax = axes[0, 0]
    for k, c in (("i1", "C0"), ("i2", "C1")):
        ax.plot(tr["time"][z] * 1e3, tr[k][z], color=c, label=f"{k} PWM")
        ax.plot(ta["time"][za] * 1e3, ta[k][za], color=c, ls="--", label=f"{k} averaged")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("armature current [A]")
    ax.set_title(f"last 5 PWM periods at {f_s / 1e3:g} kHz", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[0, 1]
    m = len(res["vx"])
    ax.plot(tw[POINTS_PER_PERIOD // 2:][:m][-5 * POINTS_PER_PERIOD:] * 1e3,
            np.hypot(res["vx"], res["vy"])[-5 * POINTS_PER_PERIOD:] * 1e6, color="C2")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("|tip velocity - 1-period mean| [um/s]")
    ax.set_title("tip velocity jitter (PWM)", fontsize=9)
    f_arr = np.array([r[0] for r in rows])
    ax = axes[1, 0]
    for j, c in ((0, "C0"), (1, "C1")):
        ax.loglog(f_arr, [r[3 + j] for r in rows], "o", color=c, label=f"i{j + 1} ripple, PWM")
        ax.loglog(f_arr, [r[5 + j] for r in rows], "-", color=c,
                  label=f"i{j + 1} exact RL ripple (mean duty)")
    ax.set_xlabel("f_pwm [Hz]")
    ax.set_ylabel("peak-to-peak current ripple [A]")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    ax.loglog(f_arr, [r[10] for r in rows], "o-", color="C2", label="tip velocity jitter [m/s]")
    ax.loglog(f_arr, [r[11] for r in rows], "--", color="C2", label="estimate J M^-1 dtau T/8")
    ax.loglog(f_arr, [r[9] for r in rows], "s-", color="C3", label="tip position jitter [m]")
    ax.set_xlabel("f_pwm [Hz]")
    ax.legend(fontsize=7)
    for a in axes.flat:
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"TwoAxisRobotPWM vs TwoAxisRobotAveraged holding q = {Q_HOLD} rad under PD + "
                 f"gravity at {1 / sample_period:g} Hz (bipolar sawtooth PWM, Vdc = {VDC:g} V)")
    save_figure(fig, out_dir / "arm_pwm.png", show)
    write_csv(out_dir / "arm_pwm.csv", HEADER, rows)
    print_table(["f_kHz", "duty1", "duty2", "di1 [A]", "di1 exp", "di2 [A]", "di2 exp",
                 "tip jit [m]", "v jit [m/s]", "v est", "wall [s]"],
                [[r[0] / 1e3, r[1], r[2], r[3], r[5], r[4], r[6], r[9], r[10], r[11], r[15]]
                 for r in rows])
    return {"rows": rows, "by_f": by_f}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    run(args[0] if args else "out/arm_pwm", quick="--quick" in sys.argv)

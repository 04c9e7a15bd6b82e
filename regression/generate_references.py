"""Write the independent references of regression/cases.toml (regression/reference/*.csv).

Nothing here runs servolab's compiler, FMUs, co-simulation master, controllers or
analysis: every trace is computed with numpy/scipy from the plant equations of the
lecture notes and the controller's difference equation as documented, so the cases
check servolab against an independent solution.  (servolab.regression.write_reference
is used only to write the file format.)

* VoltageDrive (eq 2.1.1-2.1.4, 2.2.2, 2.2.5), linear with x = (i, w_m, phi_m):
      L di/dt = u - R i - Kt w_m,   J dw_m/dt = Kt i - (b/r^2) w_m,   J = Im + Il/r^2
  solved exactly by the matrix exponential of the system augmented with the
  piecewise-constant input (closed form of a linear ODE).
* Sampled loops: the same exact solution between input changes; the controller
  u_k = kp e_k + I_k + D_k with I_k = I_{k-1} + ki T e_k (backward Euler) and
  D_k = a D_{k-1} - kd/(Tf + T) (y_k - y_{k-1}), a = Tf/(Tf + T), y_{-1} = y_0
  (derivative on the measurement); u_k applied at t_k + d, the input 0 before.
* AveragedDrive (t_dead = 0): the same motor fed by m Vdc behind 2 Ron.
* GateDrive: forward/reverse = +-Vdc behind 2 Ron, brake = armature shorted through
  2 Ron; coast: the current commutates into the diodes and dies within microseconds
  (back EMF < Vdc + 2 Vknee), then the motor spins down on the bearing damping alone
  (i = 0, J dw_m/dt = -(b/r^2) w_m).
* TwoLinkArm free swing: eq 7.1.11-7.1.13 (as in tests/library/test_arm.py) integrated
  by scipy's DOP853 at rtol = atol = 1e-12.

    python regression/generate_references.py [CASE ...]
"""

import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from servolab.regression import write_reference

HERE = Path(__file__).resolve().parent
SCRIPT = "regression/generate_references.py"
MOTOR = dict(R=1.9, L=65e-6, Kt=13.4e-3, Im=5.8e-7, r=66.0, Il=2e-3, b=1e-2)
VDC, RON = 12.0, 1e-3
ARM = dict(l1=0.3, l2=0.25, lc1=0.15, lc2=0.125, m1=1.0, m2=0.6, I1=0.0075, I2=0.003125, g=9.81)


def motor_matrices(R_extra=0.0, p=MOTOR):
    """A, B of x = (i, w_m, phi_m), input u [V]."""
    R, L, Kt, r = p["R"] + R_extra, p["L"], p["Kt"], p["r"]
    J = p["Im"] + p["Il"] / r**2
    A = np.array([[-R / L, -Kt / L, 0.0], [Kt / J, -p["b"] / r**2 / J, 0.0], [0.0, 1.0, 0.0]])
    return A, np.array([1.0 / L, 0.0, 0.0])


def propagate(A, B, x, u, h):
    """Exact state after h [s] with the constant input u."""
    n = len(x)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B * u
    return (expm(M * h) @ np.append(x, 1.0))[:n]


def outputs(x, p=MOTOR):
    i, w_m, phi_m = x
    return {"i": i, "w_m": w_m, "phi_m": phi_m, "w_l": w_m / p["r"], "phi_l": phi_m / p["r"]}


def grid(stop, h, time_range=None):
    t = np.arange(int(np.floor(stop / h * (1 + 1e-12))) + 1) * h
    if time_range is not None:
        t = t[(t >= time_range[0] * (1 - 1e-12)) & (t <= time_range[1])]
    return t


def open_loop(times, steps, R_extra=0.0):
    """Outputs at `times` for piecewise-constant u: steps = [(t, u), ...] from rest."""
    A, B = motor_matrices(R_extra)
    x, t, u, s = np.zeros(3), 0.0, 0.0, 0
    rows = []
    for tk in times:
        while s < len(steps) and steps[s][0] <= tk:
            x, t = propagate(A, B, x, u, steps[s][0] - t), steps[s][0]
            u, s = steps[s][1], s + 1
        x, t = propagate(A, B, x, u, tk - t), tk
        rows.append(outputs(x))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def sampled_loop(stop, Ts, delay, kp, ki, kd, Tf, setpoint, measurement, gain=1.0, R_extra=0.0):
    """Samples y_k and commands of a PID on the motor; the FMU input is gain * command."""
    A, B = motor_matrices(R_extra)
    n = int(np.floor(stop / Ts * (1 + 1e-12)))
    a, bd = Tf / (Tf + Ts), kd / (Tf + Ts)
    x, u_held, integ, D, y_prev = np.zeros(3), 0.0, 0.0, 0.0, None
    ts, ys, us = [], [], []
    for k in range(n + 1):
        y = outputs(x)[measurement]
        e = setpoint - y
        y_prev = y if y_prev is None else y_prev
        integ += ki * Ts * e
        D = a * D - bd * (y - y_prev)
        y_prev = y
        u = kp * e + integ + D
        ts.append(k * Ts), ys.append(y), us.append(u)
        if delay == 0.0:
            u_held = u
            x = propagate(A, B, x, gain * u_held, Ts)
        else:
            x = propagate(A, B, x, gain * u_held, delay)
            u_held = u
            x = propagate(A, B, x, gain * u_held, Ts - delay)
    return np.array(ts), np.array(ys), np.array(us)


def arm_free_swing(times, x0, p=ARM):
    def rhs(t, s):
        q1, q2, w1, w2 = s
        c2 = np.cos(q2)
        H11 = p["m1"] * p["lc1"]**2 + p["I1"] + p["m2"] * (p["l1"]**2 + p["lc2"]**2
                                                           + 2 * p["l1"] * p["lc2"] * c2) + p["I2"]
        H12 = p["m2"] * (p["lc2"]**2 + p["l1"] * p["lc2"] * c2) + p["I2"]
        H22 = p["m2"] * p["lc2"]**2 + p["I2"]
        h = p["m2"] * p["l1"] * p["lc2"] * np.sin(q2)
        G1 = p["m1"] * p["lc1"] * p["g"] * np.cos(q1) + p["m2"] * p["g"] * (
            p["lc2"] * np.cos(q1 + q2) + p["l1"] * np.cos(q1))
        G2 = p["m2"] * p["g"] * p["lc2"] * np.cos(q1 + q2)
        rhs_ = np.array([h * w2**2 + 2 * h * w1 * w2 - G1, -h * w1**2 - G2])
        return [w1, w2, *np.linalg.solve([[H11, H12], [H12, H22]], rhs_)]

    sol = solve_ivp(rhs, (0, times[-1]), x0, t_eval=times, method="DOP853", rtol=1e-12, atol=1e-12)
    assert sol.success, sol.message
    return dict(zip(["q1", "q2", "w1", "w2"], sol.y))


# ---- the cases ---------------------------------------------------------------------------

CASES = {}


def case(name, model, source):
    def register(fn):
        CASES[name] = (model, source, fn)
        return fn
    return register


@case("VoltageDrive_step", "ServoLab.Plants.VoltageDrive",
      "closed form: matrix exponential of the linear motor-gear-load ODE, u = 12 V from rest")
def _vd_step():
    t = grid(0.1, 2e-4)
    y = open_loop(t, [(0.0, 12.0)])
    return t, {k: y[k] for k in ("i", "w_m", "phi_l")}


def _position_loop(name, kind, delay_name, delay):
    ki = 3500.0 if kind == "PID" else 0.0

    @case(name, "ServoLab.Plants.VoltageDrive",
          f"exact sampled loop: matrix exponential of the linear plant between input changes and "
          f"the {kind} difference equation (kp 350, ki {ki:g}, kd 1.6, Tf 0.2 ms, Ts 1 ms, "
          f"delay {delay_name}, setpoint 0.02 rad)")
    def run():
        t, y, u = sampled_loop(0.1, 1e-3, delay, 350.0, ki, 1.6, 2e-4, 0.02, "phi_l")
        return t, {"phi_l": y, "u": u}


for _kind in ("PD", "PID"):
    for _dname, _label, _d in (("delay_0", "0", 0.0), ("delay_half", "Ts/2", 5e-4),
                               ("delay_Ts", "Ts", 1e-3)):
        _position_loop(f"VoltageDrive_{_kind}_{_dname}", _kind, _label, _d)


@case("AveragedDrive_steady", "ServoLab.Plants.AveragedDrive",
      "closed form: m Vdc = 6 V behind 2 Ron on the linear motor ODE; window 80-100 ms")
def _avg_steady():
    t = grid(0.1, 1e-4, (0.08, 0.1))
    y = open_loop(t, [(0.0, 0.5 * VDC)], R_extra=2 * RON)
    return t, {k: y[k] for k in ("i", "w_m")}


@case("AveragedDrive_PI", "ServoLab.Plants.AveragedDrive",
      "exact sampled loop: linear plant (m Vdc behind 2 Ron) and the PI difference equation "
      "(kp 0.3, ki 27 on w_l, Ts 1 ms, delay 0, setpoint 2 rad/s, unsaturated)")
def _avg_pi():
    t, y, u = sampled_loop(0.1, 1e-3, 0.0, 0.3, 27.0, 0.0, 0.0, 2.0, "w_l", gain=VDC, R_extra=2 * RON)
    assert np.max(np.abs(u)) < 1.0
    return t, {"w_l": y, "m": u}


def _gate(name, what, steps):
    @case(name, "ServoLab.Plants.GateDrive", what)
    def run():
        t = grid(0.06, 1e-4)
        y = open_loop(t, steps, R_extra=2 * RON)
        return t, {k: y[k] for k in ("i", "w_m")}


_gate("GateDrive_forward", "closed form: +Vdc behind 2 Ron (A + D on) from rest", [(0.0, VDC)])
_gate("GateDrive_reverse", "closed form: -Vdc behind 2 Ron (B + C on) from rest", [(0.0, -VDC)])
_gate("GateDrive_brake", "closed form: forward, then at 30 ms the armature shorted through 2 Ron "
      "(C + D on)", [(0.0, VDC), (0.03, 0.0)])


@case("GateDrive_coast", "ServoLab.Plants.GateDrive",
      "closed form: forward, then at 30 ms all gates off: i = 0 (the diode current dies within "
      "microseconds), the motor spins down on the bearing damping alone")
def _gate_coast():
    t = grid(0.06, 1e-4)
    before = t <= 0.03
    y = open_loop(t[before], [(0.0, VDC)], R_extra=2 * RON)
    p = MOTOR
    J = p["Im"] + p["Il"] / p["r"]**2
    w0 = open_loop([0.03], [(0.0, VDC)], R_extra=2 * RON)["w_m"][0]
    after = t[~before]
    w = np.concatenate([y["w_m"], w0 * np.exp(-(p["b"] / p["r"]**2) / J * (after - 0.03))])
    i = np.concatenate([y["i"], np.zeros(after.size)])
    return t, {"i": i, "w_m": w}


@case("TwoLinkArm_free_swing", "ServoLab.Plants.TwoLinkArm",
      "scipy DOP853 (rtol = atol = 1e-12) on the lecture-note arm equations 7.1.11-7.1.13, released "
      "from q = (0.3, 0) at rest")
def _arm():
    t = grid(2.0, 0.01)
    return t, arm_free_swing(t, [0.3, 0.0, 0.0, 0.0])


def main(names):
    import scipy

    for name in names or CASES:
        model, source, fn = CASES[name]
        t, signals = fn()
        path = write_reference(HERE / "reference" / f"{name}.csv", t, signals, {
            "case": name, "kind": "independent", "source": f"{source} ({SCRIPT}, "
            f"numpy {np.__version__}, scipy {scipy.__version__})", "model": model})
        print(f"wrote {path.relative_to(HERE.parent)} ({len(t)} rows)")


if __name__ == "__main__":
    main(sys.argv[1:])

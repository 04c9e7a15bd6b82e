"""The reference 2-link arm of the robot tests, derived here with sympy from the Lagrangian.

Nothing comes from servolab.robot: the centres of mass and the tip are written from the
geometry (q1 from the x axis, q2 relative to link 1, gravity along -y), the kinetic energy
from their velocities and the link rotation rates, and Lagrange's equations give

    E(q, q̇, q̈) = d/dt ∂L/∂q̇ - ∂L/∂q = τ + (∂p_tip/∂q)ᵀ F

from which H = ∂E/∂q̈, G = E(q, 0, 0), the velocity terms c = E(q, q̇, 0) - G and the
Christoffel matrix C_ij = Σ_k ½ (∂H_ij/∂q_k + ∂H_ik/∂q_j - ∂H_jk/∂q_i) q̇_k.

``sampled_loop`` closes a loop between a servolab controller (called at t_k = k·Ts) and
this reference arm integrated by scipy's solve_ivp, the command held (ZOH) over each
period.
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

PARAMETER_NAMES = ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "g")


def _derive():
    t = sp.Symbol("t")
    l1, l2, lc1, lc2, m1, m2, I1, I2, g = params = sp.symbols(PARAMETER_NAMES, real=True)
    q1f, q2f = sp.Function("q1")(t), sp.Function("q2")(t)
    q1, q2, w1, w2, a1, a2 = sp.symbols("q1 q2 w1 w2 a1 a2", real=True)
    com1 = sp.Matrix([lc1 * sp.cos(q1f), lc1 * sp.sin(q1f)])
    elbow = sp.Matrix([l1 * sp.cos(q1f), l1 * sp.sin(q1f)])
    com2 = elbow + sp.Matrix([lc2 * sp.cos(q1f + q2f), lc2 * sp.sin(q1f + q2f)])
    tip = elbow + sp.Matrix([l2 * sp.cos(q1f + q2f), l2 * sp.sin(q1f + q2f)])
    v1, v2 = com1.diff(t), com2.diff(t)
    omega1, omega2 = q1f.diff(t), q1f.diff(t) + q2f.diff(t)
    kinetic = (m1 * v1.dot(v1) + I1 * omega1 ** 2 + m2 * v2.dot(v2) + I2 * omega2 ** 2) / 2
    potential = g * (m1 * com1[1] + m2 * com2[1])
    lagrangian = kinetic - potential
    coordinates = (q1f, q2f)
    equations = [sp.diff(lagrangian.diff(qf.diff(t)), t) - lagrangian.diff(qf)
                 for qf in coordinates]
    plain = {q1f.diff(t, 2): a1, q2f.diff(t, 2): a2, q1f.diff(t): w1, q2f.diff(t): w2}
    plain_q = {q1f: q1, q2f: q2}

    def flat(expr):
        return sp.expand(sp.sympify(expr).subs(plain).subs(plain_q))

    E = sp.Matrix([flat(e) for e in equations])
    H = E.jacobian([a1, a2])
    G = E.subs({a1: 0, a2: 0, w1: 0, w2: 0})
    c = sp.expand(E.subs({a1: 0, a2: 0}) - G)
    qs, ws = (q1, q2), (w1, w2)
    C = sp.Matrix(2, 2, lambda i, j: sp.expand(sum(
        (H[i, j].diff(qs[k]) + H[i, k].diff(qs[j]) - H[j, k].diff(qs[i])) * ws[k] / 2
        for k in range(2))))
    tip_q = tip.subs(plain_q)
    J = tip_q.jacobian([q1, q2])
    energy = flat(kinetic + potential)
    args = (q1, q2, w1, w2, *params)
    fns = {name: sp.lambdify(args, expr, "numpy", cse=True) for name, expr in
           (("H", H), ("G", G), ("c", c), ("C", C), ("J", J), ("tip", tip_q),
            ("elbow", elbow.subs(plain_q)), ("energy", energy), ("kinetic", flat(kinetic)))}
    return fns, {"H": H, "c": c, "G": G}


class ReferenceArm:
    """Numerical functions of the sympy-derived arm; parameters as a dict of PARAMETER_NAMES."""

    def __init__(self):
        self.functions, self.symbolic = _derive()

    def _call(self, name, params, q, qd=(0.0, 0.0)):
        values = [params[n] for n in PARAMETER_NAMES]
        return np.array(self.functions[name](q[0], q[1], qd[0], qd[1], *values), dtype=float)

    def H(self, params, q):
        return self._call("H", params, q)

    def G(self, params, q):
        return self._call("G", params, q).ravel()

    def c(self, params, q, qd):
        return self._call("c", params, q, qd).ravel()

    def C(self, params, q, qd):
        return self._call("C", params, q, qd)

    def J(self, params, q):
        return self._call("J", params, q)

    def tip(self, params, q):
        return self._call("tip", params, q).ravel()

    def energy(self, params, q, qd):
        return float(self._call("energy", params, q, qd))

    def qdd(self, params, q, qd, tau, F=(0.0, 0.0)):
        rhs = np.asarray(tau, float) + self.J(params, q).T @ np.asarray(F, float)
        return np.linalg.solve(self.H(params, q), rhs - self.c(params, q, qd) - self.G(params, q))

    def rhs(self, params, tau, F=(0.0, 0.0)):
        def f(t, x):
            return np.concatenate([x[2:], self.qdd(params, x[:2], x[2:], tau, F)])
        return f


@pytest.fixture(scope="session")
def reference_arm():
    """The sympy-derived reference arm (derived once per session)."""
    return ReferenceArm()


def params_dict(arm):
    """The parameters of a servolab ArmParameters as a plain dict (read field by field)."""
    return {name: float(getattr(arm, name)) for name in PARAMETER_NAMES}


def sampled_loop(reference_arm, params, controller, x0, stop_time, F=(0.0, 0.0), rtol=1e-10):
    """Run `controller` against the reference arm; returns sample times, states, torques.

    At t_k = k·Ts the controller sees ``{"q1", "q2", "w1", "w2"}`` of the state x(t_k) and
    returns ``{"tau1", "tau2"}``, held until t_{k+1}.  States (n, 4), torques (n, 2)."""
    Ts = controller.sample_period
    n = int(round(stop_time / Ts))
    x = np.array(x0, dtype=float)
    times, states, torques = [], [], []
    if hasattr(controller, "reset"):
        controller.reset()
    for k in range(n + 1):
        t = k * Ts
        command = controller(t, {"q1": x[0], "q2": x[1], "w1": x[2], "w2": x[3]})
        tau = np.array([command["tau1"], command["tau2"]])
        times.append(t)
        states.append(x.copy())
        torques.append(tau)
        if k == n:
            break
        sol = solve_ivp(reference_arm.rhs(params, tau, F), (t, (k + 1) * Ts), x,
                        method="DOP853", rtol=rtol, atol=rtol * 1e-2)
        x = sol.y[:, -1]
    return np.array(times), np.array(states), np.array(torques)

"""Exact piecewise-exponential reference of the switch-level ``PWMDrive`` circuit (issue 11).

Written from the Modelica sources (``Plants/PWMDrive.mo`` and what it extends and contains),
independent of servolab's code.  The circuit:

* ``DCSupply`` ``Vdc`` from ``dc_n`` (ground) to ``dc_p``;
* ``HBridge``: switches A (dc_p-a), B (dc_p-b), C (a-dc_n), D (b-dc_n), parametric
  ``IdealSwitch`` (closed ``i = v/Ron``, open ``i = Goff*v``); anti-parallel ``IdealDiode``\\ s
  dA (a->dc_p), dB (b->dc_p), dC (dc_n->a), dD (dc_n->b): blocking while ``s < 0`` with
  ``v = s + Vknee``, ``i = Goff*v``; conducting with ``v = Ron*s + Vknee``,
  ``i = s + Goff*Vknee``;
* the armature from a to b: ``L di/dt = v_arm - R*i - Kt*w_m``;
* rotor, ideal gear ``r``, load inertia ``Il`` with bearing damping ``b`` and the external
  torque on the load shaft: ``(Im + Il/r^2) dw_m/dt = Kt*i - (b/r^2)*w_m + tau_ext/r``,
  ``dphi_m/dt = w_m``;
* ``PWM``: the duty sampled and clamped at the start of each period ``k*T`` and held; gates by
  the Boolean equations of ``PWM.mo`` (sawtooth or triangle carrier, bipolar or unipolar,
  dead time).

Between events the bridge is a linear resistive network driven by ``Vdc`` and the armature
current ``i``: per mode (4 gate bits, 4 diode bits) one 2x2 nodal solve gives
``v_arm = V_th - R_th*i`` and every diode's auxiliary ``s_k = s0_k + s1_k*i``, so each diode
condition is a threshold on ``i``.  The motor is then the affine system ``x' = A x + f`` in
``x = (i, w_m)``, solved in closed form with the two real eigenvalues of ``A``:
``x(t) = x_eq + P_s d e^(l_s t) + P_f d e^(l_f t)`` (``d = x(0) - x_eq``, spectral projectors
``P_s``, ``P_f``), and ``phi_m`` is its exact integral.  Gate edges are placed at their exact
instants; diode switchings at the roots of ``i(t) = threshold``, found by bracketed Newton on
the exact solution (the sum of two exponentials has at most one extremum, so the interval
splits into at most two monotone pieces).  At every event the diode states are iterated to
consistency as Modelica's event iteration does (a diode conducts iff its ``s >= 0``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

SWITCHES = ("A", "B", "C", "D")
DIODES = ("dA", "dB", "dC", "dD")
# nodes: 0 = dc_n (ground), 1 = dc_p (Vdc), 2 = arm_p (a), 3 = arm_n (b); element = (p, n)
SWITCH_NODES = ((1, 2), (1, 3), (2, 0), (3, 0))
DIODE_NODES = ((2, 1), (3, 1), (0, 2), (0, 3))
MAX_EVENTS_PER_PIECE = 1000
LOOKAHEAD = 1e-9      # fraction of T after a diode event at which the other diodes are decided


@dataclasses.dataclass(frozen=True)
class Circuit:
    """Parameters of the PWMDrive plant (the Modelica defaults).

    Attributes
    ----------
    Vdc, f_pwm, pwm_mode, carrier, t_dead, Ron, Goff, Vknee : float or int
        Bridge and modulator (``pwm_mode`` 1 bipolar / 2 unipolar, ``carrier`` 1 sawtooth /
        2 triangle).
    R, L, Kt, Im, r, Il, b : float
        Motor, gear and load.
    tau_ext : float
        Constant external torque on the load shaft [N m].
    """

    Vdc: float = 12.0
    f_pwm: float = 20e3
    pwm_mode: int = 1
    carrier: int = 1
    t_dead: float = 0.0
    Ron: float = 1e-3
    Goff: float = 1e-6
    Vknee: float = 0.0
    R: float = 1.9
    L: float = 65e-6
    Kt: float = 13.4e-3
    Im: float = 5.8e-7
    r: float = 66.0
    Il: float = 2e-3
    b: float = 1e-2
    tau_ext: float = 0.0

    @property
    def T(self):
        """PWM period [s]."""
        return 1.0 / self.f_pwm

    @property
    def J(self):
        """Inertia reflected to the motor shaft [kg m^2]."""
        return self.Im + self.Il / self.r**2


# ---- PWM gates ------------------------------------------------------------------------------

def leg_intervals(c: Circuit, m: float):
    """(a1, b1, a2, b2) of ``PWM.mo`` for the sampled duty `m` (clamped to [-1, 1])."""
    T, m = c.T, min(1.0, max(-1.0, m))
    d1 = (1 + m) / 2
    d2 = d1 if c.pwm_mode == 1 else (1 - m) / 2
    if c.carrier == 1:
        return 0.0, d1 * T, 0.0, d2 * T
    return (1 - d1) * T / 2, (1 + d1) * T / 2, (1 - d2) * T / 2, (1 + d2) * T / 2


def gates_at(c: Circuit, legs, tau: float):
    """Gate bits (A, B, C, D) at time `tau` into the period: the Boolean equations of PWM.mo."""
    a1, b1, a2, b2 = legs
    T, td = c.T, c.t_dead
    p1 = b1 > a1 and (b1 - a1 >= T or (a1 + td <= tau < b1))
    q1 = b1 - a1 < T and (b1 <= a1 or tau < a1 or tau >= b1 + td)
    p2 = b2 > a2 and (b2 - a2 >= T or (a2 + td <= tau < b2))
    q2 = b2 - a2 < T and (b2 <= a2 or tau < a2 or tau >= b2 + td)
    bipolar = c.pwm_mode == 1
    gA = p1
    gC = q1 and not gA
    gB = (bipolar and q2) or (not bipolar and p2)
    gD = ((bipolar and p2) or (not bipolar and q2)) and not gB
    return (gA, gB, gC, gD)


def gate_schedule(c: Circuit, m: float):
    """Constant-gate pieces of one period: list of (tau_start, tau_end, gates).

    The gates change only at the breakpoints of PWM.mo (edges and edges + t_dead), so their
    value at the midpoint of each piece between breakpoints is the value on the whole piece.
    """
    legs = leg_intervals(c, m)
    T = c.T
    points = {0.0, T}
    for edge in legs:
        points.update(x for x in (edge, edge + c.t_dead) if 0.0 < x < T)
    points = sorted(points)
    pieces = []
    for ta, tb in zip(points[:-1], points[1:]):
        g = gates_at(c, legs, 0.5 * (ta + tb))
        if pieces and pieces[-1][2] == g:
            pieces[-1] = (pieces[-1][0], tb, g)
        else:
            pieces.append((ta, tb, g))
    return pieces


# ---- bridge network per mode ----------------------------------------------------------------

def element_laws(c: Circuit, gates, diodes):
    """Each bridge element as ``(p, n, G, J)``: its current from p to n is ``G*v + J``."""
    out = [(p, n, 1.0 / c.Ron if on else c.Goff, 0.0) for (p, n), on in zip(SWITCH_NODES, gates)]
    for (p, n), on in zip(DIODE_NODES, diodes):
        if on:      # v = Ron*s + Vknee, i = s + Goff*Vknee
            out.append((p, n, 1.0 / c.Ron, c.Goff * c.Vknee - c.Vknee / c.Ron))
        else:       # v = s + Vknee, i = Goff*s + Goff*Vknee = Goff*v
            out.append((p, n, c.Goff, 0.0))
    return out


def references(c: Circuit, laws):
    """Reference potential (0 or Vdc) of the armature nodes a and b: the rail each is tied to
    most strongly.  The network is solved for the deviations from it, and every element
    voltage formed as an exact rail difference plus the deviations: a diode across a closed
    switch sees microvolts next to 12 V, which ``va - Vdc`` from absolute potentials would
    round to ~1e-15 V absolute, enough to split the symmetric diodes' thresholds."""
    ref = [0.0, c.Vdc, 0.0, 0.0]
    for node in (2, 3):
        to_p = sum(G for p, n, G, _ in laws if {p, n} == {node, 1})
        to_n = sum(G for p, n, G, _ in laws if {p, n} == {node, 0})
        ref[node] = c.Vdc if to_p > to_n else 0.0
    return ref


def node_voltages(c: Circuit, laws):
    """Potentials of the four nodes as reference + deviation affine in the armature current.

    Returns
    -------
    ref : list of float
        Reference potential of nodes 0..3 (exact rails).
    u : numpy.ndarray
        Shape (2, 4): deviation at i = 0 (row 0) and its derivative by i (row 1).
    """
    ref = references(c, laws)
    Y = np.zeros((2, 2))
    rhs = np.zeros((2, 2))          # columns: constant, coefficient of i
    rhs[:, 1] = (-1.0, 1.0)         # the armature current leaves a and enters b
    for p, n, G, J in laws:
        known = G * (ref[p] - ref[n]) + J       # the element's current at zero deviations
        for node, sign in ((p, 1.0), (n, -1.0)):        # current leaving p, entering n
            if node < 2:
                continue
            rhs[node - 2, 0] -= sign * known
            for other, s2 in ((p, 1.0), (n, -1.0)):
                if other >= 2:
                    Y[node - 2, other - 2] += sign * s2 * G
    u = np.zeros((2, 4))
    u[:, 2:] = np.linalg.solve(Y, rhs).T
    return ref, u


def element_voltages(laws, ref, u):
    """Element voltages ``v_p - v_n``, shape (2, n_elements): constant part and per unit i."""
    return np.array([[(ref[p] - ref[n] if j == 0 else 0.0) + u[j, p] - u[j, n] for p, n, _, _ in laws]
                     for j in (0, 1)])


def diode_aux(c: Circuit, diodes, v):
    """Diodes' auxiliary variables ``s_k = s0_k + s1_k*i`` from the diode voltages `v` (2, 4)."""
    scale = np.array([1.0 / c.Ron if on else 1.0 for on in diodes])  # s = (v - Vknee)/Ron or v - Vknee
    return np.array([scale * (v[0] - c.Vknee), scale * v[1]])


class Mode:
    """Everything of one switch/diode mode that does not depend on the state (cached).

    Parameters
    ----------
    c : Circuit
    gates, diodes : tuple of bool
        Gate bits (A, B, C, D) and conducting diodes (dA, dB, dC, dD).
    """

    def __init__(self, c: Circuit, gates, diodes):
        self.gates, self.diodes = tuple(map(bool, gates)), tuple(map(bool, diodes))
        laws = element_laws(c, gates, diodes)
        ref, u = node_voltages(c, laws)
        self.V_th = float(ref[2] - ref[3] + u[0, 2] - u[0, 3])
        self.R_th = float(-(u[1, 2] - u[1, 3]))
        v = element_voltages(laws, ref, u)
        s = diode_aux(c, diodes, v[:, 4:])
        self.s0, self.s1 = tuple(float(x) for x in s[0]), tuple(float(x) for x in s[1])
        # element currents and the supply current (dc_p -> bridge), affine in i: energy checks
        G = np.array([law[2] for law in laws])
        J = np.array([law[3] for law in laws])
        self.element_voltages = v
        self.element_currents = np.array([G * v[0] + J, G * v[1]])
        sign_p = np.array([(p == 1) - (n == 1) for p, n, _, _ in laws], float)
        self.i_dc = tuple(float(x) for x in self.element_currents @ sign_p)
        self._exponential(c)

    def _exponential(self, c):
        """Eigenvalues, spectral projectors and equilibrium of ``x' = A x + f``.

        Written to avoid cancellation with the widely separated eigenvalues (electrical
        ~1e4..1e10 1/s, mechanical ~1e2 1/s): the fast one from ``mu - delta``, the slow one as
        ``det/fast``, the projector diagonals through the trace identity.
        """
        a11, a12 = -(c.R + self.R_th) / c.L, -c.Kt / c.L
        a21, a22 = c.Kt / c.J, -(c.b / c.r**2) / c.J
        disc = (0.5 * (a11 - a22)) ** 2 + a12 * a21
        if disc <= 0:
            raise NotImplementedError("complex or repeated eigenvalues of the motor: not needed for these drives")
        delta = math.sqrt(disc)
        mu = 0.5 * (a11 + a22)
        det = a11 * a22 - a12 * a21
        lf = mu - delta if mu <= 0 else mu + delta
        ls = det / lf
        self.lam = (ls, lf)
        gap = ls - lf
        self.Ps = ((ls - a22) / gap, a12 / gap, a21 / gap, (ls - a11) / gap)
        self.Pf = ((a11 - ls) / -gap, a12 / -gap, a21 / -gap, (a22 - ls) / -gap)
        f1, f2 = self.V_th / c.L, c.tau_ext / (c.r * c.J)
        self.x_eq = ((-a22 * f1 + a12 * f2) / det, (a21 * f1 - a11 * f2) / det)

    def coefficients(self, i0, w0):
        """``(i_eq, w_eq, ci_s, ci_f, cw_s, cw_f)``: ``i(t) = i_eq + ci_s e^(l_s t) + ci_f e^(l_f t)``,
        the same for ``w``, from the state at the start of the piece."""
        ie, we = self.x_eq
        d0, d1 = i0 - ie, w0 - we
        Ps, Pf = self.Ps, self.Pf
        return (ie, we, Ps[0] * d0 + Ps[1] * d1, Pf[0] * d0 + Pf[1] * d1,
                Ps[2] * d0 + Ps[3] * d1, Pf[2] * d0 + Pf[3] * d1)

    def state(self, co, phi0, t):
        """``(i, w, phi)`` at local time `t` of a piece with coefficients `co`."""
        ie, we, cis, cif, cws, cwf = co
        ls, lf = self.lam
        es, ef = math.exp(ls * t), math.exp(lf * t)
        phi = phi0 + we * t + cws * (math.expm1(ls * t) / ls) + cwf * (math.expm1(lf * t) / lf)
        return ie + cis * es + cif * ef, we + cws * es + cwf * ef, phi


# ---- events ----------------------------------------------------------------------------------

def current(mode, co, t):
    """Armature current and its time derivative at local time `t`."""
    ls, lf = mode.lam
    a, b = co[2] * math.exp(ls * t), co[3] * math.exp(lf * t)
    return co[0] + a + b, ls * a + lf * b


def extremum(mode, co, dt):
    """Local time in (0, dt) where i(t) has its (only possible) extremum, or None."""
    ls, lf = mode.lam
    num, den = -co[3] * lf, co[2] * ls
    if num == 0 or den == 0 or (num > 0) != (den > 0):
        return None
    te = math.log(num / den) / (ls - lf)
    return te if 0.0 < te < dt else None


def root(mode, co, target, ta, tb):
    """Local time in [ta, tb] where the monotone i(t) equals `target`: Newton kept inside the
    bracket (bisection when a step leaves it), to ~1e-15 relative in time."""
    fa = current(mode, co, ta)[0] - target
    fb = current(mode, co, tb)[0] - target
    if fa == 0 or fb == 0:
        return ta if fa == 0 else tb
    t = ta - fa * (tb - ta) / (fb - fa)
    for _ in range(200):
        f, df = current(mode, co, t)
        f -= target
        if f == 0:
            return t
        if (f > 0) == (fa > 0):
            ta, fa = t, f
        else:
            tb = t
        tn = t - f / df if df != 0 else ta
        if not ta < tn < tb:
            tn = 0.5 * (ta + tb)
        if abs(tn - t) <= 1e-15 * tb or tb - ta <= 1e-15 * tb:
            return tn
        t = tn
    return t


def violation(mode, k, i):
    """Diode k's distance beyond its validity (> 0: its present state is wrong at current i)."""
    s = mode.s0[k] + mode.s1[k] * i
    return -s if mode.diodes[k] else s


def first_diode_event(mode, co, dt):
    """First diode switching in local time (0, dt]: ``(t, set of diodes)`` or None."""
    te = extremum(mode, co, dt)
    bounds = (0.0, te, dt) if te is not None else (0.0, dt)
    for ta, tb in zip(bounds[:-1], bounds[1:]):
        ia, ib = current(mode, co, ta)[0], current(mode, co, tb)[0]
        best = None
        for k in range(4):
            ga, gb = violation(mode, k, ia), violation(mode, k, ib)
            if gb > 0 and gb > ga:                       # becomes invalid on this monotone piece
                target = -mode.s0[k] / mode.s1[k]
                dist = abs(target - ia) if ga <= 0 else 0.0
                if best is None or dist < best[0]:
                    best = (dist, target, k)
        if best is not None:
            t = root(mode, co, best[1], ta, tb) if best[0] > 0 else ta
            i = current(mode, co, t)[0]
            # diodes whose thresholds coincide up to rounding (symmetric legs) switch together
            crossing = {k for k in range(4) if violation(mode, k, ib) > violation(mode, k, ia)
                        and violation(mode, k, i) >= -1e-12 * (abs(mode.s1[k] * i) + abs(mode.s0[k]))}
            return t, crossing | {best[2]}
    return None


class Reference:
    """The exact simulation: per-mode data cached, events handled as Modelica does.

    Parameters
    ----------
    circuit : Circuit, optional
        Default: the Modelica defaults.
    """

    def __init__(self, circuit: Circuit | None = None):
        self.c = circuit or Circuit()
        self._modes = {}
        self.events = {"gate": 0, "diode": 0}

    def mode(self, gates, diodes):
        """The cached :class:`Mode`."""
        key = (gates, diodes)
        if key not in self._modes:
            self._modes[key] = Mode(self.c, gates, diodes)
        return self._modes[key]

    def resolve(self, gates, diodes, i, fixed=frozenset()):
        """Event iteration: diode states consistent at current `i` (`fixed` ones kept)."""
        for _ in range(32):
            mode = self.mode(gates, diodes)
            new = tuple(on if k in fixed else bool(mode.s0[k] + mode.s1[k] * i >= 0)
                        for k, on in enumerate(diodes))
            if new == diodes:
                return mode
            diodes = new
        raise RuntimeError(f"event iteration does not converge: gates {gates}, i = {i}")

    def run_piece(self, gates, diodes, x, dt, trace=None, t_abs=0.0):
        """Propagate `x` = (i, w, phi) over a piece of constant gates of length `dt`.

        Returns
        -------
        tuple
            The state at its end and the final diode states.
        """
        mode = self.resolve(gates, diodes, x[0])
        t = 0.0
        for _ in range(MAX_EVENTS_PER_PIECE):
            co = mode.coefficients(x[0], x[1])
            event = first_diode_event(mode, co, dt - t)
            h = event[0] if event is not None else dt - t
            if trace is not None:
                trace.append((t_abs + t, h, mode, x))
            x = mode.state(co, x[2], h)
            t += h
            if event is None:
                return x, mode.diodes
            self.events["diode"] += 1
            flipped = tuple(not on if k in event[1] else on for k, on in enumerate(mode.diodes))
            # the other diodes are decided just after the instant: at the crossing the symmetric
            # diodes' thresholds differ by rounding only, and deciding them exactly there can
            # ping-pong between two one-diode modes (each inconsistent by an ulp)
            i_after = current(mode, co, h + LOOKAHEAD * self.c.T)[0]
            mode = self.resolve(gates, flipped, i_after, fixed=event[1])
        raise RuntimeError(f"more than {MAX_EVENTS_PER_PIECE} diode events between two gate edges (chattering)")

    def simulate(self, stop, m, x0=(0.0, 0.0, 0.0), t_start=0.0, diodes=(False,) * 4, trace=None):
        """Simulate from `t_start` (a period start) to `stop` at constant duty `m`.

        Parameters
        ----------
        stop : float
            End time [s].
        m : float
            Signed duty, held constant.
        x0 : tuple of float
            (i, w_m, phi_m) at `t_start`.
        t_start : float
            A multiple of the PWM period.
        diodes : tuple of bool
            Conducting diodes before `t_start` (the Modelica start: all blocking).
        trace : list, optional
            Gets ``(t, dt, mode, (i, w, phi))`` of every piece between events.

        Returns
        -------
        tuple
            (i, w_m, phi_m) at `stop` and the diode states there.
        """
        T = self.c.T
        pieces = gate_schedule(self.c, m)
        k = int(round(t_start / T))
        x = tuple(float(v) for v in x0)
        while True:
            t0 = k * T
            for ta, tb, gates in pieces:
                if t0 + ta >= stop:
                    return x, diodes
                self.events["gate"] += 1
                end = min(tb, stop - t0)
                x, diodes = self.run_piece(gates, diodes, x, end - ta, trace, t0 + ta)
            k += 1


def simulate(stop, m, **parameters):
    """(i, w_m, phi_m) at `stop` from rest at constant duty `m`.

    Parameters
    ----------
    stop : float
        End time [s].
    m : float
        Signed duty.
    **parameters
        Fields of :class:`Circuit`.

    Returns
    -------
    tuple of float
    """
    return Reference(Circuit(**parameters)).simulate(stop, m)[0]


# ---- checks of the reference itself ---------------------------------------------------------

def modelica_bridge(c: Circuit, gates, diodes, i):
    """The bridge solved as Modelica states it (unknowns va, vb and the eight ``s``), for one i.

    An independent check of :func:`node_voltages`: element laws ``v = s*fv + kv``,
    ``i = s*fi + ki`` of IdealSwitch.mo / IdealDiode.mo and KCL at the armature nodes.

    Returns
    -------
    v_arm : float
    s : numpy.ndarray
        The diodes' auxiliary variables (dA, dB, dC, dD).
    """
    A, rhs = np.zeros((10, 10)), np.zeros(10)
    fixed = {0: 0.0, 1: c.Vdc}
    elements = [(pn, on, False) for pn, on in zip(SWITCH_NODES, gates)]
    elements += [(pn, on, True) for pn, on in zip(DIODE_NODES, diodes)]
    for e, ((p, n), on, diode) in enumerate(elements):
        fv, fi = (c.Ron, 1.0) if on else (1.0, c.Goff)
        kv, ki = (c.Vknee, c.Goff * c.Vknee) if diode else (0.0, 0.0)
        for node, sign in ((p, 1.0), (n, -1.0)):       # v_p - v_n - fv*s = kv
            if node in fixed:
                rhs[e] -= sign * fixed[node]
            else:
                A[e, node - 2] += sign
        A[e, 2 + e], rhs[e] = -fv, rhs[e] + kv
        for node, sign in ((p, 1.0), (n, -1.0)):       # KCL: currents leaving a, b sum to 0
            if node not in fixed:
                A[8 + node - 2, 2 + e] += sign * fi
                rhs[8 + node - 2] -= sign * ki
    rhs[8:] -= (i, -i)
    x = np.linalg.solve(A, rhs)
    return x[0] - x[1], x[6:]


def gauss_integrals(trace, c: Circuit, nodes=12):
    """Integrals over the traced pieces, by Gauss-Legendre quadrature of the exact solution.

    Returns
    -------
    dict
        ``arm`` = int v_arm*i, ``R`` = int R*i^2, ``damper`` = int (b/r^2)*w^2,
        ``supply`` = int Vdc*i_dc, ``bridge`` = int of the bridge elements' v*i, and ``time``,
        ``i``, ``w``, ``v_arm`` (the plain integrals, for means).
    """
    xg, wg = np.polynomial.legendre.leggauss(nodes)
    out = dict.fromkeys(("arm", "R", "damper", "supply", "bridge", "time", "i", "w", "v_arm"), 0.0)
    for _, h, mode, x in trace:
        if h <= 0:
            continue
        co = mode.coefficients(x[0], x[1])
        t = 0.5 * h * (xg + 1)
        weight = 0.5 * h * wg
        ls, lf = mode.lam
        i = co[0] + co[2] * np.exp(ls * t) + co[3] * np.exp(lf * t)
        w = co[1] + co[4] * np.exp(ls * t) + co[5] * np.exp(lf * t)
        v_arm = mode.V_th - mode.R_th * i
        ve = mode.element_voltages[0][:, None] + mode.element_voltages[1][:, None] * i
        ie = mode.element_currents[0][:, None] + mode.element_currents[1][:, None] * i
        parts = {"arm": v_arm * i, "R": c.R * i**2, "damper": c.b / c.r**2 * w**2,
                 "supply": c.Vdc * (mode.i_dc[0] + mode.i_dc[1] * i), "bridge": (ve * ie).sum(axis=0),
                 "time": np.ones_like(t), "i": i, "w": w, "v_arm": v_arm}
        for key, f in parts.items():
            out[key] += float(weight @ f)
    return out


def solve_ivp_reference(ref: Reference, m, x, diodes, periods, eps=1e-12):
    """The same circuit integrated by scipy's DOP853 (rtol 1e-13) with terminal diode events.

    Uses the reference's mode data (network) and event iteration but neither its exponentials
    nor its root finding.  After each switching it steps `eps` without events and re-checks
    every diode: the symmetric diodes' thresholds differ by rounding only, and the event
    locator of solve_ivp cannot order crossings 1e-21 s apart.

    Returns
    -------
    tuple
        (i, w_m, phi_m) after `periods` PWM periods.
    """
    from scipy.integrate import solve_ivp

    c = ref.c
    for _ in range(periods):
        for ta, tb, gates in gate_schedule(c, m):
            mode, t, dt, events_on = ref.resolve(gates, diodes, x[0]), 0.0, tb - ta, True
            while t < dt:
                A = np.array([[-(c.R + mode.R_th) / c.L, -c.Kt / c.L], [c.Kt / c.J, -(c.b / c.r**2) / c.J]])
                f = np.array([mode.V_th / c.L, c.tau_ext / (c.r * c.J)])
                events = [_event(mode, k) for k in range(4)] if events_on else None
                sol = solve_ivp(lambda _t, y, A=A, f=f: [*(A @ y[:2] + f), y[1]],
                                (t, dt if events_on else min(dt, t + eps)), list(x), method="DOP853",
                                rtol=1e-13, atol=[1e-15, 1e-13, 1e-15], events=events)
                x, t = tuple(sol.y[:, -1]), sol.t[-1]
                if events_on and sol.status == 1:
                    ks = {k for k in range(4) if len(sol.t_events[k])}
                    flipped = tuple(not on if k in ks else on for k, on in enumerate(mode.diodes))
                    mode, events_on = ref.resolve(gates, flipped, x[0], fixed=ks), False
                else:
                    mode, events_on = ref.resolve(gates, mode.diodes, x[0]), True
            diodes = mode.diodes
    return x


def _event(mode, k):
    """Terminal event of diode k leaving its valid region (for solve_ivp)."""
    def g(_t, y):
        return violation(mode, k, y[0])
    g.terminal, g.direction = True, 1
    return g

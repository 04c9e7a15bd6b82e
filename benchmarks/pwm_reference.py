"""Compiled exact reference of the switch-level PWMDrive circuit (issue 11), with numba.

The circuit and the method are those of ``tests/library/pwm_reference.py`` (the pure-numpy
reference the tests use): per switch/diode mode the bridge is a linear resistive network, so
``v_arm = V_th - R_th*i`` and every diode's auxiliary ``s_k = s0_k + s1_k*i``; the motor
``x' = A x + f`` in ``x = (i, w_m)`` is solved in closed form with its two real eigenvalues,
``phi_m`` is its exact integral; gate edges at their exact instants, diode switchings at the
roots of ``i(t) = threshold`` (Newton inside a bracket on the exact solution), Modelica's
event iteration for the diode states.  The data of each of the 256 modes (4 gate bits,
4 diode bits) is computed once, on first use, and cached in an array.

    python benchmarks/pwm_reference.py [--stop 1.0] [--m 0.5] [--repeat 3]

prints the wall time of ``stop`` seconds at constant ``m`` (best of ``repeat``, after the JIT
warm-up) and the real-time factor.  ``benchmarks/pwm_speed.py`` uses :func:`simulate`.
Needs numba (the optional ``bench`` extra).
"""

import argparse
import math
import time

import numba
import numpy as np

# mode data layout: one row of the cache per mode code (gate bits 0-3: A B C D, diode bits 4-7)
V_TH, R_TH, S0, S1, LS, LF, PS, PF, IEQ, WEQ, DONE, WIDTH = 0, 1, 2, 6, 10, 11, 12, 16, 20, 21, 22, 23
# nodes 0 = dc_n, 1 = dc_p, 2 = a (arm_p), 3 = b (arm_n); switches A B C D, diodes dA dB dC dD
P_NODE = np.array([1, 1, 2, 3, 2, 3, 0, 0])
N_NODE = np.array([2, 3, 0, 0, 1, 1, 2, 3])
MAX_EVENTS = 1000
LOOKAHEAD = 1e-9      # fraction of T after a diode event at which the other diodes are decided
PARAMETERS = dict(Vdc=12.0, f_pwm=20e3, pwm_mode=1, carrier=1, t_dead=0.0, Ron=1e-3, Goff=1e-6, Vknee=0.0,
                  R=1.9, L=65e-6, Kt=13.4e-3, Im=5.8e-7, r=66.0, Il=2e-3, b=1e-2, tau_ext=0.0)


# ---- PWM gates (once per run, in Python) ------------------------------------------------------

def _gates_at(p, legs, tau):
    """Gate code (bits A B C D) at `tau` into the period: the Boolean equations of PWM.mo."""
    a1, b1, a2, b2 = legs
    T, td = 1.0 / p["f_pwm"], p["t_dead"]
    p1 = b1 > a1 and (b1 - a1 >= T or (a1 + td <= tau < b1))
    q1 = b1 - a1 < T and (b1 <= a1 or tau < a1 or tau >= b1 + td)
    p2 = b2 > a2 and (b2 - a2 >= T or (a2 + td <= tau < b2))
    q2 = b2 - a2 < T and (b2 <= a2 or tau < a2 or tau >= b2 + td)
    bip = p["pwm_mode"] == 1
    gA = p1
    gC = q1 and not gA
    gB = (bip and q2) or (not bip and p2)
    gD = ((bip and p2) or (not bip and q2)) and not gB
    return int(gA) | int(gB) << 1 | int(gC) << 2 | int(gD) << 3


def gate_schedule(p, m):
    """Pieces of constant gates in one period: arrays (tau_start, tau_end, gate code)."""
    T, m = 1.0 / p["f_pwm"], min(1.0, max(-1.0, m))
    d1 = (1 + m) / 2
    d2 = d1 if p["pwm_mode"] == 1 else (1 - m) / 2
    if p["carrier"] == 1:
        legs = (0.0, d1 * T, 0.0, d2 * T)
    else:
        legs = ((1 - d1) * T / 2, (1 + d1) * T / 2, (1 - d2) * T / 2, (1 + d2) * T / 2)
    points = {0.0, T}
    for edge in legs:
        points.update(x for x in (edge, edge + p["t_dead"]) if 0.0 < x < T)
    points = sorted(points)
    pieces = []
    for ta, tb in zip(points[:-1], points[1:]):
        g = _gates_at(p, legs, 0.5 * (ta + tb))
        if pieces and pieces[-1][2] == g:
            pieces[-1][1] = tb
        else:
            pieces.append([ta, tb, g])
    return (np.array([q[0] for q in pieces]), np.array([q[1] for q in pieces]),
            np.array([q[2] for q in pieces], dtype=np.int64))


# ---- per-mode data (compiled, cached) ---------------------------------------------------------

@numba.njit(cache=True)
def _element_law(c, code, e):
    """(G, J) of element e: its current p -> n is G*v + J (switch e < 4, diode e >= 4)."""
    on = (code >> e) & 1
    Ron, Goff, Vk = c[5], c[6], c[7]
    if on == 0:
        return Goff, 0.0
    if e < 4:
        return 1.0 / Ron, 0.0
    return 1.0 / Ron, Goff * Vk - Vk / Ron


@numba.njit(cache=True)
def _mode_data(c, code, row):
    """Fill `row` with the Thevenin form, diode thresholds and exponential data of a mode.

    The armature nodes are solved as deviations from the rail each is tied to most strongly,
    so a diode across a closed switch gets its microvolts without cancellation against 12 V.
    """
    Vdc = c[0]
    G = np.empty(8)
    J = np.empty(8)
    for e in range(8):
        G[e], J[e] = _element_law(c, code, e)
    ref = np.array([0.0, Vdc, 0.0, 0.0])
    for node in (2, 3):
        to_p, to_n = 0.0, 0.0
        for e in range(8):
            other = N_NODE[e] if P_NODE[e] == node else (P_NODE[e] if N_NODE[e] == node else -1)
            if other == 1:
                to_p += G[e]
            elif other == 0:
                to_n += G[e]
        ref[node] = Vdc if to_p > to_n else 0.0
    Y = np.zeros((2, 2))
    rhs = np.zeros((2, 2))
    rhs[0, 1], rhs[1, 1] = -1.0, 1.0
    for e in range(8):
        p, n = P_NODE[e], N_NODE[e]
        known = G[e] * (ref[p] - ref[n]) + J[e]
        for node, sign in ((p, 1.0), (n, -1.0)):
            if node >= 2:
                rhs[node - 2, 0] -= sign * known
                for other, s2 in ((p, 1.0), (n, -1.0)):
                    if other >= 2:
                        Y[node - 2, other - 2] += sign * s2 * G[e]
    u = np.zeros((2, 4))
    det = Y[0, 0] * Y[1, 1] - Y[0, 1] * Y[1, 0]
    for j in range(2):
        u[j, 2] = (Y[1, 1] * rhs[0, j] - Y[0, 1] * rhs[1, j]) / det
        u[j, 3] = (Y[0, 0] * rhs[1, j] - Y[1, 0] * rhs[0, j]) / det
    row[V_TH] = ref[2] - ref[3] + u[0, 2] - u[0, 3]
    row[R_TH] = -(u[1, 2] - u[1, 3])
    for k in range(4):
        p, n = P_NODE[4 + k], N_NODE[4 + k]
        scale = 1.0 / c[5] if (code >> (4 + k)) & 1 else 1.0
        row[S0 + k] = scale * (ref[p] - ref[n] + u[0, p] - u[0, n] - c[7])
        row[S1 + k] = scale * (u[1, p] - u[1, n])
    _exponential(c, row)
    row[DONE] = 1.0


@numba.njit(cache=True)
def _exponential(c, row):
    """Eigenvalues, spectral projectors and equilibrium of the motor (i, w_m) in this mode."""
    R, L, Kt, Jm, damping, tau_l = c[8], c[9], c[10], c[16], c[17], c[18]
    a11, a12 = -(R + row[R_TH]) / L, -Kt / L
    a21, a22 = Kt / Jm, -damping / Jm
    disc = (0.5 * (a11 - a22)) ** 2 + a12 * a21
    if disc <= 0.0:
        raise ValueError("complex or repeated eigenvalues of the motor are not supported")
    delta = math.sqrt(disc)
    mu = 0.5 * (a11 + a22)
    det = a11 * a22 - a12 * a21
    lf = mu - delta if mu <= 0 else mu + delta
    ls = det / lf
    gap = ls - lf
    row[LS], row[LF] = ls, lf
    row[PS], row[PS + 1], row[PS + 2], row[PS + 3] = (ls - a22) / gap, a12 / gap, a21 / gap, (ls - a11) / gap
    row[PF], row[PF + 1], row[PF + 2], row[PF + 3] = (ls - a11) / gap, -a12 / gap, -a21 / gap, (ls - a22) / gap
    f1, f2 = row[V_TH] / L, tau_l
    row[IEQ] = (-a22 * f1 + a12 * f2) / det
    row[WEQ] = (a21 * f1 - a11 * f2) / det


# ---- propagation and events (compiled) --------------------------------------------------------

@numba.njit(cache=True)
def _current(row, co, t):
    """i(t) and di/dt of the piece with coefficients co = (i_eq, w_eq, ci_s, ci_f, cw_s, cw_f)."""
    a = co[2] * math.exp(row[LS] * t)
    b = co[3] * math.exp(row[LF] * t)
    return co[0] + a + b, row[LS] * a + row[LF] * b


@numba.njit(cache=True)
def _root(row, co, target, ta, tb):
    """Root of the monotone i(t) - target in [ta, tb]: Newton kept inside the bracket."""
    fa = _current(row, co, ta)[0] - target
    fb = _current(row, co, tb)[0] - target
    if fa == 0.0:
        return ta
    if fb == 0.0:
        return tb
    t = ta - fa * (tb - ta) / (fb - fa)
    for _ in range(200):
        f, df = _current(row, co, t)
        f -= target
        if f == 0.0:
            return t
        if (f > 0) == (fa > 0):
            ta, fa = t, f
        else:
            tb = t
        tn = t - f / df if df != 0.0 else ta
        if not (ta < tn < tb):
            tn = 0.5 * (ta + tb)
        if abs(tn - t) <= 1e-15 * tb or tb - ta <= 1e-15 * tb:
            return tn
        t = tn
    return t


@numba.njit(cache=True)
def _violation(row, code, k, i):
    """> 0 where diode k's present state is inconsistent at current i."""
    s = row[S0 + k] + row[S1 + k] * i
    return -s if (code >> (4 + k)) & 1 else s


@numba.njit(cache=True)
def _first_event(row, code, co, dt):
    """First diode switching in (0, dt]: (local time, bit mask of switching diodes), or (dt, 0)."""
    ls, lf = row[LS], row[LF]
    te = dt                                         # split at the only extremum of i(t), if inside
    num, den = -co[3] * lf, co[2] * ls
    if num != 0.0 and den != 0.0 and (num > 0) == (den > 0):
        te = min(dt, max(0.0, math.log(num / den) / (ls - lf)))
    for j in range(2):
        ta, tb = (0.0, te) if j == 0 else (te, dt)
        if tb <= ta:
            continue
        ia, ib = _current(row, co, ta)[0], _current(row, co, tb)[0]
        best, dist, target = -1, 0.0, 0.0
        for k in range(4):
            ga, gb = _violation(row, code, k, ia), _violation(row, code, k, ib)
            if gb > 0 and gb > ga:
                tk = -row[S0 + k] / row[S1 + k]
                dk = abs(tk - ia) if ga <= 0 else 0.0
                if best < 0 or dk < dist:
                    best, dist, target = k, dk, tk
        if best >= 0:
            t = _root(row, co, target, ta, tb) if dist > 0 else ta
            i = _current(row, co, t)[0]
            mask = 1 << best
            for k in range(4):      # thresholds equal up to rounding (symmetric legs): together
                if _violation(row, code, k, ib) > _violation(row, code, k, ia) and \
                        _violation(row, code, k, i) >= -1e-12 * (abs(row[S1 + k] * i) + abs(row[S0 + k])):
                    mask |= 1 << k
            return t, mask
    return dt, 0


@numba.njit(cache=True)
def _resolve(c, cache, code, i, fixed):
    """Event iteration: the mode code with diode states consistent at current i."""
    for _ in range(32):
        row = cache[code]
        if row[DONE] == 0.0:
            _mode_data(c, code, row)
        new = code & 15
        for k in range(4):
            bit = 1 << (4 + k)
            if fixed & (1 << k):
                new |= code & bit
            elif row[S0 + k] + row[S1 + k] * i >= 0:
                new |= bit
        if new == code:
            return code
        code = new
    raise RuntimeError("event iteration does not converge")


@numba.njit(cache=True)
def _piece(c, cache, gates, code, x, dt):
    """Propagate x = [i, w, phi] in place over a piece of constant gates; return the mode code."""
    code = _resolve(c, cache, gates | (code & 0xF0), x[0], 0)
    co = np.empty(6)
    t = 0.0
    for _ in range(MAX_EVENTS):
        row = cache[code]
        d0, d1 = x[0] - row[IEQ], x[1] - row[WEQ]
        co[0], co[1] = row[IEQ], row[WEQ]
        co[2], co[3] = row[PS] * d0 + row[PS + 1] * d1, row[PF] * d0 + row[PF + 1] * d1
        co[4], co[5] = row[PS + 2] * d0 + row[PS + 3] * d1, row[PF + 2] * d0 + row[PF + 3] * d1
        h, mask = _first_event(row, code, co, dt - t)
        ls, lf = row[LS], row[LF]
        es, ef = math.exp(ls * h), math.exp(lf * h)
        x[2] += co[1] * h + co[4] * (math.expm1(ls * h) / ls) + co[5] * (math.expm1(lf * h) / lf)
        x[0] = co[0] + co[2] * es + co[3] * ef
        x[1] = co[1] + co[4] * es + co[5] * ef
        t += h
        if mask == 0:
            return code
        # the others decided just after the instant (symmetric thresholds differ by rounding only)
        i_after = _current(row, co, h + LOOKAHEAD * c[19])[0]
        code = _resolve(c, cache, code ^ (mask << 4), i_after, mask)
    raise RuntimeError("too many diode events between two gate edges (chattering)")


@numba.njit(cache=True)
def _run(c, cache, starts, ends, gates, T, stop, x):
    """All periods from rest to `stop`; returns the number of periods run."""
    code = 0
    k = 0
    while True:
        t0 = k * T
        for j in range(starts.size):
            if t0 + starts[j] >= stop:
                return k
            code = _piece(c, cache, gates[j], code, x, min(ends[j], stop - t0) - starts[j])
        k += 1


def _vector(p):
    """The parameters as the flat array the compiled code reads (index = position)."""
    J = p["Im"] + p["Il"] / p["r"] ** 2
    keys = ("Vdc", "f_pwm", "pwm_mode", "carrier", "t_dead", "Ron", "Goff", "Vknee", "R", "L", "Kt", "Im", "r",
            "Il", "b", "tau_ext")
    derived = [J, p["b"] / p["r"] ** 2, p["tau_ext"] / (p["r"] * J), 1.0 / p["f_pwm"]]
    return np.array([float(p[k]) for k in keys] + derived)


def simulate(stop, m, **parameters):
    """(i, w_m, phi_m) of PWMDrive at `stop` from rest at constant duty `m`, exactly.

    Parameters
    ----------
    stop : float
        End time [s].
    m : float
        Signed duty (clamped to [-1, 1] as PWM.mo does).
    **parameters
        PWMDrive parameters (``Vdc, f_pwm, pwm_mode, carrier, t_dead, Ron, Goff, Vknee, R, L,
        Kt, Im, r, Il, b``) and the constant ``tau_ext``; the Modelica defaults otherwise.

    Returns
    -------
    tuple of float
        (i, w_m, phi_m).
    """
    unknown = set(parameters) - set(PARAMETERS)
    if unknown:
        raise TypeError(f"unknown parameters {sorted(unknown)}")
    p = {**PARAMETERS, **parameters}
    starts, ends, gates = gate_schedule(p, m)
    x = np.zeros(3)
    _run(_vector(p), np.zeros((256, WIDTH)), starts, ends, gates, 1.0 / p["f_pwm"], float(stop), x)
    return float(x[0]), float(x[1]), float(x[2])


def main(argv=None):
    """Print the wall time and real-time factor of the compiled reference.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--m", type=float, default=0.5, help="constant duty")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    simulate(1e-3, args.m)                          # JIT compilation (or loading numba's cache)
    warm = time.perf_counter() - t0
    best, x = math.inf, None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        x = simulate(args.stop, args.m)
        best = min(best, time.perf_counter() - t0)
    print(f"compiled exact reference (numba {numba.__version__}), PWMDrive defaults, m = {args.m}, "
          f"{args.stop:g} s: {best * 1e3:.1f} ms (best of {args.repeat}; warm-up {warm:.1f} s), "
          f"{args.stop / best:.0f}x real time")
    print(f"  final i = {x[0]:.12g} A, w_m = {x[1]:.12g} rad/s, phi_m = {x[2]:.12g} rad")


if __name__ == "__main__":
    main()

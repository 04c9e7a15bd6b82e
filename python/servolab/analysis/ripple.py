"""PWM current ripple of an H-bridge driving an R-L armature, and the
modulator's switching instants (lecture notes §2.3).

With ``T = 1/f``:

* bipolar, leg duty ``d = (1 + m)/2``, armature voltage ±Vdc:
  ``Δi = 2·Vdc·d·(1 − d)/(L·f)`` (linear, T ≪ L/R);
* unipolar, sawtooth: the armature sees ±Vdc for ``|m|·T`` and 0 otherwise:
  ``Δi = Vdc·|m|·(1 − |m|)/(L·f)``; triangle: the two legs' pulses interleave,
  the armature voltage switches at ``2f``: half that (the same formula at 2f);
* the exact RL form for a square wave of height ΔV, duty δ and period T_v
  into R-L: ``Δi = (ΔV/R)(1 − e^(−δT_v/τ))(1 − e^(−(1−δ)T_v/τ))/(1 − e^(−T_v/τ))``,
  ``τ = L/R``.  In the bridge the current always flows through two on-state
  elements (switches or diodes), so R is ``R + 2·Ron``.

``pwm_mode`` is 1 (bipolar) or 2 (unipolar), ``carrier`` 1 (sawtooth) or 2
(triangle), as the parameters of ``ServoLab.Electrical.PWM``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["voltage_wave", "ripple_linear", "ripple_exact", "edges", "period_grid",
           "steady_periods"]


def voltage_wave(m: float, pwm_mode: int, carrier: int, Vdc: float,
                 f: float) -> tuple[float, float, float]:
    """Height, duty and frequency of the armature voltage square wave.

    Parameters
    ----------
    m : float
        Modulation index (duty command) in [-1, 1]; the mean armature voltage
        is ``m·Vdc``.
    pwm_mode : int
        1 bipolar, 2 unipolar.
    carrier : int
        1 sawtooth, 2 triangle (matters for unipolar only).
    Vdc : float
        Supply voltage [V].
    f : float
        PWM (carrier) frequency [Hz].

    Returns
    -------
    dV : float
        Height ΔV [V] of the square wave (2·Vdc bipolar, Vdc unipolar).
    delta : float
        Its duty δ (fraction of the period at the high level).
    f_v : float
        Its frequency [Hz] (f, or 2f for unipolar with a triangle carrier).
    """
    if pwm_mode == 1:
        return 2 * Vdc, (1 + m) / 2, f
    return Vdc, abs(m), (f if carrier == 1 else 2 * f)


def ripple_linear(m: float, pwm_mode: int, carrier: int, Vdc: float, L: float,
                  f: float) -> float:
    """Peak-to-peak ripple of the lecture notes' linear (T ≪ L/R) formulas.

    Parameters
    ----------
    m : float
        Modulation index (duty command) in [-1, 1]; the mean armature voltage
        is ``m·Vdc``.
    pwm_mode : int
        1 bipolar, 2 unipolar.
    carrier : int
        1 sawtooth, 2 triangle (matters for unipolar only).
    Vdc : float
        Supply voltage [V].
    L : float
        Armature inductance [H].
    f : float
        PWM (carrier) frequency [Hz].

    Returns
    -------
    float
        Peak-to-peak current ripple Δi [A].
    """
    if pwm_mode == 1:
        d = (1 + m) / 2
        return 2 * Vdc * d * (1 - d) / (L * f)
    a = abs(m)
    di = Vdc * a * (1 - a) / (L * f)
    return di if carrier == 1 else di / 2


def ripple_exact(m: float, pwm_mode: int, carrier: int, Vdc: float, L: float, f: float,
                 R_tot: float) -> float:
    """Exact steady-state peak-to-peak ripple of the square wave into R_tot-L.

    Parameters
    ----------
    m : float
        Modulation index (duty command) in [-1, 1]; the mean armature voltage
        is ``m·Vdc``.
    pwm_mode : int
        1 bipolar, 2 unipolar.
    carrier : int
        1 sawtooth, 2 triangle (matters for unipolar only).
    Vdc : float
        Supply voltage [V].
    L : float
        Armature inductance [H].
    f : float
        PWM (carrier) frequency [Hz].
    R_tot : float
        Total resistance [Ω] of the current path, ``R + 2·Ron``.

    Returns
    -------
    float
        Peak-to-peak current ripple Δi [A]; 0 when the wave does not switch
        (δ = 0 or 1).
    """
    dV, delta, fv = voltage_wave(m, pwm_mode, carrier, Vdc, f)
    if delta <= 0 or delta >= 1:
        return 0.0
    Tv, tau = 1 / fv, L / R_tot
    return (dV / R_tot) * (-math.expm1(-delta * Tv / tau)) * (-math.expm1(-(1 - delta) * Tv / tau)) \
        / (-math.expm1(-Tv / tau))


def edges(m: float, pwm_mode: int, carrier: int, T: float, t_dead: float = 0.0) -> list[float]:
    """Sorted gate-edge instants within one PWM period [0, T) (offsets from its start).

    Mirrors the PWM block's documented timing: leg 1 duty d1 = (1+m)/2; leg 2
    the complement (bipolar) or its own duty (1-m)/2 (unipolar); a sawtooth puts
    the high interval at the period start, a triangle centres it; the turn-on
    following each edge is delayed by t_dead.

    Parameters
    ----------
    m : float
        Modulation index (duty command) in [-1, 1]; the mean armature voltage
        is ``m·Vdc``.
    pwm_mode : int
        1 bipolar, 2 unipolar.
    carrier : int
        1 sawtooth, 2 triangle (matters for unipolar only).
    T : float
        PWM period [s].
    t_dead : float, default 0.0
        Dead time [s]; > 0 adds the delayed turn-on after each edge.

    Returns
    -------
    list of float
        Edge instants [s] in [0, T), sorted, without duplicates.
    """
    d1 = (1 + m) / 2
    d2 = d1 if pwm_mode == 1 else (1 - m) / 2
    out = set()
    for d in (d1, d2):
        if 0 < d < 1:
            a, b = ((0.0, d * T) if carrier == 1 else ((1 - d) * T / 2, (1 + d) * T / 2))
            for e in (a, b):
                out.add(e)
                if t_dead > 0:
                    out.add(e + t_dead)
    return sorted(x for x in out if 0 <= x < T)


def period_grid(t0: float, T: float, n: int, extra: ArrayLike = ()) -> np.ndarray:
    """n equal points per period from t0 (exclusive) to t0 + T (inclusive), plus t0 + extra.

    Parameters
    ----------
    t0 : float
        Start of the period [s] (not included).
    T : float
        Period [s].
    n : int
        Number of equally spaced points.
    extra : array_like, default ()
        Further offsets [s] from `t0` to include (e.g. from :func:`edges`);
        those not after `t0` are dropped.

    Returns
    -------
    numpy.ndarray
        The times [s], sorted (and without duplicates when `extra` is given).
    """
    pts = t0 + T * np.arange(1, n + 1) / n
    if len(extra):
        pts = np.union1d(pts, t0 + np.asarray(extra, float))
        pts = pts[pts > t0]
    return pts


def steady_periods(L: float, R_tot: float, T: float, tau_count: float = 14.0,
                   minimum: int = 4) -> int:
    """Number of PWM periods to wait for the RL current to reach its periodic steady state.

    Parameters
    ----------
    L : float
        Armature inductance [H].
    R_tot : float
        Total resistance [Ω] of the current path.
    T : float
        PWM period [s].
    tau_count : float, default 14.0
        Number of time constants ``L/R_tot`` to wait.
    minimum : int, default 4
        Fewest periods returned.

    Returns
    -------
    int
        ``max(minimum, ceil(tau_count · L / R_tot / T))``.
    """
    return max(minimum, int(math.ceil(tau_count * L / R_tot / T)))

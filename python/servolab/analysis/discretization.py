"""Exact discretization of a continuous plant under ZOH with computation delay.

A controller samples at ``t_k = k*Ts`` and its command ``u[k]`` acts from
``t_k + d``, ``d = m*Ts + delta`` (``0 <= delta < Ts``).  Within one period the
input is ``u[k-m-1]`` during the first ``delta`` and ``u[k-m]`` for the rest,
hence::

    x[k+1] = Phi x[k] + Gamma1 u[k-m-1] + Gamma0 u[k-m]
    Phi    = e^{A Ts}
    Gamma0 = int_0^{Ts-delta} e^{A s} ds B
    Gamma1 = e^{A (Ts-delta)} int_0^{delta} e^{A s} ds B

(``delta = 0``: the ZOH model; ``d = Ts``: the ZOH model times ``z^-1``).  The
past inputs become states; the result is a plain ``control.StateSpace`` with
``dt = Ts`` and no direct feedthrough.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import expm

from ..errors import AnalysisError

if TYPE_CHECKING:
    import control

__all__ = ["discretize"]


def _zoh_integrals(A, B, tau):
    """(e^{A tau}, int_0^tau e^{A s} ds B) from one matrix exponential."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * tau)
    return E[:n, :n], E[:n, n:]


def _split_delay(sample_period, delay):
    """delay = m*Ts + delta with 0 <= delta < Ts (snapped to 0 within 1e-9*Ts)."""
    Ts = float(sample_period)
    if not (Ts > 0 and np.isfinite(Ts)):
        raise AnalysisError(f"sample period must be positive, got {sample_period!r}")
    d = float(delay)
    if not (d >= 0 and np.isfinite(d)):
        raise AnalysisError(f"delay must be >= 0, got {delay!r}")
    m = int(math.floor(d / Ts))
    delta = d - m * Ts
    tol = 1e-9 * Ts
    if delta < tol:
        delta = 0.0
    elif Ts - delta < tol:
        m, delta = m + 1, 0.0
    return m, delta


def discretize(plant: control.StateSpace | control.TransferFunction, sample_period: float,
               delay: float = 0.0) -> control.StateSpace:
    """Exact discrete model of a continuous plant under ZOH with computation delay.

    Parameters
    ----------
    plant : control.StateSpace or control.TransferFunction
        Continuous-time plant (e.g. from :func:`linearize`); any number of
        inputs and outputs.
    sample_period : float
        Sample period Ts [s], > 0.
    delay : float, default 0.0
        Computation delay d >= 0 [s]: ``u[k]`` is applied at ``t_k + d``.
        Any value, also longer than one period.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = Ts``) model from ``u[k]`` to ``y[k] = y(t_k)`` (taken
        before ``u[k]`` acts), states ``[x, u[k-m-1] (if delta>0 or D!=0),
        u[k-m], ..., u[k-1]]``, no direct feedthrough.  Exact (up to the matrix
        exponential) for any d, integer multiple of Ts or not.

    Raises
    ------
    AnalysisError
        The plant is not continuous-time, `sample_period` is not positive
        and finite, or `delay` is negative or not finite.
    """
    import control

    sys = plant if isinstance(plant, control.StateSpace) else control.ss(plant)
    if not sys.isctime(strict=True):
        raise AnalysisError("discretize: the plant must be a continuous-time system")
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (sys.A, sys.B, sys.C, sys.D))
    n, nu = B.shape
    ny = C.shape[0]
    Ts = float(sample_period)
    m, delta = _split_delay(Ts, delay)

    Phi, Gam = _zoh_integrals(A, B, Ts)
    states = list(sys.state_labels)
    if delta == 0.0 and not np.any(D):
        Ad, Bd, Cd = Phi, Gam, C
    else:
        # z = [x; v[k-1]]  with v the (m-sample delayed) input
        Phi_r, Gam0 = _zoh_integrals(A, B, Ts - delta)
        _, Gam_d = _zoh_integrals(A, B, delta)
        Gam1 = Phi_r @ Gam_d
        Ad = np.block([[Phi, Gam1], [np.zeros((nu, n)), np.zeros((nu, nu))]])
        Bd = np.vstack([Gam0, np.eye(nu)])
        Cd = np.hstack([C, D])
        states += [f"{u}[k-{m + 1}]" for u in sys.input_labels]
    # m whole samples of delay: a shift register in front of the core
    for j in range(m):
        nz = Ad.shape[0]
        # new input register r[k] = u[k-1-j'] chain: core input is the register output
        Ad = np.block([[Ad, Bd], [np.zeros((nu, nz)), np.zeros((nu, nu))]])
        Bd = np.vstack([np.zeros((nz, nu)), np.eye(nu)])
        Cd = np.hstack([Cd, np.zeros((ny, nu))])
        states += [f"{u}[k-{m - j}]" for u in sys.input_labels]
    return control.ss(Ad, Bd, Cd, np.zeros((ny, nu)), Ts,
                      inputs=list(sys.input_labels), outputs=list(sys.output_labels),
                      states=states)

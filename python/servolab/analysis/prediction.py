"""Prediction of a sampled loop: controller realization, closed loop, loop gain.

A controller is given as its discrete transfer function
(``controller.transfer_function(kind="both")``, see
:func:`controller_state_space`).  It is brought into one minimal two-input
state space ``u = K_r(z) r + K_y(z) y`` (reference and measurement); the loop
gain broken at the plant input is ``L(z) = -K_y(z) P(z)`` and the closed loop
``T(z) = K_r P / (1 + L)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import AnalysisError
from .discretization import discretize

if TYPE_CHECKING:
    import control
    from numpy.typing import ArrayLike

__all__ = ["controller_state_space", "controller_parts", "LoopPrediction", "predict_loop",
           "predict_step", "evaluate_frequency_response"]


def _controller_object(controller):
    import control

    obj = controller
    if hasattr(obj, "transfer_function") and not isinstance(obj, control.LTI):
        try:        # servolab.control.PID: the 1x2 system [C_r, -C_y] from (r, y)
            obj = obj.transfer_function(kind="both")
        except TypeError:
            obj = obj.transfer_function()
    return obj


def controller_state_space(controller: Any,
                           sample_period: float | None = None) -> control.StateSpace:
    """The controller as one minimal discrete state space from ``(r, y)`` to ``u``.

    Transfer functions are put over a common denominator (the larger one when
    it contains the other) and realized in observable canonical form; the
    result is then reduced to its controllable and observable part, so a pole
    shared by both channels (a PID's integrator) appears once in the loop --
    a non-minimal realization would leave an uncancelled closed-loop pole at
    ``z = 1``.

    Parameters
    ----------
    controller : object, control.LTI or (control.LTI, control.LTI)
        An object with ``transfer_function()`` (servolab.control
        controllers: ``transfer_function(kind="both")`` is used when accepted, so
        derivative on measurement is honoured), a discrete ``control`` LTI
        system, or a pair ``(K_r, K_y)`` meaning ``u = K_r r + K_y y``.  A SISO
        system ``K`` is error feedback ``u = K (r - y)``, i.e. ``(K, -K)``; a
        system with two inputs is read as inputs ``(r, y)``.
    sample_period : float, optional
        Sample period Ts [s] of the loop: checked against the controller's
        ``dt``, and used as ``dt`` when the controller's is unspecified.

    Returns
    -------
    control.StateSpace
        Discrete, inputs ``"r"``, ``"y"``, output ``"u"``, minimal.

    Raises
    ------
    AnalysisError
        No transfer function can be read from `controller` (a pair not of two
        LTI systems, not one output and one or two inputs, not proper), it is
        continuous-time, or its sample period differs from `sample_period`.
    """
    import control

    obj = _controller_object(controller)
    if isinstance(obj, (tuple, list)) and len(obj) == 2:
        if not all(isinstance(k, control.LTI) for k in obj):
            raise AnalysisError("controller_state_space: a pair must hold two LTI systems")
        K = _common_denominator_ss(obj[0], obj[1])
    elif isinstance(obj, control.LTI):
        if obj.noutputs != 1 or obj.ninputs not in (1, 2):
            raise AnalysisError(f"controller_state_space: expected 1 or 2 inputs and 1 output, "
                                f"got {obj.ninputs} inputs and {obj.noutputs} outputs")
        if obj.ninputs == 1:
            K = _common_denominator_ss(obj, -obj)
        elif isinstance(obj, control.StateSpace):
            K = obj
        else:     # MIMO tf -> ss needs slycot: column by column
            K = _common_denominator_ss(obj[0, 0], obj[0, 1])
    else:
        raise AnalysisError(f"controller_state_space: cannot read a transfer function from "
                            f"{controller!r}")
    if K.isctime(strict=True):
        raise AnalysisError("controller_state_space: the controller must be discrete-time")
    if sample_period is not None and K.dt not in (True, None) and \
            not math.isclose(float(K.dt), float(sample_period), rel_tol=1e-9):
        raise AnalysisError(f"controller_state_space: controller sample period {K.dt} differs "
                            f"from the plant's {sample_period}")
    dt = K.dt if sample_period is None or K.dt not in (True, None) else float(sample_period)
    A, B, C, D = _minimal(*_mats(K))
    return control.ss(A, B, C, D, dt, inputs=["r", "y"], outputs=["u"])


def controller_parts(controller: Any, sample_period: float | None = None
                     ) -> tuple[control.StateSpace, control.StateSpace]:
    """The two channels of ``u = K_r(z) r + K_y(z) y``.

    Parameters
    ----------
    controller : object, control.LTI or (control.LTI, control.LTI)
        See :func:`controller_state_space`.
    sample_period : float, optional
        Sample period Ts [s]; see :func:`controller_state_space`.

    Returns
    -------
    K_r, K_y : control.StateSpace
        Reference and measurement channels, state spaces sharing the states
        of :func:`controller_state_space`.

    Raises
    ------
    AnalysisError
        As :func:`controller_state_space`.
    """
    K = controller_state_space(controller, sample_period)
    return K[0, 0], K[0, 1]


def _tf_coeffs(sys):
    import control
    tf = control.tf(sys)
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
    den = np.trim_zeros(den, "f")
    return num / den[0], den / den[0]


def _divides(big, small, rtol=1e-9):
    q, rem = np.polydiv(big, small)
    return q if np.max(np.abs(rem), initial=0.0) <= rtol * np.max(np.abs(big)) else None


def _common_denominator_ss(Kr, Ky):
    """2-input observable-canonical realization of [Kr, Ky] over a common denominator."""
    import control

    dt = Kr.dt if Kr.dt not in (None, True) else Ky.dt
    (nr, dr), (ny, dy) = _tf_coeffs(Kr), _tf_coeffs(Ky)
    den = nums = None
    if dr.size >= dy.size:
        q = _divides(dr, dy)
        if q is not None:
            den, nums = dr, [nr, np.polymul(ny, q)]
    else:
        q = _divides(dy, dr)
        if q is not None:
            den, nums = dy, [np.polymul(nr, q), ny]
    if den is None:
        den = np.polymul(dr, dy)
        nums = [np.polymul(nr, dy), np.polymul(ny, dr)]
    n = den.size - 1
    Dk = np.zeros((1, 2))
    Bk = np.zeros((n, 2))
    for j, num in enumerate(nums):
        if num.size > den.size:
            raise AnalysisError("controller_state_space: the controller is not proper")
        num = np.concatenate([np.zeros(den.size - num.size), num])
        Dk[0, j] = num[0]
        Bk[:, j] = (num - num[0] * den)[1:]
    Ak = np.zeros((n, n))
    Ck = np.zeros((1, n))
    if n:
        Ak[:, 0] = -den[1:]
        Ak[:-1, 1:] = np.eye(n - 1)
        Ck[0, 0] = 1.0
    return control.ss(Ak, Bk, Ck, Dk, dt)


def _minimal(A, B, C, D, rtol=1e-9):
    """Controllable and observable part of (A, B, C, D) (Kalman decomposition by SVD of
    the Krylov matrices; the discarded subspaces are A-invariant)."""
    def reduce(A, B, C):
        n = A.shape[0]
        if n == 0:
            return A, B, C
        blocks, M = [], B
        for _ in range(n):
            blocks.append(M)
            M = A @ M
        K = np.hstack(blocks)
        scale = np.max(np.abs(K)) or 1.0
        U, sv, _ = np.linalg.svd(K / scale)
        r = int(np.sum(sv > rtol * (sv[0] if sv.size else 1.0)))
        if r == n:
            return A, B, C
        Ur = U[:, :r]
        return Ur.T @ A @ Ur, Ur.T @ B, C @ Ur
    A, B, C = reduce(A, B, C)                      # controllable part
    At, Ct, Bt = reduce(A.T, C.T, B.T)             # observable part (dual)
    return At.T, Bt.T, Ct.T, D


def _mats(sys):
    return tuple(np.atleast_2d(np.asarray(M, dtype=float)).reshape(shape)
                 for M, shape in ((sys.A, (sys.nstates, sys.nstates)),
                                  (sys.B, (sys.nstates, sys.ninputs)),
                                  (sys.C, (sys.noutputs, sys.nstates)),
                                  (sys.D, (sys.noutputs, sys.ninputs))))


@dataclass
class LoopPrediction:
    """Discrete-time prediction of a sampled loop (all ``dt = Ts``).

    ``plant``: u[k] -> y[k] (with delay); ``closed_loop``: r[k] -> [y[k], u[k]]
    (outputs ``"y"``, ``"u"``); ``loop_gain``: ``L = -K_y P``, broken at the
    plant input (what an injection at the command measures as ``-c/u``);
    ``sensitivity``: ``1/(1+L)``.

    Attributes
    ----------
    sample_period : float
        Ts [s].
    delay : float
        Computation delay [s].
    plant : control.StateSpace
        Discretized plant u[k] -> y[k] (:func:`discretize`).
    Kr, Ky : control.StateSpace
        Controller channels from r and from y (:func:`controller_parts`).
    closed_loop : control.StateSpace
        r[k] -> [y[k], u[k]], outputs ``"y"``, ``"u"``.
    loop_gain : control.StateSpace
        ``L = -K_y P``, broken at the plant input.
    sensitivity : control.StateSpace, optional
        ``1/(1+L)``.
    """

    sample_period: float
    delay: float
    plant: object
    Kr: object
    Ky: object
    closed_loop: object
    loop_gain: object
    sensitivity: object = field(repr=False, default=None)

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles (eigenvalues of ``closed_loop.A``, in the z-plane)."""
        return np.linalg.eigvals(np.atleast_2d(self.closed_loop.A)) \
            if self.closed_loop.nstates else np.zeros(0)

    @property
    def stable(self) -> bool:
        """True if every closed-loop pole lies strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles) < 1.0))

    def margins(self) -> tuple[float, float, float, float]:
        """Stability margins of the loop gain (``control.stability_margins``).

        Returns
        -------
        gain_margin : float
            Gain margin (absolute, not dB); inf if the phase never crosses -180°.
        phase_margin : float
            Phase margin [deg]; inf if the gain never crosses 1.
        gm_crossover : float
            Phase crossover frequency [rad/s] (where the gain margin is read).
        pm_crossover : float
            Gain crossover frequency [rad/s] (where the phase margin is read).
        """
        import warnings

        import control
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gm, pm, _, wpc, wgc, _ = control.stability_margins(self.loop_gain, returnall=False)
        return float(gm), float(pm), float(wpc), float(wgc)


def predict_loop(plant: control.StateSpace | control.TransferFunction, controller: Any,
                 sample_period: float, delay: float = 0.0, output: str | None = None,
                 input: str | None = None) -> LoopPrediction:
    """Predicted sampled loop of a continuous plant and a discrete controller.

    Parameters
    ----------
    plant : control.StateSpace or control.TransferFunction
        Continuous plant; if it has several inputs/outputs, `input` and
        `output` select the command and the measured signal by name.
    controller : object, control.LTI or (control.LTI, control.LTI)
        See :func:`controller_state_space`.
    sample_period, delay : float
        Ts [s] and the computation delay [s] (any d >= 0, exact; default 0).
    output : str, optional
        Name of the plant output fed back; default the first.
    input : str, optional
        Name of the plant input the controller drives; default the first.

    Returns
    -------
    LoopPrediction

    Raises
    ------
    AnalysisError
        The selected plant is not SISO, or from :func:`discretize` and
        :func:`controller_state_space`.
    """
    import control

    sys = plant if isinstance(plant, control.StateSpace) else control.ss(plant)
    if output is not None or input is not None:
        oi = sys.output_labels.index(output) if output is not None else 0
        ii = sys.input_labels.index(input) if input is not None else 0
        sys = sys[oi, ii]
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise AnalysisError("predict_loop: select one input and one output of the plant")
    Ts = float(sample_period)
    P = discretize(sys, Ts, delay)
    K = controller_state_space(controller, Ts)
    Kr, Ky = K[0, 0], K[0, 1]
    Ap, Bp, Cp, _ = _mats(P)
    Ac, Bc, Cc, Dc = _mats(K)
    nc = Ac.shape[0]
    Bcr, Bcy = Bc[:, :1], Bc[:, 1:]
    Dr, Dy = Dc[:, :1], Dc[:, 1:]
    # u = Cc xc + Dr r + Dy y, y = Cp xp (P has no feedthrough)
    A = np.block([[Ap + Bp @ Dy @ Cp, Bp @ Cc], [Bcy @ Cp, Ac]])
    B = np.vstack([Bp @ Dr, Bcr])
    C = np.vstack([np.hstack([Cp, np.zeros((1, nc))]), np.hstack([Dy @ Cp, Cc])])
    D = np.vstack([np.zeros((1, 1)), Dr])
    T = control.ss(A, B, C, D, Ts, inputs=["r"], outputs=["y", "u"])
    Lg = -control.series(P, Ky)
    S = control.feedback(control.ss([], [], [], [[1.0]], Ts), Lg)
    return LoopPrediction(Ts, float(delay), P, Kr, Ky, T, Lg, S)


def predict_step(prediction: LoopPrediction, n_samples: int, step: float = 1.0,
                 initial: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Predicted step response at the samples, from rest.

    The reference is ``r[k] = step``; the model is linear, so
    ``y = initial + step*h`` with h the unit step response.

    Parameters
    ----------
    prediction : LoopPrediction
        From :func:`predict_loop`.
    n_samples : int
        Number of samples, k = 0 .. n_samples-1.
    step : float, default 1.0
        Height of the reference step (unit of the measurement, e.g. rad).
    initial : float, default 0.0
        Offset added to the predicted output `y` (not to `u`).

    Returns
    -------
    t : numpy.ndarray
        Sampling instants ``t[k] = k*Ts`` [s].
    y : numpy.ndarray
        Predicted measurement ``y[k]``.
    u : numpy.ndarray
        Predicted command ``u[k]`` (unit of the plant input, e.g. V).
    """
    import control

    k = np.arange(int(n_samples))
    t = k * prediction.sample_period
    resp = control.forced_response(prediction.closed_loop, timepts=t,
                                   inputs=np.full(t.size, float(step)))
    yout = np.atleast_2d(resp.outputs)
    return t, initial + yout[0], yout[1]


def evaluate_frequency_response(sys: control.LTI, frequencies: ArrayLike, unwrap: bool = True
                                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Magnitude (absolute) and phase [deg] of a SISO LTI system at frequencies [Hz].

    Discrete systems are evaluated at ``z = exp(j 2 pi f dt)``, continuous
    ones at ``s = j 2 pi f``.

    Parameters
    ----------
    sys : control.LTI
        SISO system, continuous or discrete.
    frequencies : array_like
        Frequencies f [Hz].
    unwrap : bool, default True
        Unwrap the phase over the frequencies (else in (-180, 180]).

    Returns
    -------
    magnitude : numpy.ndarray
        ``|H|`` (absolute).
    phase : numpy.ndarray
        ``angle(H)`` [deg].
    response : numpy.ndarray
        H as complex numbers.
    """
    import control

    f = np.asarray(frequencies, dtype=float)
    s = control.ss(sys)
    A, B, C, D = _mats(s)
    w = 2 * np.pi * f
    if s.isdtime(strict=True):
        pts = np.exp(1j * w * float(s.dt))
    else:
        pts = 1j * w
    n = A.shape[0]
    H = np.empty(f.size, dtype=complex)
    for i, p in enumerate(pts):
        H[i] = (C @ np.linalg.solve(p * np.eye(n) - A, B) + D)[0, 0] if n else D[0, 0]
    ph = np.angle(H)
    if unwrap:
        ph = np.unwrap(ph)
    return np.abs(H), np.degrees(ph), H

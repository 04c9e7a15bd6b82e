"""Rigid-body model of the 2-link planar arm: kinematics, statics and dynamics.

Notation of the lecture notes (ch. 4-7, Fig. 7.1.x): ``q1`` is the angle of
link 1 from the x axis, ``q2`` the angle of link 2 relative to link 1; link i
has length ``li``, mass ``mi``, its centre of mass at ``lci`` from its joint and
the moment of inertia ``Ii`` about that centre of mass.  Gravity ``g`` acts
along -y; the base (joint 1) is at the origin.

Equations of motion (eq 7.1.11-7.1.13, with H11 from the Lagrangian
derivation 7.2; the first printing of eq 7.1.12-a has ``lc1²`` in the m2
term)::

    H(q) q̈ + C(q, q̇) q̇ + G(q) = τ + Jᵀ(q) F

    H11 = m1 lc1² + I1 + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I2
    H12 = H21 = m2 (lc2² + l1 lc2 cos q2) + I2
    H22 = m2 lc2² + I2
    h   = m2 l1 lc2 sin q2
    C q̇ = (-h q̇2² - 2 h q̇1 q̇2,  h q̇1²)
    G1  = m1 g lc1 cos q1 + m2 g (l1 cos q1 + lc2 cos(q1 + q2))
    G2  = m2 g lc2 cos(q1 + q2)

``τ`` are the joint torques (the drives on the links) and ``F = (Fx, Fy)`` a
force applied *to* the tip by the environment, in world coordinates.  The
matrix ``C = [[-h q̇2, -h (q̇1 + q̇2)], [h q̇1, 0]]`` makes ``Ḣ - 2C`` skew
symmetric.

Array conventions
-----------------
Joint quantities are array-likes whose first axis is the joint: ``q`` of
shape ``(2,)`` for one state or ``(2, n)`` for n instants (``q[0]`` is q1 over
time), and likewise points ``p = (x, y)`` and forces ``F = (Fx, Fy)``.
Vectors come back with the same trailing shape, 2×2 matrices with shape
``(2, 2, ...)`` (matrix indices first).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigurationError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "ArmParameters", "forward_kinematics", "tip_position", "tip_velocity", "jacobian",
    "jacobian_derivative", "inverse_kinematics", "inertia_matrix", "coriolis_matrix",
    "coriolis_vector", "gravity", "inverse_dynamics", "forward_dynamics", "endpoint_torque",
    "holding_torque", "kinetic_energy", "potential_energy", "ELBOW_BRANCHES",
]

#: elbow branches of :func:`inverse_kinematics`: the sign of ``sin q2``
ELBOW_BRANCHES = (1, -1)

_WORKSPACE_SLACK = 1e-12   # relative rounding allowance on the workspace boundary


@dataclasses.dataclass(frozen=True)
class ArmParameters:
    """Geometry, masses and gravity of the 2-link planar arm (SI units).

    The defaults describe a small desktop arm: two aluminium-tube links of
    0.30 m and 0.25 m, 1.0 kg and 0.6 kg (link, joint hardware and the
    joint-2 drive lumped into link 1), each with its centre of mass at
    mid-length and the inertia of a slender rod about it, ``m l² / 12``.

    Parameters
    ----------
    l1, l2 : float
        Link lengths [m], > 0.  Default 0.3 and 0.25.
    lc1, lc2 : float
        Distance of each link's centre of mass from its joint [m],
        ``0 <= lci <= li``.  Default 0.15 and 0.125 (mid-length).
    m1, m2 : float
        Link masses [kg], >= 0, not both 0.  Default 1.0 and 0.6.
    I1, I2 : float or None
        Moments of inertia about the centres of mass [kg·m²], >= 0.  None
        (default): the slender rod ``mi li² / 12`` of the given mass and
        length (7.5e-3 and 3.125e-3 for the defaults).  The value is
        resolved at construction: :func:`dataclasses.replace` with a new
        mass keeps the old inertia unless `I1`/`I2` is passed as None.
    g : float
        Gravitational acceleration [m/s²] along -y; 0 for an arm moving
        in a horizontal plane.  Default 9.81.

    Attributes
    ----------
    l1, l2, lc1, lc2, m1, m2, I1, I2, g : float
        The parameters above (``I1``, ``I2`` resolved to numbers).

    Raises
    ------
    ConfigurationError
        A parameter that is not a finite number or is out of its range; the
        message and ``error.name`` name it.

    Examples
    --------
    >>> arm = ArmParameters(m2=0.8)
    >>> round(arm.I2, 6)
    0.004167
    """

    l1: float = 0.3
    l2: float = 0.25
    lc1: float = 0.15
    lc2: float = 0.125
    m1: float = 1.0
    m2: float = 0.6
    I1: float | None = None
    I2: float | None = None
    g: float = 9.81

    def __post_init__(self):
        for name in ("l1", "l2", "lc1", "lc2", "m1", "m2", "g"):
            self._set(name, _number(name, getattr(self, name)))
        for i in ("1", "2"):
            inertia = getattr(self, "I" + i)
            if inertia is None:
                inertia = getattr(self, "m" + i) * getattr(self, "l" + i) ** 2 / 12.0
            self._set("I" + i, _number("I" + i, inertia))
        self._validate()

    def _set(self, name, value):
        object.__setattr__(self, name, value)

    def _validate(self):
        for name in ("l1", "l2"):
            if not getattr(self, name) > 0:
                raise ConfigurationError(f"{name} must be > 0, got {getattr(self, name)!r}", name)
        for name in ("m1", "m2", "I1", "I2"):
            if getattr(self, name) < 0:
                raise ConfigurationError(f"{name} must be >= 0, got {getattr(self, name)!r}", name)
        if self.m1 == 0 and self.m2 == 0:
            raise ConfigurationError("m1 and m2 are both 0: the arm has no mass", "m1")
        for lc, length in (("lc1", "l1"), ("lc2", "l2")):
            value, limit = getattr(self, lc), getattr(self, length)
            if not 0 <= value <= limit:
                raise ConfigurationError(f"{lc} must lie in [0, {length}] = [0, {limit:g}], "
                                         f"got {value!r}", lc)


def _number(name, value):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a number, got {value!r}", name) from None
    if not math.isfinite(value):
        raise ConfigurationError(f"{name} must be finite, got {value!r}", name)
    return value


def _pair(name, value):
    """`value` as a float array whose first axis has length 2."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be numeric, got {value!r}", name) from None
    if array.ndim == 0 or array.shape[0] != 2:
        raise ConfigurationError(f"{name} must have 2 rows (one per joint or coordinate), "
                                 f"got shape {array.shape}", name)
    return array


def _matrix(a, b, c, d):
    out = np.empty((2, 2, *np.broadcast_shapes(*(np.shape(x) for x in (a, b, c, d)))))
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = a, b, c, d
    return out


def _matvec(matrix, vector):
    return np.einsum("ij...,j...->i...", matrix, vector)


def _solve2(matrix, vector):
    """``matrix⁻¹ vector`` for 2×2 matrices of shape (2, 2, ...); None if one is singular."""
    det = matrix[0, 0] * matrix[1, 1] - matrix[0, 1] * matrix[1, 0]
    if np.any(np.abs(det) <= 1e-15 * np.sum(np.abs(matrix), axis=(0, 1)) ** 2):
        return None
    return np.array([matrix[1, 1] * vector[0] - matrix[0, 1] * vector[1],
                     matrix[0, 0] * vector[1] - matrix[1, 0] * vector[0]]) / det


def _trig(q):
    q1, q2 = q[0], q[1]
    return np.cos(q1), np.sin(q1), np.cos(q1 + q2), np.sin(q1 + q2)


def _dynamics_constants(arm):
    """The parameter groups of the scalar fast paths (:func:`_inverse_dynamics_floats`, the
    gravity of ``PDGravity._torque_floats``), each formed in the order of the array functions so
    that both give the same floats: ``(G1 / cos q1 coefficient, G2 / cos(q1 + q2) coefficient,
    H11 - H22 - 2 (H12 - H22) part, H22, m2 l1 lc2)``."""
    return ((arm.m1 * arm.lc1 + arm.m2 * arm.l1) * arm.g, arm.m2 * arm.g * arm.lc2,
            arm.m1 * arm.lc1 ** 2 + arm.I1 + arm.m2 * arm.l1 ** 2, arm.m2 * arm.lc2 ** 2 + arm.I2,
            arm.m2 * arm.l1 * arm.lc2)


def _inverse_dynamics_floats(k, q1, q2, w1, w2, a1, a2):
    """``H(q) a + C(q, q̇) q̇ + G(q)`` of one state in floats (no tip force), the sum
    :func:`inertia_matrix`, :func:`coriolis_vector` and :func:`gravity` give."""
    h22 = k[3]
    h12 = h22 + k[4] * math.cos(q2)
    h11 = k[2] + h22 + 2.0 * (h12 - h22)
    h = k[4] * math.sin(q2)
    g2 = k[1] * math.cos(q1 + q2)
    return ((h11 * a1 + h12 * a2) + (-h * w2 ** 2 - 2.0 * h * w1 * w2) + (k[0] * math.cos(q1) + g2),
            (h12 * a1 + h22 * a2) + h * w1 ** 2 + g2)


def forward_kinematics(arm: ArmParameters, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and tip positions.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles (q1, q2) [rad].

    Returns
    -------
    elbow, tip : numpy.ndarray, shape (2, ...)
        ``(x, y)`` of joint 2 and of the tip [m]:
        ``elbow = l1 (cos q1, sin q1)``,
        ``tip = elbow + l2 (cos(q1+q2), sin(q1+q2))``.
    """
    c1, s1, c12, s12 = _trig(_pair("q", q))
    elbow = np.array([arm.l1 * c1, arm.l1 * s1])
    return elbow, elbow + np.array([arm.l2 * c12, arm.l2 * s12])


def tip_position(arm: ArmParameters, q: ArrayLike) -> np.ndarray:
    """Tip position ``(x, y)`` [m] (the second result of :func:`forward_kinematics`).

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].

    Returns
    -------
    numpy.ndarray, shape (2, ...)
    """
    return forward_kinematics(arm, q)[1]


def jacobian(arm: ArmParameters, q: ArrayLike) -> np.ndarray:
    """Jacobian ``J = ∂p/∂q`` of the tip position (ch. 5).

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].

    Returns
    -------
    numpy.ndarray, shape (2, 2, ...)
        ``[[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]]`` [m/rad];
        ``det J = l1 l2 sin q2`` (singular for a stretched or folded arm).
    """
    c1, s1, c12, s12 = _trig(_pair("q", q))
    return _matrix(-arm.l1 * s1 - arm.l2 * s12, -arm.l2 * s12,
                   arm.l1 * c1 + arm.l2 * c12, arm.l2 * c12)


def jacobian_derivative(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """Time derivative ``J̇(q, q̇)`` of the Jacobian (tip acceleration ``J q̈ + J̇ q̇``).

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].

    Returns
    -------
    numpy.ndarray, shape (2, 2, ...)
    """
    c1, s1, c12, s12 = _trig(_pair("q", q))
    qd = _pair("qd", qd)
    w1, w12 = qd[0], qd[0] + qd[1]
    return _matrix(-arm.l1 * c1 * w1 - arm.l2 * c12 * w12, -arm.l2 * c12 * w12,
                   -arm.l1 * s1 * w1 - arm.l2 * s12 * w12, -arm.l2 * s12 * w12)


def tip_velocity(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """Tip velocity ``(vx, vy) = J(q) q̇`` [m/s].

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].

    Returns
    -------
    numpy.ndarray, shape (2, ...)
    """
    return _matvec(jacobian(arm, q), _pair("qd", qd))


def inverse_kinematics(arm: ArmParameters, p: ArrayLike, elbow: int = 1) -> np.ndarray:
    """Joint angles that put the tip at `p`, on one elbow branch.

    ``cos q2 = (x² + y² - l1² - l2²) / (2 l1 l2)``, ``q2 = elbow · acos(cos q2)``
    and ``q1 = atan2(y, x) - atan2(l2 sin q2, l1 + l2 cos q2)``.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    p : array_like, shape (2, ...)
        Tip position(s) ``(x, y)`` [m].
    elbow : {1, -1}
        Branch: the sign of ``sin q2`` (``q2`` in ``[0, π]`` for 1, in
        ``[-π, 0]`` for -1).

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        ``(q1, q2)`` [rad], ``q1`` in ``(-π, π]`` up to the subtraction.

    Raises
    ------
    ConfigurationError
        `elbow` is not 1 or -1, or a point lies outside the workspace, the
        annulus ``|l1 - l2| <= r <= l1 + l2`` (the message gives the first
        such point and its distance from the base).
    """
    if elbow not in ELBOW_BRANCHES:
        raise ConfigurationError(f"elbow must be 1 or -1, got {elbow!r}", "elbow")
    p = _pair("p", p)
    x, y = p[0], p[1]
    r2 = x * x + y * y
    c2 = (r2 - arm.l1 ** 2 - arm.l2 ** 2) / (2.0 * arm.l1 * arm.l2)
    outside = np.abs(c2) > 1.0 + _WORKSPACE_SLACK
    if np.any(outside):
        bad = p[(slice(None), *np.nonzero(outside))][:, 0] if p.ndim > 1 else p
        raise ConfigurationError(
            f"tip position ({bad[0]:g}, {bad[1]:g}) m is outside the workspace: its distance "
            f"{math.hypot(bad[0], bad[1]):g} m from the base is not within "
            f"[|l1 - l2|, l1 + l2] = [{abs(arm.l1 - arm.l2):g}, {arm.l1 + arm.l2:g}] m", "p")
    q2 = elbow * np.arccos(np.clip(c2, -1.0, 1.0))
    q1 = np.arctan2(y, x) - np.arctan2(arm.l2 * np.sin(q2), arm.l1 + arm.l2 * np.cos(q2))
    return np.array([q1, q2])


def inertia_matrix(arm: ArmParameters, q: ArrayLike) -> np.ndarray:
    """Inertia matrix ``H(q)`` (eq 7.1.12-a..c, H11 as derived in 7.2).

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad] (only q2 matters).

    Returns
    -------
    numpy.ndarray, shape (2, 2, ...)
        [kg·m²], symmetric, positive definite unless the arm is degenerate
        (see :func:`forward_dynamics`).
    """
    q = _pair("q", q)
    c2 = np.cos(q[1])
    h22 = arm.m2 * arm.lc2 ** 2 + arm.I2
    h12 = h22 + arm.m2 * arm.l1 * arm.lc2 * c2
    h11 = arm.m1 * arm.lc1 ** 2 + arm.I1 + arm.m2 * arm.l1 ** 2 + h22 + 2.0 * (h12 - h22)
    return _matrix(h11, h12, h12, h22)


def _h(arm, q):
    return arm.m2 * arm.l1 * arm.lc2 * np.sin(_pair("q", q)[1])


def coriolis_matrix(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """Coriolis/centrifugal matrix ``C(q, q̇)`` with ``Ḣ - 2C`` skew symmetric.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].

    Returns
    -------
    numpy.ndarray, shape (2, 2, ...)
        ``[[-h q̇2, -h (q̇1 + q̇2)], [h q̇1, 0]]`` with ``h = m2 l1 lc2 sin q2``
        [kg·m²/s]; ``C q̇`` is :func:`coriolis_vector`.
    """
    h = _h(arm, q)
    qd = _pair("qd", qd)
    return _matrix(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0)


def coriolis_vector(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """Coriolis and centrifugal torques ``C(q, q̇) q̇`` (the h terms of eq 7.1.11).

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        ``(-h q̇2² - 2 h q̇1 q̇2, h q̇1²)`` [N·m].
    """
    h = _h(arm, q)
    qd = _pair("qd", qd)
    return np.array([-h * qd[1] ** 2 - 2.0 * h * qd[0] * qd[1], h * qd[0] ** 2])


def gravity(arm: ArmParameters, q: ArrayLike) -> np.ndarray:
    """Gravity torques ``G(q)`` (eq 7.1.12-e, f), gravity along -y.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        [N·m]; the joint torques that hold the arm still in pose `q`.
    """
    c1, _, c12, _ = _trig(_pair("q", q))
    g2 = arm.m2 * arm.g * arm.lc2 * c12
    return np.array([(arm.m1 * arm.lc1 + arm.m2 * arm.l1) * arm.g * c1 + g2, g2])


def endpoint_torque(arm: ArmParameters, q: ArrayLike, F: ArrayLike) -> np.ndarray:
    """Statics ``τ = Jᵀ(q) F`` (ch. 6): the joint torques equivalent to a tip force.

    They are the torques with which the tip of a motionless, weightless arm
    pushes on the environment with `F`; equivalently, a force `F` applied to
    the tip acts on the joints like the torques ``Jᵀ F``.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    F : array_like, shape (2, ...)
        Tip force ``(Fx, Fy)`` [N], world coordinates.

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        [N·m].
    """
    return np.einsum("ji...,j...->i...", jacobian(arm, q), _pair("F", F))


def holding_torque(arm: ArmParameters, q: ArrayLike, F: ArrayLike | None = None) -> np.ndarray:
    """Joint torques that hold pose `q` against gravity and a tip force: ``G(q) - Jᵀ F``.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    F : array_like, shape (2, ...), optional
        Force applied to the tip by the environment [N]; None for none.

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        [N·m]; :func:`inverse_dynamics` at rest.
    """
    tau = gravity(arm, q)
    return tau if F is None else tau - endpoint_torque(arm, q, F)


def inverse_dynamics(arm: ArmParameters, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                     F: ArrayLike | None = None) -> np.ndarray:
    """Joint torques of a motion: ``τ = H q̈ + C q̇ + G - Jᵀ F`` (eq 7.1.11).

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].
    qdd : array_like, shape (2, ...)
        Joint accelerations [rad/s²].
    F : array_like, shape (2, ...), optional
        Force applied to the tip by the environment [N]; None for none.

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        Joint torques [N·m].
    """
    tau = _matvec(inertia_matrix(arm, q), _pair("qdd", qdd)) + coriolis_vector(arm, q, qd)
    return tau + holding_torque(arm, q, F)


def forward_dynamics(arm: ArmParameters, q: ArrayLike, qd: ArrayLike, tau: ArrayLike,
                     F: ArrayLike | None = None) -> np.ndarray:
    """Joint accelerations ``q̈ = H⁻¹ (τ + Jᵀ F - C q̇ - G)``.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].
    tau : array_like, shape (2, ...)
        Joint torques [N·m].
    F : array_like, shape (2, ...), optional
        Force applied to the tip by the environment [N]; None for none.

    Returns
    -------
    numpy.ndarray, shape (2, ...)
        [rad/s²].

    Raises
    ------
    ConfigurationError
        ``H(q)`` is singular: link 2 has no inertia about joint 2
        (``m2 lc2² + I2 = 0``), or link 1 none about joint 1 and link 2 is a
        point mass on a stretched or folded arm (``det H = (m1 lc1² + I1) H22
        + m2 l1² I2 + (m2 l1 lc2 sin q2)²``).
    """
    rhs = _pair("tau", tau) - coriolis_vector(arm, q, qd) - holding_torque(arm, q, F)
    qdd = _solve2(inertia_matrix(arm, q), rhs)
    if qdd is None:
        raise ConfigurationError("the inertia matrix H(q) is singular for these parameters "
                                 f"({arm}) at this pose: the arm cannot be accelerated", "arm")
    return qdd


def kinetic_energy(arm: ArmParameters, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """Kinetic energy ``½ q̇ᵀ H(q) q̇`` [J].

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].
    qd : array_like, shape (2, ...)
        Joint speeds [rad/s].

    Returns
    -------
    numpy.ndarray, shape (...)
    """
    qd = _pair("qd", qd)
    return 0.5 * np.einsum("i...,i...->...", qd, _matvec(inertia_matrix(arm, q), qd))


def potential_energy(arm: ArmParameters, q: ArrayLike) -> np.ndarray:
    """Potential energy ``g (m1 yc1 + m2 yc2)`` [J], zero with both centres of mass at y = 0.

    Parameters
    ----------
    arm : ArmParameters
        The arm.
    q : array_like, shape (2, ...)
        Joint angles [rad].

    Returns
    -------
    numpy.ndarray, shape (...)
        Its gradient is :func:`gravity`.
    """
    _, s1, _, s12 = _trig(_pair("q", q))
    return arm.g * ((arm.m1 * arm.lc1 + arm.m2 * arm.l1) * s1 + arm.m2 * arm.lc2 * s12)

"""Reference trajectories for the arm: point-to-point joint moves and straight tip lines.

A trajectory is a callable ``trajectory(t) -> TrajectorySample`` (position,
velocity, acceleration), sampled by a controller at its own rate, at any
``t``: before its start it holds the start point, after its end the end
point, at rest.

Time scalings (rest to rest, ``τ = (t - t0) / T`` in ``[0, 1]``, the joint
moves as ``q = q_start + s(τ) (q_end - q_start)``)::

    cubic    s = 3τ² - 2τ³               peak |ṡ| = 1.5 D/T,   peak |s̈| = 6 D/T²
    quintic  s = 10τ³ - 15τ⁴ + 6τ⁵       peak |ṡ| = 1.875 D/T, peak |s̈| = 10/√3 D/T²

(``D`` the displacement).  The cubic starts and ends at rest but with a jump
of the acceleration; the quintic also starts and ends with zero acceleration.
With velocity and acceleration limits per joint, the shortest duration of
the profile is ``T = max_j max(c_v |D_j| / v_max_j, sqrt(c_a |D_j| / a_max_j))``
and all joints share it (they start and arrive together).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigurationError
from .arm import ArmParameters, _solve2, inverse_kinematics, jacobian, jacobian_derivative

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["TrajectorySample", "PointToPoint", "CartesianLine", "shortest_duration", "PROFILES"]

#: time scalings: name -> (peak |ṡ|·T/D, peak |s̈|·T²/D)
PROFILES = {"cubic": (1.5, 6.0), "quintic": (1.875, 10.0 / math.sqrt(3.0))}


@dataclasses.dataclass(frozen=True)
class TrajectorySample:
    """Position, velocity and acceleration of a trajectory at some instant(s).

    Attributes
    ----------
    position, velocity, acceleration : numpy.ndarray
        Shape ``(n_coordinates,)`` at one instant, ``(n_coordinates, n)`` for
        n instants; joint angles [rad, rad/s, rad/s²] or tip coordinates
        [m, m/s, m/s²].
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def _scaling(profile, tau):
    """s, ds/dτ, d²s/dτ² of `profile` at τ (already clipped to [0, 1])."""
    if profile == "cubic":
        return 3 * tau ** 2 - 2 * tau ** 3, 6 * tau - 6 * tau ** 2, 6 - 12 * tau
    return (tau ** 3 * (10 - 15 * tau + 6 * tau ** 2), 30 * tau ** 2 * (1 - tau) ** 2,
            60 * tau * (1 - tau) * (1 - 2 * tau))


def _check_profile(profile):
    if profile not in PROFILES:
        raise ConfigurationError(f"profile must be one of {tuple(PROFILES)}, got {profile!r}",
                                 "profile")


def _vector(name, value, size=None):
    try:
        array = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be numeric, got {value!r}", name) from None
    if array.ndim != 1 or (size is not None and array.size not in (1, size)):
        raise ConfigurationError(f"{name} must be a scalar or have {size} entries, got shape "
                                 f"{array.shape}", name)
    if np.isnan(array).any():
        raise ConfigurationError(f"{name} must not be NaN, got {value!r}", name)
    return array if size is None else np.broadcast_to(array, (size,)).copy()


def _time(name, value, allow_zero=False):
    value = _vector(name, value, 1)[0]
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ConfigurationError(f"{name} must be a finite time {'>=' if allow_zero else '>'} 0 "
                                 f"s, got {value!r}", name)
    return float(value)


def _scaled_time(t, t0, duration):
    """τ clipped to [0, 1] and the mask of instants in the move, ``t0 <= t < t0 + T``."""
    t = np.asarray(t, dtype=float)
    if duration == 0:
        return np.zeros_like(t), np.zeros(t.shape, bool)
    tau = (t - t0) / duration
    return np.clip(tau, 0.0, 1.0), (tau >= 0) & (tau < 1)


def shortest_duration(q_start: ArrayLike, q_end: ArrayLike, v_max: ArrayLike, a_max: ArrayLike,
                      profile: str = "quintic") -> float:
    """Shortest duration of a rest-to-rest `profile` move within per-joint limits.

    Parameters
    ----------
    q_start, q_end : array_like, shape (n,)
        Start and end positions (rad, or any unit).
    v_max, a_max : float or array_like, shape (n,)
        Speed and acceleration limits per joint (> 0, may be infinite).
    profile : {"cubic", "quintic"}
        Time scaling.

    Returns
    -------
    float
        ``T = max_j max(c_v |D_j| / v_max_j, sqrt(c_a |D_j| / a_max_j))`` [s]
        (see the module docstring for ``c_v``, ``c_a``); 0 if nothing moves.

    Raises
    ------
    ConfigurationError
        Bad shapes, a limit that is not > 0, or a moving joint with both
        limits infinite.
    """
    _check_profile(profile)
    q_start = _vector("q_start", q_start)
    distance = np.abs(_vector("q_end", q_end, q_start.size) - q_start)
    limits = {name: _vector(name, value, q_start.size) for name, value in
              (("v_max", v_max), ("a_max", a_max))}
    for name, value in limits.items():
        if not np.all(value > 0):
            raise ConfigurationError(f"{name} must be > 0, got {value}", name)
    c_v, c_a = PROFILES[profile]
    duration = np.maximum(c_v * distance / limits["v_max"],
                          np.sqrt(c_a * distance / limits["a_max"]))
    if not np.all(np.isfinite(duration)) or np.any((duration == 0) & (distance > 0)):
        raise ConfigurationError("a moving joint needs a finite v_max or a_max", "v_max")
    return float(np.max(duration))


class PointToPoint:
    """Rest-to-rest joint move from `q_start` to `q_end` in `duration`, starting at `t0`.

    Parameters
    ----------
    q_start, q_end : array_like, shape (n,)
        Start and end joint positions [rad].
    duration : float
        Duration T [s], > 0 (0 only if ``q_start == q_end``).
    profile : {"cubic", "quintic"}
        Time scaling (module docstring).  Default quintic.
    t0 : float
        Start time [s].

    Attributes
    ----------
    q_start, q_end : numpy.ndarray
        Read-only copies of the arguments.
    duration, t0, t_end : float
    profile : str

    Raises
    ------
    ConfigurationError
        Bad shapes, an unknown `profile`, a negative or non-finite time, or a
        zero duration with a displacement.

    Examples
    --------
    >>> move = PointToPoint([0.0, 0.0], [1.0, -0.5], duration=2.0)
    >>> move(1.0).position
    array([ 0.5 , -0.25])
    """

    def __init__(self, q_start: ArrayLike, q_end: ArrayLike, duration: float,
                 profile: str = "quintic", t0: float = 0.0) -> None:
        _check_profile(profile)
        self.q_start = _vector("q_start", q_start)
        self.q_end = _vector("q_end", q_end, self.q_start.size)
        if not (np.all(np.isfinite(self.q_start)) and np.all(np.isfinite(self.q_end))):
            raise ConfigurationError("q_start and q_end must be finite", "q_start")
        self.duration = _time("duration", duration, allow_zero=True)
        if self.duration == 0 and np.any(self.q_start != self.q_end):
            raise ConfigurationError("duration must be > 0 s for a move", "duration")
        self.t0 = float(_vector("t0", t0, 1)[0])
        self.profile = profile
        self.t_end = self.t0 + self.duration
        # the float path of one sampling instant works on copies made here: the arrays are
        # private copies and read-only, so they cannot change behind it
        self.q_start, self.q_end = self.q_start.copy(), self.q_end.copy()
        self.q_start.flags.writeable = self.q_end.flags.writeable = False
        self._start = self.q_start.tolist()
        self._delta = (self.q_end - self.q_start).tolist()

    @classmethod
    def with_limits(cls, q_start: ArrayLike, q_end: ArrayLike, v_max: ArrayLike,
                    a_max: ArrayLike, profile: str = "quintic", t0: float = 0.0) -> PointToPoint:
        """The shortest move within per-joint speed and acceleration limits.

        Parameters
        ----------
        q_start, q_end : array_like, shape (n,)
            Start and end joint positions [rad].
        v_max, a_max : float or array_like, shape (n,)
            Limits [rad/s, rad/s²] (see :func:`shortest_duration`).
        profile : {"cubic", "quintic"}
            Time scaling.
        t0 : float
            Start time [s].

        Returns
        -------
        PointToPoint
            With ``duration = shortest_duration(...)``.
        """
        duration = shortest_duration(q_start, q_end, v_max, a_max, profile)
        return cls(q_start, q_end, duration, profile, t0)

    def __call__(self, t: ArrayLike) -> TrajectorySample:
        """Sample the move at time(s) `t`.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Time(s) [s]; before `t0` the start, after `t_end` the end, at rest.

        Returns
        -------
        TrajectorySample
            Arrays of shape ``(n,)`` or ``(n, m)``.
        """
        if isinstance(t, (float, int)):      # one sampling instant: the controller's case
            return self._at(float(t))
        tau, inside = _scaled_time(t, self.t0, self.duration)
        s, ds, dds = _scaling(self.profile, tau)
        T = self.duration or 1.0
        delta = (self.q_end - self.q_start).reshape((-1,) + (1,) * tau.ndim)
        return TrajectorySample(self.q_start.reshape(delta.shape) + s * delta,
                                np.where(inside, ds / T, 0.0) * delta,
                                np.where(inside, dds / T ** 2, 0.0) * delta)

    def _at(self, t):
        """The sample at one time from :meth:`_floats` (8x faster than the array path)."""
        return TrajectorySample(*(np.array(x, dtype=float) for x in self._floats(t)))

    def _floats(self, t):
        """Position, velocity and acceleration at one time `t` as lists of floats."""
        start, delta = self._start, self._delta
        tau = (t - self.t0) / self.duration if self.duration else -1.0   # zero length: at rest
        if not 0.0 <= tau < 1.0:
            zero = [0.0] * len(delta)
            return ([a + d for a, d in zip(start, delta)] if tau >= 1.0 else
                    [a + 0.0 for a in start]), zero, zero[:]
        s, ds, dds = _scaling(self.profile, tau)
        T = self.duration
        v, a = ds / T, dds / T ** 2
        return ([x + s * d for x, d in zip(start, delta)], [v * d for d in delta],
                [a * d for d in delta])

    def _floats2(self, t):
        """:meth:`_floats` of a 2-joint move, flat: ``(q1, q2, q̇1, q̇2, q̈1, q̈2)``."""
        (x1, x2), (d1, d2) = self._start, self._delta
        tau = (t - self.t0) / self.duration if self.duration else -1.0
        if not 0.0 <= tau < 1.0:
            if tau >= 1.0:
                return x1 + d1, x2 + d2, 0.0, 0.0, 0.0, 0.0
            return x1 + 0.0, x2 + 0.0, 0.0, 0.0, 0.0, 0.0
        if self.profile == "quintic":
            # _scaling's operations, each done once and on float literals (an int operand
            # costs the interpreter a conversion): the same floats
            tau2, rest = tau ** 2, 1.0 - tau
            s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau2)
            ds = 30.0 * tau2 * rest ** 2
            dds = 60.0 * tau * rest * (1.0 - 2.0 * tau)
        else:
            s, ds, dds = _scaling(self.profile, tau)
        T = self.duration
        v, a = ds / T, dds / T ** 2
        return x1 + s * d1, x2 + s * d2, v * d1, v * d2, a * d1, a * d2

    def __repr__(self):
        return (f"PointToPoint({self.q_start.tolist()}, {self.q_end.tolist()}, "
                f"duration={self.duration:g}, profile={self.profile!r}, t0={self.t0:g})")


def _segment_distances(a, b):
    """Smallest and largest distance from the origin of the points of segment a-b."""
    d = b - a
    length2 = float(d @ d)
    u = 0.0 if length2 == 0 else min(max(-float(a @ d) / length2, 0.0), 1.0)
    return float(np.hypot(*(a + u * d))), max(float(np.hypot(*a)), float(np.hypot(*b)))


class CartesianLine:
    """Straight tip line from `start` to `end` with a quintic time scaling, in joint space.

    The tip moves as ``p = start + s(τ) (end - start)``; the joint reference
    follows by inverse kinematics on one elbow branch: ``q`` from
    :func:`~servolab.robot.arm.inverse_kinematics` (with ``q1`` made
    continuous along the line), ``q̇ = J⁻¹ ṗ`` and ``q̈ = J⁻¹ (p̈ - J̇ q̇)``.

    Parameters
    ----------
    arm : ArmParameters
        The arm (its lengths).
    start, end : array_like, shape (2,)
        Tip positions ``(x, y)`` [m].
    duration : float
        Duration [s], > 0.
    elbow : {1, -1}
        Elbow branch, the sign of ``sin q2``.
    t0 : float
        Start time [s].

    Attributes
    ----------
    arm : ArmParameters
    start, end : numpy.ndarray
    duration, t0, t_end : float
    elbow : int

    Raises
    ------
    ConfigurationError
        The segment leaves the interior of the workspace: some point of it is
        at a distance ``<= |l1 - l2|`` or ``>= l1 + l2`` from the base, where
        the Jacobian is singular and no finite joint speed moves the tip
        along the line; or a bad argument.
    """

    def __init__(self, arm: ArmParameters, start: ArrayLike, end: ArrayLike, duration: float,
                 elbow: int = 1, t0: float = 0.0) -> None:
        self.arm = arm
        self.start = _vector("start", start, 2)
        self.end = _vector("end", end, 2)
        self.duration = _time("duration", duration)
        self.t0 = float(_vector("t0", t0, 1)[0])
        self.t_end = self.t0 + self.duration
        self._path = PointToPoint(self.start, self.end, self.duration, "quintic", self.t0)
        inner, outer = abs(arm.l1 - arm.l2), arm.l1 + arm.l2
        r_min, r_max = _segment_distances(self.start, self.end)
        if not (inner < r_min and r_max < outer):
            raise ConfigurationError(
                f"the line from {tuple(self.start)} to {tuple(self.end)} m comes within "
                f"[{r_min:g}, {r_max:g}] m of the base, not strictly inside the workspace "
                f"({inner:g}, {outer:g}) m where the arm is not singular", "end")
        inverse_kinematics(arm, self.start, elbow)     # checks elbow
        self.elbow = elbow

    def tip(self, t: ArrayLike) -> TrajectorySample:
        """The tip's position, velocity and acceleration at time(s) `t`.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Time(s) [s].

        Returns
        -------
        TrajectorySample
            Arrays of shape ``(2,)`` or ``(2, m)`` [m, m/s, m/s²].
        """
        return self._path(t)

    def __call__(self, t: ArrayLike) -> TrajectorySample:
        """The joint reference at time(s) `t`.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Time(s) [s].

        Returns
        -------
        TrajectorySample
            Joint angles, speeds, accelerations, shape ``(2,)`` or ``(2, m)``.
        """
        tip = self._path(t)
        q = inverse_kinematics(self.arm, tip.position, self.elbow)
        a, p = self.start, tip.position
        # q1 = polar angle of p - atan2(l2 s2, l1 + l2 c2): the polar angle made continuous
        # as that of the start plus the angle swept from it (< π: the line misses the base)
        swept = np.arctan2(a[0] * p[1] - a[1] * p[0], a[0] * p[0] + a[1] * p[1])
        q[0] += np.arctan2(a[1], a[0]) + swept - np.arctan2(p[1], p[0])
        jac = jacobian(self.arm, q)
        qd = _solve2(jac, tip.velocity)
        qdd = _solve2(jac, tip.acceleration - np.einsum(
            "ij...,j...->i...", jacobian_derivative(self.arm, q, qd), qd))
        return TrajectorySample(q, qd, qdd)

    def __repr__(self):
        return (f"CartesianLine(start={tuple(self.start)}, end={tuple(self.end)}, "
                f"duration={self.duration:g}, elbow={self.elbow}, t0={self.t0:g})")

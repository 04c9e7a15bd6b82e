"""Digital controllers for the 2-link arm, for :func:`servolab.cosimulate`.

Every controller follows the master's protocol (see :mod:`servolab.control`):
a ``sample_period`` [s], ``controller(t, y) -> {input_name: value}`` with
``y`` the measurements at the sampling instant, and ``reset()``.  The joint
state comes from a :class:`JointFeedback` (measured names and their scale:
joint angles ``"q1"``, ``"q2"`` of the arm plants, or encoder angles on the
motor shafts divided by the gear ratio), the reference from a trajectory of
:mod:`servolab.robot.trajectory` (``reference(t) -> TrajectorySample``) or a
constant pose.  With ``e = q_r - q`` and ``ė = q̇_r - q̇``:

:class:`IndependentJointPID`
    one :class:`servolab.control.PID` per joint, ``τ_j = PID_j(q_r,j, q_j)``;
:class:`PDGravity`
    ``τ = Kp e + Kd ė + Ĝ(q)``;
:class:`ComputedTorque`
    ``τ = Ĥ(q) (q̈_r + Kd ė + Kp e) + Ĉ(q, q̇) q̇ + Ĝ(q)`` (the hat: the
    controller's model, an :class:`~servolab.robot.arm.ArmParameters` that may
    differ from the plant's); with an exact model the error obeys
    ``ë + Kd ė + Kp e = 0``;
:class:`ComplianceControl`
    stiffness control about a tip target ``p_d`` (lecture notes ch. 9.2):
    ``q_d = IK(p_d)``, ``τ = K_q (q_d - q) + D (q̇_d - q̇) + Ĝ(q)`` with
    ``K_q = Jᵀ K_p J`` (eq 9.2.5) and ``D = Jᵀ D_p J + D_q``, the Jacobian
    taken at ``q_d``; a tip force F then moves the tip by ``K_p⁻¹ F`` to
    first order (eq 9.2.12).

Commands are joint torques on the inputs named by ``commands`` (default
``("tau1", "tau2")``, the inputs of ``TwoLinkArm``).  For a plant driven by
armature voltages, :class:`TorqueToVoltage` maps them through the static
motor model (:class:`DriveParameters`).  Gains are scalars (the same on both
joints), pairs (diagonal) or 2×2 matrices.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control import PID
from ..errors import ConfigurationError
from .arm import (
    ELBOW_BRANCHES,
    ArmParameters,
    _dynamics_constants,
    _inverse_dynamics_floats,
    _solve2,
    coriolis_vector,
    gravity,
    inertia_matrix,
    inverse_kinematics,
    jacobian,
)
from .trajectory import PointToPoint, TrajectorySample

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["JointFeedback", "encoder_feedback", "JointController", "IndependentJointPID",
           "PDGravity", "ComputedTorque", "ComplianceControl", "joint_stiffness",
           "DriveParameters", "TorqueToVoltage"]

Reference = Callable[[float], TrajectorySample]


def _per_joint(name, value, positive=False, allow_inf=False):
    """`value` as a float array of shape (2,) (a scalar is used for both joints)."""
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (2,)).copy()
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a number or a pair, got {value!r}",
                                 name) from None
    if np.isnan(array).any() or (not allow_inf and np.isinf(array).any()):
        raise ConfigurationError(f"{name} must be finite, got {value!r}", name)
    if positive and not np.all(array > 0):
        raise ConfigurationError(f"{name} must be > 0, got {value!r}", name)
    return array


def _gain_matrix(name, value):
    """A gain as a 2×2 matrix: scalar -> k·I, pair -> diag, or a 2×2 matrix."""
    array = np.asarray(value, dtype=float) if value is not None else np.zeros((2, 2))
    if array.shape != (2, 2):
        array = np.diag(_per_joint(name, array))
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"{name} must be finite, got {value!r}", name)
    return array


def _names(name, value):
    names = tuple(value)
    if len(names) != 2 or not all(isinstance(n, str) and n for n in names):
        raise ConfigurationError(f"{name} must be two names, got {value!r}", name)
    return names


def _sample_period(value):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"sample_period must be a number, got {value!r}",
                                 "sample_period") from None
    if not (value > 0 and math.isfinite(value)):
        raise ConfigurationError(f"sample_period must be a finite time > 0 s, got {value!r}",
                                 "sample_period")
    return value


def _read_only(array):
    array.flags.writeable = False
    return array


class _ConstantReference:
    """A constant pose as a trajectory at rest (the same sample at every `t`)."""

    def __init__(self, q):
        q = _read_only(_per_joint("reference", q))
        zero = _read_only(np.zeros(2))
        self.sample = TrajectorySample(q, zero, zero)
        self._values = (*q.tolist(), 0.0, 0.0, 0.0, 0.0)

    def __call__(self, t):
        return self.sample

    def _floats2(self, t):
        return self._values


def _as_reference(reference):
    """A trajectory (callable) as it is, a constant pose as a trajectory at rest."""
    return reference if callable(reference) else _ConstantReference(reference)


def _fast_sampler(reference):
    """``t -> (q1, q2, q̇1, q̇2, q̈1, q̈2)`` in floats for the references that have one (a
    2-joint :class:`PointToPoint`, a constant pose), else None (the general path)."""
    kind = type(reference)
    if kind is _ConstantReference or (kind is PointToPoint and len(reference._start) == 2):
        return reference._floats2
    return None


def _sample_floats(reference, t):
    """The reference at `t` as the sample and its six floats; floats None unless each of
    position, velocity and acceleration is a float array of shape (2,)."""
    sample = reference(t)
    try:
        arrays = (sample.position, sample.velocity, sample.acceleration)
        if all(type(a) is np.ndarray and a.shape == (2,) and a.dtype == float for a in arrays):
            return sample, (*arrays[0].tolist(), *arrays[1].tolist(), *arrays[2].tolist())
    except AttributeError:
        pass
    return sample, None


class JointFeedback:
    """Where the joint state comes from: measured names, scale and offset.

    ``q_j = offset_j + scale_j · y[angles[j]]`` and ``q̇_j = scale_j ·
    y[speeds[j]]``; without speed measurements, ``q̇`` is the backward
    difference of ``q`` between samples (0 at the first one).

    Parameters
    ----------
    angles : pair of str
        Measured names of the joint angles (or motor-shaft angles).
    speeds : pair of str or None
        Measured names of the speeds; None to difference the angles.
    scale : float or pair of float
        Joint value per measured unit: 1 for joint measurements, ``1/r`` for
        an encoder on the motor shaft behind a gear of ratio r.
    offset : float or pair of float
        Joint angle [rad] at a measured angle of 0 (an incremental encoder
        counts from 0 at the start pose).

    Attributes
    ----------
    angles, speeds : tuple of str or None
    scale, offset : numpy.ndarray, shape (2,)
        Read-only; assign a new value to change them.
    """

    def __init__(self, angles: Sequence[str] = ("q1", "q2"),
                 speeds: Sequence[str] | None = ("w1", "w2"), scale: float | Sequence[float] = 1.0,
                 offset: float | Sequence[float] = 0.0) -> None:
        self.angles = _names("angles", angles)
        self.speeds = None if speeds is None else _names("speeds", speeds)
        self.scale = scale
        self.offset = offset
        self.reset()

    @property
    def scale(self) -> np.ndarray:
        """Joint value per measured unit, shape (2,) (read-only; assign a new value)."""
        return self._scale

    @scale.setter
    def scale(self, value):
        self._scale = _read_only(_per_joint("scale", value))
        self._s1, self._s2 = self._scale.tolist()

    @property
    def offset(self) -> np.ndarray:
        """Joint angle [rad] at a measured angle of 0, shape (2,) (read-only)."""
        return self._offset

    @offset.setter
    def offset(self, value):
        self._offset = _read_only(_per_joint("offset", value))
        self._o1, self._o2 = self._offset.tolist()

    def reset(self) -> None:
        """Forget the previous sample (used to difference the angles)."""
        self._previous = None

    def read(self, t: float, y: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles and speeds from the measurements `y` at the sampling instant `t`.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        y : mapping of str to float
            Measurements.

        Returns
        -------
        q, qd : numpy.ndarray, shape (2,)
            [rad], [rad/s].
        """
        q1, q2, w1, w2 = self._read_floats(t, y)
        return np.array([q1, q2]), np.array([w1, w2])

    def _read_floats(self, t, y):
        """:meth:`read` in floats: ``(q1, q2, q̇1, q̇2)``."""
        a1, a2 = self.angles
        s1, s2 = self._s1, self._s2
        q1, q2 = self._o1 + s1 * float(y[a1]), self._o2 + s2 * float(y[a2])
        speeds, previous = self.speeds, self._previous
        if speeds is not None:
            w1, w2 = s1 * float(y[speeds[0]]), s2 * float(y[speeds[1]])
        elif previous is None or t <= previous[0]:
            w1 = w2 = 0.0
        else:
            dt = t - previous[0]
            w1, w2 = (q1 - previous[1]) / dt, (q2 - previous[2]) / dt
        self._previous = (t, q1, q2)
        return q1, q2, w1, w2

    def __repr__(self):
        return (f"JointFeedback(angles={self.angles}, speeds={self.speeds}, "
                f"scale={self.scale.tolist()}, offset={self.offset.tolist()})")


def encoder_feedback(names: Sequence[str] = ("enc1", "enc2"),
                     gear_ratio: float | Sequence[float] = 66.0,
                     q0: float | Sequence[float] = 0.0, velocity: bool = True) -> JointFeedback:
    """Feedback from one :class:`servolab.sensors.QuadratureEncoder` per motor shaft.

    Parameters
    ----------
    names : pair of str
        The encoders' names (their outputs are ``<name>.angle`` and
        ``<name>.velocity``, motor-shaft rad and rad/s).
    gear_ratio : float or pair of float
        Gear ratios r (motor speed = r · joint speed).
    q0 : float or pair of float
        Joint angles [rad] where the encoders read 0 (the start pose).
    velocity : bool
        Use the encoders' velocity estimates (True) or difference the angles.

    Returns
    -------
    JointFeedback
    """
    names = _names("names", names)
    speeds = tuple(f"{n}.velocity" for n in names) if velocity else None
    return JointFeedback(tuple(f"{n}.angle" for n in names), speeds,
                         1.0 / _per_joint("gear_ratio", gear_ratio, positive=True), q0)


def _recorded(attribute, doc):
    """A property of what the last call recorded: the float fast path keeps it pending
    and the arrays are made (``_materialize``) when it is read or replaced."""
    def get(self):
        if self._pending is not None:
            self._materialize()
        return getattr(self, attribute)

    def set(self, value):
        if self._pending is not None:
            self._materialize()
        setattr(self, attribute, value)

    return property(get, set, doc=doc)


class JointController:
    """Base of the arm controllers: feedback, reference, torque limits, command names.

    A subclass implements :meth:`torque`.  After each call, ``last_position``,
    ``last_velocity`` (the joint state read), ``last_reference`` (the
    reference sample) and ``last_torque`` (the command, after saturation)
    hold what the controller saw and did.  ``tau_max`` (and the gains ``kp``,
    ``kd`` of the model-based controllers) are read-only arrays: assign a new
    value to change them.

    Parameters
    ----------
    sample_period : float
        T [s], > 0.
    reference : callable or array_like
        ``reference(t) -> TrajectorySample`` (joint space), or a constant
        pose ``(q1, q2)`` [rad].
    feedback : JointFeedback, optional
        Default ``JointFeedback()`` (``q1, q2, w1, w2``).
    commands : pair of str
        Input names of the two joint torques.
    tau_max : float or pair of float
        Torque limits [N·m] (symmetric, per joint); default unlimited.

    Raises
    ------
    ConfigurationError
        A bad argument (named).
    """

    def __init__(self, sample_period: float, reference: Reference | Sequence[float],
                 feedback: JointFeedback | None = None,
                 commands: Sequence[str] = ("tau1", "tau2"),
                 tau_max: float | Sequence[float] = math.inf) -> None:
        self.sample_period = _sample_period(sample_period)
        self.reference = reference
        self.feedback = JointFeedback() if feedback is None else feedback
        self.commands = _names("commands", commands)
        self.tau_max = tau_max
        self.reset()

    # The float path: a control law written in floats (``_torque_floats``, defined next to
    # the ``torque`` it mirrors) runs when `torque` is not overridden (by a subclass or on
    # the instance), the feedback
    # is a plain JointFeedback and the reference gives floats; the ``last_*`` records are
    # then made into arrays only when read.

    @property
    def reference(self) -> Reference:
        """``reference(t) -> TrajectorySample`` (a constant pose given is made one)."""
        return self._reference

    @reference.setter
    def reference(self, value):
        self._reference = _as_reference(value)
        self._sampler = _fast_sampler(self._reference)

    @property
    def feedback(self) -> JointFeedback:
        """Where the joint state comes from."""
        return self._feedback

    @feedback.setter
    def feedback(self, value):
        self._feedback = value
        self._fast_read = value._read_floats if type(value) is JointFeedback else None

    @property
    def tau_max(self) -> np.ndarray:
        """Torque limits [N·m] per joint, shape (2,) (read-only; assign a new value)."""
        return self._tau_max

    @tau_max.setter
    def tau_max(self, value):
        self._tau_max = _read_only(_per_joint("tau_max", value, positive=True, allow_inf=True))
        self._limits = self._tau_max.tolist()

    def _float_law(self):
        """The bound ``_torque_floats`` if it belongs to the class defining `torque`, and that
        `torque` bound to the instance; else None, None."""
        cls = next(c for c in type(self).__mro__ if "torque" in c.__dict__)
        if "_torque_floats" in cls.__dict__:
            return self._torque_floats, cls.__dict__["torque"].__get__(self, type(self))
        return None, None

    def reset(self) -> None:
        """Clear the feedback's memory and the ``last_*`` records."""
        self.feedback.reset()
        self._law, self._law_torque = self._float_law()
        self._pending = None
        self._last_position = self._last_velocity = self._last_torque = None
        self._last_reference = None

    def _materialize(self):
        """Turn the float record of the last call into the ``last_*`` arrays."""
        q1, q2, w1, w2, reference, tau1, tau2 = self._pending
        self._pending = None
        self._last_position, self._last_velocity = np.array([q1, q2]), np.array([w1, w2])
        if not isinstance(reference, TrajectorySample):
            reference = TrajectorySample(*(np.array(reference[i:i + 2]) for i in (0, 2, 4)))
        self._last_reference, self._last_torque = reference, np.array([tau1, tau2])

    last_position = _recorded("_last_position",
                              "Joint angles [rad] read at the last call, shape (2,); None before.")
    last_velocity = _recorded("_last_velocity",
                              "Joint speeds [rad/s] read at the last call, shape (2,); None before.")
    last_reference = _recorded("_last_reference",
                               "The reference sample of the last call; None before.")
    last_torque = _recorded("_last_torque",
                            "The command of the last call after saturation, shape (2,); None before.")

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray,
               reference: TrajectorySample) -> np.ndarray:
        """The control law: joint torques before saturation.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        q, qd : numpy.ndarray, shape (2,)
            Joint angles [rad] and speeds [rad/s] read.
        reference : TrajectorySample
            The reference at `t`.

        Returns
        -------
        numpy.ndarray, shape (2,)
            [N·m] (or the unit of the commanded input).
        """
        raise NotImplementedError

    def __call__(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """Commands at the sampling instant `t` from the measurements `y`.

        Parameters
        ----------
        t : float
            Sampling instant t_k [s].
        y : mapping of str to float
            Measurements (those named by the feedback).

        Returns
        -------
        dict of str to float
            ``{commands[0]: τ1, commands[1]: τ2}``.
        """
        tau1, tau2, _, _ = self._step(t, y)
        names = self.commands
        return {names[0]: tau1, names[1]: tau2}

    def _step(self, t, y):
        """One sample: record it, return the saturated torques and the joint speeds read,
        ``(τ1, τ2, q̇1, q̇2)`` in floats."""
        law, read = self._law, self._fast_read
        # a torque set on the instance is seen in self.torque, not looked for in self.__dict__:
        # made once, that dict slows every later attribute and method lookup on the instance
        if law is not None and read is not None and self.torque == self._law_torque:
            q1, q2, w1, w2 = read(t, y)
            sampler = self._sampler
            if sampler is not None:
                reference = r = sampler(t)
            else:
                reference, r = _sample_floats(self._reference, t)
            if r is not None:
                tau1, tau2 = law(t, q1, q2, w1, w2, r)
                lim1, lim2 = self._limits
                # min(max(τ, -lim), lim) by comparisons: builtin calls cost more than the law
                tau1 = lim1 if tau1 > lim1 else -lim1 if tau1 < -lim1 else tau1
                tau2 = lim2 if tau2 > lim2 else -lim2 if tau2 < -lim2 else tau2
                self._pending = (q1, q2, w1, w2, reference, tau1, tau2)
                return tau1, tau2, w1, w2
            q, qd = np.array([q1, q2]), np.array([w1, w2])
        else:
            q, qd = self.feedback.read(t, y)
            reference = self.reference(t)
        tau = np.minimum(np.maximum(self.torque(t, q, qd, reference), -self.tau_max), self.tau_max)
        self.last_position, self.last_velocity = q, qd
        self.last_reference, self.last_torque = reference, tau
        tau1, tau2 = (float(value) for value in tau)
        w1, w2 = (float(value) for value in qd)
        return tau1, tau2, w1, w2

    def __repr__(self):
        return (f"{type(self).__name__}(sample_period={self.sample_period:g}, "
                f"commands={self.commands})")


class IndependentJointPID(JointController):
    """One :class:`servolab.control.PID` per joint, each on its own angle.

    ``τ_j = PID_j.update(q_r,j(t), q_j)``: the coupling between the joints
    (inertia, Coriolis, gravity) is a disturbance to each loop.  The PIDs,
    in :attr:`pids`, take the limits and their options (derivative filter,
    anti-windup, ...) from the arguments.

    Parameters
    ----------
    kp, ki, kd : float or pair of float
        Gains per joint (command unit per rad, e.g. N·m/rad or V/rad).
    sample_period : float
        T [s].
    reference : callable or array_like
        Joint trajectory ``reference(t) -> TrajectorySample`` or a constant
        pose [rad]; only its position is used.
    feedback : JointFeedback, optional
        Default: the angles ``q1, q2`` without speeds (the PIDs difference
        the angles themselves).
    commands : pair of str
        Inputs driven: ``("tau1", "tau2")`` for torques, ``("u1", "u2")``
        for the voltages of ``TwoAxisRobot`` (gains in V/rad).
    u_max : float or pair of float
        Symmetric command limits of the PIDs (default unlimited).
    **pid_options
        Further keyword arguments of :class:`servolab.control.PID`
        (``derivative_filter``, ``anti_windup``, ``form``, ``derivative``).

    Raises
    ------
    ConfigurationError
        A bad argument, also one :class:`~servolab.control.PID` rejects.
    """

    def __init__(self, kp: float | Sequence[float], ki: float | Sequence[float],
                 kd: float | Sequence[float], sample_period: float,
                 reference: Reference | Sequence[float], feedback: JointFeedback | None = None,
                 commands: Sequence[str] = ("tau1", "tau2"),
                 u_max: float | Sequence[float] = math.inf, **pid_options: Any) -> None:
        feedback = JointFeedback(speeds=None) if feedback is None else feedback
        gains = [_per_joint(n, v) for n, v in (("kp", kp), ("ki", ki), ("kd", kd))]
        limit = _per_joint("u_max", u_max, positive=True, allow_inf=True)
        names = _names("commands", commands)
        try:
            self.pids = [PID(gains[0][j], gains[1][j], gains[2][j], sample_period,
                             measurement=feedback.angles[j], command=names[j], u_min=-limit[j],
                             u_max=limit[j], **pid_options) for j in range(2)]
        except (TypeError, ValueError) as error:
            raise ConfigurationError(f"joint PID: {error}") from error
        super().__init__(sample_period, reference, feedback, names)

    def reset(self) -> None:
        """Reset the PIDs, the feedback and the records."""
        super().reset()
        for pid in getattr(self, "pids", ()):
            pid.reset()

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray,
               reference: TrajectorySample) -> np.ndarray:
        """One sample of each joint's PID.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        q, qd : numpy.ndarray, shape (2,)
            Joint angles [rad] and speeds (unused).
        reference : TrajectorySample
            The reference at `t`.

        Returns
        -------
        numpy.ndarray, shape (2,)
            The PID outputs.
        """
        return np.array([pid.update(float(r), float(x))
                         for pid, r, x in zip(self.pids, reference.position, q)])


class _ModelBasedPD(JointController):
    """Joint PD gains and an arm model: the common part of PD + gravity and computed torque
    (see those classes for the parameters)."""

    def __init__(self, kp: ArrayLike, kd: ArrayLike, sample_period: float,
                 reference: Reference | Sequence[float], model: ArmParameters | None = None,
                 feedback: JointFeedback | None = None,
                 commands: Sequence[str] = ("tau1", "tau2"),
                 tau_max: float | Sequence[float] = math.inf) -> None:
        self.kp, self.kd = kp, kd
        self.model = ArmParameters() if model is None else model
        super().__init__(sample_period, reference, feedback, commands, tau_max)

    @property
    def kp(self) -> np.ndarray:
        """Position gain, 2×2 (read-only; assign a new value)."""
        return self._kp

    @kp.setter
    def kp(self, value):
        self._kp = _read_only(_gain_matrix("kp", value))
        self._kp_floats = tuple(self._kp.ravel().tolist())

    @property
    def kd(self) -> np.ndarray:
        """Velocity gain, 2×2 (read-only; assign a new value)."""
        return self._kd

    @kd.setter
    def kd(self, value):
        self._kd = _read_only(_gain_matrix("kd", value))
        self._kd_floats = tuple(self._kd.ravel().tolist())

    @property
    def model(self) -> ArmParameters:
        """The controller's model of the arm."""
        return self._model

    @model.setter
    def model(self, value):
        self._model = value
        self._constants = _dynamics_constants(value)


class PDGravity(_ModelBasedPD):
    """PD control with gravity compensation: ``τ = Kp e + Kd ė + Ĝ(q)``.

    With an exact model and a constant reference the arm converges to it
    for any positive definite Kp, Kd (a Lyapunov argument with the energy
    ``½ q̇ᵀ H q̇ + ½ eᵀ Kp e``; lecture notes ch. 7), sampling aside.

    Parameters
    ----------
    kp : float, pair or 2×2 array
        Stiffness gain [N·m/rad].
    kd : float, pair or 2×2 array
        Damping gain [N·m·s/rad].
    sample_period : float
        T [s].
    reference : callable or array_like
        Joint trajectory or constant pose [rad].
    model : ArmParameters, optional
        The controller's model of the arm (gravity term); default the
        default arm.
    feedback : JointFeedback, optional
        Default ``JointFeedback()``.
    commands : pair of str
        Torque input names.
    tau_max : float or pair of float
        Torque limits [N·m].
    """

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray,
               reference: TrajectorySample) -> np.ndarray:
        """``Kp e + Kd ė + Ĝ(q)``.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        q, qd : numpy.ndarray, shape (2,)
            Joint angles [rad] and speeds [rad/s].
        reference : TrajectorySample
            The reference at `t`.

        Returns
        -------
        numpy.ndarray, shape (2,)
            [N·m].
        """
        return (self.kp @ (reference.position - q) + self.kd @ (reference.velocity - qd)
                + gravity(self.model, q))

    def _torque_floats(self, t, q1, q2, w1, w2, r):
        """:meth:`torque` in floats; `r` the reference ``(q1, q2, q̇1, q̇2, q̈1, q̈2)``."""
        k11, k12, k21, k22 = self._kp_floats
        d11, d12, d21, d22 = self._kd_floats
        e1, e2, f1, f2 = r[0] - q1, r[1] - q2, r[2] - w1, r[3] - w2
        # gravity (eq 7.1.12-e, f) written out, as in _inverse_dynamics_floats: a call costs
        # as much as the formula
        k = self._constants
        g2 = k[1] * math.cos(q1 + q2)
        g1 = k[0] * math.cos(q1) + g2
        return ((k11 * e1 + k12 * e2) + (d11 * f1 + d12 * f2) + g1,
                (k21 * e1 + k22 * e2) + (d21 * f1 + d22 * f2) + g2)


class ComputedTorque(_ModelBasedPD):
    """Computed torque: ``τ = Ĥ(q) (q̈_r + Kd ė + Kp e) + Ĉ(q, q̇) q̇ + Ĝ(q)``.

    With an exact model (and no tip force) the closed loop is the linear,
    decoupled ``ë + Kd ė + Kp e = 0``: choose ``Kp = ω²``, ``Kd = 2 ζ ω``.
    A `model` different from the plant leaves the error driven by
    ``Ĥ⁻¹ ((H - Ĥ) q̈ + ...)``.

    Parameters
    ----------
    kp : float, pair or 2×2 array
        Position gain [1/s²].
    kd : float, pair or 2×2 array
        Velocity gain [1/s].
    sample_period : float
        T [s].
    reference : callable or array_like
        Joint trajectory (position, velocity and acceleration are used) or
        a constant pose [rad].
    model : ArmParameters, optional
        The controller's model of the arm; default the default arm.
    feedback : JointFeedback, optional
        Default ``JointFeedback()``.
    commands : pair of str
        Torque input names.
    tau_max : float or pair of float
        Torque limits [N·m].
    """

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray,
               reference: TrajectorySample) -> np.ndarray:
        """Inverse dynamics of the model at the commanded acceleration.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        q, qd : numpy.ndarray, shape (2,)
            Joint angles [rad] and speeds [rad/s].
        reference : TrajectorySample
            The reference at `t`.

        Returns
        -------
        numpy.ndarray, shape (2,)
            [N·m].
        """
        v = (reference.acceleration + self.kd @ (reference.velocity - qd)
             + self.kp @ (reference.position - q))
        model = self.model
        return inertia_matrix(model, q) @ v + coriolis_vector(model, q, qd) + gravity(model, q)

    def _torque_floats(self, t, q1, q2, w1, w2, r):
        """:meth:`torque` in floats; `r` the reference ``(q1, q2, q̇1, q̇2, q̈1, q̈2)``."""
        k11, k12, k21, k22 = self._kp_floats
        d11, d12, d21, d22 = self._kd_floats
        e1, e2, f1, f2 = r[0] - q1, r[1] - q2, r[2] - w1, r[3] - w2
        v1 = r[4] + (d11 * f1 + d12 * f2) + (k11 * e1 + k12 * e2)
        v2 = r[5] + (d21 * f1 + d22 * f2) + (k21 * e1 + k22 * e2)
        return _inverse_dynamics_floats(self._constants, q1, q2, w1, w2, v1, v2)


def joint_stiffness(arm: ArmParameters, q: Sequence[float], stiffness: ArrayLike) -> np.ndarray:
    """Joint feedback gain that gives an endpoint stiffness: ``K_q = Jᵀ K_p J`` (eq 9.2.5).

    Parameters
    ----------
    arm : ArmParameters
        The arm (its lengths).
    q : array_like, shape (2,)
        Nominal joint angles [rad].
    stiffness : float, pair or 2×2 array
        Endpoint stiffness K_p [N/m] in world coordinates.

    Returns
    -------
    numpy.ndarray, shape (2, 2)
        [N·m/rad].
    """
    jac = jacobian(arm, q)
    return jac.T @ _gain_matrix("stiffness", stiffness) @ jac


def _symmetric_psd(name, matrix):
    if not np.allclose(matrix, matrix.T, rtol=1e-12, atol=0.0) or \
            np.linalg.eigvalsh(matrix).min() < 0:
        raise ConfigurationError(f"{name} must be symmetric positive semi-definite, "
                                 f"got {matrix.tolist()}", name)
    return matrix


def _wrap(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _tip_target(target):
    if callable(target):
        return target
    p = _per_joint("target", target)
    zero = np.zeros(2)
    sample = TrajectorySample(p, zero, zero)
    return lambda t: sample


class ComplianceControl(JointController):
    """Joint-space stiffness control about a tip target (lecture notes ch. 9.2).

    ``q_d = IK(p_d, elbow)``, ``q̇_d = J⁻¹ ṗ_d`` and::

        τ = K_q wrap(q_d - q) + D (q̇_d - q̇) + Ĝ(q),
        K_q = Jᵀ K_p J,   D = Jᵀ D_p J + D_q,   J = J(q_d)

    (``wrap`` to ``[-π, π)``).  At rest under a tip force F (gravity
    compensated exactly) ``K_q (q - q_d) = Jᵀ(q) F``, so the tip moves by
    ``Δp = K_p⁻¹ F`` up to terms of second order in ``Δq`` (eq 9.2.12).
    ``last_reference`` holds the joint-space ``(q_d, q̇_d, 0)``.

    Parameters
    ----------
    stiffness : float, pair or 2×2 array
        Endpoint stiffness K_p [N/m], symmetric positive semi-definite.
    sample_period : float
        T [s].
    target : callable or array_like
        Tip target ``(x, y)`` [m], or ``target(t) -> TrajectorySample`` of
        the tip (e.g. :meth:`CartesianLine.tip
        <servolab.robot.trajectory.CartesianLine.tip>`).
    model : ArmParameters, optional
        The controller's model (kinematics and gravity); default the default
        arm.
    damping : float, pair or 2×2 array, optional
        Endpoint damping D_p [N·s/m], symmetric positive semi-definite.
    joint_damping : float, pair or 2×2 array, optional
        Joint damping D_q [N·m·s/rad] added to ``Jᵀ D_p J``.
    elbow : {1, -1}
        Elbow branch of the inverse kinematics.
    gravity_compensation : bool
        Add ``Ĝ(q)`` (default True).
    feedback : JointFeedback, optional
        Default ``JointFeedback()``.
    commands : pair of str
        Torque input names.
    tau_max : float or pair of float
        Torque limits [N·m].
    """

    def __init__(self, stiffness: ArrayLike, sample_period: float,
                 target: Callable[[float], TrajectorySample] | Sequence[float],
                 model: ArmParameters | None = None, damping: ArrayLike = None,
                 joint_damping: ArrayLike = None, elbow: int = 1, gravity_compensation: bool = True,
                 feedback: JointFeedback | None = None,
                 commands: Sequence[str] = ("tau1", "tau2"),
                 tau_max: float | Sequence[float] = math.inf) -> None:
        self.stiffness = _symmetric_psd("stiffness", _gain_matrix("stiffness", stiffness))
        self.damping = _symmetric_psd("damping", _gain_matrix("damping", damping))
        self.joint_damping = _gain_matrix("joint_damping", joint_damping)
        if elbow not in ELBOW_BRANCHES:
            raise ConfigurationError(f"elbow must be 1 or -1, got {elbow!r}", "elbow")
        self.elbow = elbow
        self.gravity_compensation = bool(gravity_compensation)
        self.model = ArmParameters() if model is None else model
        self.target = _tip_target(target)
        super().__init__(sample_period, self._joint_reference, feedback, commands, tau_max)

    def _joint_reference(self, t):
        tip = self.target(t)
        q_d = inverse_kinematics(self.model, tip.position, self.elbow)
        qd_d = _solve2(jacobian(self.model, q_d), tip.velocity)
        if qd_d is None:
            raise ConfigurationError(f"the tip target {tuple(tip.position)} is singular "
                                     "(stretched or folded arm)", "target")
        return TrajectorySample(q_d, qd_d, np.zeros(2))

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray,
               reference: TrajectorySample) -> np.ndarray:
        """``K_q wrap(q_d - q) + D (q̇_d - q̇) + Ĝ(q)``.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        q, qd : numpy.ndarray, shape (2,)
            Joint angles [rad] and speeds [rad/s].
        reference : TrajectorySample
            ``(q_d, q̇_d, 0)`` at `t`.

        Returns
        -------
        numpy.ndarray, shape (2,)
            [N·m].
        """
        jac = jacobian(self.model, reference.position)
        k_q = jac.T @ self.stiffness @ jac
        d_q = jac.T @ self.damping @ jac + self.joint_damping
        tau = k_q @ _wrap(reference.position - q) + d_q @ (reference.velocity - qd)
        return tau + gravity(self.model, q) if self.gravity_compensation else tau


@dataclasses.dataclass(frozen=True)
class DriveParameters:
    """Static model of one joint drive (DC motor behind a gear), lecture notes ch. 2.1-2.2.

    Defaults: those of the ``VoltageDrive`` plant.

    Parameters
    ----------
    R : float
        Armature resistance [Ω], > 0.
    Kt : float
        Torque constant = back-EMF constant [N·m/A], > 0.
    r : float
        Gear ratio (motor speed = r · joint speed), > 0.

    Attributes
    ----------
    R, Kt, r : float
        The parameters above.

    Raises
    ------
    ConfigurationError
        A parameter that is not a finite number > 0 (named).
    """

    R: float = 1.9
    Kt: float = 13.4e-3
    r: float = 66.0

    def __post_init__(self):
        for name in ("R", "Kt", "r"):
            value = _per_joint(name, getattr(self, name), positive=True)[0]
            object.__setattr__(self, name, float(value))

    def voltage(self, tau: ArrayLike, w: ArrayLike) -> np.ndarray:
        """Armature voltage for a joint torque at a joint speed, in steady current.

        ``i = τ / (r Kt)`` and ``u = R i + Kt r w`` (the inductance and the
        rotor inertia ``r² Im`` are not compensated).

        Parameters
        ----------
        tau : float or array_like
            Joint torque [N·m].
        w : float or array_like
            Joint speed [rad/s].

        Returns
        -------
        numpy.ndarray
            [V].
        """
        current = np.asarray(tau, dtype=float) / (self.r * self.Kt)
        return self.R * current + self.Kt * self.r * np.asarray(w, dtype=float)


class TorqueToVoltage:
    """Adapter: a torque controller driving a voltage-input plant (``u1``, ``u2``).

    Calls the wrapped controller, takes its joint torques (inputs named by
    its ``commands``) and returns ``u_j = drives[j].voltage(τ_j, q̇_j)`` clipped to
    ``±u_max`` on `inputs`.  The joint speeds are the wrapped controller's
    ``last_velocity`` unless a separate `feedback` is given.

    Parameters
    ----------
    controller : JointController
        The torque controller (``commands``, ``sample_period``,
        ``last_velocity``).
    drives : DriveParameters or pair of DriveParameters, optional
        Default ``DriveParameters()`` on both joints.
    inputs : pair of str
        Voltage input names.
    u_max : float or pair of float
        Voltage limits [V] (symmetric); default 12.
    feedback : JointFeedback, optional
        Where the joint speeds come from, if not from the controller (a
        separate object: its memory must not be shared with the controller's).

    Attributes
    ----------
    controller, drives, inputs, u_max, feedback
        As given; ``last_voltage`` holds the last command.
    """

    def __init__(self, controller: JointController,
                 drives: DriveParameters | Sequence[DriveParameters] | None = None,
                 inputs: Sequence[str] = ("u1", "u2"), u_max: float | Sequence[float] = 12.0,
                 feedback: JointFeedback | None = None) -> None:
        self.drives = DriveParameters() if drives is None else drives
        if feedback is not None and feedback is getattr(controller, "feedback", None):
            raise ConfigurationError("feedback must not be the controller's own", "feedback")
        self.controller = controller
        self.inputs = _names("inputs", inputs)
        self.u_max = u_max
        self.feedback = feedback
        self.reset()

    @property
    def controller(self) -> JointController:
        """The wrapped torque controller."""
        return self._controller

    @controller.setter
    def controller(self, value):
        self._controller = value
        # the float path of a JointController: its torques and speeds without the dict
        plain = isinstance(value, JointController) and \
            type(value).__call__ is JointController.__call__
        self._float_step = value._step if plain else None

    @property
    def drives(self) -> tuple[DriveParameters, DriveParameters]:
        """The two joints' drive models."""
        return self._drives

    @drives.setter
    def drives(self, value):
        drives = (value, value) if isinstance(value, DriveParameters) else tuple(value)
        if len(drives) != 2 or not all(isinstance(d, DriveParameters) for d in drives):
            raise ConfigurationError("drives must be one or two DriveParameters", "drives")
        self._drives = drives
        # DriveParameters.voltage in floats: u = R (τ / (r Kt)) + (Kt r) w
        self._drive_floats = tuple((d.R, d.r * d.Kt, d.Kt * d.r) for d in drives)

    @property
    def u_max(self) -> np.ndarray:
        """Voltage limits [V] per joint, shape (2,) (read-only; assign a new value)."""
        return self._u_max

    @u_max.setter
    def u_max(self, value):
        self._u_max = _read_only(_per_joint("u_max", value, positive=True, allow_inf=True))
        self._u_limits = self._u_max.tolist()

    @property
    def last_voltage(self) -> np.ndarray | None:
        """The last command [V], shape (2,); None before the first call."""
        if self._last_voltage is None and self._voltage_floats is not None:
            self._last_voltage = np.array(self._voltage_floats)
        return self._last_voltage

    @last_voltage.setter
    def last_voltage(self, value):
        self._last_voltage, self._voltage_floats = value, None

    @property
    def sample_period(self) -> float:
        """The wrapped controller's sample period [s]."""
        return self.controller.sample_period

    def reset(self) -> None:
        """Reset the wrapped controller (and the own feedback)."""
        if hasattr(self.controller, "reset"):
            self.controller.reset()
        if self.feedback is not None:
            self.feedback.reset()
        self.last_voltage = None

    def __call__(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """Voltages at the sampling instant `t`.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        y : mapping of str to float
            Measurements.

        Returns
        -------
        dict of str to float
            ``{inputs[0]: u1, inputs[1]: u2}`` [V].
        """
        step = self._float_step
        if step is not None and self.feedback is None:
            tau1, tau2, w1, w2 = step(t, y)
            (r1, k1, b1), (r2, k2, b2) = self._drive_floats
            lim1, lim2 = self._u_limits
            u1, u2 = r1 * (tau1 / k1) + b1 * w1, r2 * (tau2 / k2) + b2 * w2
            u1 = lim1 if u1 > lim1 else -lim1 if u1 < -lim1 else u1     # clipped as in _step
            u2 = lim2 if u2 > lim2 else -lim2 if u2 < -lim2 else u2
            self._last_voltage, self._voltage_floats = None, (u1, u2)
            names = self.inputs
            return {names[0]: u1, names[1]: u2}
        command = self.controller(t, y)
        tau = np.array([command[name] for name in self.controller.commands], dtype=float)
        w = self.controller.last_velocity if self.feedback is None else self.feedback.read(t, y)[1]
        u = np.array([drive.voltage(tau[j], w[j]) for j, drive in enumerate(self.drives)])
        self.last_voltage = np.clip(u, -self.u_max, self.u_max)
        return {name: float(value) for name, value in zip(self.inputs, self.last_voltage)}

    def __repr__(self):
        return f"TorqueToVoltage({self.controller!r}, inputs={self.inputs})"

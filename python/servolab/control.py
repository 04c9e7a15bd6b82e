"""Discrete controllers for :func:`servolab.cosimulate`: PID (positional and
incremental form) and a position/velocity cascade.

A controller is any object with a ``sample_period`` [s] that is callable as
``controller(t, y) -> {input_name: value}`` and optionally has ``reset()``.

Discretization of :class:`PID`
------------------------------
With sample period ``T``, setpoint ``r_k``, measurement ``y_k`` and error
``e_k = r_k - y_k`` at the sampling instant ``t_k``, the positional form
computes, in this order::

    P_k = kp · e_k
    I_k = I_{k-1} + ki · T · e_k                         (backward Euler)
    D_k = a · D_{k-1} - kd / (Tf + T) · (y_k - y_{k-1})   (backward difference,
                                                         a = Tf / (Tf + T))
    v_k = P_k + I_k + D_k                                 (unsaturated output)
    u_k = min(max(v_k, u_min), u_max)                     (command)

``D`` acts on the measurement (``derivative="measurement"``, default) or on
the error (``derivative="error"``: replace ``-(y_k - y_{k-1})`` by
``e_k - e_{k-1}``).  ``Tf`` is the time constant of the first-order
derivative filter (0: unfiltered).  The memories start at ``I_{-1} = 0``,
``D_{-1} = 0`` and ``y_{-1} = y_0`` (``e_{-1} = e_0``): no derivative kick at
the first sample.

The incremental (velocity) form computes ``Δv_k = P_k - P_{k-1} + ki·T·e_k +
D_k - D_{k-1}`` (same P, D as above, ``P_{-1} = 0``) and accumulates
``u_k = sat(w_{k-1} + Δv_k)``, where the accumulator ``w_k`` is ``u_k`` with
``anti_windup="clamping"`` (the classic velocity algorithm: the accumulator
never leaves the limits) and ``w_{k-1} + Δv_k`` with ``anti_windup="none"``;
``w_{-1} = 0``.  Unsaturated, both forms give the same ``u_k``.

Anti-windup of the positional form: ``"clamping"`` (conditional integration:
when ``v_k`` is beyond a limit and ``e_k`` drives it further, ``I_k =
I_{k-1}``), ``"back-calculation"`` (``I_k = I_{k-1} + ki·T·e_k + T/Tt ·
(u_{k-1} - v_{k-1})``, tracking time ``Tt``) or ``"none"``.

Linear (unsaturated) transfer functions, in ``z`` with ``dt = T``
(:meth:`PID.transfer_function`)::

    I(z) = ki·T·z / (z - 1)
    D(z) = kd / (Tf + T) · (z - 1) / (z - a)
    U(z) = C_r(z)·R(z) - C_y(z)·Y(z)
    C_y  = kp + I + D                        (feedback, from -y to u)
    C_r  = kp + I        (derivative on measurement)
    C_r  = C_y           (derivative on error)

so a plant ``P(z)`` in closed loop gives ``Y/R = C_r·P / (1 + C_y·P)`` and
the loop gain is ``C_y·P``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import control

__all__ = ["PID", "P", "PI", "PD", "Cascade", "position_velocity_cascade"]

_FORMS = ("positional", "incremental")
_ANTI_WINDUP = ("clamping", "back-calculation", "none")
_DERIVATIVE = ("measurement", "error")


def _finite(name, value, allow_inf=False):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if math.isnan(value) or (not allow_inf and math.isinf(value)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


class PID:
    """Discrete PID controller (see the module docstring for the exact equations).

    Parameters
    ----------
    kp, ki, kd : float
        Proportional gain, integral gain [1/s] and derivative gain [s]
        (parallel form ``kp + ki/s + kd·s``).  Zero gains give P, PI, PD.
    sample_period : float
        T [s].
    setpoint : float or callable, optional
        Constant setpoint, or ``setpoint(t) -> float``.  Default 0.
    measurement : str
        Name in ``y`` used as feedback (an FMU output or a sensor output).
    command : str
        FMU input driven.
    u_min, u_max : float, optional
        Output limits (default unlimited).
    form : {"positional", "incremental"}
        Positional or incremental (velocity) algorithm.
    anti_windup : {"clamping", "back-calculation", "none"}
        Anti-windup; ``"back-calculation"`` only in positional form.
    tracking_time : float, optional
        Tt of back-calculation; default ``sqrt(Ti·Td)`` for a PID, ``Ti`` for a
        PI (``Ti = kp/ki``, ``Td = kd/kp``), ``T`` if those are undefined.
    derivative_filter : float, optional
        Filter time constant Tf [s] of the derivative; 0 (default) for none.
    derivative : {"measurement", "error"}
        What the derivative acts on.

    Raises
    ------
    ValueError
        A gain, limit or time that is not a finite number (limits may be
        infinite), ``sample_period <= 0``, ``u_min > u_max``, an unknown
        `form`, `anti_windup` or `derivative`, back-calculation with the
        incremental form, ``derivative_filter < 0`` or ``tracking_time <= 0``.

    Examples
    --------
    >>> pd = PID(kp=20.0, ki=0.0, kd=0.4, sample_period=1e-3, setpoint=1.0,
    ...          measurement="phi_l", command="u", u_min=-12, u_max=12)
    >>> pd(0.0, {"phi_l": 0.0})
    {'u': 12.0}
    """

    def __init__(self, kp: float, ki: float, kd: float, sample_period: float,
                 setpoint: float | Callable[[float], float] = 0.0, measurement: str = "phi_l",
                 command: str = "u", u_min: float = -math.inf, u_max: float = math.inf,
                 form: str = "positional", anti_windup: str = "clamping",
                 tracking_time: float | None = None, derivative_filter: float = 0.0,
                 derivative: str = "measurement") -> None:
        self.kp = _finite("kp", kp)
        self.ki = _finite("ki", ki)
        self.kd = _finite("kd", kd)
        self.sample_period = _finite("sample_period", sample_period)
        if not self.sample_period > 0:
            raise ValueError(f"sample_period must be > 0, got {sample_period!r}")
        self.setpoint = setpoint if callable(setpoint) else _finite("setpoint", setpoint)
        self.measurement = measurement
        self.command = command
        self.u_min = _finite("u_min", u_min, allow_inf=True)
        self.u_max = _finite("u_max", u_max, allow_inf=True)
        if not self.u_min <= self.u_max:
            raise ValueError(f"u_min ({u_min}) must not exceed u_max ({u_max})")
        if form not in _FORMS:
            raise ValueError(f"form must be one of {_FORMS}, got {form!r}")
        if anti_windup not in _ANTI_WINDUP:
            raise ValueError(f"anti_windup must be one of {_ANTI_WINDUP}, got {anti_windup!r}")
        if form == "incremental" and anti_windup == "back-calculation":
            raise ValueError("the incremental form accumulates the saturated output "
                             "(anti_windup='clamping') or not ('none'); back-calculation "
                             "is for the positional form")
        if derivative not in _DERIVATIVE:
            raise ValueError(f"derivative must be one of {_DERIVATIVE}, got {derivative!r}")
        self.form = form
        self.anti_windup = anti_windup
        self.derivative = derivative
        self.derivative_filter = _finite("derivative_filter", derivative_filter)
        if self.derivative_filter < 0:
            raise ValueError(f"derivative_filter must be >= 0, got {derivative_filter!r}")
        if tracking_time is None:
            tracking_time = self._default_tracking_time()
        self.tracking_time = _finite("tracking_time", tracking_time)
        if not self.tracking_time > 0:
            raise ValueError(f"tracking_time must be > 0, got {tracking_time!r}")
        T, Tf = self.sample_period, self.derivative_filter
        self._a = Tf / (Tf + T)
        self._bd = self.kd / (Tf + T)
        self._bi = self.ki * T
        self._bt = T / self.tracking_time
        self.reset()

    def _default_tracking_time(self):
        T = self.sample_period
        if self.ki == 0 or self.kp == 0:
            return T
        Ti = self.kp / self.ki
        Td = self.kd / self.kp
        tt = math.sqrt(Ti * Td) if Ti * Td > 0 else abs(Ti)
        return tt if tt > 0 else T

    def reset(self) -> None:
        """Clear the memories (integral, derivative, previous values)."""
        self.integral = 0.0   # I_k
        self._d = 0.0         # D_{k-1}
        self._y_prev = None   # y_{k-1} (or e_{k-1})
        self._p_prev = 0.0    # P_{k-1} (incremental form)
        self._w = 0.0         # accumulator (incremental form)
        self._v_prev = 0.0    # v_{k-1} and u_{k-1} (back-calculation)
        self._u_prev = 0.0
        self.output = None    # last u_k

    def reference(self, t: float) -> float:
        """The setpoint at time `t`.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        float
            ``setpoint(t)`` if the setpoint is callable, else the constant.
        """
        sp = self.setpoint
        return float(sp(t)) if callable(sp) else sp

    def update(self, r: float, y: float) -> float:
        """One sample of the control law (see the module docstring).

        Updates the memories; :attr:`output` is the returned command.

        Parameters
        ----------
        r : float
            Setpoint r_k (unit of the measurement, e.g. rad).
        y : float
            Measurement y_k.

        Returns
        -------
        float
            Command u_k (unit of the FMU input, e.g. V), within
            ``[u_min, u_max]``.
        """
        e = r - y
        x = y if self.derivative == "measurement" else -e   # D acts on -x
        x_prev = x if self._y_prev is None else self._y_prev
        self._y_prev = x
        d = self._a * self._d - self._bd * (x - x_prev)
        self._d_prev, self._d = self._d, d
        p = self.kp * e
        lo, hi = self.u_min, self.u_max
        if self.form == "positional":
            i_prev = self.integral
            i = i_prev + self._bi * e
            if self.anti_windup == "back-calculation":
                i += self._bt * (self._u_prev - self._v_prev)
            v = p + i + d
            if self.anti_windup == "clamping" and ((v > hi and e * self._bi > 0)
                                                   or (v < lo and e * self._bi < 0)):
                i = i_prev
                v = p + i + d
            self.integral = i
        else:
            v = self._w + (p - self._p_prev) + self._bi * e + (d - self._d_prev)
            self._p_prev = p
            self.integral += self._bi * e
        u = hi if v > hi else lo if v < lo else v
        if self.form == "incremental":
            self._w = u if self.anti_windup == "clamping" else v
        self._v_prev, self._u_prev = v, u
        self.output = u
        return u

    def __call__(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """Command ``{command: u_k}`` at the sampling instant `t` from the measurements `y`.

        Parameters
        ----------
        t : float
            Sampling instant t_k [s].
        y : mapping of str to float
            Measurements; ``y[measurement]`` is fed back.

        Returns
        -------
        dict of str to float
            ``{command: u_k}``.
        """
        return {self.command: self.update(self.reference(t), y[self.measurement])}

    def transfer_function(self, kind: str = "feedback"
                          ) -> control.TransferFunction | control.StateSpace:
        """Discrete transfer function of the unsaturated controller (``dt = T``).

        Parameters
        ----------
        kind : {"feedback", "setpoint", "both"}
            ``"feedback"``: ``C_y(z)`` from ``-y`` to ``u`` (equal to the
            error-to-command transfer function for a constant setpoint; the
            loop gain is ``C_y·P``).  ``"setpoint"``: ``C_r(z)`` from ``r`` to
            ``u``.  ``"both"``: the 1×2 system ``[C_r, -C_y]`` from ``(r, y)``
            to ``u``, as a :class:`control.StateSpace` (inputs ``r``, ``y``;
            a MIMO transfer function could not be simulated without slycot).

        Returns
        -------
        control.TransferFunction or control.StateSpace
            See the module docstring for the formulas.  The memories start
            at zero (``y_{-1} = 0``), whereas :meth:`update` starts with
            ``y_{-1} = y_0``: the two agree when ``y_0 = 0`` (``e_0 = 0`` with
            ``derivative="error"``), e.g. a plant starting at rest.

        Raises
        ------
        ValueError
            Unknown `kind`.
        """
        import control

        T, a = self.sample_period, self._a
        terms_y = [control.tf([self.kp], [1.0], dt=T)]
        if self.ki != 0:
            terms_y.append(control.tf([self.ki * T, 0.0], [1.0, -1.0], dt=T))
        terms_r = list(terms_y)
        if self.kd != 0:
            d = control.tf([self._bd, -self._bd], [1.0, -a], dt=T)
            terms_y.append(d)
            if self.derivative == "error":
                terms_r.append(d)

        def total(terms):
            out = terms[0]
            for term in terms[1:]:
                out = out + term
            return control.tf(out.num[0][0], out.den[0][0], dt=T)

        c_y, c_r = total(terms_y), total(terms_r)
        if kind == "feedback":
            return c_y
        if kind == "setpoint":
            return c_r
        if kind == "both":
            # a 1x2 TransferFunction cannot be simulated without slycot: build the
            # state space of [C_r, -C_y] from the two SISO realizations
            s_r, s_y = control.ss(c_r), control.ss(-c_y)
            nr, ny = s_r.nstates, s_y.nstates
            A = np.zeros((nr + ny, nr + ny))
            A[:nr, :nr], A[nr:, nr:] = s_r.A, s_y.A
            B = np.zeros((nr + ny, 2))
            B[:nr, :1], B[nr:, 1:] = s_r.B, s_y.B
            C = np.hstack([s_r.C, s_y.C])
            D = np.hstack([s_r.D, s_y.D])
            return control.ss(A, B, C, D, dt=T, inputs=["r", "y"], outputs=["u"])
        raise ValueError(f"kind must be 'feedback', 'setpoint' or 'both', got {kind!r}")

    def __repr__(self):
        return (f"PID(kp={self.kp:g}, ki={self.ki:g}, kd={self.kd:g}, "
                f"sample_period={self.sample_period:g}, measurement={self.measurement!r}, "
                f"command={self.command!r}, form={self.form!r})")


def P(kp: float, sample_period: float, **kwargs: Any) -> PID:
    """Proportional controller: :class:`PID` with ``ki = kd = 0``.

    Parameters
    ----------
    kp : float
        Proportional gain (command unit per measurement unit, e.g. V/rad).
    sample_period : float
        T [s].
    **kwargs
        Further keyword arguments of :class:`PID` (``setpoint``,
        ``measurement``, ``command``, ``u_min``, ``u_max``, ...).

    Returns
    -------
    PID
    """
    return PID(kp, 0.0, 0.0, sample_period, **kwargs)


def PI(kp: float, ki: float, sample_period: float, **kwargs: Any) -> PID:
    """PI controller: :class:`PID` with ``kd = 0``.

    Parameters
    ----------
    kp : float
        Proportional gain.
    ki : float
        Integral gain [1/s] (times the proportional unit).
    sample_period : float
        T [s].
    **kwargs
        Further keyword arguments of :class:`PID` (``setpoint``,
        ``measurement``, ``command``, ``u_min``, ``u_max``, ``anti_windup``, ...).

    Returns
    -------
    PID
    """
    return PID(kp, ki, 0.0, sample_period, **kwargs)


def PD(kp: float, kd: float, sample_period: float, **kwargs: Any) -> PID:
    """PD controller: :class:`PID` with ``ki = 0``.

    Parameters
    ----------
    kp : float
        Proportional gain.
    kd : float
        Derivative gain [s] (times the proportional unit).
    sample_period : float
        T [s].
    **kwargs
        Further keyword arguments of :class:`PID` (``setpoint``,
        ``measurement``, ``command``, ``u_min``, ``u_max``,
        ``derivative_filter``, ...).

    Returns
    -------
    PID
    """
    return PID(kp, 0.0, kd, sample_period, **kwargs)


class Cascade:
    """Position loop around a velocity loop.

    At every ``ratio``-th sample the outer controller turns the position
    error into a velocity reference; the inner controller tracks it at every
    sample and drives the plant input::

        w_ref = outer.update(outer.reference(t), y[outer.measurement])
        u     = inner.update(w_ref,              y[inner.measurement])

    The inner setpoint is ignored; ``last_reference`` holds the latest
    ``w_ref``.

    Parameters
    ----------
    outer : PID
        Position controller; its ``sample_period`` must be an integer
        multiple (``ratio``) of the inner one.  Its ``command`` is only a
        label, its limits bound the velocity reference.
    inner : PID
        Velocity controller; its ``command`` is the FMU input.

    Raises
    ------
    ValueError
        The outer sample period is not a positive integer multiple of the
        inner one.
    """

    def __init__(self, outer: PID, inner: PID) -> None:
        ratio = outer.sample_period / inner.sample_period
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(f"outer sample period {outer.sample_period:g} s is not an integer "
                             f"multiple of the inner one {inner.sample_period:g} s")
        self.outer = outer
        self.inner = inner
        self.ratio = int(round(ratio))
        self.sample_period = inner.sample_period
        self.reset()

    def reset(self) -> None:
        """Reset both controllers, the sample counter and ``last_reference`` (to 0)."""
        self.outer.reset()
        self.inner.reset()
        self._k = 0
        self.last_reference = 0.0

    def __call__(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """Command ``{inner.command: u}`` at the sampling instant `t`.

        Parameters
        ----------
        t : float
            Sampling instant t_k [s].
        y : mapping of str to float
            Measurements; ``y[outer.measurement]`` and ``y[inner.measurement]``
            are fed back.

        Returns
        -------
        dict of str to float
            ``{inner.command: u}``.
        """
        if self._k % self.ratio == 0:
            outer = self.outer
            self.last_reference = outer.update(outer.reference(t), y[outer.measurement])
        self._k += 1
        inner = self.inner
        return {inner.command: inner.update(self.last_reference, y[inner.measurement])}

    def __repr__(self):
        return f"Cascade(outer={self.outer!r}, inner={self.inner!r})"


def position_velocity_cascade(setpoint: float | Callable[[float], float] = 1.0,
                              sample_period: float = 1e-3, position: str = "phi_l",
                              velocity: str = "w_l", command: str = "u", u_max: float = 12.0,
                              w_max: float = 10.0) -> Cascade:
    """Example cascade for the ``VoltageDrive`` plant: P position loop, PI velocity loop.

    Gains are tuned for the default plant (gear 66, load 2e-3 kg·m²; joint
    speed per volt about 1.13 rad/s/V with a mechanical time constant of
    about 11 ms): the inner PI (kp = 2 V·s/rad, ki = 180 V/rad, its zero
    cancelling the mechanical pole) closes the velocity loop at about 200
    rad/s, the outer P (15 1/s) the position loop at about 15 rad/s.

    Parameters
    ----------
    setpoint : float or callable
        Joint position reference [rad].
    sample_period : float
        Both loops' sample period [s].
    position, velocity : str
        Measured names of the joint position and speed (FMU outputs or
        sensor outputs such as ``"enc.velocity"`` scaled accordingly).
    command : str
        FMU input (armature voltage).
    u_max : float
        Voltage limit [V] (symmetric).
    w_max : float
        Limit of the joint speed reference [rad/s] (symmetric).

    Returns
    -------
    Cascade
    """
    outer = P(15.0, sample_period, setpoint=setpoint, measurement=position,
              command="w_ref", u_min=-w_max, u_max=w_max)
    inner = PI(2.0, 180.0, sample_period, measurement=velocity, command=command,
               u_min=-u_max, u_max=u_max, anti_windup="clamping")
    return Cascade(outer, inner)

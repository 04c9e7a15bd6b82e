"""Sensors sampled by the co-simulation master: incremental and absolute encoders.

A sensor watches one plant variable (its `signal`, e.g. the motor angle
``phi_m``) and turns it into what a digital controller reads at each
sampling instant.  Encoders sit on the motor shaft (lecture notes, Fig. 2.2.1
and 2.5.2), so their resolution on the joint is multiplied by the gear ratio.

Sensor protocol
---------------
:func:`servolab.cosimulate` drives any object with these members (derive
from :class:`Sensor` to get the defaults):

``signal`` : str
    Name of the FMU variable observed (any Real variable; it is added to
    the fine trace if it is not an output).
``outputs`` : tuple of str
    The names the sensor measures, e.g. ``("enc.count", "enc.angle",
    "enc.velocity")``.  They appear in the controller's ``y`` and as columns
    of ``result.samples``; they must not clash with FMU outputs.
``reset()``
    Called once before each run.
``observe(t, values)``
    Called at each sampling instant t_k, before :meth:`measure`, with the
    points of the fine plant trace in (t_{k-1}, t_k] (at k = 0 the single
    point t_0): 1-D float arrays of times and of the signal.  The last
    point is always at t_k.  The arrays are views into the trace: copy
    what you keep.
``measure(t)``
    Return ``{output_name: value}`` for the sampling instant `t` (= the
    last time observed).

The master steps the FMU exactly to every sampling and command-apply
instant and to every multiple of ``output_interval``; the plant signal is
known only at those points, and sensors interpolate it linearly in between.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .errors import ConfigurationError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Sensor", "QuadratureEncoder", "AbsoluteEncoder"]

TWO_PI = 2.0 * math.pi


class Sensor:
    """Base class of sensors: a signal name, output names, no-op ``reset``/``observe``.

    Parameters
    ----------
    signal : str
        FMU variable observed.
    name : str
        Prefix of the output names (``<name>.<quantity>``).
    quantities : sequence of str
        The quantities measured; ``outputs`` is ``<name>.<quantity>`` for each.

    Raises
    ------
    ConfigurationError
        (a ``ValueError``) `signal` or `name` is not a non-empty string.
    """

    def __init__(self, signal: str, name: str, quantities: Sequence[str]) -> None:
        if not isinstance(signal, str) or not signal:
            raise ConfigurationError(f"sensor signal must be a variable name, got {signal!r}",
                                     name="signal")
        if not isinstance(name, str) or not name:
            raise ConfigurationError(f"sensor name must be a non-empty string, got {name!r}",
                                     name="name")
        self.signal = signal
        self.name = name
        self.outputs = tuple(f"{name}.{q}" for q in quantities)

    def reset(self) -> None:
        """Forget everything observed (called before each run)."""

    def observe(self, t: ArrayLike, values: ArrayLike) -> None:
        """Take the fine-trace points ``(t[i], values[i])`` in (t_{k-1}, t_k].

        The base class ignores them.

        Parameters
        ----------
        t : array_like
            Times [s] of the points, increasing; the last is the sampling
            instant t_k (at k = 0 the single point t_0).
        values : array_like
            The signal at those times (unit of the signal, e.g. rad).  Views
            into the trace: copy what you keep.
        """

    def measure(self, t: float) -> dict[str, float]:
        """``{output: value}`` at the sampling instant `t`.

        Parameters
        ----------
        t : float
            Sampling instant t_k [s], the last time observed.

        Returns
        -------
        dict of str to float
            A value for every name in ``outputs``.

        Raises
        ------
        NotImplementedError
            Always, in the base class: subclasses implement it.
        """
        raise NotImplementedError

    def __repr__(self):
        return f"{type(self).__name__}({self.signal!r}, name={self.name!r})"


def _check_noise(noise):
    try:
        noise = float(noise)
    except (TypeError, ValueError):
        noise = math.nan
    if not (noise >= 0.0 and math.isfinite(noise)):
        raise ConfigurationError(f"noise must be a finite standard deviation >= 0, got {noise!r}",
                                 name="noise")
    return noise


def _whole(name, value, lo, hi=None):
    """`value` as an int in [lo, hi], else a ConfigurationError naming `name`."""
    try:
        ok = not isinstance(value, bool) and int(value) == value
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or value < lo or (hi is not None and value > hi):
        what = "a positive integer" if hi is None else f"an integer in [{lo}, {hi}]"
        raise ConfigurationError(f"{name} must be {what}, got {value!r}", name=name)
    return int(value)


class QuadratureEncoder(Sensor):
    """Incremental (quadrature) encoder with ×4 decoding and an up-down counter.

    Tracks A and B, 90° apart, give ``cpr`` cycles per revolution each; counting
    the rising and falling edges of both (×4 decoding) gives ``4·cpr`` counts
    per revolution, a resolution ``Δθ = 2π / (4·cpr)`` (lecture notes 2.5.2).
    The counter is homed at ``signal = 0``.

    Outputs (``name`` = ``"enc"`` here):

    ``enc.count``
        The counter, an exact integer: ``floor(phi · (4·cpr) / (2π))`` with
        ``phi`` the (noisy) angle at the sampling instant — sign-correct, so
        it is -1 just below zero.
    ``enc.angle``
        The quantized angle ``count · Δθ`` [rad].
    ``enc.velocity``
        The velocity estimate [rad/s] of `method`:

        ``"M"`` (pulse counting)
            ``(count_k - count_{k-1}) · Δθ / (t_k - t_{k-1})``; 0 at the first
            sample.  At constant speed the error is below one count per
            period, ``Δθ / Ts``.
        ``"T"`` (pulse interval)
            ``±Δθ / max(t_e1 - t_e2, t_k - t_e1)`` with t_e1, t_e2 the times of
            the last two edges (sign of their direction); 0 before two edges
            have been seen or when the last two edges have opposite directions
            (the shaft turned back inside one count).  The ``max`` makes the
            estimate decay as 1/t once the shaft slows down or stops.  It is
            the mean speed over the last edge interval, so it lags by about
            half that interval.
        ``"dual"``
            The T estimate while its magnitude is below `switch_speed`,
            otherwise the M estimate (lecture notes 2.5.3).  The T estimate
            decides because at low speed the M estimate jumps between 0 and
            one count per period.

    Edge times and the accuracy of the T-method.  The angle is known at the
    points of the fine trace (spacing ``h`` ≤ ``output_interval``) and is
    interpolated linearly between them; an edge is where that polyline
    crosses a multiple of Δθ.  At constant speed the angle is linear, the
    edge times are exact up to rounding, and the T estimate equals the speed
    to ~1e-9 relative.  In general one edge time is off by at most
    ``h² · max|phi''| / (8 · |phi'|)`` (linear-interpolation error divided by
    the slope), the interval by twice that.  With ``clock=f`` the edges are
    time-stamped by a counter of frequency f, ``floor(t·f) / f`` (notes Fig.
    2.5.6); the interval is then within ``1/f`` of the true one, and at
    constant speed ``v`` (true interval ``Δt = Δθ/|v|``)

        ``|v_T - v| ≤ |v| · (1/f) / (Δt - 1/f)  ≈  v² / (Δθ · f)``.

    If two edges fall into one clock tick the interval is 0 and the M
    estimate is used instead.

    Parameters
    ----------
    signal : str
        Angle observed [rad], usually ``"phi_m"`` (motor shaft).
    cpr : int
        Cycles (lines) per revolution of each track.
    name : str
        Prefix of the outputs.
    method : {"M", "T", "dual"}
        Velocity estimator for ``<name>.velocity``.
    noise : float, optional
        Standard deviation [rad] of white Gaussian noise added to the angle
        at every fine-trace point the encoder sees (linear in between); the
        counts, edges and velocities all derive from that one noisy angle.
        Default 0 (ideal).
    seed : int or numpy.random.SeedSequence, optional
        Seed of the noise generator (:func:`numpy.random.default_rng`); the
        generator is re-created at each :meth:`reset`, so a run is
        reproducible given the seed.
    clock : float, optional
        Frequency [Hz] of the edge time-stamp counter; None (default) for
        ideal edge times.
    switch_speed : float, optional
        Speed [rad/s] from which ``"dual"`` uses the M estimate; default 10
        counts per sample period, ``10 · Δθ / (t_k - t_{k-1})``, where the M
        estimate's quantization (one count per period) is below 10 %.

    Raises
    ------
    ConfigurationError
        (a ``ValueError``) `cpr` is not a positive integer, unknown `method`, a non-positive or
        infinite `clock`, a negative `switch_speed`, a negative or non-finite
        `noise`, or a bad `signal` or `name`.

    Examples
    --------
    >>> enc = QuadratureEncoder("phi_m", cpr=500, name="enc", method="dual")
    >>> enc.outputs
    ('enc.count', 'enc.angle', 'enc.velocity')
    """

    METHODS = ("M", "T", "dual")

    def __init__(self, signal: str, cpr: int, name: str, method: str = "M", noise: float = 0.0,
                 seed: int | np.random.SeedSequence | None = None, clock: float | None = None,
                 switch_speed: float | None = None) -> None:
        super().__init__(signal, name, ("count", "angle", "velocity"))
        self.cpr = _whole("cpr", cpr, 1)
        if method not in self.METHODS:
            raise ConfigurationError(f"method must be one of {self.METHODS}, got {method!r}",
                                     name="method")
        if clock is not None and not (float(clock) > 0 and math.isfinite(clock)):
            raise ConfigurationError(f"clock must be a positive frequency, got {clock!r}",
                                     name="clock")
        if switch_speed is not None and not float(switch_speed) >= 0:
            raise ConfigurationError(f"switch_speed must be >= 0, got {switch_speed!r}",
                                     name="switch_speed")
        self.method = method
        self.noise = _check_noise(noise)
        self.seed = seed
        self.clock = None if clock is None else float(clock)
        self.switch_speed = None if switch_speed is None else float(switch_speed)
        self.counts_per_rev = 4 * self.cpr
        #: counts per radian, ``4·cpr / (2π)``; count = floor(phi · scale)
        self.scale = self.counts_per_rev / TWO_PI
        #: resolution Δθ [rad]
        self.resolution = TWO_PI / self.counts_per_rev
        self.reset()

    def reset(self) -> None:
        """Home the counter at the next observed point, forget edges and the previous
        sample, and re-create the noise generator from `seed`."""
        self._rng = np.random.default_rng(self.seed) if self.noise > 0 else None
        self._last_t = None      # last fine-trace point seen
        self._last_s = None      # its scaled angle phi·scale
        self._count = 0
        self._prev_count = None  # count and time at the previous measure
        self._prev_time = None
        self._e1 = self._e2 = None  # times of the last two edges (newest first)
        self._d1 = self._d2 = 0     # their directions (+1 / -1)

    def _stamp(self, t):
        if self.clock is None:
            return t
        return math.floor(t * self.clock) / self.clock

    def _push_edge(self, t, direction):
        self._e2, self._d2 = self._e1, self._d1
        self._e1, self._d1 = self._stamp(t), direction

    def observe(self, t: ArrayLike, values: ArrayLike) -> None:
        """Count the edges of the fine-trace points in (t_{k-1}, t_k].

        Noise (if any) is added at each point; edges are where the linear
        interpolation of the scaled angle crosses an integer (the newest two
        are kept for the T-method).  The first point ever seen homes the
        counter (``floor(phi · scale)``).

        Parameters
        ----------
        t : array_like
            Times [s] of the points, increasing.
        values : array_like
            The angle [rad] at those times.
        """
        values = np.asarray(values, dtype=float)
        t = np.asarray(t, dtype=float)
        if values.size == 0:
            return
        if self._rng is not None:
            values = values + self.noise * self._rng.standard_normal(values.size)
        s = values * self.scale
        if self._last_s is None:             # first point: the counter starts here
            self._count = math.floor(s[0])
            self._last_t, self._last_s = float(t[0]), float(s[0])
            t, s = t[1:], s[1:]
            if s.size == 0:
                return
        c = np.floor(s)
        c_prev = np.empty_like(c)
        c_prev[0] = self._count
        c_prev[1:] = c[:-1]
        changed = np.flatnonzero(c != c_prev)
        if changed.size:
            # the newest two edges are all the T-method needs: walk back over
            # the segments that crossed a count boundary until two are found
            found = []
            for i in changed[::-1]:
                if i == 0:
                    ta, sa, ca = self._last_t, self._last_s, self._count
                else:
                    ta, sa, ca = float(t[i - 1]), float(s[i - 1]), int(c[i - 1])
                tb, sb, cb = float(t[i]), float(s[i]), int(c[i])
                slope = (tb - ta) / (sb - sa)
                if cb > ca:     # upward: crosses levels ca+1..cb (newest: cb)
                    levels, direction = range(cb, max(ca, cb - 2), -1), 1
                else:           # downward: crosses levels ca..cb+1 (newest: cb+1)
                    levels, direction = range(cb + 1, min(ca, cb + 2) + 1), -1
                for j in levels:
                    found.append((ta + (j - sa) * slope, direction))
                    if len(found) == 2:
                        break
                if len(found) == 2:
                    break
            for te, direction in reversed(found):   # oldest first
                self._push_edge(te, direction)
            self._count = int(c[-1])
        self._last_t, self._last_s = float(t[-1]), float(s[-1])

    def _velocity_m(self, t):
        if self._prev_time is None or not t > self._prev_time:
            return 0.0
        return (self._count - self._prev_count) * self.resolution / (t - self._prev_time)

    def _velocity_t(self, t, fallback):
        if self._e2 is None or self._d1 != self._d2:
            return 0.0
        interval = max(self._e1 - self._e2, t - self._e1)
        if not interval > 0.0:
            return fallback
        return self._d1 * self.resolution / interval

    def measure(self, t: float) -> dict[str, float]:
        """Counter, quantized angle and velocity estimate at the sampling instant `t`.

        Parameters
        ----------
        t : float
            Sampling instant t_k [s], the last time observed.

        Returns
        -------
        dict of str to float
            ``{"<name>.count": int, "<name>.angle": rad, "<name>.velocity":
            rad/s}`` (see the class docstring).
        """
        count = self._count
        v_m = self._velocity_m(t)
        if self.method == "M":
            v = v_m
        elif self.method == "T":
            v = self._velocity_t(t, v_m)
        else:
            if self.switch_speed is not None:
                threshold = self.switch_speed
            elif self._prev_time is not None and t > self._prev_time:
                threshold = 10.0 * self.resolution / (t - self._prev_time)
            else:
                threshold = math.inf
            v_t = self._velocity_t(t, v_m)
            v = v_t if abs(v_t) < threshold else v_m
        self._prev_count, self._prev_time = count, t
        name = self.name
        return {f"{name}.count": count, f"{name}.angle": count * self.resolution,
                f"{name}.velocity": v}

    def __repr__(self):
        return (f"QuadratureEncoder({self.signal!r}, cpr={self.cpr}, name={self.name!r}, "
                f"method={self.method!r})")


class AbsoluteEncoder(Sensor):
    """Absolute n-bit encoder (lecture notes 2.5.2, Fig. 2.5.4).

    Outputs ``<name>.count``, the integer ``floor(mod(phi, 2π) · 2**bits / 2π)``
    in ``[0, 2**bits)``, and ``<name>.angle = count · 2π / 2**bits`` in
    ``[0, 2π)``, read at the sampling instant (the position within one
    revolution; no counter, no homing).

    Parameters
    ----------
    signal : str
        Angle observed [rad].
    bits : int
        Number of tracks (bits).
    name : str
        Prefix of the outputs.
    noise : float, optional
        Standard deviation [rad] of Gaussian noise on the angle read at each
        sampling instant.
    seed : int or numpy.random.SeedSequence, optional
        Seed of the noise generator (re-created at :meth:`reset`).

    Raises
    ------
    ConfigurationError
        (a ``ValueError``) `bits` is not an integer in [1, 48], a negative or non-finite
        `noise`, or a bad `signal` or `name`.
    """

    def __init__(self, signal: str, bits: int, name: str, noise: float = 0.0,
                 seed: int | np.random.SeedSequence | None = None) -> None:
        super().__init__(signal, name, ("count", "angle"))
        self.bits = _whole("bits", bits, 1, 48)
        self.noise = _check_noise(noise)
        self.seed = seed
        self.counts_per_rev = 2 ** self.bits
        self.scale = self.counts_per_rev / TWO_PI
        self.resolution = TWO_PI / self.counts_per_rev
        self.reset()

    def reset(self) -> None:
        """Forget the last angle and re-create the noise generator from `seed`."""
        self._rng = np.random.default_rng(self.seed) if self.noise > 0 else None
        self._value = None

    def observe(self, t: ArrayLike, values: ArrayLike) -> None:
        """Keep the last angle of the fine-trace points (the one at t_k).

        Parameters
        ----------
        t : array_like
            Times [s] of the points (unused: the last point is at t_k).
        values : array_like
            The angle [rad] at those times.
        """
        if len(values):
            self._value = float(values[-1])

    def measure(self, t: float) -> dict[str, float]:
        """Count and angle at the sampling instant `t`, noise added if any.

        Parameters
        ----------
        t : float
            Sampling instant t_k [s], the last time observed.

        Returns
        -------
        dict of str to float
            ``{"<name>.count": int in [0, 2**bits), "<name>.angle": rad in
            [0, 2π)}``.
        """
        phi = self._value
        if self._rng is not None:
            phi += self.noise * self._rng.standard_normal()
        count = math.floor(phi * self.scale) % self.counts_per_rev
        return {f"{self.name}.count": count, f"{self.name}.angle": count * self.resolution}

    def __repr__(self):
        return f"AbsoluteEncoder({self.signal!r}, bits={self.bits}, name={self.name!r})"

"""Frequency responses of a sampled loop measured by co-simulation."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import AnalysisError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["sine_fit", "FrequencyResponse", "measure_frequency_response"]


def sine_fit(t: ArrayLike, y: ArrayLike, frequency: float) -> tuple[complex, float]:
    """Least-squares fit ``y ~ c + Re(X exp(j 2 pi f t))`` of a sine with an offset.

    Parameters
    ----------
    t : array_like
        Sample times [s].
    y : array_like
        Samples (same length as `t`), in any unit.
    frequency : float
        Frequency f [Hz] of the fitted sine.

    Returns
    -------
    X : complex
        Complex amplitude: ``|X|`` is the amplitude (unit of `y`),
        ``angle(X)`` the phase [rad] of a cosine.
    residual : float
        Root-mean-square residual of the fit (unit of `y`).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    w = 2 * np.pi * float(frequency)
    M = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(M, y, rcond=None)
    resid = y - M @ coef
    return complex(coef[0], coef[1]), float(np.sqrt(np.mean(resid ** 2)))


@dataclass
class FrequencyResponse:
    """Measured frequency responses at ``frequency`` [Hz] (magnitudes absolute, phases deg).

    ``closed_loop``: reference -> measured output; ``loop_gain``: ``-c/u``
    with c the controller's command and u the command plus the injection.
    Complex values in ``*_complex``; ``residual``: worst relative rms residual
    of the sine fits per frequency.  Entries not measured (see `mode` of
    :func:`measure_frequency_response`) are NaN.

    Attributes
    ----------
    frequency : numpy.ndarray
        Frequencies [Hz].
    closed_loop_mag : numpy.ndarray
        ``|T|`` of the closed loop, reference -> measured output (absolute).
    closed_loop_phase : numpy.ndarray
        Phase of T [deg], unwrapped over the frequencies.
    loop_gain_mag : numpy.ndarray
        ``|L|`` of the loop gain ``-c/u`` (absolute).
    loop_gain_phase : numpy.ndarray
        Phase of L [deg], unwrapped over the frequencies.
    closed_loop_complex : numpy.ndarray
        T as complex numbers.
    loop_gain_complex : numpy.ndarray
        L as complex numbers.
    residual : numpy.ndarray
        Worst rms residual of the sine fits relative to the fitted amplitude,
        per frequency.
    """

    frequency: np.ndarray
    closed_loop_mag: np.ndarray
    closed_loop_phase: np.ndarray
    loop_gain_mag: np.ndarray
    loop_gain_phase: np.ndarray
    closed_loop_complex: np.ndarray
    loop_gain_complex: np.ndarray
    residual: np.ndarray


class _Excited:
    """Wraps a controller: a sinusoidal reference offset and/or an additive
    injection at the command; records what it computed."""

    def __init__(self, controller, command, set_reference, frequency, ref_amp, inj_amp):
        self.inner = controller
        self.sample_period = controller.sample_period
        self.command = command
        self.set_reference = set_reference
        self.w = 2 * np.pi * frequency
        self.ref_amp = ref_amp
        self.inj_amp = inj_amp
        self.log = []

    def reset(self):
        if hasattr(self.inner, "reset"):
            self.inner.reset()
        self.log = []

    def __call__(self, t, y):
        r = self.ref_amp * math.sin(self.w * t)
        if self.ref_amp:
            self.set_reference(self.inner, r)
        out = dict(self.inner(t, y))
        c = float(out[self.command])
        d = self.inj_amp * math.sin(self.w * t)
        out[self.command] = c + d
        self.log.append((t, r, c, c + d))
        return out


def _default_set_reference(controller, value):
    for attr in ("setpoint", "reference"):
        if hasattr(controller, attr):
            setattr(controller, attr, value)
            return
    raise AnalysisError(f"measure_frequency_response: cannot set the reference of "
                        f"{controller!r}; pass set_reference=")


def measure_frequency_response(fmu: str | os.PathLike[str], controller: Any,
                               frequencies: ArrayLike, *, measured: str, command: str,
                               mode: str = "both", reference_amplitude: float = 0.01,
                               injection_amplitude: float = 0.1, settle_time: float = 0.1,
                               periods: int = 4, min_samples: int = 200, delay: float = 0.0,
                               start_values: Mapping[str, Any] | None = None,
                               sensors: Sequence[Any] = (),
                               set_reference: Callable[[Any, float], None] | None = None,
                               output_interval: float | None = None) -> FrequencyResponse:
    """Frequency response of a sampled loop measured by co-simulation.

    For every frequency f one co-simulation runs (:func:`servolab.cosimulate`):
    the reference is ``reference_amplitude * sin(2 pi f t_k)`` (closed loop)
    and/or ``injection_amplitude * sin(2 pi f t_k)`` is added to the command
    (loop gain).  After `settle_time` (or two periods, the larger), sines are
    fitted by least squares over a whole number of periods (at least `periods`
    and `min_samples` samples).  The fits are made on the samples, so the
    result is comparable with the discrete prediction at ``z = exp(j w Ts)``.

    Parameters
    ----------
    fmu : str or pathlib.Path
        FMI 2.0 Co-Simulation FMU of the plant.
    controller : object
        Controller as for :func:`servolab.cosimulate` (``sample_period`` [s],
        ``controller(t, y) -> {input: value}``, optional ``reset()``); it is
        reset after every frequency.
    frequencies : array_like
        Frequencies f [Hz], each in ``(0, 1/(2 Ts))``.
    measured : str
        Name (in ``result.samples``) of the fed-back measurement.
    command : str
        FMU input the controller drives.
    mode : {"both", "closed_loop", "loop_gain"}, default "both"
        "both": two separate runs per frequency (reference only, injection only).
    reference_amplitude : float, default 0.01
        Amplitude of the sinusoidal reference (unit of `measured`, e.g. rad).
    injection_amplitude : float, default 0.1
        Amplitude of the sine added to the command (unit of `command`, e.g. V).
    settle_time : float, default 0.1
        Time [s] discarded before fitting (at least two periods are).
    periods : int, default 4
        Minimum number of whole periods fitted.
    min_samples : int, default 200
        Minimum number of samples fitted (more periods are used if needed).
    delay : float, default 0.0
        Computation delay [s] of the runs (see :func:`servolab.cosimulate`).
    start_values : dict, optional
        Start values of parameters, inputs or states set before
        initialization of every run.
    sensors : sequence of Sensor, default ()
        Sensors of the runs (see :mod:`servolab.sensors`).
    set_reference : callable(controller, value), optional
        How to set the reference; default sets ``controller.setpoint``
        (restored after each run).
    output_interval : float, optional
        Fine trace spacing [s] of the runs; default the sample period (only the
        samples are used).

    Returns
    -------
    FrequencyResponse
        Closed loop and/or loop gain at `frequencies`; what `mode` does not
        measure is NaN.

    Raises
    ------
    AnalysisError
        Unknown `mode`, a frequency outside ``(0, Nyquist)``, or a controller
        whose reference cannot be set (no ``setpoint`` or ``reference`` and no
        `set_reference`).
    ConfigurationError, CosimulationError
        From :func:`servolab.cosimulate` when a run cannot start or fails.
    """
    from ..sim import cosim

    f_list = np.asarray(frequencies, dtype=float).ravel()
    if mode not in ("both", "closed_loop", "loop_gain"):
        raise AnalysisError(f"measure_frequency_response: unknown mode {mode!r}")
    Ts = float(controller.sample_period)
    setref = set_reference or _default_set_reference
    nan = complex(math.nan, math.nan)
    T_c = np.full(f_list.size, nan)
    L_c = np.full(f_list.size, nan)
    resid = np.zeros(f_list.size)
    for i, f in enumerate(f_list):
        if not (0 < f < 0.5 / Ts):
            raise AnalysisError(f"measure_frequency_response: frequency {f} Hz outside "
                                f"(0, Nyquist = {0.5 / Ts} Hz)")
        period = 1.0 / f
        n_per = max(int(periods), int(math.ceil(min_samples * Ts / period)))
        t0 = max(settle_time, 2 * period)
        stop = t0 + n_per * period
        runs = []
        if mode in ("both", "closed_loop"):
            runs.append(("T", reference_amplitude, 0.0))
        if mode in ("both", "loop_gain"):
            runs.append(("L", 0.0, injection_amplitude))
        for kind, ra, ia in runs:
            exc = _Excited(controller, command, setref, f, ra, ia)
            saved = getattr(controller, "setpoint", None)
            try:
                res = cosim.cosimulate(fmu, exc, stop_time=stop + 0.5 * Ts,
                                       start_values=start_values, sensors=sensors, delay=delay,
                                       output_interval=output_interval or Ts)
            finally:
                if ra and hasattr(controller, "setpoint"):
                    controller.setpoint = saved
            s = res.samples
            ts = np.asarray(s["time"], dtype=float)
            sel = (ts >= t0 - 1e-12) & (ts < stop - 1e-9 * Ts)
            if kind == "T":
                X, rx = sine_fit(ts[sel], np.asarray(s[measured], float)[sel], f)
                T_c[i] = X / complex(0.0, -ra)     # sin(wt) = Re(-j e^{jwt})
                resid[i] = max(resid[i], rx / max(abs(X), 1e-300))
            else:
                log = np.array(exc.log)
                lt = log[:, 0]
                lsel = (lt >= t0 - 1e-12) & (lt < stop - 1e-9 * Ts)
                Xc, rc = sine_fit(lt[lsel], log[lsel, 2], f)
                Xu, ru = sine_fit(lt[lsel], log[lsel, 3], f)
                L_c[i] = -Xc / Xu
                resid[i] = max(resid[i], rc / max(abs(Xc), 1e-300), ru / max(abs(Xu), 1e-300))
        if hasattr(controller, "reset"):
            controller.reset()
    def mp(H):
        ph = np.angle(H)
        ok = np.isfinite(ph)
        if ok.any():
            ph[ok] = np.unwrap(ph[ok])
        return np.abs(H), np.degrees(ph)
    Tm, Tp = mp(T_c)
    Lm, Lp = mp(L_c)
    return FrequencyResponse(f_list, Tm, Tp, Lm, Lp, T_c, L_c, resid)

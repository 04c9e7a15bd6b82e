"""Co-simulation master: a sampled digital controller driving a Co-Simulation FMU.

Timing semantics (what :func:`cosimulate` guarantees)
-----------------------------------------------------
With ``Ts = controller.sample_period`` and computation delay ``d``
(``0 <= d <= Ts``):

* Sampling instants are ``t_k = k·Ts``, k = 0, 1, …, N with ``t_N <=
  stop_time``, each computed as the product ``k * Ts`` (no accumulation).
* At t_k the master reads the FMU outputs, lets every sensor observe the
  fine trace since t_{k-1} and measure, then calls ``controller(t_k, y)``.
  Measurements are taken *before* any input change at t_k (they see the
  inputs in effect just before t_k; this only matters for outputs with
  direct feedthrough).
* The command returned at t_k is applied at ``t_k + d`` and held (zero-order
  hold) until the next command is applied at ``t_{k+1} + d``.  ``d = 0``:
  applied at t_k, before the step from t_k.  ``d = Ts``: applied at
  t_{k+1}, after the measurement there and before the controller is called
  there.  Inputs the controller does not return keep their value.  Until
  the first command takes effect the inputs keep their start values.
* The FMU is stepped with ``fmi2DoStep`` exactly to every sampling instant,
  every apply instant ``t_k + d`` (so ``0 < d < Ts`` splits each period into
  two steps) and every multiple of ``output_interval``; it never integrates
  across an instant where an input changes.  Grid points closer than
  ``1e-9·Ts`` to a sampling or apply instant are merged into it.
"""

import contextlib
import math
from pathlib import Path

import numpy as np

from ..errors import ConfigurationError, ControllerError, CosimulationError, ToolchainError
from .plant import Plant

try:
    from . import _loop
except ImportError as _missing:     # a checkout used without `pip install` (which builds it)
    _loop = None
    _LOOP_MISSING = str(_missing)

__all__ = ["cosimulate", "CosimResult", "MAX_TRACE_POINTS"]

_MERGE_REL = 1e-9         # grid points closer than this × Ts are merged

#: Most trace points (sampling, apply and output instants) a run may have;
#: :func:`cosimulate` refuses larger runs before it starts.
MAX_TRACE_POINTS = 10_000_000

class CosimResult:
    """Result of :func:`cosimulate`.

    Parameters
    ----------
    samples, trace : numpy.ndarray
        The structured arrays described under Attributes.
    sample_period, delay, output_interval, stop_time : float
        The run's settings [s].
    measured, commands : sequence of str
        Names of the measured and command columns of `samples`.
    log : sequence of str
        The FMU's log messages.

    Attributes
    ----------
    samples : numpy.ndarray
        Structured array, one row per sampling instant: ``time``, every
        measured name (FMU outputs, then sensor outputs), then every FMU
        input (Real, then Integer and Boolean ones as whole numbers) with the
        value *commanded* at that instant (held commands and
        start values for inputs the controller did not return; with a delay
        it takes effect ``delay`` later).
    trace : numpy.ndarray
        Structured array of the plant outputs (``time`` first, then the FMU
        outputs and any other sensor signals) at every multiple of
        ``output_interval`` and every sampling and apply instant, values at
        the end of the step arriving there (before an input change there).
    sample_period, delay, output_interval, stop_time : float
        The run's settings.
    measured, commands : tuple of str
        Names of the measured and command columns of ``samples``.
    log : list of str
        Messages the FMU logged (warnings, or debug output).
    """

    def __init__(self, samples, trace, sample_period, delay, output_interval, stop_time,
                 measured, commands, log=()):
        self.samples = samples
        self.trace = trace
        self.sample_period = sample_period
        self.delay = delay
        self.output_interval = output_interval
        self.stop_time = stop_time
        self.measured = tuple(measured)
        self.commands = tuple(commands)
        self.log = list(log)

    def to_csv(self, directory, prefix=""):
        """Write ``samples.csv`` and ``trace.csv`` to `directory`.

        The files are in the FMI cross-check CSV format that
        :func:`fmpy.util.read_csv` reads back (quoted header, ``%.17g``
        values, so every float round-trips exactly).

        Parameters
        ----------
        directory : str or pathlib.Path
            Created if missing.
        prefix : str, optional
            Prepended to the file names.

        Returns
        -------
        tuple of pathlib.Path
            The samples and trace files.

        Raises
        ------
        ConfigurationError
            If `directory` (or a parent) is a file or cannot be created.
        """
        directory = Path(directory)
        if directory.exists() and not directory.is_dir():
            raise ConfigurationError(f"to_csv: {directory} is a file, not a directory",
                                     name="directory")
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigurationError(f"to_csv: cannot create the directory {directory} "
                                     f"({exc.strerror or exc})", name="directory") from None
        paths = []
        for what, arr in (("samples", self.samples), ("trace", self.trace)):
            path = directory / f"{prefix}{what}.csv"
            _write_csv(path, arr)
            paths.append(path)
        return tuple(paths)

    def __repr__(self):
        return (f"<CosimResult {len(self.samples)} samples, {len(self.trace)} trace points, "
                f"Ts={self.sample_period:g} s, delay={self.delay:g} s>")


def _write_csv(path, arr):
    header = ",".join(f'"{n}"' for n in arr.dtype.names)
    data = np.column_stack([arr[n].astype(float) for n in arr.dtype.names])
    with open(path, "w", newline="\n") as f:
        f.write(header + "\n")
        np.savetxt(f, data, fmt="%.17g", delimiter=",")


def _positive(name, value, allow_zero=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a number, got {value!r}", name=name) from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ConfigurationError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0,"
                                 f" got {value!r}", name=name)
    return v


def _time_grid(n_samples, Ts, delay, stop, h):
    """Sorted step end-points with flags: (times, is_sample, is_apply).

    Sampling instants k*Ts (k < n_samples), apply instants k*Ts + delay (for
    0 < delay < Ts), output points j*h, and `stop`; points within
    1e-9*Ts of a sampling/apply instant are merged into it.
    """
    k = np.arange(n_samples, dtype=float)
    samples = k * Ts
    events = [samples]
    if 0.0 < delay < Ts:
        apply = samples + delay
        events.append(apply[apply < stop + _MERGE_REL * Ts])
    ev = np.sort(np.concatenate(events))
    m = int(math.floor(stop / h * (1 + 1e-12) + 1e-9))
    extra = np.concatenate([np.arange(m + 1, dtype=float) * h, [stop]])
    extra = extra[extra <= stop]
    tol = _MERGE_REL * Ts
    idx = np.searchsorted(ev, extra)
    near = np.zeros(extra.shape, bool)
    lo = np.clip(idx - 1, 0, len(ev) - 1)
    hi = np.clip(idx, 0, len(ev) - 1)
    near |= np.abs(extra - ev[lo]) <= tol
    near |= np.abs(extra - ev[hi]) <= tol
    extra = np.unique(extra[~near])
    # drop output points closer than tol to each other (j*h vs stop)
    if extra.size > 1:
        keep = np.concatenate([[True], np.diff(extra) > tol])
        extra = extra[keep]
    times = np.concatenate([ev, extra])
    kind = np.concatenate([np.ones(len(ev), np.int8), np.zeros(len(extra), np.int8)])
    order = np.argsort(times, kind="stable")
    times, kind = times[order], kind[order]
    is_sample = np.zeros(len(times), bool)
    is_sample[np.searchsorted(times, samples)] = True
    is_apply = np.zeros(len(times), bool)
    if delay == Ts:
        is_apply[is_sample] = True
        is_apply[0] = False
    elif delay > 0:
        is_apply[(kind == 1) & ~is_sample] = True
    return times, is_sample, is_apply




class _Settings:
    """The checked run settings (times in s)."""

    def __init__(self, controller, stop_time, delay, output_interval, tolerance):
        try:
            Ts = controller.sample_period
        except AttributeError:
            raise ConfigurationError("the controller has no sample_period",
                                     name="sample_period") from None
        if not callable(controller):
            raise ConfigurationError(f"the controller {controller!r} is not callable",
                                     name="controller")
        self.sample_period = Ts = _positive("sample_period", Ts)
        self.stop_time = _positive("stop_time", stop_time)
        try:
            delay = float(delay)
        except (TypeError, ValueError):
            raise ConfigurationError(f"delay must be a number, got {delay!r}",
                                     name="delay") from None
        if Ts < delay <= Ts * (1 + 1e-12):
            delay = Ts
        if not 0.0 <= delay <= Ts:
            raise ConfigurationError(f"delay {delay:g} s is outside [0, sample_period] = "
                                     f"[0, {Ts:g}] s", name="delay")
        self.delay = delay
        self.output_interval = (Ts / 10 if output_interval is None
                                else _positive("output_interval", output_interval))
        self.tolerance = None if tolerance is None else _positive("tolerance", tolerance)
        self._check_size()
        self.n_samples = int(math.floor(self.stop_time / Ts * (1 + 1e-12) + 1e-9)) + 1
        self.stop_time = max(self.stop_time, (self.n_samples - 1) * Ts)


    def _check_size(self):
        """Refuse runs with more than MAX_TRACE_POINTS trace points (an upper estimate)."""
        Ts, stop, h = self.sample_period, self.stop_time, self.output_interval
        per_sample = 2 if 0.0 < self.delay < Ts else 1
        instants = per_sample * (stop / Ts + 1)
        if not instants <= MAX_TRACE_POINTS:
            raise ConfigurationError(
                f"sample_period {Ts:g} s gives {instants:.3g} sampling and apply instants up to "
                f"stop_time {stop:g} s; at most MAX_TRACE_POINTS = {MAX_TRACE_POINTS} are allowed",
                name="sample_period")
        points = instants + stop / h + 2
        if not points <= MAX_TRACE_POINTS:
            raise ConfigurationError(
                f"output_interval {h:g} s gives {points:.3g} trace points up to stop_time "
                f"{stop:g} s; at most MAX_TRACE_POINTS = {MAX_TRACE_POINTS} are allowed",
                name="output_interval")


class _Layout:
    """Which variables a run reads (trace), measures (samples) and commands (inputs)."""

    def __init__(self, plant, sensors):
        self.outputs = plant.names("output", "Real")
        # Real inputs first, then Integer and Boolean ones (commanded as whole numbers)
        self.input_types = {n: kind for kind in ("Real", "Integer", "Boolean")
                            for n in plant.names("input", kind)}
        self.inputs = list(self.input_types)
        self.trace_names = list(self.outputs)
        for s in sensors:
            for attr in ("signal", "outputs", "observe", "measure"):
                if not hasattr(s, attr):
                    raise ConfigurationError(f"sensor {s!r} has no {attr!r}", name=str(attr))
            var = plant.variables.get(s.signal)
            if var is None or var.type != "Real":
                raise ConfigurationError(f"sensor {s!r} observes {s.signal!r}, which is not a "
                                         f"Real variable of {plant.model_name}", name=s.signal)
            if s.signal not in self.trace_names:
                self.trace_names.append(s.signal)
        self.measured = self.outputs + [n for s in sensors for n in s.outputs]
        seen = set()
        for n in self.measured + self.inputs:
            if n in seen or n == "time":
                raise ConfigurationError(f"name {n!r} appears twice among the FMU outputs, "
                                         f"sensor outputs and inputs", name=n)
            seen.add(n)
        self.sensor_columns = [1 + self.trace_names.index(s.signal) for s in sensors]


class _Commands:
    """The commanded input values (FMPy's ``Input``): checked, held, applied to the plant.

    ``values`` holds the latest command per input (start values until the
    controller returns one), Real inputs first: the first ``n_real`` (those of
    ``real_vector``); ``index`` maps an input name to its position there, and
    ``has_whole`` tells whether there are Integer or Boolean inputs.
    """

    def __init__(self, plant, layout, model_name):
        self._plant = plant
        self._types = layout.input_types
        self.index = {n: i for i, n in enumerate(layout.inputs)}
        self._model_name = model_name
        self._names = layout.inputs
        real = [n for n in layout.inputs if self._types[n] == "Real"]
        self._whole = [(i, n) for i, n in enumerate(layout.inputs) if self._types[n] != "Real"]
        self._whole_names = {n for _, n in self._whole}
        self.real_vector = plant.real_vector(real)
        self.values = np.concatenate([self.real_vector.read(),
                                      [plant.get_value(n) for _, n in self._whole]]).astype(float)
        self._real_values = self.values[:len(real)]
        self.n_real, self.has_whole = len(real), bool(self._whole)

    def update(self, t, command, controller):
        """Take the controller's `command` at `t` into :attr:`values`; False if it is None."""
        if command is None:
            return False
        try:
            items = command.items()
        except AttributeError:
            raise ControllerError(f"the controller returned {command!r} at t = {t:.9g} s;"
                                  f" expected a dict {{input_name: value}}",
                                  time=t, name=type(controller).__name__) from None
        # one loop without calls per item: it runs for every input at every sample
        index, values, whole = self.index, self.values, self._whole_names
        for name, value in items:
            i = index.get(name)
            if i is None:
                raise self._unknown(t, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ControllerError(f"the controller returned {value!r} for input {name!r} "
                                      f"at t = {t:.9g} s (not a number)", time=t,
                                      name=name) from None
            if not math.isfinite(value) or name in whole:
                self._check(t, name, value)
            values[i] = value
        return True

    def _unknown(self, t, name):
        return ControllerError(f"the controller returned unknown input {name!r} at "
                               f"t = {t:.9g} s (inputs of {self._model_name}: "
                               f"{', '.join(self._names) or 'none'})", time=t, name=name)

    def _check(self, t, name, value):
        """Raise the ControllerError of a non-finite `value`, or one that does not fit
        the type of an Integer or Boolean input."""
        if not math.isfinite(value):
            raise ControllerError(f"the controller returned {value} for input {name!r} at "
                                  f"t = {t:.9g} s", time=t, name=name)
        try:
            self._plant.typed(name, value)
        except ConfigurationError as exc:
            raise ControllerError(f"the controller returned {value} for the "
                                  f"{self._types[name]} input {name!r} at t = {t:.9g} s: "
                                  f"{exc}", time=t, name=name) from None

    def apply(self):
        """The held values become the FMU's inputs."""
        self.real_vector.write(self._real_values)
        self.apply_whole()

    def apply_whole(self):
        """The held values of the Integer and Boolean inputs become the FMU's."""
        for i, name in self._whole:
            self._plant.set(name, self.values[i])


class _Recorder:
    """The samples (one row per t_k) and the fine trace (FMPy's ``Recorder``).

    The loop fills :attr:`trace` row by row, the sensor outputs (:meth:`sense`) and
    :attr:`commanded` of the samples at each t_k; the FMU outputs of the samples, the
    trace rows of the sampling instants, are copied once in :meth:`result`.
    """

    def __init__(self, layout, times, is_sample, settings):
        self._layout = layout
        self.trace = np.empty((len(times), len(layout.trace_names) + 1))
        self.trace[:, 0] = times
        self.samples = np.empty((settings.n_samples,
                                 1 + len(layout.measured) + len(layout.inputs)))
        self.samples[:, 0] = np.arange(settings.n_samples) * settings.sample_period
        self.commanded = self.samples[:, 1 + len(layout.measured):]
        self._is_sample = is_sample
        self._n_out = len(layout.outputs)
        self._last_sample_point = 0

    def sense(self, k, p, t, sensors, y):
        """Let the sensors observe the trace up to point p (sampling instant t_k) and put
        their outputs into `y` and row k of the samples."""
        row = self.samples[k]
        first = self._last_sample_point + (k > 0)
        j = 1 + self._n_out
        for s, col in zip(sensors, self._layout.sensor_columns):
            s.observe(self.trace[first:p + 1, 0], self.trace[first:p + 1, col])
            measurement = s.measure(t)
            for name in s.outputs:
                y[name] = row[j] = measurement[name]
                j += 1
        self._last_sample_point = p

    def result(self, settings, log):
        layout = self._layout
        self.samples[:, 1:1 + self._n_out] = self.trace[self._is_sample, 1:1 + self._n_out]
        s_dtype = np.dtype([(n, np.float64) for n in ["time"] + layout.measured + layout.inputs])
        t_dtype = np.dtype([(n, np.float64) for n in ["time"] + layout.trace_names])
        return CosimResult(self.samples.view(s_dtype).reshape(-1),
                           self.trace.view(t_dtype).reshape(-1),
                           settings.sample_period, settings.delay, settings.output_interval,
                           settings.stop_time, layout.measured, layout.inputs, log=list(log))


def _controller_error(controller, t, exc):
    return ControllerError(f"the controller {type(controller).__name__} raised "
                           f"{type(exc).__name__} at t = {t:.9g} s: {exc}",
                           time=t, name=type(controller).__name__)


def _plant_for(fmu):
    """A context giving the Plant to run on: a new instance of the file `fmu`
    (freed afterwards), or `fmu` itself if it is a :class:`Plant` (reset if it
    was initialized, its log cleared, left open for the next run)."""
    if not isinstance(fmu, Plant):
        return Plant(fmu)
    if fmu.interface != "CoSimulation":
        raise ConfigurationError(f"cosimulate needs a Co-Simulation instance, got a "
                                 f"{fmu.interface} Plant of {fmu.model_name}", name="fmu")
    if fmu.initialized:
        fmu.reset()
    fmu.log.clear()
    return contextlib.nullcontext(fmu)


def cosimulate(fmu, controller, stop_time=0.5, start_values=None, sensors=(), delay=0.0,
               output_interval=None, *, tolerance=None):
    """Run a sampled digital controller against a Co-Simulation FMU.

    See the module docstring for the exact timing semantics.

    Parameters
    ----------
    fmu : str, pathlib.Path, Plant or System
        FMI 2.0 Co-Simulation FMU (or its extracted directory); or a
        Co-Simulation :class:`Plant` to reuse (a sweep worker's instance): it
        is reset first if it was initialized and stays open afterwards; the
        results are the same as with a new instance.  A
        :class:`~servolab.sim.system.System` is run by
        :func:`~servolab.sim.system.cosimulate_system` with its default coupling
        (Jacobi, ZOH, macro step = sample period).
    controller : object
        Has ``sample_period`` [s] and is callable as ``controller(t, y) ->
        {input_name: value}``; ``y`` maps every FMU output and every sensor
        output to its value at t.  An optional ``reset()`` is called first.
    stop_time : float
        End of the run [s].
    start_values : dict, optional
        Start values of parameters, inputs or states, set before
        initialization (``{"R": 1.2, "u": 3.0}``).
    sensors : sequence of Sensor
        See :mod:`servolab.sensors` for the protocol.
    delay : float
        Computation delay [s], ``0 <= delay <= controller.sample_period``.
    output_interval : float, optional
        Spacing of the fine plant trace; default ``sample_period / 10``.
    tolerance : float, optional
        Relative tolerance of the FMU's integrator (``fmi2SetupExperiment``);
        default: the FMU's own.

    Returns
    -------
    CosimResult

    Raises
    ------
    ConfigurationError
        Bad argument: sample period, delay outside ``[0, Ts]``, unknown or
        non-settable start-value name, unknown sensor signal, name clash; or
        a run of more than :data:`MAX_TRACE_POINTS` trace points (a sample
        period or output interval too small for `stop_time`), refused
        before it starts.
    ControllerError
        The controller raised (chained), or returned an unknown input name
        or a non-finite value; the message names the time and the name.
    FMUError
        An FMI call failed; the message names the time and the function and
        includes the FMU's log messages.

    Examples
    --------
    >>> from servolab.control import PD
    >>> pd = PD(20.0, 0.4, 1e-3, setpoint=1.0, measurement="phi_l", command="u",
    ...         u_min=-12, u_max=12)
    >>> res = cosimulate("fmus/VoltageDrive.fmu", pd, stop_time=0.5)  # doctest: +SKIP
    >>> res.samples["phi_l"][-1]  # doctest: +SKIP
    """
    from .system import System, cosimulate_system  # system.py builds on this module

    if isinstance(fmu, System):
        return cosimulate_system(fmu, controller, stop_time, start_values, sensors, delay,
                                 output_interval, tolerance=tolerance)
    settings = _Settings(controller, stop_time, delay, output_interval, tolerance)
    sensors = list(sensors)
    with _plant_for(fmu) as plant:
        return _run(plant, controller, settings, sensors, start_values)


def _raise_controller_error(controller, t, exc):
    raise _controller_error(controller, t, exc) from exc


def _ports(plant, trace, commands, rows):
    """How the C loop reaches `plant`: the FMI functions of a Co-Simulation :class:`Plant`
    (with the Python fallbacks unused), or the Python methods of anything else."""
    def read_row(p):
        rows[p] = trace.read()

    if isinstance(plant, Plant):
        return (plant._raw_ports(trace, commands.real_vector), plant.step_to, read_row,
                commands.apply, commands.apply_whole if commands.has_whole else None,
                plant._fail_call)
    return None, plant.step_to, read_row, commands.apply, None, None


def _run(plant, controller, settings, sensors, start_values):
    """The master loop of :func:`cosimulate` on an open `plant` (a :class:`Plant`, or
    anything with its interface: the system of :mod:`servolab.sim.system`).

    The loop over the trace points is C (``_loop.c``): per point a step and a read, per
    sampling instant the measurements, the sensors, the controller and its command, in the
    order the module docstring gives."""
    if _loop is None:
        raise ToolchainError(f"the co-simulation loop (servolab/sim/_loop.c) is not built "
                             f"({_LOOP_MISSING}): install servolab with pip (`python3 -m pip "
                             f"install -e .` in a checkout), which compiles it")
    times, is_sample, is_apply = _time_grid(settings.n_samples, settings.sample_period,
                                            settings.delay, settings.stop_time,
                                            settings.output_interval)
    layout = _Layout(plant, sensors)
    for part in (controller, *sensors):
        if hasattr(part, "reset"):
            part.reset()
    plant.initialize(start_values, tolerance=settings.tolerance)
    trace = plant.real_vector(layout.trace_names)
    commands = _Commands(plant, layout, plant.model_name)
    recorder = _Recorder(layout, times, is_sample, settings)
    rows, commanded, values = recorder.trace[:, 1:], recorder.commanded, commands.values
    rows[0] = trace.read()
    flags = (is_sample.astype(np.uint8) | (is_apply.astype(np.uint8) << 1))
    sense = (None if not sensors else
             lambda k, p, t, y: recorder.sense(k, p, t, sensors, y))
    k = _loop.run(times.ctypes.data, flags.ctypes.data, len(times),
                  recorder.trace.ctypes.data, recorder.trace.strides[0],
                  commanded.ctypes.data, commanded.strides[0], values.ctypes.data, len(values),
                  tuple(layout.outputs), *_ports(plant, trace, commands, rows),
                  controller, commands.update, commands.index, commands.n_real, sense,
                  lambda t, exc: _raise_controller_error(controller, t, exc),
                  settings.delay == 0.0, plant)
    if k != settings.n_samples:  # pragma: no cover - grid construction guarantees it
        raise CosimulationError(f"internal error: {k} of {settings.n_samples} sampling "
                                f"instants run", time=float(times[-1]))
    return recorder.result(settings, plant.log)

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

import atexit
import ctypes
import math
import os
import shutil
import tempfile
from collections import deque
from pathlib import Path

import numpy as np

from .errors import ConfigurationError, ControllerError, CosimulationError, FMUError

__all__ = ["cosimulate", "CosimResult"]

_LOG_LINES = 200          # FMU log messages kept for error reports
_MERGE_REL = 1e-9         # grid points closer than this × Ts are merged

# extracted FMUs and model descriptions, keyed by (path, mtime, size)
_CACHE = {}
_TMP_DIRS = []


@atexit.register
def _cleanup():
    for d in _TMP_DIRS:
        shutil.rmtree(d, ignore_errors=True)


def _prepare(fmu):
    """(model description, unzip directory) of `fmu` (a .fmu file or an extracted directory)."""
    import fmpy

    path = Path(fmu)
    if not path.exists():
        raise ConfigurationError(f"FMU {str(path)!r} not found", name=str(path))
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _CACHE:
        try:
            md = fmpy.read_model_description(str(path))
        except Exception as exc:
            raise ConfigurationError(f"cannot read the model description of {str(path)!r}: "
                                     f"{exc}", name=str(path)) from exc
        if md.coSimulation is None:
            raise ConfigurationError(f"{str(path)!r} has no Co-Simulation interface",
                                     name=str(path))
        if path.is_dir():
            unzip = str(path)
        else:
            unzip = tempfile.mkdtemp(prefix="servolab_fmu_")
            _TMP_DIRS.append(unzip)
            fmpy.extract(str(path), unzip)
        _CACHE[key] = (md, unzip)
    return _CACHE[key]


class CosimResult:
    """Result of :func:`cosimulate`.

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
        """
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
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


class _Logger:
    """fmi2 callbacks whose logger collects the FMU's messages."""

    def __init__(self):
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy import calloc, free

        self.messages = deque(maxlen=_LOG_LINES)
        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(self.callbacks))   # formats printf-style messages
        except Exception:  # pragma: no cover - proxy not available on this platform
            pass

    _LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")

    def _log(self, env, instance, status, category, message):
        label = self._LABELS[status] if 0 <= status < len(self._LABELS) else str(status)
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        self.messages.append(f"[{label}] {cat}: {text}" if cat else f"[{label}] {text}")


def _fmu_error(exc, t, logger, what):
    from fmpy.fmi1 import FMICallException

    log = list(logger.messages)
    if isinstance(exc, FMICallException):
        function, status = exc.function, exc.status
        label = (_Logger._LABELS[status] if 0 <= status < len(_Logger._LABELS)
                 else str(status)).lower()
        head = f"{function} failed with status {status} ({label}) at t = {t:.9g} s{what}"
    else:
        function, status = None, None
        head = f"FMU call failed at t = {t:.9g} s{what}: {exc}"
    body = ("; FMU log:\n  " + "\n  ".join(log)) if log else " (the FMU logged nothing)"
    return FMUError(head + body, time=t, function=function, status=status, log=log)


def cosimulate(fmu, controller, stop_time=0.5, start_values=None, sensors=(), delay=0.0,
               output_interval=None, *, tolerance=None):
    """Run a sampled digital controller against a Co-Simulation FMU.

    See the module docstring for the exact timing semantics.

    Parameters
    ----------
    fmu : str or pathlib.Path
        FMI 2.0 Co-Simulation FMU (or its extracted directory).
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
        non-settable start-value name, unknown sensor signal, name clash.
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
    from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

    # ---- arguments -----------------------------------------------------------
    try:
        Ts = controller.sample_period
    except AttributeError:
        raise ConfigurationError("the controller has no sample_period",
                                 name="sample_period") from None
    if not callable(controller):
        raise ConfigurationError(f"the controller {controller!r} is not callable",
                                 name="controller")
    Ts = _positive("sample_period", Ts)
    stop = _positive("stop_time", stop_time)
    try:
        delay = float(delay)
    except (TypeError, ValueError):
        raise ConfigurationError(f"delay must be a number, got {delay!r}", name="delay") from None
    if Ts < delay <= Ts * (1 + 1e-12):
        delay = Ts
    if not 0.0 <= delay <= Ts:
        raise ConfigurationError(f"delay {delay:g} s is outside [0, sample_period] = "
                                 f"[0, {Ts:g}] s", name="delay")
    h = Ts / 10 if output_interval is None else _positive("output_interval", output_interval)
    if tolerance is not None:
        tolerance = _positive("tolerance", tolerance)
    sensors = list(sensors)

    md, unzip = _prepare(fmu)
    variables = {v.name: v for v in md.modelVariables}
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    # Real inputs first, then Integer and Boolean ones (commanded as whole numbers)
    input_types = {}
    for kind in ("Real", "Integer", "Boolean"):
        input_types.update({v.name: kind for v in md.modelVariables if v.causality == "input" and v.type == kind})
    inputs = list(input_types)
    input_index = {n: i for i, n in enumerate(inputs)}

    starts = []
    for name, value in (start_values or {}).items():
        var = variables.get(name)
        if var is None:
            raise ConfigurationError(f"start value for unknown variable {name!r} "
                                     f"(not in {md.modelName})", name=name)
        settable = (var.causality in ("parameter", "input")
                    or (var.initial in ("exact", "approx") and var.variability != "constant"))
        if not settable or var.variability == "constant":
            raise ConfigurationError(f"variable {name!r} ({var.causality}, {var.variability}"
                                     f"{', ' + var.initial if var.initial else ''}) has no "
                                     f"settable start value", name=name)
        starts.append((var, value))

    trace_names = list(outputs)
    for s in sensors:
        for attr in ("signal", "outputs", "observe", "measure"):
            if not hasattr(s, attr):
                raise ConfigurationError(f"sensor {s!r} has no {attr!r}", name=str(attr))
        var = variables.get(s.signal)
        if var is None or var.type != "Real":
            raise ConfigurationError(f"sensor {s!r} observes {s.signal!r}, which is not a Real "
                                     f"variable of {md.modelName}", name=s.signal)
        if s.signal not in trace_names:
            trace_names.append(s.signal)
    sensor_outputs = [n for s in sensors for n in s.outputs]
    measured = outputs + sensor_outputs
    seen = set()
    for n in measured + inputs:
        if n in seen or n == "time":
            raise ConfigurationError(f"name {n!r} appears twice among the FMU outputs, sensor "
                                     f"outputs and inputs", name=n)
        seen.add(n)
    trace_col = {n: i + 1 for i, n in enumerate(trace_names)}
    sensor_cols = [trace_col[s.signal] for s in sensors]

    # ---- time grid and result storage -----------------------------------------
    n_samples = int(math.floor(stop / Ts * (1 + 1e-12) + 1e-9)) + 1
    stop = max(stop, (n_samples - 1) * Ts)
    times, is_sample, is_apply = _time_grid(n_samples, Ts, delay, stop, h)
    n_pts = len(times)
    n_tr = len(trace_names)
    trace = np.empty((n_pts, n_tr + 1))
    trace[:, 0] = times
    n_out, n_in = len(outputs), len(inputs)
    samples = np.empty((n_samples, 1 + len(measured) + n_in))
    samples[:, 0] = np.arange(n_samples) * Ts
    col_cmd = 1 + len(measured)

    # ---- FMU -----------------------------------------------------------------
    if hasattr(controller, "reset"):
        controller.reset()
    for s in sensors:
        if hasattr(s, "reset"):
            s.reset()

    logger = _Logger()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                      modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"servolab_{os.getpid()}")
    t = 0.0
    instantiated = initialized = False
    try:
        try:
            slave.instantiate(callbacks=logger.callbacks)
            instantiated = True
            slave.setupExperiment(tolerance=tolerance, startTime=0.0)
            for var, value in starts:
                if var.type == "Real":
                    slave.setReal([var.valueReference], [float(value)])
                elif var.type in ("Integer", "Enumeration"):
                    slave.setInteger([var.valueReference], [int(value)])
                elif var.type == "Boolean":
                    slave.setBoolean([var.valueReference], [bool(value)])
                else:
                    slave.setString([var.valueReference], [str(value)])
            slave.enterInitializationMode()
            slave.exitInitializationMode()
            initialized = True
        except (ConfigurationError, ControllerError):
            raise
        except Exception as exc:
            raise _fmu_error(exc, 0.0, logger, " (initialization)") from exc

        comp = slave.component
        tr_vr = (fmi2ValueReference * n_tr)(*[variables[n].valueReference for n in trace_names])
        tr_buf = (fmi2Real * n_tr)()
        tr_np = np.ctypeslib.as_array(tr_buf)
        real_inputs = [n for n in inputs if input_types[n] == "Real"]
        n_real = len(real_inputs)
        in_vr = (fmi2ValueReference * n_real)(*[variables[n].valueReference for n in real_inputs])
        in_buf = (fmi2Real * n_real)()
        in_np = np.ctypeslib.as_array(in_buf)
        whole = {kind: [input_index[n] for n in inputs if input_types[n] == kind] for kind in ("Integer", "Boolean")}
        whole_vr = {kind: [variables[inputs[i]].valueReference for i in idx] for kind, idx in whole.items()}
        get_real = slave.fmi2GetReal
        set_real = slave.fmi2SetReal
        do_step = slave.fmi2DoStep
        try:
            if n_real:
                get_real(comp, in_vr, n_real, in_buf)   # start values of the inputs
            get_real(comp, tr_vr, n_tr, tr_buf)
            cmd = np.concatenate([in_np, slave.getInteger(whole_vr["Integer"]) if whole["Integer"] else [],
                                  slave.getBoolean(whole_vr["Boolean"]) if whole["Boolean"] else []]).astype(float)
        except Exception as exc:
            raise _fmu_error(exc, 0.0, logger, " (reading start values)") from exc

        int_idx, int_vr = whole["Integer"], whole_vr["Integer"]
        bool_idx, bool_vr = whole["Boolean"], whole_vr["Boolean"]

        def apply_command(t):
            """The commanded values (latest, applied or pending in cmd) become the FMU's inputs at t."""
            try:
                if n_real:
                    in_np[:] = cmd[:n_real]
                    set_real(comp, in_vr, n_real, in_buf)
                if int_idx:
                    slave.setInteger(int_vr, [int(cmd[i]) for i in int_idx])
                if bool_idx:
                    slave.setBoolean(bool_vr, [bool(cmd[i]) for i in bool_idx])
            except Exception as exc:
                raise _fmu_error(exc, t, logger, " (setting inputs)") from exc
        trace[0, 1:] = tr_np

        times_l = times.tolist()
        sample_l = is_sample.tolist()
        apply_l = is_apply.tolist()
        measure_names = outputs
        immediate = delay == 0.0
        pending = False
        k = 0
        last_sample_row = 0
        call = controller

        for p in range(n_pts):
            if p:
                t_prev = times_l[p - 1]
                t = times_l[p]
                try:
                    do_step(comp, t_prev, t - t_prev, 1)
                    get_real(comp, tr_vr, n_tr, tr_buf)
                except Exception as exc:
                    raise _fmu_error(exc, t_prev, logger,
                                     f" (step to t = {t:.9g} s)") from exc
                trace[p, 1:] = tr_np
            else:
                t = times_l[0]
            if apply_l[p] and pending and not sample_l[p]:
                apply_command(t)
                pending = False
            if not sample_l[p]:
                continue

            # ---- sampling instant t_k = k*Ts -----------------------------------
            values = tr_np[:n_out].tolist()
            y = dict(zip(measure_names, values))
            row = samples[k]
            row[1:1 + n_out] = values
            if sensors:
                j = 1 + n_out
                for s, col in zip(sensors, sensor_cols):
                    s.observe(trace[last_sample_row + (k > 0):p + 1, 0],
                              trace[last_sample_row + (k > 0):p + 1, col])
                    meas = s.measure(t)
                    for name in s.outputs:
                        v = meas[name]
                        y[name] = v
                        row[j] = v
                        j += 1
                last_sample_row = p
            if pending:     # delay == Ts: the previous command takes effect now
                apply_command(t)
                pending = False
            try:
                command = call(t, y)
            except Exception as exc:
                raise ControllerError(f"the controller {type(controller).__name__} raised "
                                      f"{type(exc).__name__} at t = {t:.9g} s: {exc}",
                                      time=t, name=type(controller).__name__) from exc
            if command is not None:
                try:
                    items = command.items()
                except AttributeError:
                    raise ControllerError(f"the controller returned {command!r} at t = {t:.9g} s;"
                                          f" expected a dict {{input_name: value}}",
                                          time=t, name=type(controller).__name__) from None
                for name, value in items:
                    i = input_index.get(name)
                    if i is None:
                        raise ControllerError(
                            f"the controller returned unknown input {name!r} at t = {t:.9g} s "
                            f"(inputs of {md.modelName}: {', '.join(inputs) or 'none'})",
                            time=t, name=name)
                    try:
                        value = float(value)
                    except (TypeError, ValueError):
                        raise ControllerError(f"the controller returned {value!r} for input "
                                              f"{name!r} at t = {t:.9g} s (not a number)",
                                              time=t, name=name) from None
                    if not math.isfinite(value):
                        raise ControllerError(f"the controller returned {value} for input "
                                              f"{name!r} at t = {t:.9g} s", time=t, name=name)
                    if input_types[name] != "Real" and value != round(value):
                        raise ControllerError(f"the controller returned {value} for the "
                                              f"{input_types[name]} input {name!r} at t = {t:.9g} s",
                                              time=t, name=name)
                    cmd[i] = value
                if immediate:
                    apply_command(t)
                else:
                    pending = True
            row[col_cmd:] = cmd
            k += 1
    finally:
        if instantiated:
            try:
                if initialized:
                    slave.terminate()
            except Exception:
                pass
            try:
                slave.freeInstance()
            except Exception:
                pass

    if k != n_samples:  # pragma: no cover - grid construction guarantees it
        raise CosimulationError(f"internal error: {k} of {n_samples} sampling instants run",
                                time=t)
    s_dtype = np.dtype([(n, np.float64) for n in ["time"] + measured + inputs])
    t_dtype = np.dtype([(n, np.float64) for n in ["time"] + trace_names])
    return CosimResult(samples.view(s_dtype).reshape(-1), trace.view(t_dtype).reshape(-1),
                       Ts, delay, h, stop, measured, inputs, log=list(logger.messages))

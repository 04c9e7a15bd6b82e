"""Ready-made sweep cases and metric functions, so the common sweep needs no hand-written case.

* :class:`CosimCase` -- one :func:`~servolab.cosimulate` run per point: an
  FMU, a controller factory and its arguments, sensors, start values, stop
  time, delay; the sweep's axes may name

  - FMU parameters, inputs and states with a settable start value
    (``L``, ``f_pwm``; ``fmu.<name>`` when a name is also a controller argument),
  - controller arguments (``kp``, ``sample_period``; ``controller.<name>``),
  - sensor arguments as ``<sensor name>.<argument>`` (``enc.cpr``; the bare
    argument when only one sensor has it),
  - ``delay`` [s], ``delay_fraction`` (delay = fraction × sample period),
    ``stop_time``, ``output_interval``, ``tolerance``;

  and its metrics are functions of the :class:`~servolab.CosimResult`.
* :class:`PlantCase` -- ``function(plant, point)`` on an initialized
  :class:`~servolab.Plant` (for explicit step loops such as the PWM ripple
  measurement); axes are FMU start values or declared extra names.
* Metrics: :class:`StepMetrics`, :class:`Ripple`, :class:`RMSError`,
  :class:`Stability`, :class:`Energy`, :class:`Final`; any
  ``function(result) -> float or dict`` works as well.

Both cases carry the FMU's *bytes*: pickled to the workers (processes or a
Dask cluster, no shared file system needed), written once per worker process
to a temporary file keyed by the FMU's SHA-256 and removed at exit.  Every
worker thread keeps one :class:`~servolab.Plant` per FMU and resets it
(``fmi2Reset``) between points; the results are bit for bit those of a new
instance.  Workers must run on a platform the FMU has a binary for (the FMU
is checked, the error names its platforms); compile the FMU's ``sources/``
there otherwise.  The worker side imports only what a co-simulation needs
(numpy, fmpy, servolab's plant layer and master; the step metrics load
``servolab.analysis`` on first use).
"""

from __future__ import annotations

import atexit
import difflib
import hashlib
import inspect
import math
import os
import shutil
import tempfile
import threading
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigurationError
from .cosim import CosimResult, cosimulate
from .plant import Plant

__all__ = ["CosimCase", "PlantCase", "StepMetrics", "Ripple", "RMSError", "Stability",
           "Energy", "Final", "callable_name"]

SETTINGS = ("delay", "delay_fraction", "stop_time", "output_interval", "tolerance")


# ---- the FMU on the worker -----------------------------------------------------------------

_FILES: dict[str, str] = {}        # sha256 -> local file of this process
_TMP: list[tuple[int, str]] = []
_LOCAL = threading.local()         # .plants: sha256 -> Plant, one set per thread


def _cleanup():
    pid = os.getpid()
    for owner, d in _TMP:
        if owner == pid:
            shutil.rmtree(d, ignore_errors=True)


atexit.register(_cleanup)


def _platform_check(data_path, name):
    from fmpy import platform

    with zipfile.ZipFile(data_path) as z:
        platforms = sorted({n.split("/")[1] for n in z.namelist()
                            if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
    if platform not in platforms:
        raise ConfigurationError(
            f"the FMU {name} has no binary for this worker's platform {platform} (it has: "
            f"{', '.join(platforms) or 'none'}); sweep workers must run on the FMU's platform, "
            f"or compile its sources/ there (fmpy.util.compile_platform_binary)", name=name)


class _FMUFile:
    """An FMU's bytes with its name and hash; :meth:`path` is a local file on any machine."""

    def __init__(self, fmu):
        path = Path(fmu)
        if not path.is_file():
            raise ConfigurationError(f"FMU {str(path)!r} not found (a .fmu file is needed)",
                                     name=str(path))
        self.data = path.read_bytes()
        self.sha256 = hashlib.sha256(self.data).hexdigest()
        self.name = path.name
        self.source = str(path.resolve())

    def __getstate__(self):
        return {"data": self.data, "sha256": self.sha256, "name": self.name,
                "source": self.source}

    def path(self) -> str:
        local = _FILES.get(self.sha256)
        if local is not None and os.path.exists(local):
            return local
        if os.path.isfile(self.source) and os.path.getsize(self.source) == len(self.data) and \
                hashlib.sha256(Path(self.source).read_bytes()).hexdigest() == self.sha256:
            local = self.source
        else:
            d = tempfile.mkdtemp(prefix=f"servolab_sweep_{self.sha256[:12]}_")
            _TMP.append((os.getpid(), d))
            local = os.path.join(d, self.name)
            with open(local, "wb") as f:
                f.write(self.data)
        _platform_check(local, self.name)
        _FILES[self.sha256] = local
        return local

    def plant(self) -> Plant:
        """This thread's reusable instance of the FMU."""
        plants = getattr(_LOCAL, "plants", None)
        if plants is None:
            plants = _LOCAL.plants = {}
        plant = plants.get(self.sha256)
        if plant is None:
            plant = plants[self.sha256] = Plant(self.path(), instance_name=f"sweep_{os.getpid()}")
        return plant

    def discard(self) -> None:
        """Free this thread's instance (after a failure left it in an unknown state)."""
        plant = getattr(_LOCAL, "plants", {}).pop(self.sha256, None)
        if plant is not None:
            plant.free()


def callable_name(obj: Any) -> str:
    """``module.qualname`` of a function or class (of an instance's class otherwise).

    Parameters
    ----------
    obj : object
        A function, class or instance.

    Returns
    -------
    str
    """
    target = obj if (inspect.isfunction(obj) or inspect.isclass(obj)
                     or inspect.isbuiltin(obj)) else type(obj)
    return f"{getattr(target, '__module__', '?')}.{getattr(target, '__qualname__', repr(target))}"


def _describe(value):
    """A JSON-able, address-free description of an argument value."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _describe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_describe(v) for v in value]
    if callable(value) or inspect.isclass(value):
        described = {"callable": callable_name(value)}
        if hasattr(value, "__dataclass_fields__") and not inspect.isclass(value):
            described["fields"] = _describe(asdict(value))
        return described
    return repr(value)


def _unknown_axis(name, kinds, candidates):
    close = difflib.get_close_matches(name, candidates, n=3)
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
    return ConfigurationError(f"unknown sweep axis {name!r}: not {kinds}{hint}", name=name)


def _settable(plant_variables):
    return {n for n, v in plant_variables.items() if v.settable_before_initialization}


# ---- the co-simulation case ------------------------------------------------------------------

class CosimCase:
    """A sweep case running one co-simulation per point (see the module docstring).

    Parameters
    ----------
    fmu : str or pathlib.Path
        The Co-Simulation FMU file (its bytes travel with the case).
    controller : callable
        Controller factory: a class or function called with keyword arguments
        (``servolab.control.PI``, ``servolab.examples.position_controller``).
    controller_args : dict, optional
        Its fixed keyword arguments; axes override them.
    sensors : dict of str to (factory, dict), optional
        Sensor name -> factory and its keyword arguments (the name is passed
        as ``name=``; a point's ``seed`` as ``seed=`` to factories that take
        one and were not given one).
    start_values : dict, optional
        Fixed FMU start values; axes naming FMU variables override them.
    stop_time, delay : float
        Defaults of the run [s].
    output_interval, tolerance : float, optional
        Passed to :func:`~servolab.cosimulate`.
    metrics : sequence of callable
        Each ``metric(result) -> float or dict``; a float is named by the
        metric's ``name`` attribute (its ``__name__`` for a function).
    keep : sequence of str, optional
        Trace signals to keep per point (``time`` added), decimated to every
        `keep_every`-th trace point; returned as the array ``"trace"``.
    keep_every : int
        Decimation of the kept trace.
    keep_samples : sequence of str, optional
        Sample columns to keep per point (array ``"samples"``, every sample).
    """

    def __init__(self, fmu: str | os.PathLike, controller: Callable[..., Any],
                 controller_args: Mapping[str, Any] | None = None, *,
                 sensors: Mapping[str, tuple[Callable[..., Any], Mapping[str, Any]]] | None = None,
                 start_values: Mapping[str, Any] | None = None, stop_time: float = 0.5,
                 delay: float = 0.0, output_interval: float | None = None,
                 tolerance: float | None = None, metrics: Sequence[Callable[..., Any]] = (),
                 keep: Sequence[str] | None = None, keep_every: int = 1,
                 keep_samples: Sequence[str] | None = None):
        if not callable(controller):
            raise ConfigurationError(f"controller {controller!r} is not callable (a factory "
                                     f"such as servolab.control.PI is expected)", name="controller")
        self.fmu = _FMUFile(fmu)
        self.controller = controller
        self.controller_args = dict(controller_args or {})
        self.sensors = {str(k): (f, dict(kw)) for k, (f, kw) in (sensors or {}).items()}
        self.start_values = dict(start_values or {})
        self.settings = {"stop_time": stop_time, "delay": delay,
                         "output_interval": output_interval, "tolerance": tolerance}
        self.metrics = list(metrics)
        for m in self.metrics:
            if not callable(m):
                raise ConfigurationError(f"metric {m!r} is not callable", name="metrics")
        self.keep = list(keep or ())
        self.keep_every = max(1, int(keep_every))
        self.keep_samples = list(keep_samples or ())
        self._routes = {}

    # ---- description and axes ------------------------------------------------------------

    def fingerprint(self) -> dict[str, Any]:
        """A JSON-able description, the FMU's SHA-256 included (recorded by the store).

        Returns
        -------
        dict
        """
        return {"kind": "CosimCase", "fmu": self.fmu.name, "fmu_sha256": self.fmu.sha256,
                "controller": callable_name(self.controller),
                "controller_args": _describe(self.controller_args),
                "sensors": {k: [callable_name(f), _describe(kw)] for k, (f, kw) in
                            self.sensors.items()},
                "start_values": _describe(self.start_values), "settings": _describe(self.settings),
                "metrics": [_describe(m) for m in self.metrics],
                "keep": self.keep, "keep_every": self.keep_every, "keep_samples": self.keep_samples}

    def _controller_names(self):
        sig = inspect.signature(self.controller)
        names = {n for n, p in sig.parameters.items()
                 if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
        if any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()):
            try:        # **kwargs: what the class of the controller it makes accepts
                made = type(self.controller(**self.controller_args))
                names |= {n for n in inspect.signature(made).parameters if n != "self"}
            except Exception:
                pass
        return names

    def _sensor_names(self):
        out = {}
        for sname, (factory, _) in self.sensors.items():
            try:
                params = inspect.signature(factory).parameters
            except (TypeError, ValueError):
                params = {}
            out[sname] = {n for n in params if n not in ("self", "name")}
        return out

    def check_axes(self, names: Sequence[str]) -> None:
        """Check that every axis names something the case can vary (nothing is run).

        Parameters
        ----------
        names : sequence of str
            The sweep's axis names.

        Raises
        ------
        ConfigurationError
            Naming every unknown or ambiguous axis, with close matches.
        """
        with Plant(self.fmu.path()) as plant:
            fmu_vars = _settable(plant.variables)
            model = plant.model_name
        ctrl = self._controller_names()
        sensors = self._sensor_names()
        routes, errors = {}, []
        for name in names:
            try:
                routes[name] = self._route(name, fmu_vars, ctrl, sensors, model)
            except ConfigurationError as exc:
                errors.append(str(exc))
        if errors:
            raise ConfigurationError("; ".join(errors), name=", ".join(
                n for n in names if n not in routes))
        self._routes = routes

    def _route(self, name, fmu_vars, ctrl, sensors, model):
        if name in SETTINGS:
            return ("setting", name)
        for prefix, kind, pool in (("fmu.", "fmu", fmu_vars), ("controller.", "controller", ctrl)):
            if name.startswith(prefix) and name[len(prefix):] in pool:
                return (kind, name[len(prefix):])
        sensor_hits = [(s, name.split(".", 1)[1]) for s in sensors
                       if name.startswith(s + ".") and name.split(".", 1)[1] in sensors[s]]
        bare = [(s, name) for s, args in sensors.items() if name in args]
        hits = [("fmu", name)] * (name in fmu_vars) + [("controller", name)] * (name in ctrl)
        if sensor_hits:
            return ("sensor", *sensor_hits[0])
        if len(hits) == 1 and not bare:
            return hits[0]
        if len(bare) == 1 and not hits:
            return ("sensor", *bare[0])
        if hits or bare:
            options = [f"{k}.{name}" for k, _ in hits] + [f"{s}.{name}" for s, _ in bare]
            raise ConfigurationError(f"sweep axis {name!r} is ambiguous: write "
                                     f"{' or '.join(options)}", name=name)
        candidates = sorted(fmu_vars | ctrl | set(SETTINGS)
                            | {f"{s}.{a}" for s, args in sensors.items() for a in args})
        raise _unknown_axis(name, f"a settable variable of {model}, an argument of the "
                                  f"controller {callable_name(self.controller)}, a sensor "
                                  f"argument or one of {', '.join(SETTINGS)}", candidates)

    # ---- one point -----------------------------------------------------------------------

    def _split(self, point):
        if set(point) - {"seed"} - set(self._routes):
            self.check_axes([n for n in point if n != "seed"])
        parts = {"fmu": {}, "controller": {}, "setting": {}}
        sensor_args = {s: {} for s in self.sensors}
        for name, value in point.items():
            if name == "seed":
                continue
            kind, *where = self._routes[name]
            if kind == "sensor":
                sensor_args[where[0]][where[1]] = value
            else:
                parts[kind][where[0]] = value
        return parts, sensor_args

    def _make_sensors(self, sensor_args, seed):
        sensors = []
        for sname, (factory, kw) in self.sensors.items():
            args = {**kw, **sensor_args[sname], "name": sname}
            try:
                takes_seed = "seed" in inspect.signature(factory).parameters
            except (TypeError, ValueError):
                takes_seed = False
            if takes_seed and args.get("seed") is None:
                args["seed"] = seed
            sensors.append(factory(**args))
        return sensors

    def run(self, point: Mapping[str, Any]) -> CosimResult:
        """The co-simulation of one point on this thread's reused plant instance.

        Parameters
        ----------
        point : dict
            Axis values (and ``seed``).

        Returns
        -------
        CosimResult
        """
        parts, sensor_args = self._split(point)
        controller = self.controller(**{**self.controller_args, **parts["controller"]})
        sensors = self._make_sensors(sensor_args, point.get("seed"))
        settings = {**self.settings, **parts["setting"]}
        delay = settings.pop("delay")
        frac = settings.pop("delay_fraction", None)
        if frac is not None:
            delay = float(frac) * controller.sample_period
        plant = self.fmu.plant()
        try:
            return cosimulate(plant, controller, settings["stop_time"],
                              {**self.start_values, **parts["fmu"]}, sensors, delay,
                              settings["output_interval"], tolerance=settings["tolerance"])
        except BaseException:
            self.fmu.discard()
            raise

    def __call__(self, point: Mapping[str, Any]) -> dict[str, Any]:
        """Run one point: its metrics (and kept arrays).

        Parameters
        ----------
        point : dict
            Axis values (and ``seed``).

        Returns
        -------
        dict
        """
        result = self.run(point)
        out = {}
        for metric in self.metrics:
            value = metric(result)
            if isinstance(value, Mapping):
                out.update(value)
            else:
                out[getattr(metric, "name", None) or getattr(metric, "__name__", "metric")] = value
        if self.keep:
            out["trace"] = np.ascontiguousarray(result.trace[["time", *self.keep]][::self.keep_every])
        if self.keep_samples:
            out["samples"] = np.ascontiguousarray(result.samples[["time", *self.keep_samples]])
        return out


# ---- the plant case --------------------------------------------------------------------------

class PlantCase:
    """A sweep case calling ``function(plant, point)`` on this thread's reused, initialized plant.

    Parameters
    ----------
    fmu : str or pathlib.Path
        The FMU file (its bytes travel with the case).
    function : callable
        ``function(plant, point) -> dict`` of metrics (and arrays); top-level
        in a module, so that it pickles.
    start_values : dict, optional
        Fixed start values; axes naming FMU variables override them.
    tolerance : float, optional
        Relative tolerance of the FMU's integrator.
    extra_axes : sequence of str
        Axis names that are not FMU variables (the function reads them from
        the point).
    """

    def __init__(self, fmu: str | os.PathLike, function: Callable[[Plant, dict], dict],
                 start_values: Mapping[str, Any] | None = None, *,
                 tolerance: float | None = None, extra_axes: Sequence[str] = ()):
        self.fmu = _FMUFile(fmu)
        self.function = function
        self.start_values = dict(start_values or {})
        self.tolerance = tolerance
        self.extra_axes = list(extra_axes)
        self._fmu_vars = None

    def fingerprint(self) -> dict[str, Any]:
        """A JSON-able description, the FMU's SHA-256 included.

        Returns
        -------
        dict
        """
        return {"kind": "PlantCase", "fmu": self.fmu.name, "fmu_sha256": self.fmu.sha256,
                "function": callable_name(self.function),
                "start_values": _describe(self.start_values), "tolerance": self.tolerance,
                "extra_axes": self.extra_axes}

    def check_axes(self, names: Sequence[str]) -> None:
        """Check that every axis is a settable FMU variable or an extra axis.

        Parameters
        ----------
        names : sequence of str
            The sweep's axis names.
        """
        with Plant(self.fmu.path()) as plant:
            fmu_vars = _settable(plant.variables)
            model = plant.model_name
        bad = [n for n in names if n not in fmu_vars and n not in self.extra_axes]
        if bad:
            raise ConfigurationError("; ".join(str(_unknown_axis(
                n, f"a settable variable of {model} or an extra axis "
                   f"({', '.join(self.extra_axes) or 'none'})",
                sorted(fmu_vars | set(self.extra_axes)))) for n in bad), name=", ".join(bad))
        self._fmu_vars = fmu_vars

    def __call__(self, point: Mapping[str, Any]) -> dict[str, Any]:
        """Initialize the plant with the point's start values and call the function.

        Parameters
        ----------
        point : dict
            Axis values (and ``seed``).

        Returns
        -------
        dict
        """
        plant = self.fmu.plant()
        try:
            if plant.initialized:
                plant.reset()
            if self._fmu_vars is None:
                self._fmu_vars = _settable(plant.variables)
            values = {**self.start_values,
                      **{k: v for k, v in point.items() if k in self._fmu_vars}}
            plant.log.clear()
            plant.initialize(values, tolerance=self.tolerance)
            return self.function(plant, dict(point))
        except BaseException:
            self.fmu.discard()
            raise


# ---- metrics ---------------------------------------------------------------------------------

def _column(result, signal, where="auto"):
    for name in (("samples", "trace") if where == "auto" else (where,)):
        arr = getattr(result, name)
        if signal in arr.dtype.names:
            return arr["time"], arr[signal]
    raise KeyError(f"{signal!r} is neither a sample nor a trace column (samples: "
                   f"{', '.join(result.samples.dtype.names)})")


def _window(t, after, stop):
    if after is None:
        after = 0.5 * stop
    elif after < 0:
        after = stop + after
    return t >= after - 1e-12


@dataclass(frozen=True)
class StepMetrics:
    """Step-response metrics of a sampled signal (:func:`servolab.analysis.step_metrics`).

    Attributes
    ----------
    signal : str
        A samples column (``phi_l``) -- or a trace column with ``source="trace"``.
    reference : float, optional
        The step's reference, also the final value the overshoot, rise and
        settling refer to (as in the experiments); ``steady_state_error`` is
        reference minus the last sample.
    prefix : str
        Prepended to the metric names (``overshoot``, ``rise_time``,
        ``settling_time``, ``steady_state_error``, ``peak``).
    source : {"samples", "trace"}
        Which array to read.
    """

    signal: str = "phi_l"
    reference: float | None = None
    prefix: str = ""
    source: str = "samples"

    def __call__(self, result: CosimResult) -> dict[str, float]:
        """The metrics of `result`.

        Parameters
        ----------
        result : CosimResult
            One co-simulation.

        Returns
        -------
        dict of str to float
        """
        from ..analysis.metrics import step_metrics

        t, y = _column(result, self.signal, self.source)
        m = step_metrics(t, y, reference=self.reference, final_value=self.reference)
        p = self.prefix
        sse = m.steady_state_error if self.reference is None else self.reference - y[-1]
        return {f"{p}overshoot": float(m.overshoot), f"{p}rise_time": float(m.rise_time),
                f"{p}settling_time": float(m.settling_time),
                f"{p}steady_state_error": float(sse),
                f"{p}peak": float(np.max(np.abs(y)))}


@dataclass(frozen=True)
class Ripple:
    """Peak-to-peak value of a trace signal at steady state (t >= `after`).

    Attributes
    ----------
    signal : str
        Trace column (``i``).
    after : float, optional
        Start of the window [s]; negative: before the end; default half the run.
    name : str
        The metric's name.
    """

    signal: str = "i"
    after: float | None = None
    name: str = "ripple"

    def __call__(self, result: CosimResult) -> float:
        """The peak-to-peak value.

        Parameters
        ----------
        result : CosimResult
            One co-simulation.

        Returns
        -------
        float
        """
        t, y = _column(result, self.signal, "trace")
        y = y[_window(t, self.after, result.stop_time)]
        return float(np.max(y) - np.min(y)) if y.size else math.nan


@dataclass(frozen=True)
class RMSError:
    """Root-mean-square tracking error of a sampled signal against a reference (t >= `after`).

    Attributes
    ----------
    signal : str
        Samples column.
    reference : float
        The reference value.
    after : float
        Start of the window [s] (negative: before the end).
    name : str
        The metric's name.
    """

    signal: str = "phi_l"
    reference: float = 0.0
    after: float = 0.0
    name: str = "rms_error"

    def __call__(self, result: CosimResult) -> float:
        """The RMS error.

        Parameters
        ----------
        result : CosimResult
            One co-simulation.

        Returns
        -------
        float
        """
        t, y = _column(result, self.signal, "samples")
        e = y[_window(t, self.after, result.stop_time)] - self.reference
        return float(np.sqrt(np.mean(e * e))) if e.size else math.nan


@dataclass(frozen=True)
class Stability:
    """Stability from the error envelope: stable when the last quarter's largest |error|
    does not exceed the second quarter's, and everything is finite.

    Attributes
    ----------
    signal : str
        Samples column.
    reference : float
        The value it should settle at.
    name : str
        Metric names: ``<name>`` (bool) and ``<name>_growth`` (envelope ratio).
    """

    signal: str = "phi_l"
    reference: float = 0.0
    name: str = "stable"

    def __call__(self, result: CosimResult) -> dict[str, Any]:
        """``{name: bool, name_growth: float}``.

        Parameters
        ----------
        result : CosimResult
            One co-simulation.

        Returns
        -------
        dict
        """
        _, y = _column(result, self.signal, "samples")
        e = np.abs(y - self.reference)
        n = len(e)
        if n < 4 or not np.all(np.isfinite(e)):
            return {self.name: False, f"{self.name}_growth": math.inf}
        q2, q4 = float(np.max(e[n // 4: n // 2])), float(np.max(e[3 * n // 4:]))
        growth = q4 / q2 if q2 > 0 else (0.0 if q4 == 0 else math.inf)
        return {self.name: bool(q4 <= q2), f"{self.name}_growth": growth}


@dataclass(frozen=True)
class Energy:
    """Energy ∫ a·b dt of two signals (``v_arm``·``i``: electrical energy into the armature).

    Trapezoidal rule on the trace when both are trace columns; else on the
    samples with each value held over its period (commands are held).

    Attributes
    ----------
    a, b : str
        The two signals.
    name : str
        The metric's name.
    """

    a: str = "v_arm"
    b: str = "i"
    name: str = "energy"

    def __call__(self, result: CosimResult) -> float:
        """The energy [J for V·A].

        Parameters
        ----------
        result : CosimResult
            One co-simulation.

        Returns
        -------
        float
        """
        names = result.trace.dtype.names
        if self.a in names and self.b in names:
            t, p = result.trace["time"], result.trace[self.a] * result.trace[self.b]
            return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))
        _, a = _column(result, self.a, "samples")
        t, b = _column(result, self.b, "samples")
        return float(np.sum(a[:-1] * b[:-1] * np.diff(t)))


@dataclass(frozen=True)
class Final:
    """The last sample of a signal.

    Attributes
    ----------
    signal : str
        Samples (or trace) column.
    name : str, optional
        The metric's name; default ``final_<signal>``.
    """

    signal: str = "phi_l"
    name: str | None = None

    def __call__(self, result: CosimResult) -> dict[str, float]:
        """``{name: last value}``.

        Parameters
        ----------
        result : CosimResult
            One co-simulation.

        Returns
        -------
        dict
        """
        _, y = _column(result, self.signal)
        return {self.name or f"final_{self.signal}": float(y[-1])}

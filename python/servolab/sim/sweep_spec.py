"""The TOML format of ``servolab sweep SPEC.toml``: a :class:`~servolab.sim.cases.CosimCase`,
its axes and metrics, the sweep's options and plots.

Format (every table but ``[case]`` and one of ``[axes]``/``[sampler]`` optional)::

    [case]
    fmu = "../fmus/AveragedDrive.fmu"   # relative to this file
    controller = "PI"                   # servolab.control or servolab.examples name, or "module:attr"
    stop_time = 0.5                     # also: delay, output_interval, tolerance

    [controller]                        # the controller's keyword arguments
    kp = 0.02
    ki = 0.5
    sample_period = 1e-3
    setpoint = 10.0
    measurement = "w_l"
    command = "m"

    [start_values]                      # fixed FMU start values
    Vdc = 12.0

    [sensors.enc]                       # sensor "enc" (axes: "enc.cpr")
    type = "QuadratureEncoder"          # servolab.sensors name or "module:attr"
    signal = "phi_m"
    cpr = 500

    [axes]                              # full factorial, the last axis fastest
    kp = [0.01, 0.02, 0.04]
    L = { log = [2e-5, 1e-3], n = 5 }   # log-spaced
    ki = { linspace = [0.1, 1.0], n = 4 }

    # or, instead of [axes]:
    # [sampler]
    # kind = "sobol"                    # "random", "lhs", "sobol"
    # n = 64
    # ranges = { kp = [0.01, 0.1], L = { log = [2e-5, 1e-3] } }

    [[metrics]]
    kind = "step"                       # step, ripple, rms_error, stability, energy, final
    signal = "w_l"                      # the keyword arguments of the metric class
    reference = 10.0
    [[metrics]]
    kind = "python"                     # any function(result) -> float or dict
    function = "mypackage.metrics:peak_current"

    [sweep]
    seed = 0
    timeout = 60.0
    retries = 0

    [[plots]]                           # default: a heatmap/lines per metric over the first axes
    kind = "heatmap"                    # or "lines" (x, y, hue)
    x = "kp"
    y = "L"
    z = "rms_error"

Every mistake is a :class:`~servolab.ConfigurationError` naming the file,
the line when it can be found, and the key.
"""

from __future__ import annotations

import importlib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigurationError
from ..tomlfile import read_toml
from . import cases, samplers

__all__ = ["SweepSpec", "load_spec", "METRICS"]

#: ``kind`` of a ``[[metrics]]`` entry -> metric class.
METRICS = {"step": cases.StepMetrics, "ripple": cases.Ripple, "rms_error": cases.RMSError,
           "stability": cases.Stability, "energy": cases.Energy, "final": cases.Final}
_TABLES = {"case", "controller", "start_values", "sensors", "axes", "sampler", "metrics",
           "sweep", "plots"}
_CASE_KEYS = {"fmu", "controller", "stop_time", "delay", "output_interval", "tolerance", "keep",
              "keep_every", "keep_samples"}
_SWEEP_KEYS = {"seed", "timeout", "retries", "chunksize", "workers"}


@dataclass
class SweepSpec:
    """A parsed sweep file.

    Attributes
    ----------
    path : pathlib.Path
        The file.
    case : CosimCase
        The case.
    grid : dict or None
        Full-factorial axes (from ``[axes]``).
    points : Sampler or None
        The sampler (from ``[sampler]``).
    options : dict
        ``[sweep]``: seed, timeout, retries, chunksize, workers.
    plots : list of dict
        ``[[plots]]`` entries.
    """

    path: Path
    case: Any
    grid: dict[str, list] | None = None
    points: Any = None
    options: dict[str, Any] = field(default_factory=dict)
    plots: list[dict[str, Any]] = field(default_factory=list)


class _Where:
    """Error messages naming file, line and key."""

    def __init__(self, path, text):
        self.path = path
        self.lines = text.splitlines()

    def line(self, table, key=None):
        header = None
        for n, raw in enumerate(self.lines, 1):
            s = raw.strip()
            m = re.match(r"^\[\[?\s*([^\]]+?)\s*\]\]?", s)
            if m:
                header = m.group(1)
                if key is None and header == table:
                    return n
                continue
            if key is not None and (header == table or (header or "").startswith(table + ".")
                                    or header is None and not table):
                if re.match(rf"^\"?{re.escape(key)}\"?\s*=", s):
                    return n
        return None

    def error(self, table, key, message):
        n = self.line(table, key) or self.line(table)
        at = f"{self.path}:{n}" if n else str(self.path)
        what = f"[{table}] {key}" if key else f"[{table}]"
        return ConfigurationError(f"{at}: {what}: {message}", name=key or table)


def _import(ref, where, table, key, defaults):
    """A named object: 'module:attr', or a bare name looked up in the default modules."""
    if not isinstance(ref, str) or not ref:
        raise where.error(table, key, f"expected a name, got {ref!r}")
    try:
        if ":" in ref:
            module, attr = ref.split(":", 1)
            obj = importlib.import_module(module)
            for part in attr.split("."):
                obj = getattr(obj, part)
            return obj
        for module in defaults:
            obj = getattr(importlib.import_module(module), ref, None)
            if obj is not None:
                return obj
    except (ImportError, AttributeError) as exc:
        raise where.error(table, key, f"cannot import {ref!r}: {exc}") from exc
    raise where.error(table, key, f"unknown name {ref!r} (not in {', '.join(defaults)}; write "
                                  f"'module:attr')")


def _axis_values(where, name, spec):
    if isinstance(spec, list):
        return spec
    if isinstance(spec, dict):
        kinds = [k for k in ("log", "linspace") if k in spec]
        extra = set(spec) - {"log", "linspace", "n"}
        if len(kinds) != 1 or extra or "n" not in spec:
            raise where.error("axes", name, "a table axis is { log = [low, high], n = N } or "
                                            "{ linspace = [low, high], n = N }")
        try:
            low, high = spec[kinds[0]]
            f = samplers.log_axis if kinds[0] == "log" else samplers.lin_axis
            return f(float(low), float(high), spec["n"])
        except (TypeError, ValueError, ConfigurationError) as exc:
            raise where.error("axes", name, str(exc)) from exc
    if isinstance(spec, (int, float, str, bool)):
        return [spec]
    raise where.error("axes", name, f"expected a list of values, got {spec!r}")


def _sampler(where, spec):
    kinds = {"random": samplers.RandomSampler, "lhs": samplers.LatinHypercube,
             "sobol": samplers.Sobol}
    unknown = set(spec) - {"kind", "n", "seed", "ranges"}
    if unknown:
        raise where.error("sampler", sorted(unknown)[0], "unknown key (kind, n, seed, ranges)")
    kind = spec.get("kind")
    if kind not in kinds:
        raise where.error("sampler", "kind", f"expected one of {', '.join(kinds)}, got {kind!r}")
    ranges = {}
    for name, r in (spec.get("ranges") or {}).items():
        try:
            if isinstance(r, dict) and set(r) == {"log"}:
                ranges[name] = samplers.Range(float(r["log"][0]), float(r["log"][1]), log=True)
            else:
                ranges[name] = samplers.Range(float(r[0]), float(r[1]))
        except (TypeError, ValueError, IndexError, KeyError, ConfigurationError) as exc:
            raise where.error("sampler", name, f"a range is [low, high] or {{ log = [low, high] "
                                               f"}}: {exc}") from exc
    try:
        return kinds[kind](ranges, spec.get("n", 0), spec.get("seed"))
    except ConfigurationError as exc:
        raise where.error("sampler", "n" if "number" in str(exc) else "ranges", str(exc)) from exc


def _metrics(where, entries):
    out = []
    for k, entry in enumerate(entries or []):
        if not isinstance(entry, dict):
            raise where.error("metrics", None, f"entry {k + 1} is not a table")
        kw = dict(entry)
        kind = kw.pop("kind", None)
        if kind == "python":
            out.append(_import(kw.get("function"), where, "metrics", "function", ()))
            continue
        cls = METRICS.get(kind)
        if cls is None:
            raise where.error("metrics", "kind", f"unknown metric kind {kind!r} (one of "
                                                 f"{', '.join([*METRICS, 'python'])})")
        try:
            out.append(cls(**kw))
        except TypeError as exc:
            raise where.error("metrics", next(iter(kw), "kind"), f"{kind}: {exc}") from exc
    if not out:
        raise where.error("metrics", None, "no [[metrics]]: a sweep needs at least one")
    return out


def _sensors(where, table):
    out = {}
    for name, spec in (table or {}).items():
        if not isinstance(spec, dict) or "type" not in spec:
            raise where.error(f"sensors.{name}", "type", "every sensor needs a type")
        kw = dict(spec)
        factory = _import(kw.pop("type"), where, f"sensors.{name}", "type",
                          ("servolab.sensors",))
        out[name] = (factory, kw)
    return out


def _case(where, doc, base):
    case = doc.get("case")
    if not isinstance(case, dict) or "fmu" not in case:
        raise where.error("case", "fmu", "the [case] table with fmu = \"path.fmu\" is required")
    unknown = set(case) - _CASE_KEYS
    if unknown:
        raise where.error("case", sorted(unknown)[0], f"unknown key (allowed: "
                                                      f"{', '.join(sorted(_CASE_KEYS))})")
    fmu = Path(case["fmu"])
    fmu = fmu if fmu.is_absolute() else base / fmu
    if not fmu.is_file():
        raise where.error("case", "fmu", f"FMU {str(fmu)!r} not found")
    controller = _import(case.get("controller", "PID"), where, "case", "controller",
                         ("servolab.control", "servolab.examples"))
    settings = {k: case[k] for k in ("stop_time", "delay", "output_interval", "tolerance",
                                     "keep", "keep_every", "keep_samples") if k in case}
    try:
        return cases.CosimCase(fmu, controller, doc.get("controller", {}),
                               sensors=_sensors(where, doc.get("sensors")),
                               start_values=doc.get("start_values", {}),
                               metrics=_metrics(where, doc.get("metrics")), **settings)
    except (TypeError, ValueError) as exc:
        raise where.error("case", None, str(exc)) from exc


def load_spec(path: str | os.PathLike) -> SweepSpec:
    """Read and check a sweep file (see the module docstring for the format).

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file.

    Returns
    -------
    SweepSpec

    Raises
    ------
    ConfigurationError
        A missing file, a TOML syntax error (with its line), an unknown
        table, key, controller, sensor or metric, an FMU that is not found,
        axis names the case does not know (naming them and their line).
    """
    path = Path(path)
    text, doc = read_toml(path, "sweep file")
    where = _Where(path, text)
    unknown = set(doc) - _TABLES
    if unknown:
        raise where.error(sorted(unknown)[0], None, f"unknown table (allowed: "
                                                    f"{', '.join(sorted(_TABLES))})")
    case = _case(where, doc, path.parent)
    if ("axes" in doc) == ("sampler" in doc):
        raise where.error("axes", None, "give exactly one of [axes] (a grid) and [sampler]")
    grid = points = None
    if "axes" in doc:
        grid = {name: _axis_values(where, name, v) for name, v in doc["axes"].items()}
        if not grid:
            raise where.error("axes", None, "no axes")
        names = list(grid)
    else:
        points = _sampler(where, doc["sampler"])
        names = list(points.ranges)
    try:
        case.check_axes(names)
    except ConfigurationError as exc:
        bad = [n for n in names if f"'{n}'" in str(exc)]
        table = "axes" if grid is not None else "sampler"
        raise where.error(table, bad[0] if bad else None, str(exc)) from exc
    options = dict(doc.get("sweep", {}))
    unknown = set(options) - _SWEEP_KEYS
    if unknown:
        raise where.error("sweep", sorted(unknown)[0], f"unknown key (allowed: "
                                                       f"{', '.join(sorted(_SWEEP_KEYS))})")
    plots = doc.get("plots", [])
    for p in plots:
        if p.get("kind") not in ("lines", "heatmap"):
            raise where.error("plots", "kind", f"expected 'lines' or 'heatmap', got "
                                               f"{p.get('kind')!r}")
    return SweepSpec(path, case, grid, points, options, plots)

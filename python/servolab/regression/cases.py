"""Regression cases: the TOML cases file and running one case.

Format (paths relative to the cases file)::

    manifest = "../fmus/manifest.toml"  # optional: where `model` entries are built;
                                        # default: fmus/manifest.toml found upwards

    [[case]]
    name = "VoltageDrive_PD_delay_half"           # unique; also the default reference name
    description = "PD position loop, delay Ts/2"  # optional
    model = "ServoLab.Plants.VoltageDrive"        # a plant of the manifest ...
    # source = "../modelica/MyLib"                # ... or with source: built from this .mo
    #                                             #     file or package into .build/ (when changed)
    # fmu = "build/MyDrive.fmu"                   # ... or an FMU file
    start_values = { R = 1.9 }                    # parameters, inputs, states (before initialization)
    inputs = { gates = [[0.0, 1], [0.06, 4]] }    # open loop only: [time, value] steps of inputs
    stop_time = 0.1                               # [s]
    output_interval = 1e-4                        # [s]; with a controller: of the fine trace
    tolerance = 1e-6                              # optional: the FMU's relative tolerance
    delay = 5e-4                                  # optional: computation delay [s] (controller)
    compare = "samples"                           # "samples" (default with a controller) or "trace"
    time_range = [0.09, 0.1]                      # optional: compare only this window [s]
    reference = "reference/VoltageDrive_PD_delay_half.csv"   # default reference/<name>.csv
    signals = ["phi_l", "u"]                      # or a table with tubes per signal:
    # [case.signals]
    # i = { rel = 0.002, abs = 1e-4, window = 1e-6 }

    [case.controller]                             # optional: a servolab.control controller
    type = "PD"                                   # P, PI, PD, PID, or "package.module:factory"
    kp = 350.0
    kd = 1.6
    sample_period = 1e-3
    setpoint = 0.02
    derivative_filter = 2e-4

    [[case.sensors]]                              # optional: servolab.sensors
    type = "QuadratureEncoder"
    signal = "phi_m"
    cpr = 500
    name = "enc"

Without a controller the plant runs open loop (inputs from `start_values`,
then the `inputs` steps) and every multiple of `output_interval` is recorded;
with one, :func:`servolab.cosimulate` runs it and its ``samples`` (or
``trace``) are compared.  Each case runs in a fresh plant instance, so cases
are independent and :func:`run_cases` can hand them to an executor.
"""

from __future__ import annotations

import importlib
import math
import os
import re
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigurationError, ServoLabError
from ..tomlfile import read_toml
from .compare import Tolerance, compare
from .references import file_sha256, read_reference

__all__ = ["Case", "CaseResult", "load_cases", "resolve_fmus", "run_case", "run_cases"]

_KEYS = {"name", "description", "model", "source", "fmu", "start_values", "inputs", "stop_time",
         "output_interval", "tolerance", "delay", "compare", "time_range", "reference",
         "signals", "controller", "sensors"}
_TOLERANCE_KEYS = {"rel", "abs", "window"}
_CONTROLLERS = ("P", "PI", "PD", "PID")


@dataclass
class Case:
    """One regression case (the fields of a ``[[case]]`` table, paths resolved).

    Attributes
    ----------
    name : str
        Unique name.
    file : pathlib.Path
        The cases file.
    line : int
        Line of the case's ``name`` in that file.
    signals : dict of str to Tolerance
        Signals to compare and their tubes.
    reference : pathlib.Path
        The reference CSV.
    stop_time, output_interval : float
        [s].
    model : str or None
        Qualified model name, built from the manifest.
    fmu : pathlib.Path or None
        FMU file (given, or resolved from `model` by :func:`resolve_fmus`).
    start_values : dict
        Set before initialization.
    inputs : dict of str to list of (float, float)
        Open-loop input steps ``[time, value]``.
    tolerance : float or None
        Relative tolerance of the FMU's solver.
    delay : float
        Computation delay of the controller [s].
    controller : dict or None
        ``type`` and the arguments of the controller.
    sensors : list of dict
        ``type`` and the arguments of each sensor.
    compare : str
        ``"samples"`` or ``"trace"``.
    time_range : tuple of float or None
        Compared window [s].
    description : str
        Free text, shown in reports.
    manifest : pathlib.Path or None
        The manifest `model` is built from.
    source : pathlib.Path or None
        Modelica file or package `model` is built from instead of the manifest.
    """

    name: str
    file: Path
    line: int
    signals: dict[str, Tolerance]
    reference: Path
    stop_time: float
    output_interval: float
    model: str | None = None
    fmu: Path | None = None
    start_values: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, list] = field(default_factory=dict)
    tolerance: float | None = None
    delay: float = 0.0
    controller: dict[str, Any] | None = None
    sensors: list[dict[str, Any]] = field(default_factory=list)
    compare: str = "trace"
    time_range: tuple[float, float] | None = None
    description: str = ""
    manifest: Path | None = None
    source: Path | None = None

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line} (case {self.name!r})"

    def settings(self) -> str:
        """The run's settings as one line (for reference provenance).

        Returns
        -------
        str
        """
        parts = [f"stop_time={self.stop_time!r}", f"output_interval={self.output_interval!r}"]
        for key in ("start_values", "inputs", "tolerance", "controller", "sensors", "time_range"):
            value = getattr(self, key)
            if value:
                parts.append(f"{key}={value!r}")
        if self.controller:
            parts.append(f"delay={self.delay!r} compare={self.compare}")
        return " ".join(parts)


@dataclass
class CaseResult:
    """Outcome of :func:`run_case`.

    Attributes
    ----------
    case : Case
    comparisons : list of SignalComparison
        One per signal (empty if the case failed to run).
    error : str
        Why the case failed to run or could not be compared, else "".
    data : dict of str to numpy.ndarray
        ``time`` and the case's signals as computed (for ``--update`` and plots).
    fmu_sha256 : str
        Hash of the FMU that ran.
    elapsed : float
        Wall time [s].
    """

    case: Case
    comparisons: list = field(default_factory=list)
    error: str = ""
    data: dict[str, np.ndarray] = field(default_factory=dict)
    fmu_sha256: str = ""
    elapsed: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.error and all(c.ok for c in self.comparisons)


# ---- reading the cases file ------------------------------------------------------------

def _case_lines(text):
    """Line numbers of the ``name = ...`` of each [[case]] table, in order."""
    lines, in_case = [], False
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped.startswith("["):
            in_case = stripped.replace(" ", "") == "[[case]]"
            if in_case:
                lines.append(number)
        elif in_case and re.match(r"name\s*=", stripped):
            lines[-1] = number
    return lines


def _number(where, key, value, positive=True, allow_zero=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigurationError(f"{where}: {key} must be a finite number, got {value!r}", name=key)
    if positive and (value < 0 or (value == 0 and not allow_zero)):
        raise ConfigurationError(f"{where}: {key} must be {'>=' if allow_zero else '>'} 0, "
                                 f"got {value!r}", name=key)
    return float(value)


def _table(where, key, value, kind=dict):
    if not isinstance(value, kind):
        raise ConfigurationError(f"{where}: {key} must be a {'table' if kind is dict else 'list'}, "
                                 f"got {value!r}", name=key)
    return value


def _signals(where, value):
    if isinstance(value, list) and value and all(isinstance(s, str) for s in value):
        return {s: Tolerance() for s in value}
    if not isinstance(value, dict) or not value:
        raise ConfigurationError(f"{where}: signals must be a non-empty list of names or a table "
                                 f"name = {{rel, abs, window}}", name="signals")
    out = {}
    for name, tol in value.items():
        tol = _table(where, f"signals.{name}", tol)
        unknown = set(tol) - _TOLERANCE_KEYS
        if unknown:
            raise ConfigurationError(f"{where}: signal {name!r}: unknown key(s) {sorted(unknown)} "
                                     f"(allowed: rel, abs, window)", name=name)
        window = tol.get("window")
        out[name] = Tolerance(_number(where, f"{name}.rel", tol.get("rel", 0.002), allow_zero=True),
                              _number(where, f"{name}.abs", tol.get("abs", 0.0), allow_zero=True),
                              None if window is None else _number(where, f"{name}.window", window,
                                                                  allow_zero=True))
    return out


def _inputs(where, value):
    out = {}
    for name, steps in _table(where, "inputs", value).items():
        ok = isinstance(steps, list) and steps and all(
            isinstance(s, list) and len(s) == 2 and all(isinstance(v, (int, float)) for v in s)
            for s in steps)
        if not ok:
            raise ConfigurationError(f"{where}: inputs.{name} must be a list of [time, value] "
                                     f"pairs, got {steps!r}", name=name)
        times = [s[0] for s in steps]
        if times != sorted(times):
            raise ConfigurationError(f"{where}: inputs.{name}: times must increase", name=name)
        out[name] = [(float(t), v) for t, v in steps]
    return out


def _case(entry, path, line, manifest):
    where = f"{path}:{line}"
    if not isinstance(entry, dict) or not isinstance(entry.get("name"), str) or not entry["name"]:
        raise ConfigurationError(f"{where}: every [[case]] needs a name", name="name")
    where = f"{path}:{line} (case {entry['name']!r})"
    unknown = set(entry) - _KEYS
    if unknown:
        raise ConfigurationError(f"{where}: unknown key(s) {sorted(unknown)}", name=sorted(unknown)[0])
    if ("model" in entry) == ("fmu" in entry) or ("source" in entry and "model" not in entry):
        raise ConfigurationError(f"{where}: give either model (a plant of the manifest, or with "
                                 "source: a Modelica file or package) or fmu", name="model")
    for key in ("stop_time", "output_interval", "signals"):
        if key not in entry:
            raise ConfigurationError(f"{where}: {key} is required", name=key)
    controller = entry.get("controller")
    if controller is not None:
        controller = dict(_table(where, "controller", controller))
        if not isinstance(controller.get("type"), str):
            raise ConfigurationError(f"{where}: controller.type is required ({', '.join(_CONTROLLERS)} "
                                     "or 'module:factory')", name="controller.type")
    if controller is not None and "inputs" in entry:
        raise ConfigurationError(f"{where}: inputs (open-loop steps) and a controller exclude each "
                                 "other", name="inputs")
    sensors = _table(where, "sensors", entry.get("sensors", []), list)
    for s in sensors:
        if not isinstance(s, dict) or not isinstance(s.get("type"), str):
            raise ConfigurationError(f"{where}: every sensor needs a type", name="sensors")
    compare_with = entry.get("compare", "samples" if controller else "trace")
    if compare_with not in ("samples", "trace"):
        raise ConfigurationError(f"{where}: compare must be 'samples' or 'trace', got {compare_with!r}",
                                 name="compare")
    if compare_with == "samples" and not controller:
        raise ConfigurationError(f"{where}: compare = 'samples' needs a controller", name="compare")
    time_range = entry.get("time_range")
    if time_range is not None:
        if not (isinstance(time_range, list) and len(time_range) == 2):
            raise ConfigurationError(f"{where}: time_range must be [start, stop]", name="time_range")
        time_range = tuple(_number(where, "time_range", t, allow_zero=True) for t in time_range)
        if time_range[0] >= time_range[1]:
            raise ConfigurationError(f"{where}: time_range start must be below its stop",
                                     name="time_range")
    reference = path.parent / entry.get("reference", f"reference/{entry['name']}.csv")
    return Case(
        name=entry["name"], file=path, line=line, signals=_signals(where, entry["signals"]),
        reference=reference, stop_time=_number(where, "stop_time", entry["stop_time"]),
        output_interval=_number(where, "output_interval", entry["output_interval"]),
        model=entry.get("model"), fmu=path.parent / entry["fmu"] if "fmu" in entry else None,
        start_values=dict(_table(where, "start_values", entry.get("start_values", {}))),
        inputs=_inputs(where, entry.get("inputs", {})),
        tolerance=None if "tolerance" not in entry else _number(where, "tolerance", entry["tolerance"]),
        delay=_number(where, "delay", entry.get("delay", 0.0), allow_zero=True),
        controller=controller, sensors=[dict(s) for s in sensors], compare=compare_with,
        time_range=time_range, description=str(entry.get("description", "")), manifest=manifest,
        source=path.parent / entry["source"] if "source" in entry else None)


def load_cases(path: str | os.PathLike, only=None) -> list[Case]:
    """Read a cases file (format: see the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file.
    only : sequence of str, optional
        Keep only these cases (by name), in the file's order.

    Returns
    -------
    list of Case

    Raises
    ------
    ConfigurationError
        The file is missing or not valid TOML, a case lacks a required key,
        has an unknown key or a bad value, two cases share a name, or a name
        in `only` is not a case; the message names the file, the line and
        the case.
    """
    path = Path(path).resolve()
    text, data = read_toml(path, "cases file")
    unknown = set(data) - {"manifest", "case"}
    if unknown:
        raise ConfigurationError(f"{path}: unknown top-level key(s) {sorted(unknown)} "
                                 "(allowed: manifest, [[case]])", name=sorted(unknown)[0])
    entries = data.get("case", [])
    if not isinstance(entries, list) or not entries:
        raise ConfigurationError(f"{path}: no [[case]] tables", name=str(path))
    manifest = (path.parent / data["manifest"]).resolve() if "manifest" in data else None
    lines = _case_lines(text) + [0] * len(entries)
    cases, seen = [], {}
    for entry, line in zip(entries, lines):
        case = _case(entry, path, line, manifest)
        if case.name in seen:
            raise ConfigurationError(f"{path}:{line}: case {case.name!r} is already defined at line "
                                     f"{seen[case.name]}", name=case.name)
        seen[case.name] = line
        cases.append(case)
    if only:
        missing = [n for n in only if n not in seen]
        if missing:
            raise ConfigurationError(f"{path}: no case named {', '.join(map(repr, missing))} "
                                     f"(cases: {', '.join(seen)})", name=missing[0])
        cases = [c for c in cases if c.name in set(only)]
    return cases


def resolve_fmus(cases: list[Case], manifest: str | os.PathLike | None = None,
                 log=lambda line: None) -> list[Case]:
    """Set the FMU of every case that names a `model`, building the manifest once.

    Parameters
    ----------
    cases : list of Case
        Cases from :func:`load_cases`; changed in place.
    manifest : str or pathlib.Path, optional
        Overrides the cases' own manifest (default: the one of the cases file,
        else ``fmus/manifest.toml`` found upwards from it).
    log : callable
        Receives the build lines.

    Returns
    -------
    list of Case
        `cases`.

    Raises
    ------
    ConfigurationError
        A model is not in the manifest, or an FMU file is missing.
    """
    by_manifest = {}
    for case in cases:
        if case.source is not None:
            case.fmu = _build_source(case, log)
        elif case.model is not None:
            m = Path(manifest).resolve() if manifest else case.manifest
            by_manifest.setdefault(m, []).append(case)
        elif not case.fmu.is_file():
            raise ConfigurationError(f"{case.where}: FMU {case.fmu} not found", name=str(case.fmu))
    if by_manifest:
        from ..compiler.manifest import build_all, find_manifest, read_manifest
    for m, group in by_manifest.items():
        m = m if m is not None else find_manifest(group[0].file.parent)
        targets = {t.model: m.parent / t.fmu_name for t in read_manifest(m)}
        for case in group:
            if case.model not in targets:
                raise ConfigurationError(f"{case.where}: model {case.model} is not in {m} "
                                         f"(it lists {', '.join(targets)})", name=case.model)
        build_all(m, log=log)
        for case in group:
            case.fmu = targets[case.model]
    return cases


def _build_source(case, log):
    """Build `case.model` from `case.source` into .build/ next to the cases file, if changed."""
    import zipfile

    from ..compiler.packaging import build_fmu, inputs_digest, model_identifier

    if not case.source.exists():
        raise ConfigurationError(f"{case.where}: source {case.source} not found", name=str(case.source))
    out = case.file.parent / ".build" / case.model
    fmu = out / f"{model_identifier(case.model)}.fmu"
    digest = inputs_digest(case.source, case.model)
    try:
        with zipfile.ZipFile(fmu) as zf:
            if zf.read("resources/build-inputs.txt").decode() == digest:
                return fmu
    except (OSError, KeyError, zipfile.BadZipFile):
        pass
    fmu = build_fmu(case.source, case.model, out, stamp=digest)
    log(f"built {fmu}")
    return fmu


# ---- running ---------------------------------------------------------------------------

def _factory(case, kind, namespace, spec):
    name = spec["type"]
    if ":" in name:
        module, _, attr = name.partition(":")
        try:
            return getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise ConfigurationError(f"{case.where}: {kind} type {name!r}: {exc}", name=name) from None
    module = importlib.import_module(namespace)
    if name.startswith("_") or name not in getattr(module, "__all__", ()):
        raise ConfigurationError(f"{case.where}: unknown {kind} type {name!r} (in {namespace}: "
                                 f"{', '.join(getattr(module, '__all__', ()))})", name=name)
    return getattr(module, name)


def _build(case, kind, namespace, spec):
    factory = _factory(case, kind, namespace, spec)
    args = {k: v for k, v in spec.items() if k != "type"}
    try:
        return factory(**args)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(f"{case.where}: {kind} {spec['type']}: {exc}", name=spec["type"]) from None


def _open_loop(case):
    from ..sim.plant import Plant

    n = int(math.floor(case.stop_time / case.output_interval * (1 + 1e-12)))
    grid = np.arange(n + 1) * case.output_interval
    if case.time_range is not None:     # record only the compared window
        grid = grid[(grid >= case.time_range[0] * (1 - 1e-12)) & (grid <= case.time_range[1])]
    steps = sorted((t, name, v) for name, s in case.inputs.items() for t, v in s)
    data = np.empty((len(grid), len(case.signals)))
    with Plant(case.fmu) as plant:
        _check_names(case, plant, case.signals, "signal")
        _check_names(case, plant, case.inputs, "input")
        plant.initialize(case.start_values, tolerance=case.tolerance)
        s = 0
        names = list(case.signals)
        for k, t in enumerate(grid.tolist()):
            while s < len(steps) and steps[s][0] <= t:
                if steps[s][0] > plant.time:
                    plant.step_to(steps[s][0])
                plant.set(steps[s][1], steps[s][2])
                s += 1
            if t > plant.time:
                plant.step_to(t)
            data[k] = plant.get(names)
    return {"time": grid, **{name: data[:, j] for j, name in enumerate(names)}}


def _check_names(case, plant, names, what):
    for name in names:
        if name not in plant.variables:
            raise ConfigurationError(f"{case.where}: {what} {name!r} is not a variable of "
                                     f"{plant.model_name}", name=name)


def _closed_loop(case):
    from ..sim.cosim import cosimulate

    controller = _build(case, "controller", "servolab.control", case.controller)
    sensors = [_build(case, "sensor", "servolab.sensors", s) for s in case.sensors]
    res = cosimulate(case.fmu, controller, stop_time=case.stop_time, start_values=case.start_values,
                     sensors=sensors, delay=case.delay, output_interval=case.output_interval,
                     tolerance=case.tolerance)
    table = getattr(res, case.compare)
    missing = [s for s in case.signals if s not in table.dtype.names]
    if missing:
        raise ConfigurationError(f"{case.where}: signal(s) {missing} not in the co-simulation's "
                                 f"{case.compare} (it has {', '.join(table.dtype.names[1:])})",
                                 name=missing[0])
    keep = np.ones(len(table), bool)
    if case.time_range is not None:     # keep only the compared window
        keep = (table["time"] >= case.time_range[0]) & (table["time"] <= case.time_range[1])
    return {"time": table["time"][keep].astype(float),
            **{s: table[s][keep].astype(float) for s in case.signals}}


def run_case(case: Case, reference: bool = True) -> CaseResult:
    """Run one case and compare it with its reference.

    Parameters
    ----------
    case : Case
        With its FMU set (see :func:`resolve_fmus`).
    reference : bool, default True
        Compare with the reference (False: only run, e.g. to record a new one).

    Returns
    -------
    CaseResult
        A servolab error while running or comparing (bad settings, a failing
        FMU, a missing or malformed reference) is returned as its `error`,
        never raised, so one broken case does not stop a whole run.
    """
    start = _time.perf_counter()
    out = CaseResult(case)
    try:
        if case.fmu is None:
            raise ConfigurationError(f"{case.where}: no FMU (call resolve_fmus first)", name=case.name)
        out.fmu_sha256 = file_sha256(case.fmu)
        out.data = _closed_loop(case) if case.controller else _open_loop(case)
        if reference:
            if not case.reference.is_file():
                raise ConfigurationError(f"{case.where}: reference {case.reference} does not exist "
                                         "(record it with servolab regress --update)",
                                         name=str(case.reference))
            out.comparisons = compare(out.data, read_reference(case.reference), case.signals,
                                      time_range=case.time_range)
    except ServoLabError as exc:
        out.error = str(exc)
    out.elapsed = _time.perf_counter() - start
    return out


def run_cases(cases: list[Case], executor=None, reference: bool = True) -> list[CaseResult]:
    """Run cases serially, or through ``executor.map`` (e.g. a process pool).

    Parameters
    ----------
    cases : list of Case
        With their FMUs set.
    executor : object, optional
        Anything with ``map(function, iterable)`` returning results in order
        (``concurrent.futures`` executors, the sweep engine's).
    reference : bool, default True
        Compare with the references.

    Returns
    -------
    list of CaseResult
        In the order of `cases`.
    """
    if executor is None:
        return [run_case(c, reference) for c in cases]
    return list(executor.map(run_case, cases, [reference] * len(cases)))

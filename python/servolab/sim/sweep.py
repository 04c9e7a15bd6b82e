"""The parameter-sweep engine: one case, many points, serial, in processes or on Dask.

::

    table = servolab.sweep(case, grid={"f_pwm": [5e3, 1e4], "L": [2e-5, 2e-4]},
                           store="out/ripple", executor="processes")

Semantics
---------
* **Points.** ``grid`` (full factorial, last axis fastest), ``points`` (a list
  of dicts, or a sampler from :mod:`servolab.sim.samplers`).  Point ``k`` gets
  the seed :func:`~servolab.sim.samplers.point_seed` ``(seed, k)``; the case
  is called as ``case(point)`` with the axis values and ``"seed"``, and
  returns a dict of metrics (numbers, bools, strings; numpy arrays are kept
  apart as the point's arrays, e.g. decimated traces).
* **Axes are checked first.**  A case with ``check_axes(names)`` (the
  :mod:`~servolab.sim.cases` helpers) rejects unknown axis names before any
  point runs; with ``executor="processes"`` the case is pickled first, and a
  case that cannot be pickled is a :class:`~servolab.ConfigurationError`
  telling how to fix it.
* **Table.**  A ``pandas.DataFrame`` indexed by ``index`` (the point's
  number): the axes, ``seed``, the metrics (in order of first appearance),
  ``status`` (``"ok"``/``"failed"``), ``error`` (message), ``seconds``
  (wall time of the point).  Every column but ``seconds`` is identical, bit
  for bit, whether the sweep ran serially, in processes or on Dask, in one go
  or resumed.  ``table.attrs``: ``"sweep"`` (the description: case
  fingerprint with the FMU's SHA-256, axes, seed, number of points, counts),
  ``"arrays"`` (``{index: {name: array}}`` of the points that kept some).
* **Faults.**  A point that raises, exceeds ``timeout`` or whose worker
  process dies is recorded as failed with its message and all others
  complete; ``retries`` runs failed points again (up to that many times).
* **Store.**  With ``store=DIR`` every finished point is written at once and
  atomically (:mod:`~servolab.sim.sweep_store`): after a ``kill -9`` the same
  call completes the rest -- every point exactly once, the table equal to an
  uninterrupted run's.  A store of a different sweep (other points, seed,
  case or FMU) is refused unless ``fresh=True``; ``rerun_failed=True`` runs
  the recorded failures again.  The table is also written as
  ``results.csv`` and ``results.parquet``.
* **Executors.**  ``"serial"``, ``"processes"`` (``workers`` processes, default
  the machine's cores, fault-isolated; see :mod:`~servolab.sim.sweep_pool`),
  a ``dask.distributed.Client`` (the case, FMU bytes included, is scattered
  to the workers once) or any ``concurrent.futures.Executor``.
* **Progress.**  A tqdm bar on stderr (done, failed, rate, ETA) when stderr is a
  terminal and ``progress`` is true (``"always"``: also when it is not).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from ..errors import ConfigurationError
from . import sweep_pool
from .cases import callable_name
from .samplers import grid_points, point_seed, scalar
from .sweep_store import SweepStore

__all__ = ["sweep", "sweep_points", "RESERVED"]

#: Column names an axis or metric may not take.
RESERVED = ("index", "seed", "status", "error", "seconds")


def sweep_points(grid: Mapping[str, Sequence[Any]] | None = None,
                 points: Iterable[Mapping[str, Any]] | Any | None = None,
                 seed: int = 0) -> list[dict[str, Any]]:
    """The sweep's points from a grid, a list or a sampler (in index order).

    Parameters
    ----------
    grid : dict of str to sequence, optional
        Full factorial.
    points : list of dict or sampler, optional
        Explicit points (all with the same axes) or an object with
        ``points(seed)``.
    seed : int
        The sweep's seed (for a sampler without its own).

    Returns
    -------
    list of dict

    Raises
    ------
    ConfigurationError
        Neither or both given, no points, mixed or reserved axis names.
    """
    if (grid is None) == (points is None):
        raise ConfigurationError("give the sweep either grid= or points=", name="grid")
    if grid is not None:
        pts = grid_points(grid)
    elif hasattr(points, "points"):
        pts = points.points(seed)
    else:
        pts = [{str(k): scalar(k, v) for k, v in dict(p).items()} for p in points]
    if not pts:
        raise ConfigurationError("the sweep has no points", name="points")
    axes = list(pts[0])
    for k, p in enumerate(pts):
        if list(p) != axes:
            raise ConfigurationError(f"point {k} has the axes {list(p)}, point 0 {axes}",
                                     name="points")
    bad = [a for a in axes if a in RESERVED]
    if bad:
        raise ConfigurationError(f"axis names {bad} are reserved for table columns "
                                 f"({', '.join(RESERVED)})", name=", ".join(bad))
    return pts


def _fingerprint(case):
    fp = getattr(case, "fingerprint", None)
    if callable(fp):
        return fp()
    return {"kind": "function", "name": callable_name(case)}


def _spec(case, points, seed):
    spec = {"case": _fingerprint(case), "axes": list(points[0]), "points": points,
            "seed": int(seed)}
    return json.loads(json.dumps(spec))


def _executor_name(executor):
    return executor if isinstance(executor, str) else callable_name(executor)


def _runner(case, tasks, executor, workers, timeout, chunksize, start_method, case_bytes):
    if executor == "serial":
        return sweep_pool.run_serial(case, tasks, timeout)
    if executor == "processes":
        return sweep_pool.run_processes(case_bytes, tasks, workers, timeout, chunksize,
                                        start_method)
    if hasattr(executor, "submit"):
        return sweep_pool.run_futures(executor, case, tasks, workers, timeout, chunksize)
    raise ConfigurationError(f"executor must be 'serial', 'processes', a dask.distributed.Client "
                             f"or a concurrent.futures.Executor, got {executor!r}",
                             name="executor")


class _Progress:
    def __init__(self, progress, total, done, failed):
        self.bar = None
        show = progress == "always" or (progress and sys.stderr.isatty())
        if show:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, desc="sweep", unit="pt", file=sys.stderr,
                            dynamic_ncols=True)
            self.failed = failed
            self.bar.set_postfix(failed=failed)

    def update(self, record):
        if self.bar is not None:
            if record["status"] != "ok":
                self.failed += 1
                self.bar.set_postfix(failed=self.failed)
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _check_workers(workers):
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or int(workers) != workers or workers < 1:
        raise ConfigurationError(f"workers must be a whole number >= 1, got {workers!r}",
                                 name="workers")
    return int(workers)


def _check_options(timeout, retries):
    if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
        raise ConfigurationError(f"timeout must be a number of seconds > 0, got {timeout!r}",
                                 name="timeout")
    if isinstance(retries, bool) or int(retries) != retries or retries < 0:
        raise ConfigurationError(f"retries must be a whole number >= 0, got {retries!r}",
                                 name="retries")


def sweep(case: Callable[[dict], dict], grid: Mapping[str, Sequence[Any]] | None = None,
          points: Iterable[Mapping[str, Any]] | Any | None = None, *,
          store: str | os.PathLike | None = None, executor: Any = "processes",
          workers: int | None = None, progress: bool | str = True, timeout: float | None = None,
          retries: int = 0, seed: int = 0, chunksize: int | None = None, resume: bool = True,
          fresh: bool = False, rerun_failed: bool = False,
          start_method: str | None = None) -> Any:
    """Run `case` on every point of a grid or list and return the table (see the module docstring).

    Parameters
    ----------
    case : callable
        ``case(point) -> dict`` of metrics; top-level (picklable) for
        processes and Dask.  :class:`~servolab.sim.cases.CosimCase` and
        :class:`~servolab.sim.cases.PlantCase` build one from an FMU.
    grid : dict of str to sequence, optional
        Full-factorial axes.
    points : list of dict or sampler, optional
        Explicit points, or a sampler (:mod:`servolab.sim.samplers`).
    store : str or pathlib.Path, optional
        Directory of the resumable store; None: in memory only.
    executor : {"serial", "processes"} or Client or Executor
        Where the points run.
    workers : int, optional
        Processes (``"processes"``) or parallel slots of an Executor; default
        the machine's cores.
    progress : bool or "always"
        The tqdm progress bar on stderr (only on a terminal unless "always").
    timeout : float, optional
        Seconds per point before it is recorded as failed.
    retries : int
        Times a failed point is run again.
    seed : int
        The sweep's seed (per-point seeds, samplers).
    chunksize : int, optional
        Points sent to a worker at once; default guided (<= 8; on Dask or an executor grown
        to ~0.1 s of work once the points' cost is known).
    resume : bool
        Continue an existing store of the same sweep (False: refuse it).
    fresh : bool
        Start an existing store over.
    rerun_failed : bool
        Run the points recorded as failed in the store again.
    start_method : str, optional
        ``multiprocessing`` start method of the worker processes (default fork
        where available).

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ConfigurationError
        Bad points or options, unknown axis names, a non-picklable case for
        processes, a store of a different sweep.
    """
    _check_options(timeout, retries)
    pts = sweep_points(grid, points, seed)
    check = getattr(case, "check_axes", None)
    if callable(check):
        check(list(pts[0]))
    workers = _check_workers(workers)
    case_bytes = sweep_pool.check_picklable(case) if executor == "processes" else None
    spec = _spec(case, pts, seed)
    records = {}
    st = None
    if store is not None:
        st = SweepStore(store)
        st.open(spec, resume=resume, fresh=fresh)
        for index in sorted(st.done()):
            rec = st.read(index)
            if rerun_failed and rec["status"] != "ok":
                st.discard(index)
            else:
                records[index] = rec
    t0 = time.perf_counter()
    _execute(case, spec["points"], int(seed), records, st, executor, workers, progress,
             timeout, retries, chunksize, start_method, case_bytes)
    table = _table(spec, records, executor, time.perf_counter() - t0)
    if st is not None:
        st.write_table(table)
        table.attrs["sweep"]["store"] = str(st.path)
    return table


def _execute(case, points, seed, records, st, executor, workers, progress, timeout, retries,
             chunksize, start_method, case_bytes):
    """Run the points without a record into `records` (and the store), with retries."""
    todo = [(k, points[k], point_seed(seed, k)) for k in range(len(points)) if k not in records]
    failed_before = sum(r["status"] != "ok" for r in records.values())
    bar = _Progress(progress, len(points), len(points) - len(todo), failed_before)
    attempts = dict.fromkeys((t[0] for t in todo), 0)
    try:
        while todo:
            again = []
            for rec in _runner(case, todo, executor, workers, timeout, chunksize, start_method,
                               case_bytes):
                k = rec["index"]
                attempts[k] += 1
                if rec["status"] != "ok" and attempts[k] <= retries:
                    again.append((k, points[k], rec["seed"]))
                    continue
                records[k] = rec
                if st is not None:
                    st.write(rec)
                bar.update(rec)
            todo = sorted(again)
    finally:
        bar.close()


def _columns(records, axes):
    metrics = []
    seen = set()
    for k in sorted(records):
        for name in records[k]["metrics"]:
            if name not in seen:
                seen.add(name)
                metrics.append(name)
    clash = [m for m in metrics if m in RESERVED or m in axes]
    if clash:
        raise ConfigurationError(f"metric names {clash} clash with axis or table columns",
                                 name=", ".join(clash))
    return metrics


def _table(spec, records, executor, seconds):
    import pandas as pd

    axes = spec["axes"]
    metrics = _columns(records, axes)
    index = sorted(records)
    data = {a: [records[k]["point"][a] for k in index] for a in axes}
    data["seed"] = [records[k]["seed"] for k in index]
    for m in metrics:
        data[m] = [records[k]["metrics"].get(m, math.nan) for k in index]
    for c in ("status", "error", "seconds"):
        data[c] = [records[k][c] for k in index]
    table = pd.DataFrame(data, index=pd.Index(index, name="index"))
    ok = int(sum(s == "ok" for s in data["status"]))
    table.attrs["sweep"] = {**spec, "n_points": len(spec["points"]), "ok": ok,
                            "failed": len(index) - ok, "executor": _executor_name(executor),
                            "wall_seconds": seconds}
    del table.attrs["sweep"]["points"]
    table.attrs["arrays"] = {k: records[k]["arrays"] for k in index if records[k].get("arrays")}
    return table

"""``servolab sweep``: run a TOML sweep file, write the store, tables and plots, print a summary.

Outputs in ``--out DIR``: the store (``sweep.json``, ``points/``, ``arrays/``),
``results.csv`` and ``results.parquet``, one PNG per plot (``[[plots]]`` of the
file, or by default per numeric metric a heatmap over the first two axes and a
line plot over the first axis with one line per value of the second).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigurationError
from .sweep_spec import load_spec

__all__ = ["run_spec", "standard_plots", "summary"]

_MAX_PLOTS = 12


@contextlib.contextmanager
def _executor(workers, scheduler, dask_local, serial):
    if sum(bool(x) for x in (scheduler, dask_local, serial)) > 1:
        raise ConfigurationError("choose one of --serial, --scheduler and --dask-local",
                                 name="executor")
    if serial:
        yield "serial"
    elif scheduler or dask_local:
        from distributed import Client, LocalCluster

        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise ConfigurationError(f"cannot connect to the Dask scheduler {scheduler}: "
                                         f"{exc}", name="--scheduler") from exc
            with client:
                yield client
        else:
            with LocalCluster(n_workers=int(dask_local), threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                yield client
    else:
        yield "processes"


def _numeric_metrics(table, axes):
    skip = set(axes) | {"seed", "status", "error", "seconds"}
    out = []
    for c in table.columns:
        if c not in skip and table[c].dtype.kind in "fiub":
            out.append(c)
    return out


def standard_plots(table: Any, axes: Sequence[str]) -> list[dict[str, Any]]:
    """The default plots of a sweep table.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep's table.
    axes : sequence of str
        Its axes.

    Returns
    -------
    list of dict
        ``{"kind": "heatmap", x, y, z}`` / ``{"kind": "lines", x, y, hue}`` entries.
    """
    plots = []
    numeric_axes = [a for a in axes if table[a].dtype.kind in "fiu" and table[a].nunique() > 1]
    for m in _numeric_metrics(table, axes):
        if len(numeric_axes) >= 2:
            x, y = numeric_axes[:2]
            plots.append({"kind": "heatmap", "x": x, "y": y, "z": m})
            if table[y].nunique() <= 8:
                plots.append({"kind": "lines", "x": x, "y": m, "hue": y})
        elif numeric_axes:
            plots.append({"kind": "lines", "x": numeric_axes[0], "y": m})
    return plots[:_MAX_PLOTS]


def _draw(table, plots, out):
    from ..plotting import sweep_heatmap, sweep_lines

    paths = []
    for p in plots:
        if p["kind"] == "heatmap":
            path = out / f"heatmap_{p['z']}.png"
            sweep_heatmap(table, p["x"], p["y"], p["z"], path=path,
                          log_color=bool(p.get("log_color", False)))
        else:
            path = out / f"lines_{p['y']}.png"
            sweep_lines(table, p["x"], p["y"], p.get("hue"), path=path)
        paths.append(path)
    return paths


def summary(table: Any) -> list[list[Any]]:
    """Rows ``[metric, min, median, max]`` of the numeric metrics over the ok points.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep's table.

    Returns
    -------
    list of list
    """
    axes = table.attrs.get("sweep", {}).get("axes", [])
    ok = table[table["status"] == "ok"]
    rows = []
    for m in _numeric_metrics(table, axes):
        col = ok[m].astype(float)
        rows.append([m, col.min(), col.median(), col.max()])
    return rows


def run_spec(spec_file: str | os.PathLike, out: str | os.PathLike, *, workers: int | None = None,
             scheduler: str | None = None, dask_local: int | None = None, serial: bool = False,
             resume: bool = False, fresh: bool = False, rerun_failed: bool = False,
             progress: bool = True) -> Any:
    """Run a sweep file into `out` (store, results.csv/.parquet, plots) and print a summary.

    Parameters
    ----------
    spec_file : str or pathlib.Path
        The TOML sweep file (:mod:`servolab.sim.sweep_spec`).
    out : str or pathlib.Path
        Output directory, also the store.
    workers : int, optional
        Worker processes (default: the file's ``[sweep] workers``, else the cores).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``).
    dask_local : int, optional
        Run on a Dask LocalCluster with that many worker processes.
    serial : bool
        Run in this process.
    resume : bool
        Continue a store in `out` of the same sweep.
    fresh : bool
        Start a store in `out` over.
    rerun_failed : bool
        Run the points recorded as failed again (with `resume`).
    progress : bool
        Show the progress bar (on a terminal).

    Returns
    -------
    pandas.DataFrame
    """
    from ..tables import print_table
    from .sweep import sweep

    spec = load_spec(spec_file)
    opts = dict(spec.options)
    workers = workers or opts.pop("workers", None)
    opts.pop("workers", None)
    out = Path(out)
    with _executor(workers, scheduler, dask_local, serial) as executor:
        table = sweep(spec.case, spec.grid, spec.points, store=out, executor=executor,
                      workers=workers, progress=progress, resume=resume, fresh=fresh,
                      rerun_failed=rerun_failed, **opts)
    axes = table.attrs["sweep"]["axes"]
    plots = _draw(table, spec.plots or standard_plots(table, axes), out)
    info = table.attrs["sweep"]
    print(f"{info['n_points']} points: {info['ok']} ok, {info['failed']} failed, "
          f"{info['wall_seconds']:.2f} s on {info['executor']}")
    rows = summary(table)
    if rows:
        print_table(["metric", "min", "median", "max"], rows)
    for k, err in table.loc[table["status"] != "ok", "error"].head(5).items():
        print(f"point {k} failed: {err.splitlines()[0] if err else ''}")
    print(f"wrote {out / 'results.csv'}, results.parquet and {len(plots)} plot(s) to {out}")
    return table

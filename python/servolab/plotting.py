"""Figure handling shared by the examples and the experiments, and the sweep plots
(:func:`sweep_lines`, :func:`sweep_heatmap` of a :func:`servolab.sweep` table)."""

from __future__ import annotations

import os
from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["pyplot", "save_figure", "sweep_lines", "sweep_heatmap"]


def pyplot(show: bool = False) -> ModuleType:
    """matplotlib.pyplot, on the non-interactive Agg backend unless the figure is to be shown.

    Parameters
    ----------
    show : bool, default False
        False: select the Agg backend first (no window, works headless);
        True: keep matplotlib's default backend.

    Returns
    -------
    module
        ``matplotlib.pyplot``.
    """
    import matplotlib

    if not show:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Figure, path: str | os.PathLike[str], show: bool = False,
                **tight_layout: Any) -> None:
    """Lay out `fig`, write it to `path` (PNG, 120 dpi), show it if asked, and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; it is closed afterwards.
    path : str or pathlib.Path
        Output file (PNG at 120 dpi; the format follows the suffix).
    show : bool, default False
        Show the figure interactively before closing it.
    **tight_layout
        Passed to ``fig.tight_layout`` (e.g. ``rect=...``).
    """
    plt = pyplot(show)
    fig.tight_layout(**tight_layout)
    fig.savefig(path, dpi=120)
    if show:
        plt.show()
    plt.close(fig)


def _sweep_frame(table, columns):
    missing = [c for c in columns if c is not None and c not in table.columns]
    if missing:
        from .errors import ConfigurationError

        raise ConfigurationError(f"the sweep table has no column(s) {missing} (columns: "
                                 f"{', '.join(map(str, table.columns))})", name=", ".join(missing))
    return table[table["status"] == "ok"] if "status" in table.columns else table


def _log_axis(values):
    v = [float(x) for x in values if isinstance(x, (int, float))]
    return len(v) > 2 and min(v) > 0 and max(v) / min(v) >= 20


def sweep_lines(table: Any, x: str, y: str, hue: str | None = None, ax: Any = None,
                path: str | os.PathLike[str] | None = None, logx: bool | None = None,
                logy: bool = False, title: str | None = None) -> Any:
    """Line plot of a sweep metric against an axis, one line per value of a second axis.

    Points with ``status != "ok"`` are left out; several rows per (x, hue)
    (further axes) are averaged.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`servolab.sweep` table.
    x : str
        The axis on the horizontal axis.
    y : str
        The metric.
    hue : str, optional
        A second axis: one line per value.
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    path : str or pathlib.Path, optional
        Save the figure there (PNG) and close it.
    logx : bool, optional
        Log-scaled x; default when the values span >= 20x.
    logy : bool
        Log-scaled y.
    title : str, optional
        The title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ok = _sweep_frame(table, [x, y, hue])
    plt = pyplot(False)
    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.5))
    groups = [(None, ok)] if hue is None else list(ok.groupby(hue, sort=True))
    for value, part in groups:
        line = part.groupby(x, sort=True)[y].mean()
        ax.plot(line.index, line.to_numpy(dtype=float), "o-", ms=4,
                label=None if hue is None else f"{hue} = {value:g}" if isinstance(value, float)
                else f"{hue} = {value}")
    if logx if logx is not None else _log_axis(ok[x].unique()):
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, which="both", alpha=0.3)
    if hue is not None:
        ax.legend(fontsize=8)
    ax.set_title(title or f"{y} vs {x}", fontsize=10)
    if path is not None:
        save_figure(ax.figure, path)
    return ax


def sweep_heatmap(table: Any, x: str, y: str, z: str, ax: Any = None,
                  path: str | os.PathLike[str] | None = None, log_color: bool = False,
                  cmap: str = "viridis", title: str | None = None, label: str | None = None,
                  annotate: bool = False) -> Any:
    """Heatmap of a sweep metric over two axes, with a colour bar.

    Cells are the grid values of `x` and `y` (equally spaced cells, tick
    labels the values); several rows per cell (further axes) are averaged;
    failed points and missing cells are blank.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`servolab.sweep` table.
    x, y : str
        The two axes.
    z : str
        The metric (colour).
    ax : matplotlib.axes.Axes, optional
        Draw into it; default a new figure.
    path : str or pathlib.Path, optional
        Save the figure there (PNG) and close it.
    log_color : bool
        Logarithmic colour scale.
    cmap : str
        Matplotlib colour map.
    title : str, optional
        The title.
    label : str, optional
        Colour-bar label (default `z`).
    annotate : bool
        Write each cell's value into it.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import numpy as np

    ok = _sweep_frame(table, [x, y, z])
    plt = pyplot(False)
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5.5))
    xs = sorted(table[x].unique())
    ys = sorted(table[y].unique())
    cells = ok.groupby([y, x])[z].mean()
    grid = np.full((len(ys), len(xs)), np.nan)
    for (yv, xv), value in cells.items():
        grid[ys.index(yv), xs.index(xv)] = float(value)
    norm = None
    if log_color:
        from matplotlib.colors import LogNorm

        positive = grid[np.isfinite(grid) & (grid > 0)]
        if positive.size:
            norm = LogNorm(positive.min(), positive.max())
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap, norm=norm,
                      interpolation="nearest")
    ax.figure.colorbar(image, ax=ax, label=label or z)
    step_x, step_y = max(1, len(xs) // 10), max(1, len(ys) // 10)
    ax.set_xticks(range(0, len(xs), step_x), [f"{v:.3g}" if isinstance(v, float) else str(v)
                                              for v in xs[::step_x]], rotation=45)
    ax.set_yticks(range(0, len(ys), step_y), [f"{v:.3g}" if isinstance(v, float) else str(v)
                                              for v in ys[::step_y]])
    if annotate:
        for (r, c), value in np.ndenumerate(grid):
            if np.isfinite(value):
                ax.text(c, r, f"{value:.3g}", ha="center", va="center", fontsize=6, color="w")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(title or f"{z} over {x} x {y}", fontsize=10)
    if path is not None:
        save_figure(ax.figure, path)
    return ax

"""Figure handling shared by the examples and the experiments."""

from __future__ import annotations

import os
from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["pyplot", "save_figure"]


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

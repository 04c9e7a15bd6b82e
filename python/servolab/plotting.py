"""Figure handling shared by the examples and the experiments."""

__all__ = ["pyplot", "save_figure"]


def pyplot(show=False):
    """matplotlib.pyplot, on the non-interactive Agg backend unless the figure is to be shown."""
    import matplotlib

    if not show:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, show=False, **tight_layout):
    """Lay out `fig`, write it to `path` (PNG, 120 dpi), show it if asked, and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or pathlib.Path
    show : bool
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

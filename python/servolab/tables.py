"""Tables of results: CSV files and aligned tables printed to the terminal."""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

__all__ = ["write_csv", "print_table"]


def write_csv(path: str | os.PathLike, header: Sequence[str],
              rows: Iterable[Sequence[object]]) -> Path:
    """Write `rows` under `header` to a CSV file (floats with 10 significant digits).

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write.
    header : sequence of str
        Column names.
    rows : iterable of sequences
        One sequence per row, as long as `header`.

    Returns
    -------
    pathlib.Path
        `path`.
    """
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in rows:
            w.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])
    return Path(path)


def print_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> None:
    """Print `rows` as right-aligned columns under `header` (floats with 4 digits).

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : iterable of sequences
        One sequence per row.
    """
    cells = [[f"{v:.4g}" if isinstance(v, float) else str(v) for v in r] for r in rows]
    width = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(header)]
    print("  ".join(h.rjust(w) for h, w in zip(header, width)))
    for c in cells:
        print("  ".join(x.rjust(w) for x, w in zip(c, width)))

"""HTML report of a regression run: ``index.html`` with every case and its verdict, and
for each failing signal a PNG of the reference, its tube, the result and the violations."""

from __future__ import annotations

import html
import os
import re
from pathlib import Path

import numpy as np

__all__ = ["plot_signal", "write_report"]


def _slug(text):
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def plot_signal(result, comparison, path: str | os.PathLike) -> Path:
    """PNG of one signal: reference, tube band, result, violations; full run and a zoom.

    Parameters
    ----------
    result : CaseResult
        The case's run (its `data` holds the result trace).
    comparison : SignalComparison
        The signal's comparison (with its tube band).
    path : str or pathlib.Path
        The PNG file.

    Returns
    -------
    pathlib.Path
    """
    from ..plotting import pyplot, save_figure

    plt = pyplot()
    band = comparison.tube.band
    t, name = band["time"], comparison.signal
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    t0 = comparison.tube.violation_time
    span = max(40 * comparison.tube.window, 0.02 * (t[-1] - t[0]), 1e-12)
    for ax, zoom in zip(axes, (False, True)):
        sel = (np.abs(t - t0) <= span) if zoom else np.ones(t.shape, bool)
        ax.fill_between(t[sel], band["lower"][sel], band["upper"][sel], color="tab:blue",
                        alpha=0.25, lw=0, label="tube")
        ax.plot(t[sel], band["reference"][sel], color="tab:blue", lw=1, label="reference")
        tr, yr = result.data["time"], result.data[name]
        rs = (np.abs(tr - t0) <= span) if zoom else np.ones(tr.shape, bool)
        ax.plot(tr[rs], yr[rs], color="tab:orange", lw=1, ls="--", label="result")
        bad = sel & band["outside"]
        ax.plot(t[bad], band["result"][bad], "rx", ms=5, label="outside the tube")
        ax.set_xlabel("time [s]")
        ax.set_title(f"zoom at t = {t0:.6g} s" if zoom else f"{result.case.name}: {name}")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel(name)
    axes[0].legend(loc="best", fontsize=8)
    save_figure(fig, path)
    return Path(path)


_STYLE = """body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}.pass{color:#070}.fail{color:#b00;
font-weight:bold}img{max-width:100%;border:1px solid #ddd;margin:4px 0}"""


def _row(result, c, image):
    r = c.tube
    ratio = "" if r is None else f"{r.max_tube_ratio:.3g}"
    where = "" if r is None else f"{r.violation_time:.9g}"
    verdict = "pass" if c.ok else "FAIL"
    cells = [html.escape(result.case.name), html.escape(c.signal), ratio, where,
             f'<span class="{verdict.lower()}">{verdict}</span>', html.escape("" if c.ok else c.describe())]
    row = "<tr>" + "".join(f"<td>{x}</td>" for x in cells) + "</tr>"
    if image:
        row += f'<tr><td colspan="6"><img src="{html.escape(image)}" alt="{html.escape(c.signal)}"></td></tr>'
    return row


def write_report(results, directory: str | os.PathLike, title: str = "servolab regress") -> Path:
    """Write ``index.html`` and one PNG per failing signal into `directory`.

    Parameters
    ----------
    results : list of CaseResult
        From :func:`~servolab.regression.run_cases`.
    directory : str or pathlib.Path
        Created if missing.
    title : str
        Page title.

    Returns
    -------
    pathlib.Path
        The ``index.html``.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    failed = sum(not r.ok for r in results)
    rows = []
    for result in results:
        case = result.case
        if result.error:
            rows.append(f'<tr><td>{html.escape(case.name)}</td><td>(run)</td><td></td><td></td>'
                        f'<td><span class="fail">ERROR</span></td><td>{html.escape(result.error)}</td></tr>')
            continue
        for c in result.comparisons:
            image = None
            if not c.ok and c.tube is not None:
                image = f"{_slug(case.name)}__{_slug(c.signal)}.png"
                plot_signal(result, c, directory / image)
            rows.append(_row(result, c, image))
    summary = (f"{len(results)} cases, {failed} failed" if failed else f"{len(results)} cases, all passed")
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title><style>{_STYLE}</style></head>
<body><h1>{html.escape(title)}</h1><p>{html.escape(summary)}. "max error / tube": the largest
distance of the result from the reference's range in the time window, divided by the tube's
half-width (pass &le; 1).</p>
<table><tr><th>case</th><th>signal</th><th>max error / tube</th><th>where [s]</th><th>verdict</th>
<th>detail</th></tr>
{chr(10).join(rows)}
</table></body></html>
"""
    index = directory / "index.html"
    index.write_text(page)
    return index

"""The whole regression run behind ``servolab regress``: load, build, run, compare,
print the table, write the report and JUnit XML, update references."""

from __future__ import annotations

import os
import time
from pathlib import Path

from ..tables import print_table
from .cases import load_cases, resolve_fmus, run_cases
from .compare import compare
from .junit import write_junit
from .references import read_reference
from .report import write_report
from .update import update_references

__all__ = ["regress", "find_cases", "summary_rows"]

CASES_FILE = Path("regression") / "cases.toml"


def find_cases(start: str | os.PathLike | None = None) -> Path:
    """``regression/cases.toml`` in `start` or one of its parents.

    Parameters
    ----------
    start : str or pathlib.Path, optional
        Default the working directory.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigurationError
        There is none.
    """
    from ..errors import ConfigurationError

    here = Path(start or Path.cwd()).resolve()
    for folder in [here, *here.parents]:
        if (folder / CASES_FILE).is_file():
            return folder / CASES_FILE
    raise ConfigurationError(f"no {CASES_FILE} in {here} or its parents; give the cases file",
                             name=str(CASES_FILE))


def summary_rows(results) -> list[tuple]:
    """Rows (case, signal, max error / tube, where [s], verdict) of the printed table.

    Parameters
    ----------
    results : list of CaseResult

    Returns
    -------
    list of tuple
    """
    rows = []
    for r in results:
        if r.error:
            rows.append((r.case.name, "(run)", "-", "-", "ERROR"))
        for c in r.comparisons:
            t = c.tube
            rows.append((r.case.name, c.signal, "-" if t is None else f"{t.max_tube_ratio:.3g}",
                         "-" if t is None else f"{t.violation_time:.6g}", "pass" if c.ok else "FAIL"))
    return rows


def regress(cases_file=None, only=None, update=False, force=False, report=None, junit=None,
            manifest=None, executor=None, log=print) -> int:
    """Run the cases of a cases file; returns the exit status (0: every signal in its tube).

    Parameters
    ----------
    cases_file : str or pathlib.Path, optional
        Default ``regression/cases.toml`` found upwards from the working directory.
    only : sequence of str, optional
        Names of the cases to run.
    update : bool
        Rewrite the references from this run (see :mod:`servolab.regression.update`).
    force : bool
        With `update`: also overwrite independent references.
    report : str or pathlib.Path, optional
        Folder for ``index.html`` and the PNGs of failing signals.
    junit : str or pathlib.Path, optional
        JUnit XML file.
    manifest : str or pathlib.Path, optional
        Manifest to build `model` cases from (overrides the cases file's).
    executor : object, optional
        ``map``-capable executor for the cases (default serial).
    log : callable
        Receives the output lines.

    Returns
    -------
    int
        0 if every case ran and every signal stayed in its tube (with
        `update`: if every case ran and no kept independent reference fails),
        else 1.
    """
    start = time.perf_counter()
    cases = load_cases(cases_file or find_cases(), only)
    resolve_fmus(cases, manifest, log=lambda line: log(line) if "built" in line else None)
    results = run_cases(cases, executor, reference=True)
    if update:
        status = update_references(results, force=force, log=log)
        for r in results:       # show the table against the references as they are now
            if status[r.case.name] in ("written", "unchanged"):
                r.error = ""
                r.comparisons = compare(r.data, read_reference(r.case.reference), r.case.signals,
                                        time_range=r.case.time_range)
        bad = [r for r in results if status[r.case.name] == "skipped"
               or (status[r.case.name] == "kept" and not r.ok)]
        ok = not bad
    else:
        ok = all(r.ok for r in results)
    rows = summary_rows(results)
    print_table(("case", "signal", "max error / tube", "where [s]", "verdict"), rows)
    for r in results:
        if r.error:
            log(f"{r.case.name}: error: {r.error}")
        for c in r.comparisons:
            if not c.ok:
                log(f"{r.case.name}: {c.describe()}")
    if report is not None:
        log(f"report: {write_report(results, report)}")
    if junit is not None:
        log(f"JUnit XML: {write_junit(results, junit)}")
    failed = [r.case.name for r in results if not r.ok]
    log(f"{len(results)} cases, {len(rows)} signals, {len(failed)} failed"
        + (f" ({', '.join(failed)})" if failed else "") + f", {time.perf_counter() - start:.1f} s")
    return 0 if ok else 1

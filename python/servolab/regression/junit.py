"""JUnit XML of a regression run, one test case per case and signal (for CI systems)."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

__all__ = ["write_junit"]


def write_junit(results, path: str | os.PathLike, suite: str = "servolab regress") -> Path:
    """Write JUnit XML: a ``testcase`` per compared signal (``classname`` = the case).

    A case that failed to run gives one ``testcase`` named ``run`` with an
    ``error``; a signal outside its tube a ``failure`` whose message names the
    time and the distance outside the tube.

    Parameters
    ----------
    results : list of CaseResult
        From :func:`~servolab.regression.run_cases`.
    path : str or pathlib.Path
        The XML file; its folder is created if missing.
    suite : str
        Name of the test suite.

    Returns
    -------
    pathlib.Path
    """
    root = ET.Element("testsuites")
    ts = ET.SubElement(root, "testsuite", name=suite)
    tests = failures = errors = 0
    total = 0.0
    for result in results:
        case = result.case
        total += result.elapsed
        if result.error:
            tc = ET.SubElement(ts, "testcase", classname=case.name, name="run",
                               time=f"{result.elapsed:.3f}", file=str(case.file), line=str(case.line))
            ET.SubElement(tc, "error", message=result.error).text = result.error
            tests += 1
            errors += 1
            continue
        share = result.elapsed / max(len(result.comparisons), 1)
        for c in result.comparisons:
            tc = ET.SubElement(ts, "testcase", classname=case.name, name=c.signal,
                               time=f"{share:.3f}", file=str(case.file), line=str(case.line))
            tests += 1
            if not c.ok:
                failures += 1
                ET.SubElement(tc, "failure", message=c.describe()).text = (
                    f"{case.name}: {c.describe()}\nreference: {case.reference}")
    for element in (root, ts):
        element.set("tests", str(tests))
        element.set("failures", str(failures))
        element.set("errors", str(errors))
        element.set("time", f"{total:.3f}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path

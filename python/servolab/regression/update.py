"""``servolab regress --update``: rewrite regression references from a run.

Rules: only the references of cases that ran are touched; a reference of kind
``independent`` (closed form, scipy, rumoca) is kept unless ``force`` is
given; the provenance lines of the old file are kept, with ``kind``,
``source``, ``fmu_sha256``, ``settings`` and ``recorded`` brought up to date
(and ``replaces`` naming the source of an overwritten independent reference).
"""

from __future__ import annotations

import datetime

import numpy as np

from .. import __version__
from .references import INDEPENDENT, REGRESSION, read_reference, write_reference

__all__ = ["update_references", "difference"]


def difference(old, new_time, new_values):
    """Largest ``|new - old|`` of one signal, with `new` interpolated onto the old times.

    Parameters
    ----------
    old : tuple of numpy.ndarray
        (time, values) of the old reference.
    new_time, new_values : numpy.ndarray
        The new trace.

    Returns
    -------
    float
        ``inf`` if the time ranges differ.
    """
    t_old, y_old = old
    if t_old[0] != new_time[0] or t_old[-1] != new_time[-1]:
        return float("inf")
    return float(np.max(np.abs(np.interp(t_old, new_time, new_values) - y_old)))


def _provenance(result, old, replaced):
    case = result.case
    prov = dict(old.provenance) if old is not None else {}
    prov.setdefault("case", case.name)
    if case.description:
        prov.setdefault("description", case.description)
    prov["kind"] = REGRESSION
    prov["source"] = (f"servolab {__version__} run (servolab regress --update): a regression "
                      "reference, checks that results do not change, not that they are right")
    if replaced:
        prov["replaces"] = f"{old.kind} reference: {old.provenance.get('source', '?')}"
    prov["model"] = case.model or str(case.fmu.name)
    prov["fmu_sha256"] = result.fmu_sha256
    prov["settings"] = case.settings()
    prov["recorded"] = datetime.date.today().isoformat()
    return prov


def update_references(results, force: bool = False, log=print) -> dict[str, str]:
    """Rewrite the references of the cases in `results` (rules: see the module docstring).

    Parameters
    ----------
    results : list of CaseResult
        From :func:`~servolab.regression.run_cases` (cases that failed to run
        are skipped).
    force : bool, default False
        Also overwrite independent references.
    log : callable
        Receives one line per reference and one per changed signal (max
        difference).

    Returns
    -------
    dict of str to str
        Case name -> ``"written"``, ``"unchanged"``, ``"kept"`` (independent,
        not forced) or ``"skipped"`` (did not run).
    """
    status = {}
    for result in results:
        case = result.case
        if not result.data:
            log(f"{case.name}: not updated, the case did not run: {result.error}")
            status[case.name] = "skipped"
            continue
        old = read_reference(case.reference) if case.reference.is_file() else None
        if old is not None and old.kind == INDEPENDENT and not force:
            log(f"{case.name}: kept {case.reference.name}: an independent reference "
                f"({old.provenance.get('source', '?')}); use --force to overwrite it with a servolab run")
            status[case.name] = "kept"
            continue
        time = result.data["time"]
        signals = {s: result.data[s] for s in case.signals}
        lines = []
        for name, values in signals.items():
            if old is None or name not in old.signals:
                lines.append(f"  {name}: new")
                continue
            d = difference((old.time, old.signals[name]), time, values)
            if d != 0.0:
                scale = max(float(np.max(np.abs(old.signals[name]))), 1e-300)
                lines.append(f"  {name}: max difference {d:.4g} ({d / scale:.3g} of max|reference|)")
        if old is not None:
            lines += [f"  {name}: removed" for name in old.signals if name not in signals]
        if old is not None and not lines and len(old.time) == len(time):
            log(f"{case.name}: {case.reference.name} unchanged")
            status[case.name] = "unchanged"
            continue
        write_reference(case.reference, time, signals,
                        _provenance(result, old, old is not None and old.kind == INDEPENDENT))
        log(f"{case.name}: wrote {case.reference}" + ("" if old else " (new)"))
        for line in lines:
            log(line)
        status[case.name] = "written"
    return status

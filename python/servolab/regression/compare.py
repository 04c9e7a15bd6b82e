"""Signal-by-signal tube comparison of a result with a reference, and the pytest helper.

A *result* is anything with named columns and a ``time`` column: a
:class:`~servolab.CosimResult` (its ``trace`` and ``samples`` are searched, in
that order, unless ``source`` picks one), a structured array (as returned by
:func:`fmpy.util.read_csv`), a :class:`~servolab.regression.Reference` or a
dict of arrays.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigurationError
from .references import Reference, read_reference
from .tube import TubeResult, tube_check

__all__ = ["Tolerance", "SignalComparison", "compare", "assert_matches", "columns"]

#: Default relative tube size (MSL regression tests).
DEFAULT_REL = 0.002


@dataclass(frozen=True)
class Tolerance:
    """Tube of one signal (see :func:`servolab.regression.tube_check`).

    Attributes
    ----------
    rel : float
        Relative tube size (of ``max|reference|``), default 0.002.
    abs : float
        Absolute tolerance, unit of the signal; the tube's half-width is
        ``max(rel * max|reference|, abs)``.
    window : float or None
        Half-width of the time window [s]; default ``rel`` times the
        compared duration.
    """

    rel: float = DEFAULT_REL
    abs: float = 0.0
    window: float | None = None


@dataclass
class SignalComparison:
    """Outcome of comparing one signal.

    Attributes
    ----------
    signal : str
        Signal name.
    tube : TubeResult or None
        The tube check; None if the signal could not be compared.
    tolerance : Tolerance
        The tube used.
    error : str
        Why it could not be compared (missing in the result), else "".
    """

    signal: str
    tube: TubeResult | None
    tolerance: Tolerance = field(default_factory=Tolerance)
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.tube is not None and self.tube.ok

    def describe(self) -> str:
        """One line: the verdict, the largest error relative to the tube and where.

        Returns
        -------
        str
        """
        if self.tube is None:
            return f"{self.signal}: {self.error}"
        r = self.tube
        where = f"t = {r.violation_time:.9g} s"
        if r.ok:
            return f"{self.signal}: inside the tube (max error {r.max_tube_ratio:.3g} × tube at {where})"
        return (f"{self.signal}: outside the tube at {where} by {r.max_violation:.4g} "
                f"(tube ±{r.tolerance:.4g}, error {r.max_tube_ratio:.3g} × tube)")


def columns(result, source: str | None = None) -> Mapping[str, np.ndarray]:
    """Named columns of a result (a ``time`` column included).

    Parameters
    ----------
    result : CosimResult, numpy structured array, Reference or dict
        See the module docstring.
    source : {"trace", "samples"}, optional
        Which table of a CosimResult; default both (trace first).

    Returns
    -------
    mapping of str to numpy.ndarray
        Merged tables keep the first table's ``time``; a column found only in
        a later table is returned as ``(time, values)`` of that table under
        ``columns.tables``.
    """
    if isinstance(result, Reference):
        return {"time": result.time, **result.signals}
    if hasattr(result, "trace") and hasattr(result, "samples"):
        tables = [result.trace, result.samples] if source is None else [getattr(result, source)]
        return _Tables([{n: t[n] for n in t.dtype.names} for t in tables])
    if isinstance(result, np.ndarray) and result.dtype.names:
        return {n: result[n] for n in result.dtype.names}
    if isinstance(result, Mapping):
        return result
    raise ConfigurationError(f"cannot compare a {type(result).__name__}: give a CosimResult, "
                             "a structured array or a dict of arrays with 'time'")


class _Tables(dict):
    """Columns of several tables with their own time bases."""

    def __init__(self, tables):
        super().__init__()
        self.tables = tables
        for table in reversed(tables):
            self.update(table)

    def series(self, name):
        for table in self.tables:
            if name in table:
                return table["time"], table[name]
        raise KeyError(name)


def _series(cols, name):
    if isinstance(cols, _Tables):
        return cols.series(name)
    return cols["time"], cols[name]


def compare(result, reference, signals=None, rel: float = DEFAULT_REL,
            source: str | None = None, time_range=None) -> list[SignalComparison]:
    """Tube-compare every signal of `reference` (or those named) with `result`.

    Parameters
    ----------
    result : CosimResult, numpy structured array, Reference or dict
        What was computed (see the module docstring).
    reference : Reference, str, pathlib.Path or dict
        The reference, its CSV file, or a dict of arrays with ``time``.
    signals : sequence of str or mapping of str to Tolerance, optional
        Signals to compare (default every signal of the reference), each with
        the default tube `rel` or its own :class:`Tolerance`.
    rel : float, default 0.002
        Relative tube size of signals without their own tolerance.
    source : {"trace", "samples"}, optional
        Table of a CosimResult to compare with.
    time_range : (float, float), optional
        Compare only reference samples in ``[start, stop]`` [s].

    Returns
    -------
    list of SignalComparison

    Raises
    ------
    ConfigurationError
        A named signal is not in the reference.
    """
    if isinstance(reference, Mapping):
        reference = Reference(reference["time"], {k: v for k, v in reference.items() if k != "time"})
    elif not isinstance(reference, Reference):
        reference = read_reference(reference)
    if signals is None:
        signals = {name: Tolerance(rel) for name in reference.signals}
    elif not isinstance(signals, Mapping):
        signals = {name: Tolerance(rel) for name in signals}
    cols = columns(result, source)
    t_ref = reference.time
    keep = np.ones(t_ref.shape, bool)
    if time_range is not None:
        keep = (t_ref >= time_range[0]) & (t_ref <= time_range[1])
        if not keep.any():
            raise ConfigurationError(f"{reference.path or 'reference'}: no samples in the time range "
                                     f"{list(time_range)}", name="time_range")
    out = []
    for name, tol in signals.items():
        if name not in reference.signals:
            raise ConfigurationError(f"{reference.path or 'reference'}: no signal {name!r} "
                                     f"(it has {', '.join(reference.signals)})", name=name)
        if name not in cols:
            out.append(SignalComparison(name, None, tol, "missing in the result"))
            continue
        t, y = _series(cols, name)
        res = tube_check(t_ref[keep], reference.signals[name][keep], t, y, rel=tol.rel,
                         abs_tol=tol.abs, window=tol.window)
        out.append(SignalComparison(name, res, tol))
    return out


def assert_matches(result, reference, signals=None, rel: float = DEFAULT_REL) -> list[SignalComparison]:
    """Assert that `result` lies in the tube of `reference` (a pytest helper).

    Parameters
    ----------
    result : CosimResult, numpy structured array, Reference or dict
        What was computed.
    reference : Reference, str, pathlib.Path or dict
        The reference, its CSV file, or a dict of arrays with ``time``.
    signals : sequence of str or mapping of str to Tolerance, optional
        Signals to compare; default every signal of the reference.
    rel : float, default 0.002
        Relative tube size.

    Returns
    -------
    list of SignalComparison
        When every signal passed.

    Raises
    ------
    AssertionError
        Naming each failing signal, the time of its largest violation and the
        distance outside the tube.
    """
    comparisons = compare(result, reference, signals, rel)
    bad = [c for c in comparisons if not c.ok]
    if bad:
        ref = reference.path if isinstance(reference, Reference) else reference
        raise AssertionError(f"result does not match {ref or 'the reference'}:\n  "
                             + "\n  ".join(c.describe() for c in bad))
    return comparisons

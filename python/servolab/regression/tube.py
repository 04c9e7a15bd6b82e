"""Tube comparison of a result trace with a reference trace (as in MSL regression tests).

Around every reference sample t_k the tube is the range of the reference
within the time window ``[t_k - window, t_k + window]``, widened vertically by
the tolerance ``max(rel * max|reference|, abs)``.  The result, interpolated
linearly onto the reference instants, must lie inside.  The time window
(default ``rel * (t_end - t_start)``) lets traces with a jump pass when the
event is located a little differently; the vertical margin scales with the
signal.

The *tube ratio* of a sample is its distance from the reference's window range
divided by the tolerance: at most 1 inside the tube, 0 on the reference.  Its
maximum is what ``servolab regress`` prints as "max error / tube".
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["tube_check", "TubeResult"]


class TubeResult:
    """Outcome of :func:`tube_check`; true if the check passed.

    The parameters are kept as attributes of the same names.

    Parameters
    ----------
    ok : bool
        True if every result sample lies inside the tube.
    max_violation : float
        Largest distance outside the tube (0 when ok), unit of the signal.
    worst_time : float
        Time of the largest distance from the reference centre line [s].
    max_relative_error : float
        Largest ``|result - reference| / max|reference|`` at the samples.
    violation_time : float, optional
        Time of the largest distance outside the tube (of the largest tube
        ratio when ok) [s].
    max_tube_ratio : float, optional
        Largest distance from the reference's window range divided by the
        tolerance (<= 1 inside the tube).
    tolerance : float, optional
        Vertical half-width of the tube, unit of the signal.
    window : float, optional
        Half-width of the time window [s].
    band : dict of str to numpy.ndarray, optional
        ``time``, ``reference``, ``lower``, ``upper``, ``result`` (the result at
        the reference instants) and ``outside`` (bool), for plots.
    """

    def __init__(self, ok: bool, max_violation: float, worst_time: float,
                 max_relative_error: float, violation_time: float = float("nan"),
                 max_tube_ratio: float = float("nan"), tolerance: float = float("nan"),
                 window: float = float("nan"), band: dict | None = None) -> None:
        self.ok = ok
        self.max_violation = max_violation
        self.worst_time = worst_time
        self.max_relative_error = max_relative_error
        self.violation_time = violation_time
        self.max_tube_ratio = max_tube_ratio
        self.tolerance = tolerance
        self.window = window
        self.band = band or {}

    def __bool__(self):
        return self.ok

    def __repr__(self):
        return (f"TubeResult(ok={self.ok}, max_violation={self.max_violation:.3g}, "
                f"worst_time={self.worst_time:.6g}, max_relative_error={self.max_relative_error:.3g}, "
                f"max_tube_ratio={self.max_tube_ratio:.3g} at t={self.violation_time:.6g})")


def _window_ranges(t, y, window):
    """Min and max of y over [t_k - window, t_k + window] for every k (sparse table)."""
    n = len(t)
    first = np.searchsorted(t, t - window, side="left")
    last = np.searchsorted(t, t + window, side="right")      # exclusive
    mins, maxs = [y], [y]
    width = 1
    while 2 * width <= n:
        mins.append(np.minimum(mins[-1][:-width], mins[-1][width:]))
        maxs.append(np.maximum(maxs[-1][:-width], maxs[-1][width:]))
        width *= 2
    length = last - first
    level = np.floor(np.log2(length)).astype(int)
    lo = np.empty(n)
    hi = np.empty(n)
    for j in np.unique(level):
        sel = level == j
        a, b = first[sel], last[sel] - (1 << int(j))
        lo[sel] = np.minimum(mins[j][a], mins[j][b])
        hi[sel] = np.maximum(maxs[j][a], maxs[j][b])
    return lo, hi


def tube_check(t_ref: ArrayLike, y_ref: ArrayLike, t: ArrayLike, y: ArrayLike, rel: float = 0.002,
               abs_floor: float = 1e-12, *, abs_tol: float = 0.0,
               window: float | None = None) -> TubeResult:
    """Check that the trace (t, y) lies in the tube around (t_ref, y_ref).

    Parameters
    ----------
    t_ref, y_ref : array_like
        Reference trace, times [s] non-decreasing (an event instant may
        appear twice: values before and after).
    t, y : array_like
        Result trace; it is interpolated linearly onto ``t_ref``.
    rel : float, default 0.002
        Relative tube size (0.002 as in MSL regression tests): the tolerance
        is ``rel * max|y_ref|``.
    abs_floor : float, default 1e-12
        Smallest scale ``max|reference|`` (unit of `y_ref`), for references
        that are identically 0.
    abs_tol : float, default 0
        Absolute tolerance (unit of `y_ref`); the tube's half-width is
        ``max(rel * max|y_ref|, abs_tol)``.
    window : float, optional
        Half-width of the time window [s]; default ``rel * (t_end - t_start)``.

    Returns
    -------
    TubeResult
        Not ok (with an infinite violation at the first bad time) if `y`
        holds a NaN or an infinity.

    Raises
    ------
    ValueError
        A trace's times and values differ in shape, or a trace is empty.
    """
    t_ref = np.asarray(t_ref, dtype=float)
    y_ref = np.asarray(y_ref, dtype=float)
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t_ref.shape != y_ref.shape or t.shape != y.shape:
        raise ValueError("time and value arrays must have the same shape")
    if t_ref.size == 0 or t.size == 0:
        raise ValueError("empty trace")
    scale = max(float(np.max(np.abs(y_ref))), abs_floor)
    dy = max(rel * scale, abs_tol, abs_floor * 1e-3)
    dt = rel * (t_ref[-1] - t_ref[0]) if window is None else float(window)
    if not np.all(np.isfinite(y)):
        bad = float(t[np.argmax(~np.isfinite(y))])
        return TubeResult(False, np.inf, bad, np.inf, bad, np.inf, dy, dt)
    rmin, rmax = _window_ranges(t_ref, y_ref, dt)
    # result at the reference instants; duplicates (events) keep the value after
    y_at = np.interp(t_ref, t, y)
    distance = np.maximum(np.maximum(rmin - y_at, y_at - rmax), 0.0)
    violation = distance - dy
    err = np.abs(y_at - y_ref)
    k = int(np.argmax(err))
    j = int(np.argmax(distance))
    worst = float(max(violation.max(), 0.0))
    band = {"time": t_ref, "reference": y_ref, "lower": rmin - dy, "upper": rmax + dy,
            "result": y_at, "outside": violation > 0}
    return TubeResult(worst == 0.0, worst, float(t_ref[k]), float(err[k] / scale),
                      float(t_ref[j]), float(distance[j] / dy), dy, dt, band)

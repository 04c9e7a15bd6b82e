"""Tube comparison of a result trace with a reference trace (as in MSL regression tests).

Around every reference sample the tube is the reference's range within a
time window of ``rel * (t_end - t_start)``, widened vertically by
``rel * max|reference|``.  The time window lets traces with a jump pass
when the event is located a little differently; the vertical margin scales
with the signal.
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
        Largest distance outside the tube (0 when ok).
    worst_time : float
        Time of the largest distance from the reference centre line.
    max_relative_error : float
        Largest ``|result - reference| / max|reference|`` at the samples.
    """

    def __init__(self, ok: bool, max_violation: float, worst_time: float,
                 max_relative_error: float) -> None:
        self.ok = ok
        self.max_violation = max_violation
        self.worst_time = worst_time
        self.max_relative_error = max_relative_error

    def __bool__(self):
        return self.ok

    def __repr__(self):
        return (f"TubeResult(ok={self.ok}, max_violation={self.max_violation:.3g}, "
                f"worst_time={self.worst_time:.6g}, max_relative_error={self.max_relative_error:.3g})")


def tube_check(t_ref: ArrayLike, y_ref: ArrayLike, t: ArrayLike, y: ArrayLike, rel: float = 0.002,
               abs_floor: float = 1e-12) -> TubeResult:
    """Check that the trace (t, y) lies in the tube around (t_ref, y_ref).

    Parameters
    ----------
    t_ref, y_ref : array_like
        Reference trace, times [s] increasing (values in any unit).
    t, y : array_like
        Result trace; it is interpolated linearly onto ``t_ref``.
    rel : float, default 0.002
        Relative tube size (0.002 as in MSL regression tests).
    abs_floor : float, default 1e-12
        Smallest scale ``max|reference|`` (unit of `y_ref`), for references
        that are identically 0.

    Returns
    -------
    TubeResult
        Not ok (with an infinite violation at the first bad time) if `y`
        holds a NaN or an infinity.

    Raises
    ------
    ValueError
        A trace's times and values differ in shape.
    """
    t_ref = np.asarray(t_ref, dtype=float)
    y_ref = np.asarray(y_ref, dtype=float)
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t_ref.shape != y_ref.shape or t.shape != y.shape:
        raise ValueError("time and value arrays must have the same shape")
    if not np.all(np.isfinite(y)):
        return TubeResult(False, np.inf, float(t[np.argmax(~np.isfinite(y))]), np.inf)
    scale = max(float(np.max(np.abs(y_ref))), abs_floor)
    dy = rel * scale
    dt = rel * (t_ref[-1] - t_ref[0])
    lo = np.empty_like(y_ref)
    hi = np.empty_like(y_ref)
    for k, tk in enumerate(t_ref):
        window = (t_ref >= tk - dt) & (t_ref <= tk + dt)
        lo[k] = y_ref[window].min() - dy
        hi[k] = y_ref[window].max() + dy
    # result at the reference instants; duplicates (events) keep the value after
    y_at = np.interp(t_ref, t, y)
    violation = np.maximum(lo - y_at, y_at - hi)
    err = np.abs(y_at - y_ref)
    k = int(np.argmax(err))
    worst = float(max(violation.max(), 0.0))
    return TubeResult(worst == 0.0, worst, float(t_ref[k]), float(err[k] / scale))

"""Step-response characteristics of sampled or continuous responses.

:func:`step_metrics` uses the definitions of ``control.step_info`` (first
sample at or beyond the rise limits, settling = first sample after the last
one outside the band), so both agree on the same data.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import AnalysisError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["StepMetrics", "step_metrics"]


@dataclass
class StepMetrics:
    """Step-response characteristics (times in s, overshoot/undershoot in %).

    ``rise_time``: time from the first sample at or beyond ``rise_limits[0]`` of
    the final value to the first at or beyond ``rise_limits[1]``;
    ``settling_time``: time of the first sample after the last one outside
    ``settling_threshold`` (relative to the final value) -- NaN if the last
    sample is outside; ``overshoot``: peak above the final value in % of it;
    ``steady_state_error``: ``reference - final_value`` (NaN without a
    reference).  Everything is measured from ``initial_value``.

    Attributes
    ----------
    rise_time : float
        Rise time [s] between the two ``rise_limits`` fractions of the final
        value; NaN if a limit is never reached.
    settling_time : float
        Time [s] of the first sample after the last one outside the
        ``settling_threshold`` band; NaN if the last sample is outside.
    overshoot : float
        Peak beyond the final value, in % of the step (0 if none).
    undershoot : float
        Largest excursion opposite to the step, in % of the step (0 if none).
    peak : float
        Largest ``|y - initial_value|`` (unit of the response).
    peak_time : float
        Time [s] of `peak`.
    settling_min, settling_max : float
        Smallest and largest value from the first sample at or beyond
        ``rise_limits[1]`` on (bounded by the final value).
    final_value : float
        Steady-state value used (unit of the response).
    steady_state_error : float
        ``reference - final_value``; NaN without a reference.
    """

    rise_time: float
    settling_time: float
    overshoot: float
    undershoot: float
    peak: float
    peak_time: float
    settling_min: float
    settling_max: float
    final_value: float
    steady_state_error: float

    def as_dict(self) -> dict[str, float]:
        """The characteristics as a dictionary.

        Returns
        -------
        dict of str to float
            ``{field name: value}`` in the order of the fields, e.g.
            ``{"rise_time": ..., "settling_time": ..., ...}``.
        """
        return asdict(self)


def step_metrics(t: ArrayLike, y: ArrayLike, reference: float | None = None, *,
                 initial_value: float = 0.0, final_value: float | None = None,
                 settling_threshold: float = 0.02,
                 rise_limits: Sequence[float] = (0.1, 0.9)) -> StepMetrics:
    """Rise time, overshoot, settling time and steady-state error of a step response.

    Parameters
    ----------
    t, y : array_like
        Times [s] and response (same length; the response in any unit, e.g.
        rad).
    reference : float, optional
        The commanded final value; gives ``steady_state_error = reference - final_value``.
    initial_value : float, default 0.0
        Value before the step; all characteristics are of ``y - initial_value``.
    final_value : float, optional
        Steady-state value; default the last sample of `y`.
    settling_threshold : float, default 0.02
        Relative band for the settling time (``control.step_info``'s
        ``SettlingTimeThreshold``).
    rise_limits : (float, float), default (0.1, 0.9)
        Fractions of the final value for the rise time (``RiseTimeLimits``).

    Returns
    -------
    StepMetrics
        Consistent with ``control.step_info(y - initial_value, t,
        yfinal=final_value - initial_value)``.  If the response never reaches
        a rise limit, that time is NaN.  If the step is zero or not finite, all
        characteristics but `final_value` and `steady_state_error` are NaN.

    Raises
    ------
    AnalysisError
        `t` and `y` differ in length or are empty.
    """
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if t.shape != y.shape or t.size == 0:
        raise AnalysisError(f"step_metrics: t and y must have the same non-zero length "
                            f"(got {t.size} and {y.size})")
    y0 = float(initial_value)
    z = y - y0
    yf = float(y[-1] if final_value is None else final_value)
    zf = yf - y0
    sse = float(reference) - yf if reference is not None else math.nan
    nan = math.nan
    if not np.isfinite(zf) or zf == 0.0 or not np.all(np.isfinite(z)):
        return StepMetrics(nan, nan, nan, nan, nan, nan, nan, nan, yf, sse)
    sgn = math.copysign(1.0, zf)
    lo = np.nonzero(sgn * (z - rise_limits[0] * zf) >= 0)[0]
    hi = np.nonzero(sgn * (z - rise_limits[1] * zf) >= 0)[0]
    rise = float(t[hi[0]] - t[lo[0]]) if lo.size and hi.size else nan
    outside = np.nonzero(np.abs(z / zf - 1.0) >= settling_threshold)[0]
    settled = 0 if outside.size == 0 else outside[-1] + 1
    settling = float(t[settled]) if settled < t.size else nan
    i_hi = hi[0] if hi.size else 0
    smin = min(float(z[i_hi:].min()), zf) + y0
    smax = max(float(z[i_hi:].max()), zf) + y0
    dy_os = abs((sgn * z).max()) - abs(zf)
    overshoot = abs(100.0 * dy_os / zf) if dy_os > 0 else 0.0
    y_us = z[(sgn * z).argmin()]
    undershoot = -100.0 * y_us / zf if sgn * y_us < 0 else 0.0
    ipk = int(np.abs(z).argmax())
    return StepMetrics(rise_time=rise, settling_time=settling, overshoot=float(overshoot),
                       undershoot=float(undershoot), peak=float(abs(z[ipk])) + 0.0,
                       peak_time=float(t[ipk]), settling_min=smin, settling_max=smax,
                       final_value=yf, steady_state_error=sse)

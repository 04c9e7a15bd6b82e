"""Analysis of sampled-data servo loops: step metrics, linearization of an FMU,
exact discrete-time prediction with computation delay, frequency responses,
PWM current ripple.

Conventions
-----------
A digital controller samples the plant at ``t_k = k*Ts``, computes ``u[k]`` and
applies it at ``t_k + delay`` (zero-order hold until the next command takes
effect), which are the timing semantics of :func:`servolab.cosimulate`.  The
measurement ``y[k] = y(t_k)`` is taken *before* ``u[k]`` takes effect.

Modules, one concept each:

* :mod:`~servolab.analysis.metrics` -- :func:`step_metrics` (``control.step_info``
  definitions);
* :mod:`~servolab.analysis.linearization` -- :func:`linearize` an FMU (Model
  Exchange) around an operating point;
* :mod:`~servolab.analysis.discretization` -- :func:`discretize`: the exact ZOH
  model with any computation delay;
* :mod:`~servolab.analysis.prediction` -- the controller as one minimal state
  space, the predicted closed loop, loop gain and step response;
* :mod:`~servolab.analysis.frequency_response` -- Bode points measured by
  co-simulation;
* :mod:`~servolab.analysis.ripple` -- the PWM current ripple formulas and the
  modulator's switching instants.
"""

from ..errors import AnalysisError
from . import ripple
from .discretization import discretize
from .frequency_response import FrequencyResponse, measure_frequency_response, sine_fit
from .linearization import linearize
from .metrics import StepMetrics, step_metrics
from .prediction import (
                         LoopPrediction,
                         controller_parts,
                         controller_state_space,
                         evaluate_frequency_response,
                         predict_loop,
                         predict_step,
)

__all__ = [
    "AnalysisError",
    "StepMetrics",
    "step_metrics",
    "linearize",
    "discretize",
    "controller_parts",
    "controller_state_space",
    "LoopPrediction",
    "predict_loop",
    "predict_step",
    "evaluate_frequency_response",
    "sine_fit",
    "FrequencyResponse",
    "measure_frequency_response",
    "ripple",
]

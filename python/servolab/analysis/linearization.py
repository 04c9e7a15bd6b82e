"""Linearization of an FMU around an operating point (Model Exchange)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import AnalysisError, ConfigurationError, FMUError
from ..sim.plant import Plant

if TYPE_CHECKING:
    import control

__all__ = ["linearize"]


def linearize(fmu: str | os.PathLike[str], inputs: Sequence[str], outputs: Sequence[str],
              operating_point: Mapping[str, Any] | None = None, *,
              start_values: Mapping[str, Any] | None = None, time: float = 0.0,
              method: str = "auto", rel_step: float = 1e-6) -> control.StateSpace:
    """Linear state-space model of an FMU around an operating point.

    Uses the Model Exchange interface (a :class:`~servolab.Plant`): the states
    and their order are those of the FMU's ``ModelStructure/Derivatives``.
    With ``providesDirectionalDerivative`` the Jacobians come from
    ``fmi2GetDirectionalDerivative``; otherwise (or with ``method="central"``)
    from central differences of ``fmi2GetDerivatives`` and the outputs, with a
    perturbation ``rel_step * max(|v|, nominal)`` per state / input.

    Parameters
    ----------
    fmu : str or pathlib.Path
        FMU with Model Exchange.
    inputs, outputs : sequence of str
        Names of input variables (the B, D columns) and of variables to
        observe (the C, D rows; any Real variable, usually outputs).
    operating_point : dict, optional
        ``{name: value}``: state variables (e.g. ``"load.w"``) and inputs give
        the linearization point; other names (parameters, start values) are
        set before initialization.  Default: the FMU's initial state.
    start_values : dict, optional
        More parameters / start values set before initialization.
    time : float, default 0.0
        Time [s] of the operating point.
    method : {"auto", "directional", "central"}, default "auto"
        ``"directional"``: ``fmi2GetDirectionalDerivative`` (the FMU must
        provide it); ``"central"``: central differences; ``"auto"``: the
        former when the FMU provides it, else the latter.
    rel_step : float, default 1e-6
        Relative perturbation for central differences.

    Returns
    -------
    control.StateSpace
        Continuous, with input, output and state names.

    Raises
    ------
    AnalysisError
        Unknown `method`; an unknown or non-Real variable, an input name that
        is not an FMU input, an unknown operating-point or start-value name;
        ``method="directional"`` on an FMU without directional derivatives; or
        the FMU cannot be opened or initialized (the
        :class:`~servolab.ConfigurationError` or :class:`~servolab.FMUError`
        is chained).
    """
    import control

    inputs, outputs = list(inputs), list(outputs)
    if method not in ("auto", "directional", "central"):
        raise AnalysisError(f"linearize: unknown method {method!r}")
    try:
        with Plant(fmu, "ModelExchange", instance_name="servolab_linearize") as plant:
            return control.ss(*_jacobians(plant, inputs, outputs, operating_point or {},
                                          start_values or {}, time, method, rel_step),
                              inputs=inputs, outputs=outputs, states=plant.state_names)
    except (ConfigurationError, FMUError) as exc:
        raise AnalysisError(f"linearize: {fmu}: {exc}") from exc


def _jacobians(plant, inputs, outputs, operating_point, start_values, time, method, rel_step):
    """(A, B, C, D) of `plant` at the operating point."""
    states = plant.state_names
    for name in inputs + outputs:
        if name not in plant.variables:
            raise AnalysisError(f"linearize: unknown variable {name!r} in {plant.path}")
        if plant.variables[name].type != "Real":
            raise AnalysisError(f"linearize: {name!r} is not a Real variable")
    for name in inputs:
        if plant.variables[name].causality != "input":
            raise AnalysisError(f"linearize: {name!r} is not an input of {plant.path}")
    before = dict(start_values)
    at_state, at_input = {}, {}
    for name, value in operating_point.items():
        if name not in plant.variables:
            raise AnalysisError(f"linearize: unknown operating-point variable {name!r}")
        if name in states:
            at_state[name] = float(value)
        elif plant.variables[name].causality == "input":
            at_input[name] = float(value)
        else:
            before[name] = value
    for name in before:
        if name not in plant.variables:
            raise AnalysisError(f"linearize: unknown start value {name!r}")
    use_dd = method == "directional" or (method == "auto" and plant.provides_directional_derivative)
    if use_dd and not plant.provides_directional_derivative:
        raise AnalysisError(f"linearize: {plant.path} does not provide directional derivatives")

    plant.initialize(before, start_time=time, before_initialization=at_input)
    plant.set_time(time)
    x0 = plant.continuous_states()
    for k, name in enumerate(states):
        if name in at_state:
            x0[k] = at_state[name]
    u0 = plant.get(inputs)

    def evaluate(x, u):
        plant.set_continuous_states(x)
        if inputs:
            plant.set_values(dict(zip(inputs, u)))
        return plant.derivatives(), plant.get(outputs)

    nx, nu = len(states), len(inputs)
    J = np.zeros((nx + len(outputs), nx + nu))     # [A B; C D]
    evaluate(x0, u0)
    if use_dd:
        derivatives = [d.variable.name for d in plant.model_description.derivatives]
        for j, known in enumerate(states + inputs):
            J[:, j] = plant.directional_derivative(derivatives + outputs, [known], [1.0])
    else:
        nominal = np.concatenate([plant.state_nominals(),
                                  [abs(plant.variables[n].nominal or 1.0) for n in inputs]])
        point = np.concatenate([x0, u0])
        for j in range(nx + nu):
            h = rel_step * max(abs(point[j]), abs(nominal[j]), 1e-300 if j < nx else 0.0)
            J[:, j] = _central_difference(evaluate, x0, u0, j, h)
        evaluate(x0, u0)
    return J[:nx, :nx], J[:nx, nx:], J[nx:, :nx], J[nx:, nx:]


def _central_difference(evaluate, x0, u0, j, h):
    """Column j (a state, then an input) of [A B; C D] by central differences with step h."""
    nx = x0.size
    x_step, u_step = np.zeros(nx), np.zeros(u0.size)
    (x_step if j < nx else u_step)[j if j < nx else j - nx] = h
    fp, yp = evaluate(x0 + x_step, u0 + u_step)
    fm, ym = evaluate(x0 - x_step, u0 - u_step)
    return np.concatenate([(fp - fm) / (2 * h), (yp - ym) / (2 * h)])

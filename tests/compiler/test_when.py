"""when-clauses, pre() and discrete variables: sampled events at exact instants, state-triggered events."""

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import read_model_description
from fmpy.validation import validate_fmu

import servolab

MODELS = Path(__file__).resolve().parents[1] / "models"


@pytest.fixture(scope="module")
def sampler(tmp_path_factory):
    return servolab.build_fmu(MODELS / "WhenSampler.mo", "WhenSampler", tmp_path_factory.mktemp("when"))


def expected(t, T=0.1, a=2.0):
    """Closed form of WhenSampler (see its documentation)."""
    k = np.floor(t / T + 1e-9)
    return np.exp(-a * k * T), k + 1


def test_valid(sampler):
    assert validate_fmu(str(sampler)) == []
    md = read_model_description(str(sampler))
    kinds = {v.name: (v.causality, v.variability) for v in md.modelVariables}
    assert kinds["x_held"] == ("local", "discrete") and kinds["k"] == ("local", "discrete")


def test_cosimulation_with_large_steps(sampler):
    """0.25 s steps: every sample instant inside a step is still hit exactly."""
    md = read_model_description(str(sampler))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=servolab_unzip(sampler),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="s")
    fmu.instantiate()
    fmu.setupExperiment(tolerance=1e-10, startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t = 0.0
    rows = []
    for h in (0.25, 0.25, 0.04, 0.01):
        fmu.doStep(t, h)
        t += h
        x_held, x, t_half = fmu.getReal([vr["x_held"], vr["x"], vr["t_half"]])
        [k] = fmu.getInteger([vr["k"]])
        rows.append((t, x_held, k, x, t_half))
    fmu.terminate()
    fmu.freeInstance()
    for t, x_held, k, x, _t_half in rows:
        held, count = expected(t)
        assert k == count, (t, k)
        assert x_held == pytest.approx(held, rel=1e-8), t
        assert x == pytest.approx(math.exp(-2 * t), rel=1e-8)
    assert rows[-1][4] == pytest.approx(math.log(2) / 2, abs=1e-9)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_simulate(sampler, fmi_type):
    # output instants chosen off the sample instants (fmpy's CVode loop cannot step
    # between a communication point and an event 1e-17 s apart)
    result = simulate_fmu(str(sampler), fmi_type=fmi_type, stop_time=0.55, output_interval=0.0073,
                          relative_tolerance=1e-9, output=["x_held", "k", "y", "t_half"],
                          start_values={"T": 0.05})
    # fmpy records the values just before and just after each event: compare away from them
    t = result["time"]
    away = np.abs(t / 0.05 - np.round(t / 0.05)) > 1e-6
    assert away.sum() > 50
    held, count = expected(t[away], T=0.05)
    assert np.all(result["k"][away] == count)
    np.testing.assert_allclose(result["x_held"][away], held, rtol=1e-6)
    np.testing.assert_allclose(result["y"][away], held + count, rtol=1e-6)
    assert result["t_half"][-1] == pytest.approx(math.log(2) / 2, abs=1e-6)


def servolab_unzip(fmu):
    from fmpy import extract

    return extract(str(fmu))


class _Log:
    def __init__(self):
        self.lines = []

    def __call__(self, component, instance, status, category, message):
        self.lines.append((category.decode(), message.decode()))


@pytest.fixture(scope="module")
def assertions(tmp_path_factory):
    return servolab.build_fmu(MODELS / "Assertions.mo", "Assertions", tmp_path_factory.mktemp("assert"))


@pytest.mark.parametrize("start,text", [({"f": -1.0}, "f_pwm must be positive"),
                                        ({"td": 0.01}, "t_dead must be less than half a period")])
def test_error_assertion_rejects_parameters(assertions, start, text):
    log = _Log()
    with pytest.raises(Exception, match="fmi2EnterInitializationMode"):
        simulate_fmu(str(assertions), fmi_type="CoSimulation", stop_time=0.1, start_values=start, logger=log)
    assert any(text in message and "Assertions.mo:" in message for _, message in log.lines), log.lines


def test_warning_assertion_logs_once_and_continues(assertions):
    log = _Log()
    result = simulate_fmu(str(assertions), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.1,
                          start_values={"m": 1.5}, logger=log, output=["x"])
    warnings = [m for _, m in log.lines if "clamped" in m]
    assert len(warnings) == 1, log.lines
    assert result["x"][-1] == pytest.approx(1.5, rel=1e-9)

"""servolab.cosimulate: timing semantics, results, CSV, errors, end-to-end loops.

The timing tests use tests/models/Integrator.mo (der(xs) = u, x = xs,
y_u = u, y_v = v): with piecewise-constant commands the exact answer is a
piecewise-linear integral written out here by hand.
"""

import fractions
import math
import types

import numpy as np
import pytest
from fmpy.util import read_csv

import servolab
from servolab import (
    ConfigurationError,
    ControllerError,
    CosimulationError,
    FMUError,
    ServoLabError,
    ToolchainError,
    cosimulate,
)
from servolab.control import PD, PID, position_velocity_cascade
from servolab.sensors import QuadratureEncoder

TS = 0.01


@pytest.fixture(scope="module")
def integrator(fmu):
    return fmu("Integrator")


@pytest.fixture(scope="module")
def voltage_drive(fmu):
    return fmu("ServoLab.Plants.VoltageDrive")


class Staircase:
    """Commands u = k + 1 at t_k (k counted from the calls, not from t)."""

    sample_period = TS

    def __init__(self, name="u"):
        self.name = name
        self.resets = 0
        self.calls = []

    def reset(self):
        self.resets += 1
        self.calls = []

    def __call__(self, t, y):
        k = len(self.calls)
        self.calls.append((t, dict(y)))
        return {self.name: k + 1.0}


def applied_u(tau, delay, start=0.0):
    """Input in effect on the step ending at tau (left limit): start before the
    first apply instant, k+1 on (t_k + delay, t_{k+1} + delay]."""
    tau = np.asarray(tau, float)
    k = np.ceil((tau - delay) / TS - 1e-9) - 1     # last k with t_k + delay < tau
    return np.where(k >= 0, k + 1.0, start)


def exact_x(tau, delay, start=0.0):
    """x(tau) = integral of the staircase input from 0."""
    out = []
    for t in np.asarray(tau, float):
        x = start * min(t, delay)
        k = 0
        while k * TS + delay < t:
            a = k * TS + delay
            b = min((k + 1) * TS + delay, t)
            x += (k + 1.0) * (b - a)
            k += 1
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("delay", [0.0, TS / 2, TS])
def test_commands_take_effect_at_t_k_plus_delay(integrator, delay):
    ctl = Staircase()
    res = cosimulate(integrator, ctl, stop_time=0.1, delay=delay)
    tr, s = res.trace, res.samples
    assert ctl.resets == 1
    # every apply instant is a step boundary: the FMU never integrates across one
    # (k*Ts + delay; for delay = Ts the next sampling instant (k+1)*Ts itself)
    applies = np.arange(1, 12) * TS if delay == TS else np.arange(11) * TS + delay
    applies = applies[applies <= 0.1 + 1e-12]
    for a in applies:
        assert np.min(np.abs(tr["time"] - a)) == 0.0, a
    # the input in effect on each step, seen through the feedthrough output y_u
    np.testing.assert_array_equal(tr["y_u"][1:], applied_u(tr["time"][1:], delay))
    # the integral of the staircase, exactly (the integrator is exact for constant u)
    np.testing.assert_allclose(tr["x"], exact_x(tr["time"], delay), rtol=1e-9, atol=1e-12)
    # samples: one row per t_k, measured x(t_k), commanded u = k + 1
    np.testing.assert_array_equal(s["time"], np.arange(11) * TS)
    np.testing.assert_allclose(s["x"], exact_x(s["time"], delay), rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(s["u"], np.arange(11) + 1.0)
    # the controller saw y at t_k: x(t_k) and y_u = the input just before t_k
    for k, (t, y) in enumerate(ctl.calls):
        assert t == k * TS
        assert y["x"] == pytest.approx(exact_x([t], delay)[0], rel=1e-9, abs=1e-12)
        assert y["y_u"] == (applied_u([t], delay)[0] if k else 0.0)


def test_delay_zero_applies_before_the_step_from_t_k(integrator):
    res = cosimulate(integrator, Staircase(), stop_time=0.03, delay=0.0)
    # u = 1 on (0, Ts]: x(Ts) = Ts exactly, not 0 (no hidden one-step delay)
    assert res.samples["x"][1] == pytest.approx(TS, rel=1e-12)
    res = cosimulate(integrator, Staircase(), stop_time=0.03, delay=TS)
    assert res.samples["x"][1] == 0.0 and res.samples["x"][2] == pytest.approx(TS, rel=1e-12)


class Sparse:
    """Commands u only at the samples listed, v at every other sample."""

    sample_period = TS

    def __init__(self, u_at):
        self.u_at = u_at
        self.k = 0

    def reset(self):
        self.k = 0

    def __call__(self, t, y):
        k, self.k = self.k, self.k + 1
        out = {}
        if k in self.u_at:
            out["u"] = self.u_at[k]
        if k % 2 == 0:
            out["v"] = float(k)
        return out


def test_zero_order_hold_and_start_values_until_first_command(integrator):
    delay = TS / 4
    ctl = Sparse({2: 5.0, 5: -1.0})
    res = cosimulate(integrator, ctl, stop_time=0.08, delay=delay, start_values={"u": 2.0})
    tr = res.trace
    t = tr["time"][1:]
    # u: start value 2 until 2*Ts + delay, then 5 until 5*Ts + delay, then -1 (held)
    expected_u = np.where(t <= 2 * TS + delay, 2.0, np.where(t <= 5 * TS + delay, 5.0, -1.0))
    np.testing.assert_array_equal(tr["y_u"][1:], expected_u)
    # v: start 0, then k at t_k + delay for even k, held in between
    k_last = np.ceil((t - delay) / TS - 1e-9) - 1
    expected_v = np.where(k_last >= 0, 2 * np.floor(k_last / 2), 0.0)
    np.testing.assert_array_equal(tr["y_v"][1:], expected_v)
    # samples hold the commanded values (with their start values before any command)
    np.testing.assert_array_equal(res.samples["u"], [2, 2, 5, 5, 5, -1, -1, -1, -1])
    np.testing.assert_array_equal(res.samples["v"], [0, 0, 2, 2, 4, 4, 6, 6, 8])
    x_end = 2.0 * (2 * TS + delay) + 5.0 * 3 * TS - 1.0 * (0.08 - 5 * TS - delay)
    assert tr["x"][-1] == pytest.approx(x_end, rel=1e-9)


def test_no_command_keeps_start_values(integrator):
    class Silent:
        sample_period = TS

        def __call__(self, t, y):
            return {}

    res = cosimulate(integrator, Silent(), stop_time=0.05, start_values={"u": 3.0, "v": -1.0})
    np.testing.assert_allclose(res.trace["x"], 3.0 * res.trace["time"], rtol=1e-12)
    assert set(res.trace["y_v"]) == {-1.0}
    assert set(res.samples["u"]) == {3.0}


def test_sampling_instants_have_no_drift(integrator):
    class Zero:
        sample_period = 1e-3

        def __call__(self, t, y):
            return {"u": 1.0}

    res = cosimulate(integrator, Zero(), stop_time=1.0, output_interval=1e-3)
    k = np.arange(1001)
    np.testing.assert_array_equal(res.samples["time"], k * 1e-3)
    np.testing.assert_array_equal(res.trace["time"], k * 1e-3)
    np.testing.assert_allclose(res.samples["x"], k * 1e-3, rtol=1e-9)
    # a period that is not a binary fraction, and a stop time between samples
    Zero.sample_period = 0.1
    res = cosimulate(integrator, Zero(), stop_time=3.05, delay=0.03)
    np.testing.assert_array_equal(res.samples["time"], np.arange(31) * 0.1)
    assert res.trace["time"][-1] == 3.05
    assert np.all(np.diff(res.trace["time"]) > 1e-10)


def test_trace_grid(integrator):
    res = cosimulate(integrator, Staircase(), stop_time=0.1, delay=0.0035)
    t = res.trace["time"]
    assert res.output_interval == TS / 10
    assert t[0] == 0.0 and t[-1] == 0.1
    assert np.all(np.diff(t) > 0)
    for tk in np.arange(11) * TS:          # sampling instants
        assert np.any(t == tk)
    grid = np.arange(101) * TS / 10        # output points (up to merging)
    assert np.all(np.min(np.abs(t[:, None] - grid[None, :]), axis=0) < 1e-12)
    assert len(t) == 101 + 10              # + one apply instant per period
    # an apply instant on the output grid is merged with it
    res = cosimulate(integrator, Staircase(), stop_time=0.1, delay=0.003)
    assert len(res.trace) == 101
    assert res.trace.dtype.names == ("time", "x", "y_u", "y_v")
    assert res.samples.dtype.names == ("time", "x", "y_u", "y_v", "u", "v")
    assert res.measured == ("x", "y_u", "y_v") and res.commands == ("u", "v")


def test_to_csv_round_trip(integrator, tmp_path):
    enc = QuadratureEncoder("x", cpr=10, name="enc")
    res = cosimulate(integrator, Staircase(), stop_time=0.05, sensors=[enc], delay=TS / 3)
    samples_csv, trace_csv = res.to_csv(tmp_path / "out")
    for path, arr in ((samples_csv, res.samples), (trace_csv, res.trace)):
        back = read_csv(path)
        assert back.dtype.names == arr.dtype.names
        for name in arr.dtype.names:
            np.testing.assert_array_equal(back[name], arr[name])
    assert "enc.count" in res.samples.dtype.names


def test_controller_reset_and_repeatability(integrator):
    ctl = Staircase()
    a = cosimulate(integrator, ctl, stop_time=0.05, delay=TS / 2)
    b = cosimulate(integrator, ctl, stop_time=0.05, delay=TS / 2)
    assert ctl.resets == 2
    np.testing.assert_array_equal(a.samples, b.samples)
    np.testing.assert_array_equal(a.trace, b.trace)


def test_controller_without_reset_and_plain_function(integrator):
    def ctl(t, y):
        return {"u": 1.0}
    ctl.sample_period = TS
    res = cosimulate(integrator, ctl, stop_time=0.02)
    assert res.samples["x"][-1] == pytest.approx(0.02, rel=1e-9)


class MethodCall:
    sample_period = TS

    def __call__(self, t, y):
        return {"u": 1.0}


class InheritedCall(MethodCall):
    pass


class StaticCall:
    sample_period = TS

    @staticmethod
    def __call__(t, y):
        return {"u": 1.0}


def call_set_on_the_instance():
    ctl = MethodCall()
    ctl.__call__ = types.MethodType(lambda self, t, y: {"u": 5.0}, ctl)   # not what ctl() calls
    return ctl


@pytest.mark.parametrize("make", [MethodCall, InheritedCall, StaticCall, call_set_on_the_instance])
def test_controllers_called_as_python_calls_them(integrator, make):
    """The loop calls the class's __call__ itself where it is a Python function (own or
    inherited), anything else as it is: the same commands as ``controller(t, y)``."""
    res = cosimulate(integrator, make(), stop_time=0.02)
    assert set(res.samples["u"]) == {1.0}
    assert res.samples["x"][-1] == pytest.approx(0.02, rel=1e-9)


@pytest.mark.parametrize("value", [2.0, 2, True, np.float64(2.0), np.int64(2), np.float32(2.0),
                                   "2", fractions.Fraction(5, 2), 2**80])
def test_command_values_of_any_number_type(integrator, value):
    """The loop takes plain floats and ints itself and every other kind through float(),
    with the same result as the float."""
    def ctl(t, y):
        return {"u": value}
    ctl.sample_period = TS
    res = cosimulate(integrator, ctl, stop_time=0.02)
    assert res.samples["x"][-1] == pytest.approx(float(value) * 0.02, rel=1e-9)
    assert set(res.samples["u"]) == {float(value)}


def test_command_mapping_that_is_not_a_dict(integrator):
    def ctl(t, y):
        return types.MappingProxyType({"u": 1.0, "v": 3.0})
    ctl.sample_period = TS
    res = cosimulate(integrator, ctl, stop_time=0.02)
    assert res.samples["x"][-1] == pytest.approx(0.02, rel=1e-9)
    assert set(res.trace["y_v"][1:]) == {3.0}


def test_measurements_are_a_fresh_dict_per_sample(integrator):
    kept = []

    def ctl(t, y):
        kept.append(y)
        y["x"] = -1.0                       # the controller's own copy: changes nothing
        return {"u": 1.0}
    ctl.sample_period = TS
    res = cosimulate(integrator, ctl, stop_time=0.01)
    assert len({id(y) for y in kept}) == len(kept) == len(res.samples)
    np.testing.assert_allclose(res.samples["x"], res.samples["time"], rtol=1e-9, atol=1e-15)


# ---- errors -------------------------------------------------------------------

def test_error_loop_not_built(integrator, monkeypatch):
    """A checkout used without `pip install` has no compiled loop: a clear error, not an
    ImportError at `import servolab`."""
    from servolab.sim import cosim
    monkeypatch.setattr(cosim, "_loop", None)
    monkeypatch.setattr(cosim, "_LOOP_MISSING", "No module named 'servolab.sim._loop'", raising=False)
    with pytest.raises(ToolchainError, match=r"_loop\.c.*not built.*pip install"):
        cosimulate(integrator, Staircase(), stop_time=0.01)



class Failing:
    sample_period = TS

    def __init__(self, at=0.03, result=None, exc=None):
        self.at, self.result, self.exc = at, result, exc

    def __call__(self, t, y):
        if t >= self.at - 1e-12:
            if self.exc is not None:
                raise self.exc
            return self.result
        return {"u": 1.0}


def test_error_controller_raises(integrator):
    original = ZeroDivisionError("division by zero in my law")
    with pytest.raises(ControllerError) as info:
        cosimulate(integrator, Failing(exc=original), stop_time=0.1)
    err = info.value
    assert err.__cause__ is original
    assert err.time == pytest.approx(0.03)
    assert "t = 0.03 s" in str(err) and "ZeroDivisionError" in str(err)
    assert "Failing" in str(err) and err.name == "Failing"
    assert isinstance(err, CosimulationError) and isinstance(err, RuntimeError)
    assert isinstance(err, ServoLabError)


def test_controller_system_exit_is_not_wrapped(integrator):
    """Only an Exception of the controller becomes a ControllerError; SystemExit (like
    KeyboardInterrupt) ends the run as it is."""
    with pytest.raises(SystemExit):
        cosimulate(integrator, Failing(exc=SystemExit(3)), stop_time=0.1)


def test_error_unknown_input(integrator):
    with pytest.raises(ControllerError, match=r"unknown input 'w'.*t = 0.03 s") as info:
        cosimulate(integrator, Failing(result={"w": 1.0}), stop_time=0.1)
    assert info.value.name == "w" and info.value.time == pytest.approx(0.03)
    assert "u, v" in str(info.value)      # lists the inputs there are


@pytest.mark.parametrize("value", [math.nan, math.inf, "abc", None])
def test_error_nan_or_non_number(integrator, value):
    with pytest.raises(ControllerError, match=r"input 'u' at t = 0.03 s") as info:
        cosimulate(integrator, Failing(result={"u": value}), stop_time=0.1)
    assert info.value.name == "u"


def test_error_not_a_dict(integrator):
    with pytest.raises(ControllerError, match=r"t = 0.03 s.*dict"):
        cosimulate(integrator, Failing(result=[1.0]), stop_time=0.1)


@pytest.mark.parametrize("delay", [-1e-6, 1.5 * TS, math.nan])
def test_error_delay_outside_range(integrator, delay):
    with pytest.raises(ConfigurationError, match=r"delay .* outside \[0, sample_period\]") as info:
        cosimulate(integrator, Staircase(), stop_time=0.1, delay=delay)
    assert info.value.name == "delay"
    assert isinstance(info.value, ValueError)


def test_error_unknown_start_value(integrator):
    with pytest.raises(ConfigurationError, match="'R_typo'") as info:
        cosimulate(integrator, Staircase(), start_values={"R_typo": 1.0})
    assert info.value.name == "R_typo"


def test_error_start_value_not_settable(voltage_drive):
    with pytest.raises(ConfigurationError, match="'motor.R'"):
        cosimulate(voltage_drive, PD(1, 0, 1e-3), start_values={"motor.R": 1.0})


def test_error_bad_arguments(integrator):
    class NoPeriod:
        def __call__(self, t, y):
            return {}

    with pytest.raises(ConfigurationError, match="sample_period"):
        cosimulate(integrator, NoPeriod())
    bad = Staircase()
    bad.sample_period = 0.0
    with pytest.raises(ConfigurationError, match="sample_period"):
        cosimulate(integrator, bad)
    with pytest.raises(ConfigurationError, match="stop_time"):
        cosimulate(integrator, Staircase(), stop_time=-1)
    with pytest.raises(ConfigurationError, match="output_interval"):
        cosimulate(integrator, Staircase(), output_interval=0)
    with pytest.raises(ConfigurationError, match="'nope'"):
        cosimulate(integrator, Staircase(), sensors=[QuadratureEncoder("nope", 10, "enc")])
    with pytest.raises(ConfigurationError, match="'x.count'"):     # clash with an output
        cosimulate(integrator, Staircase(), sensors=[QuadratureEncoder("x", 10, "x"),
                                                     QuadratureEncoder("x", 10, "x")])
    with pytest.raises(ConfigurationError, match="not found"):
        cosimulate("no/such.fmu", Staircase())


def test_error_fmu_fails_during_step(fmu):
    plant = fmu("SqrtPlant")          # der(xs) = sqrt(u): non-finite for u < 0
    with pytest.raises(FMUError) as info:
        cosimulate(plant, Failing(at=0.05, result={"u": -1.0}), stop_time=0.1)
    err = info.value
    assert err.function == "fmi2DoStep" and err.name == "fmi2DoStep"
    assert err.time == pytest.approx(0.05)
    assert "t = 0.05 s" in str(err)
    assert any("der(xs)" in line for line in err.log)
    assert "der(xs)" in str(err)                 # the FMU's log is in the message
    assert isinstance(err, CosimulationError)


def test_error_fmu_fails_at_initialization(fmu):
    plant = fmu("SqrtPlant")
    with pytest.raises(FMUError, match=r"(?s)fmi2ExitInitializationMode.*t = 0 s.*der\(xs\)"):
        cosimulate(plant, Staircase(), start_values={"u": -4.0})


# ---- end to end on VoltageDrive ------------------------------------------------

def test_pd_position_loop_on_voltage_drive(voltage_drive):
    pd = PD(20.0, 0.4, 1e-3, setpoint=1.0, measurement="phi_l", command="u",
            u_min=-12.0, u_max=12.0)
    res = cosimulate(voltage_drive, pd, stop_time=0.5)
    s = res.samples
    assert len(s) == 501
    assert s["phi_l"][-1] == pytest.approx(1.0, abs=1e-3)
    assert s["u"][0] == 12.0 and np.all(np.abs(s["u"]) <= 12.0)
    # the trace agrees with the samples at the sampling instants
    at = np.searchsorted(res.trace["time"], s["time"])
    np.testing.assert_array_equal(res.trace["phi_l"][at], s["phi_l"])
    # gear: phi_m = r * phi_l
    np.testing.assert_allclose(s["phi_m"], 66.0 * s["phi_l"], rtol=1e-9, atol=1e-12)


def test_pd_loop_with_encoder_feedback(voltage_drive):
    enc = QuadratureEncoder("phi_m", cpr=500, name="enc")
    r = 66.0
    pd = PD(20.0 / r, 0.4 / r, 1e-3, setpoint=r * 1.0, measurement="enc.angle", command="u",
            u_min=-12.0, u_max=12.0)
    res = cosimulate(voltage_drive, pd, stop_time=0.5, sensors=[enc], delay=0.5e-3)
    s = res.samples
    assert abs(s["phi_l"][-1] - 1.0) < 5e-3
    scale = 4 * 500 / (2 * np.pi)
    np.testing.assert_array_equal(s["enc.count"], np.floor(s["phi_m"] * scale))


def test_cascade_example_on_voltage_drive(voltage_drive):
    cascade = position_velocity_cascade(setpoint=1.0)
    res = cosimulate(voltage_drive, cascade, stop_time=1.0)
    s = res.samples
    assert s["phi_l"][-1] == pytest.approx(1.0, abs=1e-4)
    assert s["phi_l"].max() < 1.02                # no significant overshoot
    assert np.all(np.abs(s["u"]) <= 12.0)


def test_pid_fmu_parameters_and_tolerance(voltage_drive):
    pid = PID(20.0, 5.0, 0.5, 1e-3, setpoint=1.0, measurement="phi_l", command="u",
              u_min=-12, u_max=12)
    a = cosimulate(voltage_drive, pid, stop_time=0.2, start_values={"R": 1.9})
    b = cosimulate(voltage_drive, pid, stop_time=0.2, start_values={"R": 3.8}, tolerance=1e-8)
    assert not np.allclose(a.samples["phi_l"], b.samples["phi_l"])
    c = cosimulate(voltage_drive, pid, stop_time=0.2, tolerance=1e-8)
    np.testing.assert_allclose(a.samples["phi_l"], c.samples["phi_l"], rtol=1e-4, atol=1e-6)


def test_public_api():
    assert servolab.cosimulate is cosimulate
    assert servolab.CosimResult.__name__ == "CosimResult"
    assert servolab.control.PID is PID
    assert servolab.sensors.QuadratureEncoder is QuadratureEncoder
    for name in ("cosimulate", "CosimResult", "control", "sensors", "ConfigurationError",
                 "CosimulationError", "ControllerError", "FMUError"):
        assert name in servolab.__all__


class _GatePattern:
    """Forward (gates = 1) until t_off, then coast (3): an Integer command."""

    sample_period = 1e-3

    def __init__(self, t_off):
        self.t_off = t_off

    def __call__(self, t, y):
        return {"gates": 1 if t < self.t_off - 1e-12 else 3}


def test_integer_inputs_are_commanded(fmu):
    """GateDrive's Integer input driven by cosimulate equals a hand-written FMU2Slave loop."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    from fmpy.model_description import read_model_description

    fmu = fmu("ServoLab.Plants.GateDrive")
    result = servolab.cosimulate(fmu, _GatePattern(5e-3), stop_time=10e-3, output_interval=1e-3)
    assert list(result.samples["gates"][:7]) == [1, 1, 1, 1, 1, 3, 3]

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bare")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    speeds = []
    for k in range(10):
        slave.setInteger([vr["gates"]], [1 if k < 5 else 3])
        slave.doStep(k * 1e-3, 1e-3)
        speeds.append(slave.getReal([vr["w_m"]])[0])
    slave.terminate()
    slave.freeInstance()
    np.testing.assert_allclose(result.samples["w_m"][1:], speeds, rtol=1e-12)
    assert speeds[4] > 10 and speeds[-1] < speeds[5]   # driven, then coasting down


def test_integer_input_rejects_fractions(fmu):
    fmu = fmu("ServoLab.Plants.GateDrive")

    class Half:
        sample_period = 1e-3

        def __call__(self, t, y):
            return {"gates": 1.5}

    with pytest.raises(servolab.ControllerError, match="Integer input 'gates'"):
        servolab.cosimulate(fmu, Half(), stop_time=2e-3)

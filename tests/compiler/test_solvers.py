"""The co-simulation solvers chosen by the __servolab(solver=...) annotation."""

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

import servolab

MODELS = Path(__file__).resolve().parents[1] / "models"


def ramp_rc(t, k=10.0, tau=0.02, t_off=0.05):
    """Closed form of RampRC."""
    def on(t):
        return k * (t - tau * (1 - np.exp(-t / tau)))
    t = np.asarray(t, dtype=float)
    return np.where(t < t_off, on(t), on(t_off) * np.exp(-(t - t_off) / tau))


def test_exponential_solver_is_exact_for_affine_models(tmp_path):
    fmu = servolab.build_fmu(MODELS / "RampRC.mo", "RampRC", tmp_path)
    config = zipfile.ZipFile(fmu).read("sources/config.h").decode()
    assert "#define SL_SOLVER_METHOD 2" in config and "#define SL_JACOBIAN_CONSTANT 1" in config
    # loose tolerance and 0.03 s steps: the solution does not depend on them
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.09, output_interval=0.03,
                          relative_tolerance=1e-2, output=["y"])
    np.testing.assert_allclose(result["y"], ramp_rc(result["time"]), rtol=1e-9, atol=1e-12)
    changed = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.09, output_interval=0.03,
                           start_values={"tau": 0.01, "t_off": 0.04}, output=["y"])
    np.testing.assert_allclose(changed["y"], ramp_rc(changed["time"], tau=0.01, t_off=0.04),
                               rtol=1e-9, atol=1e-12)


def test_exponential_solver_is_exact_over_long_stiff_steps(tmp_path):
    """|J h| up to 3000: the phi_k(hJ) matrices by scaling and modified squaring (up to 13
    doublings) keep the solution exact, the ramp's df/dt included."""
    fmu = servolab.build_fmu(MODELS / "RampRC.mo", "RampRC", tmp_path)
    for tau in (2e-3, 1e-4, 1e-5):
        result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.09,
                              output_interval=0.03, relative_tolerance=1e-2,
                              start_values={"tau": tau, "t_off": 0.045}, output=["y"])
        np.testing.assert_allclose(result["y"], ramp_rc(result["time"], tau=tau, t_off=0.045),
                                   rtol=1e-11, atol=1e-13)


def switched_rlc(times, R=200.0, L=1e-2, C=1e-5, V0=10.0, e_max=0.02):
    """SwitchedRLC piecewise exact: per interval expm of the augmented matrix of x' = A x + b, the
    relay's switchings at the roots of e = e_max (brentq after a 0.1 ms scan); x at `times`."""
    from scipy.linalg import expm
    from scipy.optimize import brentq

    def flow(on, x0, t):
        M = np.zeros((4, 4))
        M[:3, :3] = [[-R / L, -1 / L, 0], [1 / C, 0, 0], [0, 1, 0]]
        M[0, 3] = (V0 if on else -V0) / L
        return (expm(M * t) @ np.append(x0, 1.0))[:3]

    def relay(s, on, x0):
        return flow(on, x0, s)[2] - e_max

    out, x, t, on = [], np.zeros(3), 0.0, True
    for target in times:
        while True:
            scan = np.linspace(0.0, target - t, int((target - t) / 1e-4) + 2)[1:]
            k = next((j for j, s in enumerate(scan) if (flow(on, x, s)[2] > e_max) == on), None)
            if k is None:
                break
            root = brentq(relay, scan[k - 1] if k else 0.0, scan[k], args=(on, x), xtol=1e-18, rtol=1e-15)
            x, t, on = flow(on, x, root), t + root, not on
        x, t = flow(on, x, target - t), target
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("R,spectral", [(200.0, True), (50.0, False), (2 * math.sqrt(1e3), False)],
                         ids=["real eigenvalues", "complex pair", "double eigenvalue"])
def test_exponential_solver_is_exact_with_or_without_the_eigen_decomposition(tmp_path, R, spectral):
    """An affine, time-invariant mode with real, well-separated eigenvalues steps by its
    eigen-decomposition, the others by the phi matrices; either way the states (and the relay's
    events on them, 12 to 18 in 20 ms) follow the piecewise exact solution, at any tolerance."""
    fmu = servolab.build_fmu(MODELS / "SwitchedRLC.mo", "SwitchedRLC", tmp_path)
    messages = []
    for rtol in (1e-2, 1e-8):
        messages.clear()
        result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.02, output_interval=1e-3,
                              relative_tolerance=rtol, start_values={"R": R}, output=["i", "v", "e"],
                              debug_logging=True, logger=lambda *args: messages.append(args[-1].decode()))
        ref = switched_rlc(result["time"][1:], R=R)
        got = np.column_stack([result["i"], result["v"], result["e"]])[1:]
        assert np.max(np.abs(got - ref) / np.max(np.abs(ref), axis=0)) < 1e-9
        statistics = next(m for m in messages if "solver statistics" in m)
        steps = int(statistics.split(" spectral steps")[0].rsplit(" ", 1)[1])
        assert (steps > 0) == spectral, statistics


@pytest.mark.parametrize("interval", [1.0, 0.5, 0.2, 0.07])
def test_when_clause_samples_an_algebraic_variable_at_a_time_event(tmp_path, interval):
    """The sampled y = 3x + 1 is computed by the model's evaluation: each sample sees it at its
    instant, with the samples inside a doStep or at its end."""
    fmu = servolab.build_fmu(MODELS / "WhenSamplesAlgebraic.mo", "WhenSamplesAlgebraic", tmp_path)
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, output_interval=interval,
                          output=["out"])
    t = result["time"]
    last = np.floor(np.minimum(t, 0.8) / 0.2 + 1e-9) * 0.2   # the last sample at or before t
    expected = np.where(t >= 0.2 - 1e-12, 3 * (1 - np.exp(-0.5 * last)) / 0.5 + 1, 0.0)
    np.testing.assert_allclose(result["out"], expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("fmi_type,interval", [("CoSimulation", 0.3), ("CoSimulation", 0.25),
                                               ("ModelExchange", 0.3), ("ModelExchange", 0.25)])
def test_when_clause_samples_a_variable_its_own_event_switches(tmp_path, fmi_type, interval):
    """y = v sampled when time >= 0.5, v = if time >= 0.5 then 2x else 0 (x = t): Modelica's
    equations hold together at the event, so y = 1.  The event inside a doStep, at a
    communication point (redone at the next doStep) and under Model Exchange; without the
    evaluation before the clause (codegen) the last three read v from before the relation
    switched (y = 0)."""
    fmu = servolab.build_fmu(MODELS / "WhenSamplesSwitched.mo", "WhenSamplesSwitched", tmp_path)
    result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=interval,
                          output=["y", "v"])
    t = result["time"]
    after = t > 0.5 + 1e-9
    np.testing.assert_array_equal(result["y"][after], 1.0)
    np.testing.assert_array_equal(result["y"][t < 0.5 - 1e-9], 0.0)
    np.testing.assert_allclose(result["v"][after], 2 * t[after], rtol=1e-12)


@pytest.mark.parametrize("fmi_type,interval", [("CoSimulation", 1.0), ("CoSimulation", 0.1),
                                               ("CoSimulation", 0.05), ("ModelExchange", 0.3),
                                               ("ModelExchange", 0.25), ("ModelExchange", 0.1)])
@pytest.mark.parametrize("model", ["RelayWhen", "RelayWhenGE"])
def test_when_clause_never_acts_on_a_mode_the_event_discards(tmp_path, model, fmi_type, interval):
    """RelayWhen: x = t crosses c (x > c; RelayWhenGE: x >= c), the relay makes v = x - 1 < 0 and
    a when-clause counts it: once, at t = c, for thresholds on and between the communication
    points.  An affine event shown by the indicators' difference quotients but not by the model
    once fired the clause on the relay's guessed mode (n = 2, or n = 1 at the wrong time).  Under
    Model Exchange (fmpy's CVode) the event was missed (n = 0): restarted at its root, where the
    indicator x - c was exactly 0, CVODE took the sign from a little later as its start's."""
    fmu = servolab.build_fmu(MODELS / f"{model}.mo", model, tmp_path)
    for c in [k * 0.05 for k in range(1, 20)] + [0.123, 0.777]:
        result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=interval,
                              start_values={"c": c}, output=["n", "tv"])
        assert result["n"][-1] == 1.0, f"c = {c}: n = {result['n'][-1]}"
        assert abs(result["tv"][-1] - c) <= 1e-12, f"c = {c}: tv = {result['tv'][-1]!r}"


def test_relation_holding_at_equality_is_switched_on_the_grid_point_reaching_it(tmp_path):
    """RelayWhenGE under fmpy's fixed-step Euler (ME, step 0.05): a threshold c on the grid is
    reached exactly, x >= c holds there, so the clause counts at t = c -- its indicator 0 was on
    the z <= 0 side (a relation that does not hold), and the event came a step late."""
    fmu = servolab.build_fmu(MODELS / "RelayWhenGE.mo", "RelayWhenGE", tmp_path)
    for k in range(1, 19):
        c = k * 0.05
        result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="Euler", step_size=0.05,
                              stop_time=1.0, output_interval=0.05, start_values={"c": c}, output=["n", "tv"])
        assert result["n"][-1] == 1.0 and abs(result["tv"][-1] - c) <= 1e-9, (c, result["tv"][-1])


@pytest.mark.parametrize("fmi_type,interval", [("CoSimulation", 1.0), ("CoSimulation", 0.25),
                                               ("CoSimulation", 0.1), ("ModelExchange", 0.1)])
def test_relation_holding_with_its_indicator_zero_ends_when_it_turns_negative(tmp_path, fmi_type, interval):
    """ZeroHoldGE: x >= 0 holds with x exactly 0 until t = 0.5, then x falls: the event is at
    0.5.  Its indicator 0 counted as the side where the relation does not hold, so the fall was
    no crossing: the event came at the next doStep (0.6, 0.75), never with one doStep, and
    never under ME (fmpy's CVode)."""
    fmu = servolab.build_fmu(MODELS / "ZeroHoldGE.mo", "ZeroHoldGE", tmp_path)
    result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=interval,
                          output=["n", "tx"])
    assert result["n"][-1] == 1.0 and abs(result["tx"][-1] - 0.5) <= 1e-9, result["tx"][-1]


@pytest.mark.parametrize("fmi_type,interval", [("CoSimulation", 1.0), ("CoSimulation", 0.3),
                                               ("CoSimulation", 0.1), ("ModelExchange", 0.1)])
def test_relation_and_its_indicator_agree_at_rounding(tmp_path, fmi_type, interval):
    """HeldAtRounding: x + a >= b with x0 + a = b in decimals (its indicator x + a - b is 0 in
    doubles, (x + a) >= b computed apart is false): the relation holds until x moves, so a fall
    from t = 0.5 switches it there once and a rise never.  Computed apart, the relation and the
    indicator disagreed: the rise was taken for a crossing that never came (y = -1 to the end
    in one doStep, a doStep late otherwise)."""
    fmu = servolab.build_fmu(MODELS / "HeldAtRounding.mo", "HeldAtRounding", tmp_path)
    for slope, falls in ((-1.0, 1.0), (1.0, 0.0)):
        result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=interval,
                              start_values={"s": slope}, output=["nr", "nf", "tf", "y"])
        assert result["y"][0] == 1.0 and result["nr"][-1] == 0.0, slope
        assert result["nf"][-1] == falls and result["y"][-1] == (-1.0 if falls else 1.0), slope
        if falls:
            assert abs(result["tf"][-1] - 0.5) <= 1e-9, result["tf"][-1]


@pytest.mark.parametrize("gap", [1e-1, 1e-2, 1e-3, 3e-4, 1e-4, 1e-5])
def test_root_of_a_path_flat_at_its_rounding_is_found(tmp_path, gap):
    """SettleRC in one doStep of 40 T: v = V (1 - exp(-t/T)) passes hi = V - gap at
    T ln(V/gap).  Where the computed indicator v - hi is exactly 0 over many ulps, Newton's step is
    0 and nudges of half the tolerance crawled, so the root was returned many time constants
    late (9.6 T at gap = 3e-4); within the conditioning, eps V T / gap, of the exact time."""
    fmu = servolab.build_fmu(MODELS / "SettleRC.mo", "SettleRC", tmp_path)
    V, T = 10.0, 1e-3
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=40 * T, output_interval=40 * T,
                          start_values={"hi": V - gap}, output=["th"])
    exact = T * np.log(V / gap)
    assert abs(result["th"][-1] - exact) <= 1e-13 + 1e3 * np.finfo(float).eps * V * T / gap, result["th"][-1]


@pytest.mark.parametrize("interval", [1.0, 0.25, 0.1])
def test_relation_its_own_event_makes_false_again_fires_nothing(tmp_path, interval):
    """RelayMakesFalse: x and v = 2x cross zero together, and the relay's switch makes v = x - 1:
    v is never positive, so the clause on v > 0 never fires (it fired once the new mode's
    v, far from zero, was taken for a crossing shown by rounding alone)."""
    fmu = servolab.build_fmu(MODELS / "RelayMakesFalse.mo", "RelayMakesFalse", tmp_path)
    for x0 in (-0.25, -0.3, -0.123, -0.5):
        result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, output_interval=interval,
                              start_values={"x0": x0}, output=["n"])
        assert result["n"][-1] == 0.0, f"x0 = {x0}"


@pytest.mark.parametrize("fmi_type,interval", [("CoSimulation", 0.3), ("CoSimulation", 0.25),
                                               ("CoSimulation", 0.1), ("ModelExchange", 0.3),
                                               ("ModelExchange", 0.25)])
def test_event_paths_agree_on_relations_a_time_event_switches(tmp_path, fmi_type, interval):
    """WhenTwoTriggers at t = 0.5: the time relation makes v = x - 1 < 0, so both triggers of one
    clause become true together (n = 1, one activation) and w = 2, which the other clause samples
    (y = 2) -- the same inside a doStep, at a communication point (the event redone at the next
    doStep) and under Model Exchange, which gave n = 2 and y = 1 on some of them."""
    fmu = servolab.build_fmu(MODELS / "WhenTwoTriggers.mo", "WhenTwoTriggers", tmp_path)
    result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=interval,
                          output=["n", "y", "w"])
    t = result["time"]
    np.testing.assert_array_equal(result["n"][t > 0.5 + 1e-9], 1.0)
    np.testing.assert_array_equal(result["y"][t > 0.5 + 1e-9], 2.0)
    np.testing.assert_array_equal(result["n"][t < 0.5 - 1e-9], 0.0)


@pytest.mark.parametrize("fmi_type,interval", [("CoSimulation", 1.0), ("CoSimulation", 0.3),
                                               ("CoSimulation", 0.1), ("ModelExchange", 0.3)])
def test_time_relation_whose_instant_an_equation_computes_switches_in_the_same_event(tmp_path, fmi_type,
                                                                                     interval):
    """TimeChainInteger: k = 1 from t1 on (a time relation) moves the instant of time >= 10 - 10k
    to 0, so at t1 that relation becomes true too and its clause fires once, at t1; with t1 = 0
    it holds from the start (w = 1) and never rises.  The event iteration's rounds once left the
    second relation as switched before k changed (tw at the next doStep, a firing at t = 0)."""
    fmu = servolab.build_fmu(MODELS / "TimeChainInteger.mo", "TimeChainInteger", tmp_path)
    for t1 in (0.3, 0.123, 0.0):
        result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=interval,
                              start_values={"t1": t1}, output=["n", "tw", "w"])
        t = result["time"]
        away = np.abs(t - t1) > 1e-9   # fmpy's ME records an output point at an event before it
        np.testing.assert_array_equal(result["w"][away], (t[away] > t1).astype(float))
        if t1 > 0:
            assert result["n"][-1] == 1.0 and abs(result["tw"][-1] - t1) <= 1e-12, (t1, result["tw"][-1])
        else:
            assert result["n"][-1] == 0.0, t1


@pytest.mark.parametrize("c", [0.5, 0.5 - 1e-16, 0.5 + 1e-16, 0.4999999999, 0.75])
def test_time_event_at_a_step_end_samples_the_input_set_there_with_a_state_event(tmp_path, c):
    """InputAtStateAndTimeEvent: doSteps to t = 0.5 with u = 1, then u = 2: the period-start-like
    sample at t = 0.5 takes u = 2 (the event at a doStep's end is redone with the inputs set
    there), also where the relation on x switches at the same instant (it took u = 1 there)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    fmu = servolab.build_fmu(MODELS / "InputAtStateAndTimeEvent.mo", "InputAtStateAndTimeEvent", tmp_path)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "x")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.setReal([vr["c"]], [c])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setReal([vr["u"]], [1.0])
    slave.doStep(0.0, 0.25)
    slave.doStep(0.25, 0.25)
    slave.setReal([vr["u"]], [2.0])
    slave.doStep(0.5, 0.25)
    s, w = slave.getReal([vr["s"], vr["w"]])
    slave.terminate()
    slave.freeInstance()
    assert s == 2.0
    assert w == (1.0 if c < 0.75 else 0.0)


def exponential_nonlinear(t, k=1e4):
    """ExponentialNonlinear integrated by scipy (Radau, rtol 1e-12)."""
    from scipy.integrate import solve_ivp
    sol = solve_ivp(lambda _, v: [-v[0] ** 2, -k * (v[1] - v[0] ** 2)], (0.0, t[-1]), [1.0, 0.0],
                    method="Radau", t_eval=t, rtol=1e-12, atol=1e-14)
    return sol.y


def test_exponential_solver_controls_the_error_of_nonlinear_models(tmp_path):
    """Not affine: exponential Rosenbrock (exprb32), stable on the stiff part, error following the tolerance."""
    fmu = servolab.build_fmu(MODELS / "ExponentialNonlinear.mo", "ExponentialNonlinear", tmp_path)
    config = zipfile.ZipFile(fmu).read("sources/config.h").decode()
    assert "#define SL_SOLVER_METHOD 2" in config and "#define SL_JACOBIAN_CONSTANT 0" in config
    errors = []
    for rtol in (1e-5, 1e-8):
        result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.1,
                              relative_tolerance=rtol, output=["x", "y"])
        t = result["time"]
        np.testing.assert_allclose(result["x"], 1.0 / (1.0 + t), rtol=10 * rtol)
        ref = exponential_nonlinear(t)
        np.testing.assert_allclose(result["y"][1:], ref[1][1:], rtol=10 * rtol)
        errors.append(np.max(np.abs(result["x"] - 1.0 / (1.0 + t))))
    assert errors[1] < 1e-2 * errors[0]


@pytest.mark.parametrize("solver,method", [("dopri5", 0), ("rosenbrock", 1)])
def test_annotation_selects_the_method(tmp_path, solver, method):
    src = (MODELS / "RampRC.mo").read_text().replace('solver = "exponential"', f'solver = "{solver}"')
    (tmp_path / "RampRC.mo").write_text(src)
    fmu = servolab.build_fmu(tmp_path / "RampRC.mo", "RampRC", tmp_path / "out")
    config = zipfile.ZipFile(fmu).read("sources/config.h").decode()
    assert f"#define SL_SOLVER_METHOD {method}" in config
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.09, output_interval=0.03,
                          relative_tolerance=1e-8, output=["y"])
    np.testing.assert_allclose(result["y"], ramp_rc(result["time"]), rtol=1e-5, atol=1e-9)
    assert math.isfinite(result["y"][-1])

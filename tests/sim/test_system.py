"""servolab.sim.system: systems of FMUs, coupling schemes, their convergence to the monolithic
model, and the checks made before anything is stepped.

References: the monolithic ``CompliantTwoAxisRobot`` (the same equations solved as one FMU)
for the split robot; exact sums written out by hand for two Integrators; ``cosimulate`` on
the same FMU for a system of one instance.
"""

import math

import numpy as np
import pytest
from numpy.lib.recfunctions import structured_to_unstructured as columns

import servolab
from servolab import ConfigurationError, robot
from servolab.control import PD
from servolab.examples import split_robot
from servolab.sensors import QuadratureEncoder
from servolab.sim.system import System, cosimulate_system

TS = 1e-3
STOP = 0.2
MOVE = robot.PointToPoint([0.0, 0.0], [0.4, -0.3], duration=0.15, profile="quintic")


@pytest.fixture(scope="module")
def robot_fmus(fmu):
    return {name: fmu(f"ServoLab.Plants.{name}")
            for name in ("CompliantTwoAxisRobot", "CompliantVoltageDrive", "SplitTwoLinkArm")}


def controller(split):
    """PD + gravity behind the voltage adapter, on the split system's or the robot's names."""
    q = ("arm.q1", "arm.q2", "arm.w1", "arm.w2") if split else ("q1", "q2", "w1", "w2")
    u = ("drive1.u", "drive2.u") if split else ("u1", "u2")
    pd = robot.PDGravity([120.0, 40.0], [8.0, 2.5], TS, MOVE,
                         feedback=robot.JointFeedback(q[:2], q[2:]))
    return robot.TorqueToVoltage(pd, inputs=u)


@pytest.fixture(scope="module")
def monolithic(robot_fmus):
    return servolab.cosimulate(robot_fmus["CompliantTwoAxisRobot"], controller(False),
                               stop_time=STOP, tolerance=1e-8)


def run_split(robot_fmus, **coupling):
    system = split_robot(robot_fmus["CompliantVoltageDrive"], robot_fmus["SplitTwoLinkArm"])
    return cosimulate_system(system, controller(True), stop_time=STOP, tolerance=1e-8,
                             **coupling)


def max_error(result, monolithic):
    return max(np.max(np.abs(result.samples[f"arm.{q}"] - monolithic.samples[q]))
               for q in ("q1", "q2"))


def test_a_system_of_one_is_bit_identical_to_cosimulate(fmu):
    drive = fmu("ServoLab.Plants.VoltageDrive")

    def run(prefix, run):
        pd = PD(20.0, 0.4, TS, setpoint=1.0, measurement=f"{prefix}phi_l", command=f"{prefix}u",
                u_min=-12, u_max=12)
        enc = QuadratureEncoder(f"{prefix}phi_m", cpr=500, name="enc")
        return run(pd, enc)

    ref = run("", lambda pd, enc: servolab.cosimulate(drive, pd, stop_time=0.1, sensors=[enc],
                                                      delay=0.4e-3, start_values={"R": 2.0}))
    res = run("p.", lambda pd, enc: cosimulate_system(
        System({"p": drive}), pd, stop_time=0.1, sensors=[enc], delay=0.4e-3,
        start_values={"p.R": 2.0}))
    assert res.samples.dtype.names[1:] == tuple(
        n if n.startswith("enc.") else f"p.{n}" for n in ref.samples.dtype.names[1:])
    assert np.array_equal(columns(res.samples), columns(ref.samples))
    assert np.array_equal(columns(res.trace), columns(ref.trace))
    via = run("p.", lambda pd, enc: servolab.cosimulate(
        System({"p": drive}), pd, stop_time=0.1, sensors=[enc], delay=0.4e-3,
        start_values={"p.R": 2.0}))                    # cosimulate takes a System too
    assert isinstance(via, servolab.sim.system.SystemResult)
    assert np.array_equal(columns(via.samples), columns(ref.samples))


def test_iterative_split_robot_matches_the_monolithic_robot(robot_fmus, monolithic, tube):
    res = run_split(robot_fmus, scheme="iterative", macro_step=TS / 100)
    assert res.unconverged == 0 and res.iterations.max() <= 8
    t = monolithic.samples["time"]
    for q in ("q1", "q2", "w1", "w2"):
        tube("CompliantTwoAxisRobot", f"split {q}", t, monolithic.samples[q], t,
             res.samples[f"arm.{q}"], kind="system/monolithic")
    for j in (1, 2):
        tube("CompliantTwoAxisRobot", f"split i{j}", t, monolithic.samples[f"i{j}"], t,
             res.samples[f"drive{j}.i"], kind="system/monolithic")
    assert all(abs(e) < 1e-6 for e in res.energy_error.values()), res.energy_error


@pytest.mark.parametrize("scheme,extrapolation,low,high", [
    ("jacobi", "zoh", 0.7, 1.4), ("jacobi", "linear", 1.6, 2.6),
    ("gauss-seidel", "zoh", 0.7, 1.4), ("gauss-seidel", "linear", 1.6, 2.6)])
def test_jacobi_and_gauss_seidel_converge_with_their_order(robot_fmus, monolithic, scheme,
                                                           extrapolation, low, high):
    errors, energy = [], []
    steps = (TS / 20, TS / 40) if extrapolation == "zoh" else (TS / 10, TS / 20)
    for h in steps:
        res = run_split(robot_fmus, scheme=scheme, extrapolation=extrapolation, macro_step=h)
        errors.append(max_error(res, monolithic))
        energy.append(sum(abs(e) for e in res.energy_error.values()))
    order = math.log2(errors[0] / errors[1])
    print(f"{scheme}/{extrapolation}: max |q - q_mono| {errors[0]:.3e} (h = {steps[0]:g} s), "
          f"{errors[1]:.3e} (h = {steps[1]:g} s): order {order:.2f}; |interface energy error| "
          f"{energy[0]:.3e} -> {energy[1]:.3e} J")
    assert low <= order <= high
    assert energy[1] < energy[0]


def test_gauss_seidel_order_is_derived_from_state_outputs(robot_fmus):
    system = split_robot(robot_fmus["CompliantVoltageDrive"], robot_fmus["SplitTwoLinkArm"])
    res = cosimulate_system(system, controller(True), stop_time=0.01, scheme="gauss-seidel")
    assert res.order == ("arm", "drive1", "drive2")
    res = cosimulate_system(system, controller(True), stop_time=0.01, scheme="gauss-seidel",
                            order=["drive2", "drive1", "arm"])
    assert res.order == ("drive2", "drive1", "arm")


@pytest.fixture(scope="module")
def integrator(fmu):
    return fmu("Integrator")


class Constant:
    sample_period = 0.01

    def __call__(self, t, y):
        return {"a.u": 1.0}


@pytest.mark.parametrize("scheme,extrapolation,expected", [
    # a.x = t exactly; b.u held at a.x(t_n): b.x(t_n) = h^2 n (n - 1) / 2
    ("jacobi", "zoh", lambda n, h: h * h * n * (n - 1) / 2),
    # b steps after a and takes a.x(t_{n+1}): b.x = h^2 n (n + 1) / 2
    ("gauss-seidel", "zoh", lambda n, h: h * h * n * (n + 1) / 2),
    # the mean of a.x over each step: b.x = t^2 / 2 exactly
    ("gauss-seidel", "linear", lambda n, h: (n * h) ** 2 / 2),
    ("iterative", "linear", lambda n, h: (n * h) ** 2 / 2)])
def test_schemes_on_a_chain_of_integrators_by_hand(integrator, scheme, extrapolation, expected):
    system = System({"b": integrator, "a": integrator}, ["a.x -> b.u"])
    res = cosimulate_system(system, Constant(), stop_time=0.1, macro_step=0.0025,
                            output_interval=0.0025, scheme=scheme, extrapolation=extrapolation)
    n = np.round(res.trace["time"] / 0.0025)
    np.testing.assert_allclose(res.trace["a.x"], res.trace["time"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.trace["b.x"], expected(n, 0.0025), rtol=0, atol=1e-12)
    assert res.steps == 40
    if scheme == "gauss-seidel":
        assert res.order == ("a", "b")


class Recording:
    sample_period = TS
    called = False

    def __call__(self, t, y):
        Recording.called = True
        return {}


@pytest.mark.parametrize("connections,start,message", [
    (["drive3.tau -> arm.tau1"], {}, "unknown instance 'drive3'"),
    (["drive1.torque -> arm.tau1"], {}, "has no variable 'torque'"),
    (["drive1.tau -> arm.x"], {}, "'arm.x' is output, not an input"),
    (["drive1.u -> arm.tau1"], {}, "'drive1.u' is input, not an output"),
    (["drive1.tau -> arm.tau1", "drive2.tau -> arm.tau1"], {}, "input 'arm.tau1' is fed twice"),
    (["arm.q1 -> drive1.w_load"], {}, "units differ (arm.q1 in 'rad', drive1.w_load in 'rad/s')"),
    (["drive1.phi_g -> drive2.phi_load", "drive2.phi_g -> drive1.phi_load"], {"scheme":
     "gauss-seidel"}, "Gauss-Seidel cannot order the instances drive1, drive2"),
    (["drive1.tau -> arm.tau1"], {"scheme": "gauss-seidel", "order": ["arm", "drive1"]},
     "order ['arm', 'drive1'] must name every instance once"),
    (["drive1.tau arm.tau1"], {}, "is not of the form 'instance.output -> instance.input'"),
    (["drive1 -> arm.tau1"], {}, "'drive1' is not 'instance.variable'"),
    (["drive1.tau -> arm.tau1"], {"macro_step": 2 * TS}, "macro_step 0.002 s is longer"),
    (["drive1.tau -> arm.tau1"], {"scheme": "newton"}, "scheme 'newton' is not one of"),
    (["drive1.tau -> arm.tau1"], {"macro_step": TS / 2, "output_interval": TS / 10},
     "output_interval 0.0001 s is shorter than macro_step 0.0005 s"),
])
def test_bad_systems_are_refused_before_stepping(robot_fmus, connections, start, message):
    Recording.called = False
    with pytest.raises(ConfigurationError) as info:
        system = System({"drive1": robot_fmus["CompliantVoltageDrive"],
                         "drive2": robot_fmus["CompliantVoltageDrive"],
                         "arm": robot_fmus["SplitTwoLinkArm"]}, connections)
        cosimulate_system(system, Recording(), stop_time=0.01, **start)
    assert message in str(info.value)
    assert not Recording.called


def test_an_algebraic_loop_is_refused(integrator):
    system = System({"a": integrator, "b": integrator}, ["a.y_u -> b.u", "b.y_u -> a.u"])
    with pytest.raises(ConfigurationError, match=r"algebraic loop through direct feedthrough "
                                                 r"\(a.y_u -> b.y_u -> a.y_u\)"):
        system.check()


def test_bad_power_bonds_and_instances_are_refused(robot_fmus):
    drive = robot_fmus["CompliantVoltageDrive"]
    with pytest.raises(ConfigurationError, match="instance name 'a.b'"):
        System({"a.b": drive})
    with pytest.raises(ConfigurationError, match="start values for unknown instance 'x'"):
        System({"a": drive}, start_values={"x": {"R": 1}})
    with pytest.raises(ConfigurationError, match=r"'a.u' \(A flow\) is not a connected input"):
        System({"a": drive}, power={"p": ("a.tau", "a.u", "a.u", "a.tau")}).check()
    with pytest.raises(ConfigurationError, match="unknown variable 'Rx'"):
        System({"a": drive}, start_values={"a": {"Rx": 1}}).check()

"""Plants.TwoLinkArm against the closed form of the lecture notes (Asada eq. 7.1.11-7.1.13).

The reference is written here from the notes and integrated by scipy (DOP853, rtol 1e-12):
angles theta1 of link 1 from the x axis, theta2 of link 2 relative to link 1, gravity -y,

    H11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I2
    H22 = m2 lc2^2 + I2,   H12 = m2 (lc2^2 + l1 lc2 cos q2) + I2,   h = m2 l1 lc2 sin q2
    tau1 = H11 q1'' + H12 q2'' - h q2'^2 - 2 h q1' q2' + G1
    tau2 = H22 q2'' + H12 q1'' + h q1'^2 + G2
    G1 = m1 lc1 g cos q1 + m2 g (lc2 cos(q1 + q2) + l1 cos q1),   G2 = m2 g lc2 cos(q1 + q2)

(I1, I2 about the centres of mass; the first printing's lc1^2 inside the m2 term of H11 is
corrected as in the Lagrangian derivation of ch. 7.2).  Endpoint forces enter as J^T F.

The bad-parameter tests at the end cover every arm plant: TwoLinkArm and the four robots.
"""

import math
import re

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from servolab import FMUError, Plant

ARM = "ServoLab.Plants.TwoLinkArm"
P = dict(l1=0.3, l2=0.25, lc1=0.15, lc2=0.125, m1=1.0, m2=0.6, I1=0.0075, I2=0.003125, g=9.81)
STATES = ["q1", "q2", "w1", "w2"]
TOL = 1e-10          # FMU tolerance for the comparisons


def mass_matrix(q2, p=P):
    c2 = np.cos(q2)
    H11 = p["m1"] * p["lc1"] ** 2 + p["I1"] + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2
                                                       + 2 * p["l1"] * p["lc2"] * c2) + p["I2"]
    H12 = p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"]
    H22 = p["m2"] * p["lc2"] ** 2 + p["I2"]
    return np.array([[H11, H12], [H12, H22]])


def gravity(q1, q2, p=P):
    g, m1, m2, l1, lc1, lc2 = p["g"], p["m1"], p["m2"], p["l1"], p["lc1"], p["lc2"]
    return np.array([m1 * lc1 * g * np.cos(q1) + m2 * g * (lc2 * np.cos(q1 + q2) + l1 * np.cos(q1)),
                     m2 * g * lc2 * np.cos(q1 + q2)])


def jacobian(q1, q2, p=P):
    l1, l2 = p["l1"], p["l2"]
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


def closed_form_rhs(torque, force=(0.0, 0.0), p=P):
    def rhs(t, s):
        q1, q2, w1, w2 = s
        h = p["m2"] * p["l1"] * p["lc2"] * np.sin(q2)
        tau = np.asarray(torque(t), float) + jacobian(q1, q2, p).T @ np.asarray(force, float)
        b = tau - np.array([-h * w2 ** 2 - 2 * h * w1 * w2, h * w1 ** 2]) - gravity(q1, q2, p)
        return [w1, w2, *np.linalg.solve(mass_matrix(q2, p), b)]
    return rhs


def energy(q1, q2, w1, w2, p=P):
    """Kinetic + potential energy from the geometry (y up, zero at the shoulder height)."""
    H = np.array([mass_matrix(q, p) for q in np.atleast_1d(q2)])
    w = np.stack([np.atleast_1d(w1), np.atleast_1d(w2)], axis=1)
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", w, H, w)
    y1 = p["lc1"] * np.sin(q1)
    y2 = p["l1"] * np.sin(q1) + p["lc2"] * np.sin(q1 + q2)
    return kinetic + p["g"] * (p["m1"] * y1 + p["m2"] * y2)


def reference(x0, times, torque=lambda t: (0.0, 0.0)):
    sol = solve_ivp(closed_form_rhs(torque), (0, times[-1]), x0, t_eval=times, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    assert sol.success
    return sol.y


def start_values(x0):
    return dict(zip(["q1_0", "q2_0", "w1_0", "w2_0"], x0))


POSES = {   # released from rest (and one with initial speeds)
    "horizontal": [0.0, 0.0, 0.0, 0.0],
    "straight_q2_0": [0.3, 0.0, 0.0, 0.0],
    "folded_near_pi": [-0.4, math.pi - 0.05, 0.0, 0.0],
    "folded_near_minus_pi": [1.0, -math.pi + 0.02, 0.0, 0.0],
    "hanging_with_speed": [-math.pi / 2 + 0.2, 0.3, 1.5, -2.0],
}


def torques(t):
    """Time-varying joint torques [N.m]."""
    return (0.8 * np.sin(3 * t) + 0.3, 0.25 * np.cos(5 * t))


def held_torques(torque, times):
    """The torque held over each step [times[k], times[k+1]], evaluated midway (ZOH)."""
    return np.array([torque(0.5 * (a + b)) for a, b in zip(times[:-1], times[1:])])


def cs_trace(path, x0, times, torque=None):
    """Co-Simulation states at `times`; `torque` (if given) held over each step (ZOH)."""
    held = None if torque is None else held_torques(torque, times)
    with Plant.open(path, start_values(x0), tolerance=TOL) as arm:
        rows = [arm.get(STATES)]
        for k, t in enumerate(times[1:]):
            if held is not None:
                arm.set_values(dict(zip(["tau1", "tau2"], held[k])))
            arm.step_to(t)
            rows.append(arm.get(STATES))
    return np.array(rows).T


def me_trace(path, x0, times, torque=None):
    """Model Exchange (fmpy's CVode at tolerance TOL) on the uniform grid `times`: (time, states).
    `torque` (if given) is held over each step as in cs_trace: an input table with both values
    at every step instant, which fmpy treats as input events (the integrator stops and restarts
    there)."""
    signals = None
    if torque is not None:
        held = held_torques(torque, times)
        signals = np.zeros(2 * held.shape[0], dtype=[(n, float) for n in ("time", "tau1", "tau2",
                                                                         "F_x", "F_y")])
        signals["time"] = np.repeat(times, 2)[1:-1]          # t0, t1, t1, t2, t2, ..., tN
        signals["tau1"], signals["tau2"] = np.repeat(held, 2, axis=0).T
    res = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=times[-1],
                       output_interval=times[1] - times[0], relative_tolerance=TOL,
                       start_values=start_values(x0), input=signals, output=STATES,
                       record_events=False)
    return res["time"], np.array([res[name] for name in STATES])


@pytest.mark.parametrize("pose", POSES, ids=list(POSES))
def test_free_swing_matches_closed_form_cs_and_me(fmu, tube, pose):
    path = fmu(ARM)
    times = np.linspace(0.0, 5.0, 501)
    ref = reference(POSES[pose], times)
    cs = cs_trace(path, POSES[pose], times)
    me_time, me = me_trace(path, POSES[pose], times)
    for k, name in enumerate(STATES):
        tube("TwoLinkArm", f"CS {pose}: {name}", times, ref[k], times, cs[k], kind="CS/closed form")
        tube("TwoLinkArm", f"ME {pose}: {name}", times, ref[k], me_time, me[k], kind="ME/closed form")


@pytest.mark.parametrize("changed", [dict(g=0.0), dict(g=3.0, l1=0.4, lc1=0.1),
                                     dict(m2=1.5, lc2=0.2, I2=0.01, l2=0.3)], ids=str)
def test_changed_parameters_match_closed_form(fmu, tube, changed):
    """Parameters set through start values reach every equation (gravity, lengths, masses)."""
    p = dict(P, **changed)
    times = np.linspace(0.0, 2.0, 201)
    x0 = [0.3, 0.5, 0.0, 0.0]
    sol = solve_ivp(closed_form_rhs(lambda t: (0.5, -0.2), p=p), (0, 2.0), x0, t_eval=times,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    with Plant.open(fmu(ARM), {**start_values(x0), **changed, "tau1": 0.5, "tau2": -0.2},
                    tolerance=TOL) as arm:
        cs = np.vstack([arm.get(STATES), arm.sample(times[1:], STATES)]).T
    for k, name in enumerate(STATES):
        tube("TwoLinkArm", f"CS {changed}: {name}", times, sol.y[k], times, cs[k],
             kind="CS/closed form")


def test_time_varying_torques_match_closed_form_cs_and_me(fmu, tube):
    """Torques held over 1 ms steps (ZOH, the value at mid-step) in CS and ME; the reference
    integrates the closed form step by step with the same held values."""
    dt = 1e-3
    times = np.arange(0, 5001) * dt
    x0 = [0.2, 0.4, 0.0, 0.0]
    ref = np.empty((4, times.size))
    ref[:, 0] = x0
    x = np.array(x0)
    for k, tau in enumerate(held_torques(torques, times)):  # piece by piece: the torque jumps
        sol = solve_ivp(closed_form_rhs(lambda t, tau=tau: tau), (times[k], times[k + 1]), x,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        ref[:, k + 1] = x
    path = fmu(ARM)
    cs = cs_trace(path, x0, times, torque=torques)
    me_time, me = me_trace(path, x0, times, torque=torques)
    assert me_time.size == times.size and np.allclose(me_time, times, rtol=0, atol=1e-12)
    ratios = {}
    for k, name in enumerate(STATES):
        for kind, t, y in (("CS", times, cs[k]), ("ME", me_time, me[k])):
            res = tube("TwoLinkArm", f"{kind} torques: {name}", times, ref[k], t, y,
                       kind=f"{kind}/closed form")
            ratios[f"{kind} {name}"] = (res.max_relative_error, res.max_tube_ratio)
    for key, (err, ratio) in ratios.items():
        print(f"TwoLinkArm time-varying torques {key}: max relative error {err:.3g}, "
              f"tube ratio {ratio:.3g}")


def test_energy_is_conserved_without_friction(fmu):
    """Frictionless, unforced, g = 9.81: |E(t) - E(0)| over 10 s, relative to the largest
    kinetic energy of the swing, stays below 1e-6 at tolerance 1e-10."""
    times = np.linspace(0.0, 10.0, 2001)
    q1, q2, w1, w2 = cs_trace(fmu(ARM), [0.3, 0.5, 0.0, 0.0], times)
    e = energy(q1, q2, w1, w2)
    kinetic = e - energy(q1, q2, 0 * w1, 0 * w2)
    drift = np.max(np.abs(e - e[0])) / np.max(kinetic)
    print(f"TwoLinkArm energy drift over 10 s: {drift:.3g} (relative to max kinetic energy)")
    assert drift < 1e-6


STATIC_CASES = [([0.3, 0.5], [0.0, 0.0]), ([-0.7, 1.9], [0.0, 0.0]), ([0.4, -1.2], [2.0, -3.0]),
                ([1.2, 0.0], [-1.5, 0.5])]


@pytest.mark.parametrize("q,force", STATIC_CASES)
def test_holding_torques_are_gravity_minus_jt_f(fmu, q, force):
    """From the plant's own equilibrium (Model Exchange: the torques for which der(w) = 0 at
    rest, solved from its derivatives, which are affine in the torques): G(q) - J^T F."""
    with Plant(fmu(ARM), "ModelExchange") as arm:
        arm.initialize({"q1_0": q[0], "q2_0": q[1]})
        arm.set_values({"F_x": force[0], "F_y": force[1]})
        index = [arm.state_names.index(n) for n in ("shoulder.w", "elbow.w")]

        def accelerations(tau):
            arm.set_values({"tau1": tau[0], "tau2": tau[1]})
            return arm.derivatives()[index]

        a0 = accelerations([0.0, 0.0])
        M = np.column_stack([accelerations(e) - a0 for e in np.eye(2)])
        holding = np.linalg.solve(M, -a0)
    expected = gravity(*q) - jacobian(*q).T @ np.asarray(force)
    np.testing.assert_allclose(holding, expected, rtol=1e-9, atol=1e-12)


ARM_PLANTS = [ARM, "ServoLab.Plants.TwoAxisRobot", "ServoLab.Plants.TwoAxisRobotAveraged",
              "ServoLab.Plants.TwoAxisRobotPWM", "ServoLab.Plants.CompliantTwoAxisRobot"]
FMI2_ERROR = 3
BAD_ARM_PARAMETERS = [("l1", 0.0), ("l2", -0.1), ("m1", -1.0), ("I2", -1e-3), ("lc1", 0.31),
                      ("lc2", -0.01)]
BAD_DRIVE_PARAMETERS = [("m_drive2", -0.1), ("I_drive2", -1e-6), ("Im2", -1e-7), ("r1", 0.5), ("R1", -1.0),
                        ("L2", -1e-6), ("L1", 0.0), ("Im1", 0.0), ("R2", -0.5),
                        ("Kt1", 0.0), ("Kt2", -13.4e-3)]


def rejection(path, values):
    """The error lines of the FMUError that initializing the FMU at `path` with `values` raises:
    fmi2Error (not a crash, not fmi2Fatal) in fmi2EnterInitializationMode."""
    with pytest.raises(FMUError) as info:
        Plant.open(path, values).free()
    error = info.value
    assert error.function == "fmi2EnterInitializationMode"
    assert error.status == FMI2_ERROR, error
    lines = [line for line in error.log if "[ERROR]" in line]
    assert lines, error.log
    return lines


def names_parameter(line, name):
    """`line` names the parameter `name` itself (not a longer name containing it)."""
    return re.search(rf"(?<![\w.]){re.escape(name)}(?!\w)", line) is not None


BAD_CASES = [pytest.param(plant, name, value, id=f"{plant.rsplit('.', 1)[-1]}-{name}={value}")
             for plant in ARM_PLANTS
             for name, value in BAD_ARM_PARAMETERS + (BAD_DRIVE_PARAMETERS if plant != ARM else [])]


@pytest.mark.parametrize("plant,name,value", BAD_CASES)
def test_bad_parameters_are_rejected_at_initialization(fmu, plant, name, value):
    """Every arm plant refuses a bad link parameter (and the robots a bad drive parameter) with
    fmi2Error in fmi2EnterInitializationMode and an error message naming that parameter."""
    lines = rejection(fmu(plant), {name: value})
    assert any(names_parameter(line, name) for line in lines), lines


@pytest.mark.parametrize("plant", ARM_PLANTS, ids=lambda m: m.rsplit(".", 1)[-1])
def test_both_masses_zero_is_rejected(fmu, plant):
    lines = rejection(fmu(plant), {"m1": 0.0, "m2": 0.0})
    assert any("both 0" in line and names_parameter(line, "m1") and names_parameter(line, "m2")
               for line in lines), lines


def test_states_are_the_joint_coordinates_and_the_fmu_is_valid(fmu):
    path = fmu(ARM)
    assert validate_fmu(str(path)) == []
    with Plant(path) as arm:
        assert sorted(arm.state_names) == ["elbow.phi", "elbow.w", "shoulder.phi", "shoulder.w"]
        assert arm.info("q1").unit == "rad" and arm.info("vx").unit == "m/s"
        assert sorted(arm.names("input")) == ["F_x", "F_y", "tau1", "tau2"]

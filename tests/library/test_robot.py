"""Plants.TwoAxisRobot (the arm with a geared DC motor in each joint) and joint control of
the arm FMUs.

Independent references: the energy of the drive-and-arm system written here from the
geometry (links as in test_arm, rotor and drive-2 housing kinetic energies, magnetic energy
of the armatures), the single-joint plant VoltageDrive, the encoder count formula, and the
lecture-note closed form for the computed-torque model.
"""

import math

import numpy as np
import pytest
from test_arm import P, gravity
from test_arm import energy as arm_energy

import servolab
from servolab import Plant, analysis
from servolab.control import PD
from servolab.robot import arm as arm_model
from servolab.robot.control import ComputedTorque
from servolab.robot.trajectory import PointToPoint
from servolab.sensors import QuadratureEncoder

ROBOT = "ServoLab.Plants.TwoAxisRobot"
ARM = "ServoLab.Plants.TwoLinkArm"
DRIVE = dict(R=1.9, L=65e-6, Kt=13.4e-3, Im=5.8e-7, r=66.0)
M_D2, I_D2 = 0.15, 2e-5          # drive 2 housing (PartialTwoAxisRobot defaults)
NAMES = ["q1", "q2", "w1", "w2", "i1", "i2"]


def total_energy(q1, q2, w1, w2, i1, i2, g=P["g"]):
    """Links + rotors (rotor 1 turns at r*w1, rotor 2 at w1 + r*w2 absolute) + drive 2's
    housing at the elbow + the armatures' magnetic energy."""
    r, Im, L, l1 = DRIVE["r"], DRIVE["Im"], DRIVE["L"], P["l1"]
    links = arm_energy(q1, q2, w1, w2, dict(P, g=g))
    rotors = 0.5 * Im * (r * w1) ** 2 + 0.5 * Im * (w1 + r * w2) ** 2
    housing = 0.5 * M_D2 * (l1 * w1) ** 2 + 0.5 * I_D2 * w1 ** 2 + M_D2 * g * l1 * np.sin(q1)
    return links + rotors + housing + 0.5 * L * (i1 ** 2 + i2 ** 2)


@pytest.mark.parametrize("b1,b2", [(0.0, 0.0), (0.02, 0.01)], ids=["undamped", "damped"])
def test_energy_balance_over_a_move(fmu, b1, b2):
    """Electrical energy in (sum of u*i dt) = change of the stored energy + R i^2 losses +
    joint damping losses (sum of (b1 w1^2 + b2 w2^2) dt; the Revolute's viscous torque -b*w acts
    on the joint's relative speed), to 1e-6 relative: checks the reaction torque of drive 2 on
    link 1, the reflected rotor inertias and, damped, that b1, b2 dissipate b*w^2 at the
    joints.  Every integral is Simpson's rule over the same samples."""
    from scipy.integrate import simpson

    def grid(t0, t1):    # 1 us steps while the armature current settles (L/R = 34 us)
        return np.concatenate([t0 + np.arange(0, 500) * 1e-6, np.arange(t0 + 5e-4, t1 + 1e-12, 2e-5)])

    segments = [(grid(0.0, 0.2), (6.0, -3.0)), (grid(0.2, 0.5), (-4.0, 5.0))]
    e_in = losses = damping = 0.0
    traces = []
    with Plant.open(fmu(ROBOT), {"q1_0": 0.2, "q2_0": 0.6, "b1": b1, "b2": b2},
                    tolerance=1e-10) as robot:
        for times, voltages in segments:
            robot.set_values(dict(zip(["u1", "u2"], voltages)))
            y = np.vstack([robot.get(NAMES), robot.sample(times[1:], NAMES)]).T
            e_in += simpson(voltages[0] * y[4] + voltages[1] * y[5], x=times)
            losses += simpson(DRIVE["R"] * (y[4] ** 2 + y[5] ** 2), x=times)
            damping += simpson(b1 * y[2] ** 2 + b2 * y[3] ** 2, x=times)
            traces.append(y)
    q1, q2, w1, w2, i1, i2 = np.hstack(traces)
    assert np.max(np.abs(w2)) > 1.0 and np.max(np.abs(i1)) > 1.0      # a real move
    if b1 or b2:    # the damping term weighs far more than the tolerance in the balance
        assert damping > 1e-2 * e_in
    stored = total_energy(q1, q2, w1, w2, i1, i2)
    balance = e_in - losses - damping - (stored[-1] - stored[0])
    print(f"TwoAxisRobot energy (b1={b1}, b2={b2}): in {e_in:.6g} J, R losses {losses:.6g} J, "
          f"damping losses {damping:.6g} J, stored {stored[-1] - stored[0]:.6g} J, "
          f"residual {balance:.3g} J ({abs(balance) / e_in:.3g} of the input)")
    assert abs(balance) <= 1e-6 * e_in


# a drive's parameters: the defaults, and all five changed (the plant's R1 ... r2 reach the drive)
DRIVE_CASES = [dict(DRIVE), dict(R=3.1, L=1.2e-4, Kt=0.021, Im=9e-7, r=40.0)]


def locked_load_inertia(joint, q2):
    """The load inertia of `joint` with the other joint locked at elbow angle q2 (the notes' H11
    of eq. 7.1.12-a as corrected in ch. 7.2, or H22): for joint 1 also what link 1 carries for
    drive 2, its housing (point mass m_drive2 at the elbow, l1 from the shoulder, and its own
    I_drive2) and rotor 2 (Im2, turning with link 1 while its joint does not move); drive 2's
    housing stands still while joint 1 is locked."""
    m1, m2, l1, lc1, lc2, I1, I2 = (P[k] for k in ("m1", "m2", "l1", "lc1", "lc2", "I1", "I2"))
    if joint == 2:
        return m2 * lc2 ** 2 + I2
    H11 = m1 * lc1 ** 2 + I1 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * math.cos(q2)) + I2
    return H11 + M_D2 * l1 ** 2 + I_D2 + DRIVE["Im"]


@pytest.mark.parametrize("joint", [1, 2])
@pytest.mark.parametrize("drive", DRIVE_CASES, ids=["default", "changed"])
def test_one_joint_with_the_other_locked_matches_voltage_drive(fmu, tube, joint, drive):
    """g = 0, the other joint locked by a very stiff damper: the driven joint is a geared motor
    driving the arm's inertia about its axis (:func:`locked_load_inertia`), the single-joint
    VoltageDrive with that load inertia, the same drive parameters and no bearing damping."""
    q0, other = {"q1_0": 0.3, "q2_0": 0.7}, 3 - joint
    inertia = locked_load_inertia(joint, q0["q2_0"])
    times = np.arange(0, 501) * 1e-3
    names = [f"q{joint}", f"w{joint}", f"i{joint}"]
    start = {"g": 0.0, **q0, f"b{other}": 1e5, f"u{joint}": 12.0,
             **{f"{k}{joint}": v for k, v in drive.items()}}
    with Plant.open(fmu(ROBOT), start, tolerance=1e-8) as robot:
        locked = np.vstack([robot.get(names), robot.sample(times[1:], names)])
        moved = abs(robot.get([f"q{other}"])[0] - q0[f"q{other}_0"])
    assert moved < 1e-5                                   # locked: moved by < 1e-5 rad
    with Plant.open(fmu("ServoLab.Plants.VoltageDrive"), {"Il": inertia, "b": 0.0, "u": 12.0, **drive},
                    tolerance=1e-8) as single_joint:
        single = np.vstack([single_joint.get(["phi_l", "w_l", "i"]),
                            single_joint.sample(times[1:], ["phi_l", "w_l", "i"])])
    single[:, 0] += q0[f"q{joint}_0"]                   # VoltageDrive starts at phi_l = 0
    for k, name in enumerate(names):
        res = tube("TwoAxisRobot", f"joint {other} locked: {name}", times, single[:, k], times,
                   locked[:, k], kind="locked/VoltageDrive")
        print(f"joint {other} locked, load inertia {inertia:.6g} kg.m2: {name} max relative error "
              f"{res.max_relative_error:.3g}, tube ratio {res.max_tube_ratio:.3g}, other joint moved "
              f"{moved:.2g} rad")


@pytest.mark.parametrize("plant", ["ServoLab.Plants.TwoAxisRobot", "ServoLab.Plants.TwoAxisRobotAveraged",
                                   "ServoLab.Plants.TwoAxisRobotPWM",
                                   "ServoLab.Plants.CompliantTwoAxisRobot"])
def test_every_drive_parameter_reaches_its_drive(fmu, plant):
    """Each of R, L, Kt, Im, r of each joint, 50 % up, changes that joint's current after 5 ms
    of a voltage or duty step (a parameter that does not reach its drive leaves it
    bit-identical)."""
    commands = ({"duty1": 0.5, "duty2": -0.4} if "Averaged" in plant or "PWM" in plant
                else {"u1": 6.0, "u2": -5.0})

    def currents(changes):
        with Plant.open(fmu(plant), {**commands, **changes}) as robot:
            robot.step_to(5e-3)
            return robot.get(["i1", "i2"])

    default = currents({})
    for joint in (1, 2):
        for name, value in DRIVE.items():
            changed = currents({f"{name}{joint}": 1.5 * value})
            assert changed[joint - 1] != default[joint - 1], f"{plant}: {name}{joint} has no effect"


def test_encoders_on_the_motor_shafts_count_their_joint(fmu):
    """phi_m = r*q of each joint (relative to its housing; drive 2's housing turns with link 1)
    and the quadrature counts are floor(phi_m*4*cpr/2pi)."""
    cpr = 500

    class Voltages:
        sample_period = 1e-3

        def __call__(self, t, y):
            return {"u1": 8.0 * math.sin(20 * t), "u2": -6.0 * math.cos(15 * t)}

    res = servolab.cosimulate(fmu(ROBOT), Voltages(), stop_time=0.3,
                              start_values={"q1_0": -0.5, "q2_0": 1.0},
                              sensors=[QuadratureEncoder("phi_m1", cpr, "enc1"),
                                       QuadratureEncoder("phi_m2", cpr, "enc2")])
    s = res.samples
    np.testing.assert_allclose(s["phi_m1"], DRIVE["r"] * s["q1"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s["phi_m2"], DRIVE["r"] * s["q2"], rtol=1e-12, atol=1e-12)
    for k in ("1", "2"):
        expected = np.floor(s[f"phi_m{k}"] * 4 * cpr / (2 * math.pi))
        np.testing.assert_array_equal(s[f"enc{k}.count"], expected)
    assert np.ptp(s["enc2.count"]) > 100


def test_computed_torque_with_the_exact_model_tracks_a_quintic_move(fmu):
    model = arm_model.ArmParameters(**P)
    move = PointToPoint([0.0, 0.3], [1.2, -0.6], duration=0.8, profile="quintic")
    ctrl = ComputedTorque(kp=900.0, kd=60.0, sample_period=1e-3, reference=move, model=model)
    res = servolab.cosimulate(fmu(ARM), ctrl, stop_time=1.0, start_values={"q2_0": 0.3})
    s = res.samples
    ref = move(s["time"]).position
    error = max(np.max(np.abs(s["q1"] - ref[0])), np.max(np.abs(s["q2"] - ref[1])))
    print(f"computed torque, exact model, 1 kHz: max tracking error {error:.3g} rad")
    assert error < 1e-3


def test_predicted_joint_loop_matches_cosimulated_small_step(fmu):
    """Joint 1 under a PD at 1 kHz with a half-period delay, link 2 hanging (a stable
    pendulum, lightly damped) and the gravity torques held: the linearized, sampled, delayed
    loop predicts the co-simulated 0.01 rad step to 1 % of the step."""
    q0 = [-1.2, -math.pi / 2 + 1.2]          # link 2 hangs straight down
    holding = gravity(*q0)                      # the notes' G(q): the torques that hold the pose
    start = {"q1_0": q0[0], "q2_0": q0[1], "b2": 0.05, "tau1": holding[0], "tau2": holding[1]}
    plant = analysis.linearize(fmu(ARM), ["tau1"], ["q1"], start_values=start)
    Ts, delay, step = 1e-3, 0.5e-3, 0.01

    class HeldGravity:
        """PD on joint 1 around the holding torques; joint 2 keeps its holding torque."""
        sample_period = Ts

        def __init__(self):
            self.pd = PD(12.0, 0.5, Ts, setpoint=q0[0] + step, measurement="q1", command="tau1",
                         derivative_filter=2e-3)

        def reset(self):
            self.pd.reset()

        def __call__(self, t, y):
            return {"tau1": holding[0] + self.pd(t, y)["tau1"], "tau2": holding[1]}

    controller = HeldGravity()
    prediction = analysis.predict_loop(plant, controller.pd, Ts, delay=delay)
    assert prediction.stable
    n = 400
    t, y, _ = analysis.predict_step(prediction, n, step, initial=q0[0])
    res = servolab.cosimulate(fmu(ARM), controller, stop_time=(n - 1) * Ts, start_values=start,
                              delay=delay)
    worst = np.max(np.abs(res.samples["q1"] - y)) / step
    print(f"arm joint-1 loop: predicted vs co-simulated, worst {worst * 100:.3g} % of the step")
    assert worst < 0.01


@pytest.mark.parametrize("plant", ["ServoLab.Plants.TwoAxisRobotAveraged", "ServoLab.Plants.TwoAxisRobotPWM"])
def test_bridge_robots_start_anywhere_and_follow_their_duties(fmu, plant):
    """Both bridge variants start at the pose q*_0 and turn each joint the way its duty
    drives it (the switched one against the averaged one: sweeps and experiments)."""
    with Plant.open(fmu(plant), {"q1_0": 0.4, "q2_0": -0.3, "duty1": 0.5, "duty2": -0.4}) as robot:
        assert robot.get(["q1", "q2"]).tolist() == [0.4, -0.3]
        robot.step_to(0.02)
        state = robot.get(["q1", "q2", "w1", "w2"])
    assert state[2] > 0 and state[3] < 0

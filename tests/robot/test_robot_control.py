"""Arm controllers in closed loop with the sympy-derived reference arm (tests/robot/conftest.py),
sampled with a zero-order hold (``sampled_loop``), and their configuration."""

import math

import numpy as np
import pytest
from conftest import params_dict, sampled_loop

from servolab import ConfigurationError
from servolab import robot as rb
from servolab.control import PID

ARM = rb.ArmParameters()
MOVE = rb.PointToPoint([-1.2, 0.4], [0.6, 1.5], duration=1.0, t0=0.1)
START = [-1.2, 0.4, 0.0, 0.0]


def tracking_error(t, x, reference):
    return np.abs(x[:, :2] - reference(t).position.T)


def test_computed_torque_with_the_exact_model_tracks_a_quintic_move(reference_arm):
    """ω = 30 rad/s, ζ = 1, 1 kHz ZOH: max error over the move 2.2e-4 rad (< 1e-3); a 30 %
    heavier link 2 in the model raises it above 1e-2 (the test can fail)."""
    p = params_dict(ARM)
    ct = rb.ComputedTorque(900.0, 60.0, 1e-3, MOVE, model=ARM)
    t, x, tau = sampled_loop(reference_arm, p, ct, START, 1.3)
    error = tracking_error(t, x, MOVE)
    assert np.max(error) < 1e-3
    assert np.max(np.abs(tau)) > 1.0                    # it did work against gravity
    wrong = rb.ComputedTorque(900.0, 60.0, 1e-3, MOVE, model=rb.ArmParameters(m2=0.78))
    t, x, _ = sampled_loop(reference_arm, p, wrong, START, 1.3)
    assert np.max(tracking_error(t, x, MOVE)) > 1e-2


def test_pd_with_gravity_compensation_converges_to_the_setpoint(reference_arm):
    """Kp = (30, 10) N·m/rad, Kd = (3, 0.6) N·m·s/rad, 500 Hz: error < 1e-6 rad after 2 s;
    without the gravity term (model g = 0) the error stays near Kp⁻¹ G (> 1e-2 rad)."""
    p, setpoint = params_dict(ARM), np.array([0.5, 1.0])
    pd = rb.PDGravity([30.0, 10.0], [3.0, 0.6], 2e-3, setpoint, model=ARM)
    t, x, _ = sampled_loop(reference_arm, p, pd, START, 2.0)
    assert np.max(np.abs(x[-1, :2] - setpoint)) < 1e-6
    assert np.max(np.abs(x[-1, 2:])) < 1e-5
    no_gravity = rb.PDGravity([30.0, 10.0], [3.0, 0.6], 2e-3, setpoint,
                              model=rb.ArmParameters(g=0.0))
    t, x, _ = sampled_loop(reference_arm, p, no_gravity, START, 2.0)
    assert np.max(np.abs(x[-1, :2] - setpoint)) > 1e-2


def test_independent_joint_pid_removes_the_gravity_error_by_integral_action(reference_arm):
    """One PID per joint, 500 Hz: after a quintic move the error is < 1e-4 rad at 3 s with
    integral action and of the order Kp⁻¹ G (> 3e-2 rad) without."""
    p = params_dict(ARM)
    pid = rb.IndependentJointPID([40.0, 6.0], [200.0, 30.0], [4.0, 0.6], 2e-3, MOVE)
    t, x, _ = sampled_loop(reference_arm, p, pid, START, 3.0)
    assert np.max(tracking_error(t, x, MOVE)[-1]) < 1e-4
    pd_only = rb.IndependentJointPID([40.0, 6.0], 0.0, [4.0, 0.6], 2e-3, MOVE)
    t, x, _ = sampled_loop(reference_arm, p, pd_only, START, 3.0)
    assert np.min(tracking_error(t, x, MOVE)[-1]) > 3e-2


def test_independent_joint_pid_is_one_servolab_pid_per_joint():
    ctrl = rb.IndependentJointPID([2.0, 3.0], [1.0, 0.5], [0.1, 0.2], 1e-3, MOVE, u_max=5.0,
                                  derivative_filter=2e-3)
    twins = [PID(2.0, 1.0, 0.1, 1e-3, u_min=-5, u_max=5, derivative_filter=2e-3),
             PID(3.0, 0.5, 0.2, 1e-3, u_min=-5, u_max=5, derivative_filter=2e-3)]
    rng = np.random.default_rng(1)
    for k in range(50):
        t, q = k * 1e-3, rng.normal(size=2)
        out = ctrl(t, {"q1": q[0], "q2": q[1]})
        for j, twin in enumerate(twins):
            assert out[f"tau{j + 1}"] == twin.update(MOVE(t).position[j], q[j])
    assert all(isinstance(p, PID) for p in ctrl.pids)
    with pytest.raises(ConfigurationError, match="joint PID"):
        rb.IndependentJointPID(1.0, 0.0, 0.0, 1e-3, MOVE, derivative_filter=-1.0)


@pytest.mark.parametrize("scale", [1.0, 0.5])
def test_compliance_control_gives_the_endpoint_stiffness(reference_arm, scale):
    """K_q = Jᵀ K_p J about a tip target, tip force F held on the reference arm until rest
    (500 Hz, 1.5 s): Δp = K_p⁻¹ F up to the linearization error, which is second order in
    Δq: |Δp - K_p⁻¹F| ≤ |Δq|·|K_p⁻¹F| (measured 0.31 % at |F| = 0.58 N with |Δq| =
    4.2e-3 rad, 0.15 % at half the force: it halves with F)."""
    p = params_dict(ARM)
    Kp = np.array([[400.0, 100.0], [100.0, 800.0]])
    target = np.array([0.3, 0.25])
    F = scale * np.array([0.5, -0.3])
    q_d = rb.inverse_kinematics(ARM, target)
    ctrl = rb.ComplianceControl(Kp, 2e-3, target, model=ARM, damping=60.0)
    t, x, _ = sampled_loop(reference_arm, p, ctrl, [*q_d, 0.0, 0.0], 1.5, F=F)
    assert np.max(np.abs(x[-1, 2:])) < 1e-4                      # at rest
    dp = reference_arm.tip(p, x[-1, :2]) - target
    expected = np.linalg.solve(Kp, F)
    dq = np.linalg.norm(x[-1, :2] - q_d)
    relative = np.linalg.norm(dp - expected) / np.linalg.norm(expected)
    assert relative < dq
    assert relative == pytest.approx(0.0031 * scale, rel=0.15)    # linear in F: second order
    np.testing.assert_allclose(ctrl.last_reference.position, q_d)


def test_joint_stiffness_is_JT_Kp_J():
    q = np.array([0.4, 1.1])
    J = rb.jacobian(ARM, q)
    Kp = np.array([[300.0, 50.0], [50.0, 900.0]])
    np.testing.assert_allclose(rb.joint_stiffness(ARM, q, Kp), J.T @ Kp @ J, rtol=1e-15)
    # ch. 9.2 eq 12: J K_q⁻¹ Jᵀ is the compliance K_p⁻¹
    np.testing.assert_allclose(J @ np.linalg.solve(rb.joint_stiffness(ARM, q, Kp), J.T),
                               np.linalg.inv(Kp), rtol=1e-12)
    with pytest.raises(ConfigurationError, match="stiffness"):
        rb.ComplianceControl([[1.0, 2.0], [0.0, 1.0]], 1e-3, (0.3, 0.2))
    with pytest.raises(ConfigurationError, match="stiffness"):
        rb.ComplianceControl([-1.0, 1.0], 1e-3, (0.3, 0.2))


def test_encoder_feedback_scales_motor_angles_to_joint_angles():
    fb = rb.encoder_feedback(("e1", "e2"), gear_ratio=(66.0, 50.0), q0=(-1.0, 0.5))
    q, qd = fb.read(0.0, {"e1.angle": 66.0 * 0.25, "e2.angle": -50.0 * 0.5,
                          "e1.velocity": 66.0 * 2.0, "e2.velocity": 50.0})
    np.testing.assert_allclose(q, [-0.75, 0.0], rtol=1e-15)
    np.testing.assert_allclose(qd, [2.0, 1.0], rtol=1e-15)
    diff = rb.encoder_feedback(gear_ratio=10.0, velocity=False)
    assert np.all(diff.read(0.0, {"enc1.angle": 0.0, "enc2.angle": 0.0})[1] == 0)
    _, qd = diff.read(0.01, {"enc1.angle": 1.0, "enc2.angle": -2.0})
    np.testing.assert_allclose(qd, [10.0, -20.0], rtol=1e-12)


def test_torque_to_voltage_is_the_static_motor_model():
    """u = R τ/(r Kt) + Kt r w with the VoltageDrive numbers (R 1.9 Ω, Kt 13.4e-3 N·m/A,
    r 66): τ = 0.5 N·m at w = 1 rad/s is 1.9·0.5/0.8844 + 0.8844 = 1.95866 V."""
    ctrl = rb.PDGravity(0.0, 0.0, 1e-3, [0.0, 0.0], model=rb.ArmParameters(g=0.0))
    ctrl.torque = lambda t, q, qd, ref: np.array([0.5, -20.0])
    adapter = rb.TorqueToVoltage(ctrl, u_max=(12.0, 12.0))
    u = adapter(0.0, {"q1": 0.0, "q2": 0.0, "w1": 1.0, "w2": 0.0})
    assert u["u1"] == pytest.approx(1.9 * 0.5 / (66 * 13.4e-3) + 13.4e-3 * 66 * 1.0, rel=1e-14)
    assert u["u2"] == -12.0                                                # clipped
    assert adapter.sample_period == 1e-3
    with pytest.raises(ConfigurationError) as info:
        rb.DriveParameters(Kt=0.0)
    assert info.value.name == "Kt"


def test_controllers_follow_the_master_protocol_and_reject_bad_arguments():
    ctrl = rb.ComputedTorque(100.0, 20.0, 1e-3, MOVE, commands=("t1", "t2"), tau_max=2.0)
    out = ctrl(0.5, {"q1": 3.0, "q2": -3.0, "w1": 0.0, "w2": 0.0})
    assert set(out) == {"t1", "t2"} and all(abs(v) <= 2.0 for v in out.values())
    assert ctrl.last_torque is not None
    ctrl.reset()
    assert ctrl.last_torque is None
    for kwargs, name in [({"sample_period": 0.0}, "sample_period"),
                         ({"commands": ("tau1",)}, "commands"),
                         ({"tau_max": -1.0}, "tau_max"), ({"kp": [1.0, 2.0, 3.0]}, "kp")]:
        args = {"kp": 1.0, "kd": 1.0, "sample_period": 1e-3, "reference": (0.0, 0.0), **kwargs}
        with pytest.raises(ConfigurationError) as info:
            rb.PDGravity(**args)
        assert info.value.name == name
    with pytest.raises(ConfigurationError, match="elbow"):
        rb.ComplianceControl(100.0, 1e-3, (0.3, 0.2), elbow=2)
    assert math.isinf(rb.PDGravity(1.0, 1.0, 1e-3, (0, 0)).tau_max[0])

"""servolab.robot.arm against the sympy-derived Lagrangian arm (tests/robot/conftest.py),
finite differences, virtual work and energy conservation."""

import dataclasses
import math

import numpy as np
import pytest
from conftest import params_dict
from scipy.integrate import solve_ivp

from servolab import ConfigurationError
from servolab import robot as rb

RTOL = 1e-12


def random_arms(rng, n):
    """The default arm and n - 1 arms with random parameters in sensible ranges."""
    arms = [rb.ArmParameters()]
    for _ in range(n - 1):
        l1, l2 = rng.uniform(0.1, 1.0, 2)
        arms.append(rb.ArmParameters(l1=l1, l2=l2, lc1=rng.uniform(0, l1), lc2=rng.uniform(0, l2),
                                     m1=rng.uniform(0.1, 5), m2=rng.uniform(0.1, 5),
                                     I1=rng.uniform(0, 0.1), I2=rng.uniform(0, 0.1),
                                     g=rng.uniform(0, 10)))
    return arms


def states(rng, n=20):
    return rng.uniform(-math.pi, math.pi, (n, 2)), rng.uniform(-5, 5, (n, 2))


def close(actual, expected):
    scale = np.max(np.abs(expected)) + 1e-300
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


@pytest.fixture
def rng():
    return np.random.default_rng(20240608)


def test_default_parameters_are_the_documented_desktop_arm():
    arm = rb.ArmParameters()
    assert (arm.l1, arm.l2, arm.lc1, arm.lc2, arm.m1, arm.m2, arm.g) == (
        0.3, 0.25, 0.15, 0.125, 1.0, 0.6, 9.81)
    assert arm.I1 == pytest.approx(1.0 * 0.3 ** 2 / 12, rel=1e-15)
    assert arm.I2 == pytest.approx(0.6 * 0.25 ** 2 / 12, rel=1e-15)
    assert rb.ArmParameters(m1=2.0).I1 == pytest.approx(2.0 * 0.09 / 12, rel=1e-15)


def test_H_C_G_equal_the_lagrangian_derivation(reference_arm, rng):
    """H(q), Christoffel C(q, q̇), C q̇ and G(q) vs sympy, rel 1e-12, 5 arms × 20 states."""
    for arm in random_arms(rng, 5):
        p = params_dict(arm)
        for q, qd in zip(*states(rng)):
            close(rb.inertia_matrix(arm, q), reference_arm.H(p, q))
            close(rb.coriolis_matrix(arm, q, qd), reference_arm.C(p, q, qd))
            close(rb.coriolis_vector(arm, q, qd), reference_arm.c(p, q, qd))
            close(rb.gravity(arm, q), reference_arm.G(p, q))


def test_the_misprinted_H11_would_fail_the_comparison(reference_arm):
    """The reference separates the correct H11 from eq 7.1.12-a's first printing (lc1² in
    the m2 term): the comparison above can fail."""
    arm, q = rb.ArmParameters(), np.array([0.3, 0.8])
    a = arm
    misprint = (a.m1 * a.lc1 ** 2 + a.I1 + a.m2 * (a.lc1 ** 2 + a.lc2 ** 2 + 2 * a.lc1 * a.lc2
                                                   * math.cos(q[1])) + a.I2)
    h11 = reference_arm.H(params_dict(arm), q)[0, 0]
    assert abs(misprint - h11) > 1e-3 * h11
    assert rb.inertia_matrix(arm, q)[0, 0] == pytest.approx(h11, rel=RTOL)


def test_Hdot_minus_2C_is_skew_symmetric(rng):
    arm = rb.ArmParameters()
    for q, qd in zip(*states(rng)):
        eps = 1e-6
        Hdot = (rb.inertia_matrix(arm, q + eps * qd) - rb.inertia_matrix(arm, q - eps * qd)) / (2 * eps)
        N = Hdot - 2 * rb.coriolis_matrix(arm, q, qd)
        assert np.max(np.abs(N + N.T)) < 1e-8 * (1 + np.max(np.abs(N)))


def test_inverse_and_forward_dynamics_with_tip_force(reference_arm, rng):
    """τ = H q̈ + C q̇ + G - Jᵀ F against the reference's Lagrange equations with the generalized
    force of F; forward dynamics inverts it."""
    for arm in random_arms(rng, 4):
        p = params_dict(arm)
        for q, qd in zip(*states(rng, 10)):
            qdd, F = rng.uniform(-10, 10, 2), rng.uniform(-20, 20, 2)
            tau = rb.inverse_dynamics(arm, q, qd, qdd, F)
            close(reference_arm.qdd(p, q, qd, tau, F), qdd)
            close(rb.forward_dynamics(arm, q, qd, tau, F), qdd)


def test_functions_are_vectorised_over_time(rng):
    arm = rb.ArmParameters()
    q, qd = (a.T for a in states(rng, 7))
    qdd, F = rng.normal(size=(2, 7)), rng.normal(size=(2, 7))
    tau = rb.inverse_dynamics(arm, q, qd, qdd, F)
    assert tau.shape == (2, 7) and rb.inertia_matrix(arm, q).shape == (2, 2, 7)
    assert rb.kinetic_energy(arm, q, qd).shape == (7,)
    for k in range(7):
        np.testing.assert_array_equal(tau[:, k], rb.inverse_dynamics(arm, q[:, k], qd[:, k],
                                                                     qdd[:, k], F[:, k]))
        assert np.allclose(rb.forward_kinematics(arm, q)[1][:, k], rb.tip_position(arm, q[:, k]))


def test_forward_kinematics_is_the_geometry(reference_arm, rng):
    for arm in random_arms(rng, 3):
        for q in states(rng, 10)[0]:
            close(rb.tip_position(arm, q), reference_arm.tip(params_dict(arm), q))
            elbow, _ = rb.forward_kinematics(arm, q)
            close(elbow, arm.l1 * np.array([math.cos(q[0]), math.sin(q[0])]))


def test_jacobian_equals_central_differences_of_forward_kinematics(rng):
    """J vs central differences (step 1e-6: truncation ~1e-13, rounding ~1e-10): 1e-8 abs."""
    for arm in random_arms(rng, 3):
        for q, qd in zip(*states(rng, 10)):
            h = 1e-6
            numeric = np.column_stack([(rb.tip_position(arm, q + h * e) - rb.tip_position(arm, q - h * e))
                                       / (2 * h) for e in np.eye(2)])
            assert np.max(np.abs(rb.jacobian(arm, q) - numeric)) < 1e-8
            np.testing.assert_allclose(rb.tip_velocity(arm, q, qd), numeric @ qd, atol=1e-7)
            Jdot = (rb.jacobian(arm, q + h * qd) - rb.jacobian(arm, q - h * qd)) / (2 * h)
            assert np.max(np.abs(rb.jacobian_derivative(arm, q, qd) - Jdot)) < 1e-7


def test_inverse_kinematics_round_trip_on_both_branches(rng):
    arm = rb.ArmParameters()
    q = rng.uniform(-math.pi, math.pi, (2, 200))
    tip = rb.tip_position(arm, q)
    for elbow in rb.ELBOW_BRANCHES:
        qi = rb.inverse_kinematics(arm, tip, elbow)
        assert np.max(np.abs(rb.tip_position(arm, qi) - tip)) < 1e-14
        assert np.all(elbow * qi[1] >= 0)
    # the branch of q itself gives back q (mod 2π)
    same = rb.inverse_kinematics(arm, tip, 1) * (q[1] >= 0) + rb.inverse_kinematics(arm, tip, -1) * (q[1] < 0)
    assert np.max(np.abs(np.angle(np.exp(1j * (same - q))))) < 1e-7


def test_inverse_kinematics_on_the_workspace_boundary_and_outside():
    arm = rb.ArmParameters()
    np.testing.assert_allclose(rb.inverse_kinematics(arm, [0.55, 0.0]), [0.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(rb.inverse_kinematics(arm, [0.0, 0.05]), [math.pi / 2, math.pi],
                               atol=1e-7)
    for point in ([0.56, 0.0], [0.0, 0.04], [[0.1, 0.6], [0.2, 0.0]]):
        with pytest.raises(ConfigurationError, match="outside the workspace") as info:
            rb.inverse_kinematics(arm, point)
        assert info.value.name == "p"
    with pytest.raises(ConfigurationError, match="elbow"):
        rb.inverse_kinematics(arm, [0.3, 0.1], elbow=0)


def test_statics_by_virtual_work(reference_arm, rng):
    """Jᵀ F does the work of F: τ·δq = F·δp for a virtual displacement δp = FK(q ± δq)
    (central difference, 1e-9 relative); the holding torque G - Jᵀ F is an equilibrium of
    the reference arm."""
    for arm in random_arms(rng, 3):
        p = params_dict(arm)
        for q in states(rng, 10)[0]:
            F, dq = rng.uniform(-10, 10, 2), rng.normal(size=2)
            eps = 1e-5
            dp = (rb.tip_position(arm, q + eps * dq) - rb.tip_position(arm, q - eps * dq)) / 2
            tau = rb.endpoint_torque(arm, q, F)
            assert tau @ (eps * dq) == pytest.approx(F @ dp, rel=1e-9, abs=1e-15)
            qdd = reference_arm.qdd(p, q, (0, 0), rb.holding_torque(arm, q, F), F)
            assert np.max(np.abs(qdd)) < 1e-9 * (1 + np.max(np.abs(reference_arm.G(p, q))))


def test_energies(reference_arm, rng):
    for arm in random_arms(rng, 3):
        p = params_dict(arm)
        for q, qd in zip(*states(rng, 10)):
            total = rb.kinetic_energy(arm, q, qd) + rb.potential_energy(arm, q)
            assert total == pytest.approx(reference_arm.energy(p, q, qd), rel=1e-12, abs=1e-12)
        # the potential's gradient is G
        h = 1e-6
        grad = [(rb.potential_energy(arm, q + h * e) - rb.potential_energy(arm, q - h * e)) / (2 * h)
                for e in np.eye(2)]
        np.testing.assert_allclose(grad, rb.gravity(arm, q), atol=1e-7)


ENERGY_POSES = [((-math.pi / 2 + 1.0, 0.0), (0.0, 0.0)), ((0.3, 2.9), (1.0, -2.0)),
                ((2.0, -3.0), (-3.0, 4.0))]


@pytest.mark.parametrize("q0,w0", ENERGY_POSES)
def test_forward_dynamics_conserves_energy(reference_arm, q0, w0):
    """Frictionless unforced arm, solve_ivp (DOP853, rtol 1e-12, atol 1e-14) over 5 s: total
    energy (of the reference) drifts < 1e-9 of E0 - V_min (V_min: hanging straight down)."""
    arm = rb.ArmParameters()
    p = params_dict(arm)

    def f(t, x):
        return np.concatenate([x[2:], rb.forward_dynamics(arm, x[:2], x[2:], (0.0, 0.0))])

    sol = solve_ivp(f, (0, 5), [*q0, *w0], method="DOP853", rtol=1e-12, atol=1e-14,
                    dense_output=True)
    assert sol.success
    energy = np.array([reference_arm.energy(p, x[:2], x[2:]) for x in sol.sol(np.linspace(0, 5, 501)).T])
    v_min = -arm.g * (arm.m1 * arm.lc1 + arm.m2 * (arm.l1 + arm.lc2))
    drift = np.max(np.abs(energy - energy[0])) / (energy[0] - v_min)
    assert drift < 1e-9
    assert np.ptp(sol.y[0]) > 0.5          # it did swing


BAD = [("l1", 0.0), ("l2", -0.25), ("lc1", -0.01), ("lc1", 0.31), ("lc2", 0.26), ("m1", -1.0),
       ("m2", -0.1), ("I1", -1e-4), ("I2", -1e-9), ("g", math.inf), ("l1", math.nan),
       ("m2", "heavy")]


@pytest.mark.parametrize("name,value", BAD)
def test_bad_parameters_are_rejected_naming_the_parameter(name, value):
    with pytest.raises(ConfigurationError, match=name) as info:
        rb.ArmParameters(**{name: value})
    assert info.value.name == name


def test_massless_arm_is_rejected_and_a_singular_one_cannot_be_accelerated():
    with pytest.raises(ConfigurationError, match="m1 and m2") as info:
        rb.ArmParameters(m1=0.0, m2=0.0)
    assert info.value.name == "m1"
    point_mass_tip = rb.ArmParameters(m2=0.0, I2=0.0)     # H22 = 0
    with pytest.raises(ConfigurationError, match="singular"):
        rb.forward_dynamics(point_mass_tip, [0.1, 0.2], [0, 0], [0, 0])
    arm = rb.ArmParameters()
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.l1 = 1.0
    with pytest.raises(ConfigurationError, match="2 rows"):
        rb.inertia_matrix(arm, [0.1, 0.2, 0.3])

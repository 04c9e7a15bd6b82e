"""The float fast paths of the arm controllers (issue 8, Performance) give the numbers of the
numpy formulas.

The scalar dynamics are checked against closed forms of eq 7.1.11-7.1.13 written out here
(H11 from the Lagrangian derivation 7.2), independently of ``servolab.robot.arm``; the
controllers' float path against the same controller forced onto its array path (the
documented ``torque`` methods, built from ``inertia_matrix``, ``coriolis_vector`` and
``gravity``), and the trajectories' float sampler against their array path.
"""

import math

import numpy as np
import pytest

from servolab import robot as rb
from servolab.robot import arm as arm_module

RTOL = 1e-13


def closed_form(p, q1, q2, w1, w2, a1, a2):
    """H(q) a + C(q, q̇) q̇ and G(q) of the seed equations, term by term."""
    c2, s2 = math.cos(q2), math.sin(q2)
    H11 = p.m1 * p.lc1 ** 2 + p.I1 + p.m2 * (p.l1 ** 2 + p.lc2 ** 2 + 2 * p.l1 * p.lc2 * c2) + p.I2
    H12 = p.m2 * (p.lc2 ** 2 + p.l1 * p.lc2 * c2) + p.I2
    H22 = p.m2 * p.lc2 ** 2 + p.I2
    h = p.m2 * p.l1 * p.lc2 * s2
    C = (-h * w2 ** 2 - 2 * h * w1 * w2, h * w1 ** 2)
    G1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * math.cos(q1) + p.m2 * p.lc2 * p.g * math.cos(q1 + q2)
    G2 = p.m2 * p.lc2 * p.g * math.cos(q1 + q2)
    Ha = (H11 * a1 + H12 * a2, H12 * a1 + H22 * a2)
    return Ha, C, (G1, G2)


def random_arms(rng, n):
    yield rb.ArmParameters()
    for _ in range(n - 1):
        l1, l2 = rng.uniform(0.1, 1.0, 2)
        yield rb.ArmParameters(l1=l1, l2=l2, lc1=rng.uniform(0, l1), lc2=rng.uniform(0, l2),
                               m1=rng.uniform(0.1, 3.0), m2=rng.uniform(0.1, 3.0),
                               g=rng.choice([0.0, 9.81]))


def random_states(rng, n):
    for _ in range(n):
        yield (*rng.uniform(-math.pi, math.pi, 2).tolist(), *rng.uniform(-5.0, 5.0, 2).tolist(),
               *rng.uniform(-50.0, 50.0, 2).tolist())


def assert_close(actual, expected, scale):
    """Relative agreement, with sums that cancel judged against the size of their terms."""
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


def test_scalar_dynamics_match_the_closed_form_of_eq_7_1_11():
    rng = np.random.default_rng(8)
    for arm in random_arms(rng, 10):
        k = arm_module._dynamics_constants(arm)
        gravity_only = rb.PDGravity(0.0, 0.0, 1e-3, (0.0, 0.0), model=arm)._torque_floats
        for q1, q2, w1, w2, a1, a2 in random_states(rng, 50):
            Ha, C, G = closed_form(arm, q1, q2, w1, w2, a1, a2)
            scale = max(map(abs, (*Ha, *C, *G)))
            assert_close(gravity_only(0.0, q1, q2, w1, w2, (0.0,) * 6), G, max(map(abs, G)))
            tau = arm_module._inverse_dynamics_floats(k, q1, q2, w1, w2, a1, a2)
            assert_close(tau, np.add(np.add(Ha, C), G), scale)
            # and the numpy formulas the controllers' array path uses
            q, qd = np.array([q1, q2]), np.array([w1, w2])
            numpy_tau = (rb.inertia_matrix(arm, q) @ [a1, a2] + rb.coriolis_vector(arm, q, qd)
                         + rb.gravity(arm, q))
            assert_close(tau, numpy_tau, scale)
            assert all(type(x) is float for x in tau)


class ArrayPath:
    """Mixin: the same controller with `torque` overridden, so it takes the array path."""

    def torque(self, t, q, qd, reference):
        return super().torque(t, q, qd, reference)


class ArrayPDGravity(ArrayPath, rb.PDGravity):
    pass


class ArrayComputedTorque(ArrayPath, rb.ComputedTorque):
    pass


def controllers(reference, model):
    gains = dict(kp=[[30.0, 3.0], [-2.0, 10.0]], kd=[2.0, 0.6])
    yield (rb.PDGravity(**gains, sample_period=1e-3, reference=reference, model=model),
           ArrayPDGravity(**gains, sample_period=1e-3, reference=reference, model=model))
    gains = dict(kp=400.0, kd=[[40.0, 1.0], [0.5, 30.0]], tau_max=(3.0, 1.5))
    yield (rb.ComputedTorque(**gains, sample_period=1e-3, reference=reference, model=model),
           ArrayComputedTorque(**gains, sample_period=1e-3, reference=reference, model=model))


REFERENCES = {
    "quintic": lambda: rb.PointToPoint((-1.37, 0.0), (0.4, 1.3), 1.0, t0=0.1),
    "cubic": lambda: rb.PointToPoint((0.3, -0.2), (-0.4, 1.1), 0.7, profile="cubic"),
    "constant": lambda: (0.2, -0.5),
    "callable": lambda: (lambda t: rb.TrajectorySample(np.array([0.1 * t, 0.2]),
                                                       np.array([0.1, 0.0]), np.zeros(2))),
}


@pytest.mark.parametrize("name", REFERENCES)
def test_controllers_float_path_gives_the_array_path(name):
    rng = np.random.default_rng(12)
    model = rb.ArmParameters(m2=0.8, lc1=0.12)
    for fast, slow in controllers(REFERENCES[name](), model):
        assert fast._law is not None and slow._law is None
        for k in range(0, 1600, 7):
            t = k * 1e-3
            y = dict(zip(("q1", "q2", "w1", "w2"), rng.uniform(-2.0, 2.0, 4)))
            u_fast, u_slow = fast(t, y), slow(t, y)
            assert list(u_fast) == ["tau1", "tau2"]
            assert all(type(v) is float for v in u_fast.values())
            scale = max(abs(v) for v in u_slow.values()) + 1.0
            assert_close(list(u_fast.values()), list(u_slow.values()), scale)
            for attr in ("last_position", "last_velocity", "last_torque"):
                value = getattr(fast, attr)
                assert isinstance(value, np.ndarray) and value.shape == (2,)
                assert_close(value, getattr(slow, attr), scale)
            ref_fast, ref_slow = fast.last_reference, slow.last_reference
            assert isinstance(ref_fast, rb.TrajectorySample)
            for field in ("position", "velocity", "acceleration"):
                np.testing.assert_array_equal(getattr(ref_fast, field), getattr(ref_slow, field))
        fast.reset()
        assert fast.last_position is None and fast.last_torque is None


def test_controllers_float_path_matches_the_closed_form():
    move = rb.PointToPoint((-1.37, 0.0), (0.4, 1.3), 1.0)
    model = rb.ArmParameters()
    ctrl = rb.ComputedTorque([100.0, 200.0], [20.0, 30.0], 1e-3, move, model=model)
    pdg = rb.PDGravity([30.0, 10.0], [2.0, 0.6], 1e-3, move, model=model)
    for t, (q1, q2, w1, w2) in ((0.3, (0.1, 0.2, 0.3, -0.4)), (0.77, (-1.0, 2.9, 1.5, 2.0)),
                                (1.5, (0.4, 1.3, 0.0, 0.0))):
        r = move(t)
        e = r.position - (q1, q2)
        ed = r.velocity - (w1, w2)
        v = r.acceleration + np.array([20.0, 30.0]) * ed + np.array([100.0, 200.0]) * e
        Ha, C, G = closed_form(model, q1, q2, w1, w2, *v)
        y = {"q1": q1, "q2": q2, "w1": w1, "w2": w2}
        expected = np.add(np.add(Ha, C), G)
        assert_close(list(ctrl(t, y).values()), expected, max(map(abs, (*Ha, *C, *G))))
        expected = np.array([30.0, 10.0]) * e + np.array([2.0, 0.6]) * ed + G
        assert_close(list(pdg(t, y).values()), expected, max(map(abs, expected)) + 1.0)


def test_point_to_point_float_sampler_gives_the_array_path():
    for move in (rb.PointToPoint((-1.37, 0.0), (0.4, 1.3), 1.0, t0=0.25),
                 rb.PointToPoint((0.3, -0.2), (-0.4, 1.1), 0.7, profile="cubic"),
                 rb.PointToPoint((0.3, -0.2), (0.3, -0.2), 0.0)):
        times = np.linspace(-0.5, 2.0, 401)
        arrays = move(times)
        for j, t in enumerate(times):
            floats = move._floats2(float(t))
            sample = move(float(t))
            for i, field in enumerate(("position", "velocity", "acceleration")):
                np.testing.assert_allclose(floats[2 * i:2 * i + 2], getattr(arrays, field)[:, j],
                                           rtol=RTOL, atol=1e-15)
                np.testing.assert_array_equal(getattr(sample, field), floats[2 * i:2 * i + 2])
                assert getattr(sample, field).dtype == float
    three = rb.PointToPoint((0.0, 1.0, 2.0), (1.0, 0.0, 2.0), 1.0)
    np.testing.assert_allclose(three(0.5).position, three(np.array([0.5])).position[:, 0])
    with pytest.raises(ValueError):
        three.q_start[0] = 5.0             # read-only: the float sampler cannot go stale


def test_torque_to_voltage_float_path_gives_the_array_path():
    class ArrayCall(rb.PDGravity):         # own __call__: the adapter uses the dict path
        def __call__(self, t, y):
            return super().__call__(t, y)

    move = rb.PointToPoint((-1.37, 0.0), (0.4, 1.3), 1.0)
    drives = (rb.DriveParameters(), rb.DriveParameters(R=2.5, Kt=0.02, r=50.0))
    fast = rb.TorqueToVoltage(rb.PDGravity([30.0, 10.0], [2.0, 0.6], 1e-3, move), drives,
                              u_max=(12.0, 6.0))
    slow = rb.TorqueToVoltage(ArrayCall([30.0, 10.0], [2.0, 0.6], 1e-3, move), drives,
                              u_max=(12.0, 6.0))
    assert fast._float_step is not None and slow._float_step is None
    rng = np.random.default_rng(3)
    for k in range(0, 1500, 11):
        y = dict(zip(("q1", "q2", "w1", "w2"), rng.uniform(-2.0, 2.0, 4)))
        u_fast, u_slow = fast(k * 1e-3, y), slow(k * 1e-3, y)
        assert all(type(v) is float for v in u_fast.values())
        assert_close(list(u_fast.values()), list(u_slow.values()), 1.0)
        assert isinstance(fast.last_voltage, np.ndarray)
        assert_close(fast.last_voltage, slow.last_voltage, 1.0)
        assert_close(fast.controller.last_velocity, [y["w1"], y["w2"]], 1.0)
    fast.reset()
    assert fast.last_voltage is None


def test_settings_assigned_after_construction_take_effect():
    ctrl = rb.PDGravity(30.0, 2.0, 1e-3, (0.0, 0.0), model=rb.ArmParameters(g=0.0))
    y = {"q1": 0.1, "q2": -0.2, "w1": 0.0, "w2": 0.0}
    assert ctrl(0.0, y) == pytest.approx({"tau1": -3.0, "tau2": 6.0}, rel=1e-14)
    ctrl.kp = 10.0
    ctrl.tau_max = (0.5, 10.0)
    ctrl.reference = (0.2, 0.0)
    assert ctrl(0.0, y) == pytest.approx({"tau1": 0.5, "tau2": 2.0}, rel=1e-14)
    ctrl.model = rb.ArmParameters()
    g = rb.gravity(rb.ArmParameters(), [0.1, -0.2])
    assert ctrl(0.0, y)["tau2"] == pytest.approx(2.0 + g[1], rel=1e-14)
    with pytest.raises(ValueError):
        ctrl.kp[0, 0] = 1.0                 # read-only: assign a new gain instead
    ctrl.feedback.scale = 2.0
    assert ctrl(0.0, y)["tau2"] == pytest.approx(10.0 * 0.4 + rb.gravity(
        rb.ArmParameters(), [0.2, -0.4])[1], rel=1e-14)


def test_differenced_speeds_in_floats():
    fb = rb.JointFeedback(speeds=None, scale=(0.5, 2.0), offset=(0.1, 0.0))
    ctrl = rb.PDGravity(0.0, 1.0, 1e-3, (0.0, 0.0), feedback=fb, model=rb.ArmParameters(g=0.0))
    assert ctrl(0.0, {"q1": 1.0, "q2": 1.0}) == {"tau1": 0.0, "tau2": 0.0}
    out = ctrl(1e-3, {"q1": 1.2, "q2": 0.9})
    assert out == pytest.approx({"tau1": -0.5 * 0.2 / 1e-3, "tau2": 2.0 * 0.1 / 1e-3}, rel=1e-12)
    np.testing.assert_allclose(ctrl.last_position, [0.1 + 0.6, 1.8], rtol=1e-15)
    q, qd = fb.read(2e-3, {"q1": 1.2, "q2": 0.9})
    assert isinstance(q, np.ndarray) and qd.tolist() == [0.0, 0.0]


def test_a_torque_set_on_the_instance_takes_over_the_float_path_at_once():
    ctrl = rb.PDGravity(30.0, 2.0, 1e-3, (0.0, 0.0))
    y = {"q1": 0.1, "q2": -0.2, "w1": 0.0, "w2": 0.0}
    ctrl(0.0, y)                                    # on the float path
    ctrl.torque = lambda t, q, qd, ref: np.array([0.5, -0.25])
    assert ctrl(1e-3, y) == {"tau1": 0.5, "tau2": -0.25}
    ctrl.torque = rb.PDGravity(0.0, 0.0, 1e-3, (0.0, 0.0)).torque   # another object's law
    assert ctrl(2e-3, y)["tau1"] == pytest.approx(rb.gravity(rb.ArmParameters(), [0.1, -0.2])[0])
    del ctrl.torque
    assert ctrl(3e-3, y)["tau1"] == pytest.approx(-3.0 + rb.gravity(rb.ArmParameters(),
                                                                      [0.1, -0.2])[0])

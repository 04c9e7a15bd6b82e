"""Point-to-point joint moves and straight tip lines: boundary conditions, derivatives,
limits, holding, and the line through inverse kinematics."""

import math

import numpy as np
import pytest

from servolab import ConfigurationError
from servolab import robot as rb

Q0, Q1 = np.array([-1.2, 0.4]), np.array([0.6, -1.1])


def derivative(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
def test_boundary_conditions_and_holding(profile):
    move = rb.PointToPoint(Q0, Q1, duration=2.0, profile=profile, t0=0.5)
    assert move.t_end == 2.5
    for t in (-1.0, 0.0, 0.5):
        s = move(t)
        np.testing.assert_array_equal(s.position, Q0)
        np.testing.assert_array_equal(s.velocity, [0, 0])
    for t in (2.5, 3.0, 100.0):
        s = move(t)
        np.testing.assert_allclose(s.position, Q1, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(s.velocity, [0, 0])
        np.testing.assert_array_equal(s.acceleration, [0, 0])
    np.testing.assert_allclose(move(1.5).position, (Q0 + Q1) / 2, atol=1e-15)  # symmetric
    # velocity at the ends of the move (just inside) tends to 0; acceleration too for the quintic
    for t in (0.5 + 1e-9, 2.5 - 1e-9):
        assert np.max(np.abs(move(t).velocity)) < 1e-7
        a = np.max(np.abs(move(t).acceleration))
        assert (a < 1e-6) if profile == "quintic" else (a == pytest.approx(
            6 * np.max(np.abs(Q1 - Q0)) / 4, rel=1e-6))


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
def test_velocity_and_acceleration_are_the_derivatives(profile):
    move = rb.PointToPoint(Q0, Q1, duration=1.3, profile=profile, t0=0.2)
    t = np.linspace(0.25, 1.45, 37)
    sample = move(t)
    assert sample.position.shape == (2, 37)
    np.testing.assert_allclose(sample.velocity, derivative(lambda x: move(x).position, t), atol=1e-8)
    np.testing.assert_allclose(sample.acceleration, derivative(lambda x: move(x).velocity, t),
                               atol=1e-7)


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
@pytest.mark.parametrize("v_max,a_max", [([2.0, 3.0], [4.0, 20.0]),       # acceleration-limited
                                         ([0.5, 3.0], [40.0, 40.0])])     # speed-limited
def test_shortest_duration_within_limits(profile, v_max, a_max):
    """Peaks (on a fine grid) stay within the limits and one of them is reached (so the
    duration cannot be shorter)."""
    v_max, a_max = np.array(v_max), np.array(a_max)
    move = rb.PointToPoint.with_limits(Q0, Q1, v_max, a_max, profile)
    t = np.linspace(0, move.duration, 200001)
    peak_v = np.max(np.abs(move(t).velocity), axis=1)
    peak_a = np.max(np.abs(move(t).acceleration), axis=1)
    assert np.all(peak_v <= v_max * (1 + 1e-12)) and np.all(peak_a <= a_max * (1 + 1e-12))
    reached = max(np.max(peak_v / v_max), np.max(peak_a / a_max))
    assert reached == pytest.approx(1.0, rel=1e-6)
    # the closed form of the module docstring
    c_v, c_a = rb.PROFILES[profile]
    expected = max(max(c_v * d / v, math.sqrt(c_a * d / a))
                   for d, v, a in zip(np.abs(Q1 - Q0), v_max, a_max))
    assert move.duration == pytest.approx(expected, rel=1e-15)


def test_a_tighter_limit_gives_a_longer_move():
    fast = rb.shortest_duration(Q0, Q1, 10.0, 10.0)
    assert rb.shortest_duration(Q0, Q1, [10.0, 1.0], 10.0) > fast
    assert rb.shortest_duration(Q0, Q0, 1.0, 1.0) == 0.0
    hold = rb.PointToPoint.with_limits(Q0, Q0, 1.0, 1.0)
    np.testing.assert_array_equal(hold(0.3).position, Q0)


@pytest.mark.parametrize("kwargs,name", [
    ({"duration": 0.0}, "duration"), ({"duration": -1.0}, "duration"),
    ({"duration": math.inf}, "duration"), ({"duration": 1.0, "profile": "septic"}, "profile"),
    ({"duration": 1.0, "q_end": [1.0, 2.0, 3.0]}, "q_end")])
def test_bad_moves_are_rejected(kwargs, name):
    args = {"q_start": Q0, "q_end": Q1, **kwargs}
    with pytest.raises(ConfigurationError) as info:
        rb.PointToPoint(**args)
    assert info.value.name == name
    with pytest.raises(ConfigurationError, match="v_max"):
        rb.shortest_duration(Q0, Q1, 0.0, 1.0)
    with pytest.raises(ConfigurationError, match="finite"):
        rb.shortest_duration(Q0, Q1, math.inf, math.inf)


ARM = rb.ArmParameters()


@pytest.mark.parametrize("start,end,elbow", [
    ((0.45, -0.1), (0.15, 0.35), 1), ((0.45, -0.1), (0.15, 0.35), -1),
    ((-0.3, 0.2), (-0.35, -0.25), 1)])      # the last one crosses the -x axis (atan2 wraps)
def test_cartesian_line_is_straight_and_consistent(start, end, elbow):
    line = rb.CartesianLine(ARM, start, end, duration=1.5, elbow=elbow, t0=0.1)
    t = np.linspace(0.0, 1.8, 1801)
    s = line(t)
    tip = rb.tip_position(ARM, s.position)
    a, b = np.array(start), np.array(end)
    d = (b - a) / np.linalg.norm(b - a)
    off_line = np.abs((tip[0] - a[0]) * d[1] - (tip[1] - a[1]) * d[0])
    assert np.max(off_line) < 1e-14
    np.testing.assert_allclose(tip, line.tip(t).position, atol=1e-14)
    np.testing.assert_allclose(tip[:, 0], a, atol=1e-15)
    np.testing.assert_allclose(tip[:, -1], b, atol=1e-15)
    assert np.all(elbow * s.position[1] > 0)
    assert np.max(np.abs(np.diff(s.position, axis=1))) < 0.01          # continuous, no 2π jump
    inner = t[(t > 0.11) & (t < 1.59)]
    np.testing.assert_allclose(line(inner).velocity, derivative(lambda x: line(x).position, inner),
                               atol=1e-7)
    np.testing.assert_allclose(line(inner).acceleration,
                               derivative(lambda x: line(x).velocity, inner), atol=1e-6)
    np.testing.assert_allclose(rb.tip_velocity(ARM, s.position, s.velocity), line.tip(t).velocity,
                               atol=1e-14)


@pytest.mark.parametrize("start,end", [((0.4, 0.0), (0.6, 0.0)),          # leaves the reach
                                       ((0.2, 0.0), (-0.2, 0.01)),        # through the hole r < 0.05
                                       ((0.55, 0.0), (0.3, 0.3))])        # starts stretched (singular)
def test_cartesian_line_outside_the_open_workspace_is_rejected(start, end):
    with pytest.raises(ConfigurationError, match="workspace"):
        rb.CartesianLine(ARM, start, end, duration=1.0)


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
def test_one_instant_equals_the_array_evaluation(profile):
    """The float path a controller takes at each sample gives what the array path gives."""
    move = rb.PointToPoint([0.1, -0.2], [1.0, 0.7], 0.8, profile=profile, t0=0.1)
    times = np.linspace(-0.1, 1.2, 1301)
    together = move(times)
    for k, t in enumerate(times):
        one = move(float(t))
        for a, b in ((together.position, one.position), (together.velocity, one.velocity),
                     (together.acceleration, one.acceleration)):
            np.testing.assert_allclose(b, a[:, k], rtol=1e-13, atol=1e-13)

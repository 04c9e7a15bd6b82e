"""servolab.sensors: quadrature encoder (counts, M/T/dual velocity, noise), absolute encoder.

Co-simulated at constant speed on tests/models/Integrator.mo (x = w·t for
u = w): the plant angle is linear, so the exact counts and edge times are
known by hand.  The interpolation bound of the T-method is checked directly
through the sensor protocol with a quadratic angle.
"""

import math

import numpy as np
import pytest

from servolab import cosimulate
from servolab.sensors import AbsoluteEncoder, QuadratureEncoder, Sensor

TS = 1e-3
CPR = 100
DTHETA = 2 * math.pi / (4 * CPR)


@pytest.fixture(scope="module")
def integrator(fmu):
    return fmu("Integrator")


class Hold:
    """Commands nothing: the inputs keep their start values."""

    sample_period = TS

    def __call__(self, t, y):
        return {}


def constant_speed(integrator, w, sensors, stop_time=0.2, **kw):
    return cosimulate(integrator, Hold(), stop_time=stop_time, start_values={"u": w},
                      sensors=sensors, **kw)


@pytest.mark.parametrize("w", [37.3, -12.9, 0.41])
def test_counts_are_exact_integers_of_the_quantized_angle(integrator, w):
    enc = QuadratureEncoder("x", cpr=CPR, name="enc")
    s = constant_speed(integrator, w, [enc]).samples
    scale = 4 * CPR / (2 * np.pi)
    expected = np.floor(s["x"] * scale)
    np.testing.assert_array_equal(s["enc.count"], expected)
    assert np.all(s["enc.count"] == np.round(s["enc.count"]))
    np.testing.assert_array_equal(s["enc.angle"], expected * DTHETA)
    if w < 0:
        assert s["enc.count"][-1] < 0 and s["enc.count"][1] == -1   # sign-correct floor


def test_count_is_a_python_int_in_y(integrator):
    seen = []

    class Spy(Hold):
        def __call__(self, t, y):
            seen.append(y["enc.count"])
            return {}

    cosimulate(integrator, Spy(), stop_time=0.01, start_values={"u": 50.0},
               sensors=[QuadratureEncoder("x", CPR, "enc")])
    assert all(type(c) is int for c in seen) and seen[-1] > 0


@pytest.mark.parametrize("w", [37.3, -12.9, 2.0])
def test_m_method_within_one_count_per_period(integrator, w):
    enc = QuadratureEncoder("x", cpr=CPR, name="enc", method="M")
    s = constant_speed(integrator, w, [enc]).samples
    v = s["enc.velocity"]
    assert v[0] == 0.0
    assert np.all(np.abs(v[1:] - w) < DTHETA / TS)
    # and it is exactly the count difference per period
    np.testing.assert_allclose(v[1:], np.diff(s["enc.count"]) * DTHETA / TS, rtol=1e-12)


@pytest.mark.parametrize("w", [3.7, -1.3, 40.0])
def test_t_method_exact_at_constant_speed(integrator, w):
    # the angle is linear in time: interpolated edge times are exact (bound 0 + rounding)
    enc = QuadratureEncoder("x", cpr=CPR, name="enc", method="T")
    s = constant_speed(integrator, w, [enc]).samples
    v = s["enc.velocity"]
    edge_interval = DTHETA / abs(w)
    valid = s["time"] >= 2 * edge_interval + TS      # two edges seen
    assert valid.sum() > 100
    np.testing.assert_allclose(v[valid], w, rtol=1e-8)
    assert np.all(v[s["time"] < edge_interval] == 0.0)   # before two edges: 0


@pytest.mark.parametrize("w, clock", [(3.7, 1e6), (-25.0, 2e5), (40.0, 1e5)])
def test_t_method_within_documented_clock_bound(integrator, w, clock):
    enc = QuadratureEncoder("x", cpr=CPR, name="enc", method="T", clock=clock)
    s = constant_speed(integrator, w, [enc]).samples
    dt = DTHETA / abs(w)
    valid = s["time"] >= 2 * dt + TS
    bound = abs(w) * (1 / clock) / (dt - 1 / clock)       # documented in QuadratureEncoder
    err = np.abs(s["enc.velocity"][valid] - w)
    assert np.all(err <= bound * (1 + 1e-9))
    assert err.max() > 0                                   # the clock does quantize


def test_t_method_interpolation_bound_with_acceleration():
    """phi = a t^2 / 2 observed on a trace of spacing h: each edge time is off by at
    most h^2 a / (8 v) (documented), so the interval by twice that."""
    a, h, stop = 2000.0, 1e-4, 0.2
    enc = QuadratureEncoder("phi", cpr=CPR, name="e", method="T")
    enc.reset()
    t = np.arange(int(round(stop / h)) + 1) * h
    phi = 0.5 * a * t**2
    k_per_sample = 10
    worst = 0.0
    for k in range(0, len(t) // k_per_sample):
        lo = 0 if k == 0 else (k - 1) * k_per_sample + 1
        hi = k * k_per_sample + 1
        enc.observe(t[lo:hi], phi[lo:hi])
        tk = t[hi - 1]
        v_est = enc.measure(tk)["e.velocity"]
        n = math.floor(phi[hi - 1] / DTHETA)           # last edge: level n
        if n < 3:
            continue
        te1, te2 = math.sqrt(2 * n * DTHETA / a), math.sqrt(2 * (n - 1) * DTHETA / a)
        v_true = DTHETA / max(te1 - te2, tk - te1)       # same estimator, exact edge times
        edge_err = h**2 * a / (8 * a * te2)              # bound at the slower edge
        interval = max(te1 - te2, tk - te1)
        bound = v_true * 2 * edge_err / (interval - 2 * edge_err)
        assert abs(v_est - v_true) <= bound * (1 + 1e-6) + 1e-9, (tk, v_est, v_true, bound)
        worst = max(worst, abs(v_est - v_true))
    assert worst > 0


def test_t_method_direction_reversal_and_stop():
    enc = QuadratureEncoder("phi", cpr=CPR, name="e", method="T")
    enc.reset()
    t = np.linspace(0, 0.01, 11)
    phi = 5 * DTHETA * t / 0.01 + 0.5 * DTHETA              # 5 edges up
    enc.observe(t, phi)
    v_up = enc.measure(0.01)["e.velocity"]
    assert v_up == pytest.approx(5 * DTHETA / 0.01, rel=1e-9)
    # stop: no more edges, the estimate decays as dtheta / (t - last edge)
    enc.observe([0.02], [phi[-1]])
    v_stop = enc.measure(0.02)["e.velocity"]
    assert 0 < v_stop < v_up
    assert v_stop == pytest.approx(DTHETA / (0.02 - 0.009), rel=1e-9)
    # turn back across one edge: the last two edges have opposite directions -> 0
    enc.observe([0.03], [phi[-1] - 0.6 * DTHETA])
    assert enc.measure(0.03)["e.velocity"] == 0.0


def test_dual_mode_switches_by_speed(integrator):
    fast, slow = 60.0, 0.5          # 3.8 and 0.03 counts per period
    for w, expect in ((fast, "M"), (slow, "T")):
        dual = QuadratureEncoder("x", cpr=CPR, name="d", method="dual", switch_speed=10.0)
        ref = QuadratureEncoder("x", cpr=CPR, name="r", method=expect)
        s = constant_speed(integrator, w, [dual, ref]).samples
        np.testing.assert_array_equal(s["d.velocity"], s["r.velocity"])
    # default threshold: 10 counts per sample period
    dual = QuadratureEncoder("x", cpr=CPR, name="d", method="dual")
    m = QuadratureEncoder("x", cpr=CPR, name="m", method="M")
    t_ = QuadratureEncoder("x", cpr=CPR, name="t", method="T")
    s = constant_speed(integrator, 200.0, [dual, m, t_]).samples   # ~12.7 counts/period
    np.testing.assert_array_equal(s["d.velocity"][1:], s["m.velocity"][1:])
    s = constant_speed(integrator, 20.0, [dual, m, t_]).samples    # ~1.3 counts/period
    np.testing.assert_array_equal(s["d.velocity"][5:], s["t.velocity"][5:])


def test_noise_is_deterministic_given_a_seed(integrator):
    def run(seed):
        enc = QuadratureEncoder("x", cpr=CPR, name="enc", method="T", noise=DTHETA, seed=seed)
        return constant_speed(integrator, 7.0, [enc], stop_time=0.05).samples

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a["enc.count"], b["enc.count"])
    np.testing.assert_array_equal(a["enc.velocity"], b["enc.velocity"])
    assert not np.array_equal(a["enc.count"], c["enc.count"])
    ideal = np.floor(a["x"] * (4 * CPR / (2 * np.pi)))
    assert not np.array_equal(a["enc.count"], ideal)                # noise changes counts
    assert np.all(np.abs(a["enc.count"] - ideal) <= 8)              # ~ a few sigma
    # reset() re-seeds: the same encoder object twice gives the same run
    enc = QuadratureEncoder("x", cpr=CPR, name="enc", noise=DTHETA, seed=5)
    r1 = constant_speed(integrator, 7.0, [enc], stop_time=0.05).samples
    r2 = constant_speed(integrator, 7.0, [enc], stop_time=0.05).samples
    np.testing.assert_array_equal(r1["enc.count"], r2["enc.count"])


def test_absolute_encoder(integrator):
    enc = AbsoluteEncoder("x", bits=10, name="abs")
    s = constant_speed(integrator, 100.0, [enc]).samples        # several revolutions
    n = 2 ** 10
    expected = np.mod(np.floor(s["x"] * (n / (2 * np.pi))), n)
    np.testing.assert_array_equal(s["abs.count"], expected)
    assert s["abs.count"].min() >= 0 and s["abs.count"].max() < n
    np.testing.assert_array_equal(s["abs.angle"], expected * 2 * np.pi / n)
    assert s["x"][-1] > 2 * np.pi * 3
    noisy = AbsoluteEncoder("x", bits=10, name="abs", noise=0.01, seed=3)
    a = constant_speed(integrator, 1.0, [noisy]).samples
    b = constant_speed(integrator, 1.0, [noisy]).samples
    np.testing.assert_array_equal(a["abs.count"], b["abs.count"])


def test_sensor_protocol_sees_the_fine_trace(integrator):
    class Recorder(Sensor):
        def __init__(self):
            super().__init__("x", "rec", ("last",))
            self.reset()

        def reset(self):
            self.t, self.v, self.measured_at = [], [], []

        def observe(self, t, values):
            self.t.extend(t)
            self.v.extend(values)

        def measure(self, t):
            assert self.t[-1] == t
            self.measured_at.append(t)
            return {"rec.last": self.v[-1]}

    rec = Recorder()
    res = cosimulate(integrator, Hold(), stop_time=0.0105, start_values={"u": 1.0},
                     sensors=[rec], delay=TS / 3)
    # every trace point up to the last sample, each exactly once, in order
    last = np.searchsorted(res.trace["time"], res.samples["time"][-1])
    np.testing.assert_array_equal(rec.t, res.trace["time"][:last + 1])
    np.testing.assert_array_equal(rec.v, res.trace["x"][:last + 1])
    np.testing.assert_array_equal(rec.measured_at, res.samples["time"])
    np.testing.assert_array_equal(res.samples["rec.last"], res.samples["x"])


def test_sensor_signal_need_not_be_an_output(integrator):
    enc = QuadratureEncoder("xs", cpr=CPR, name="enc")      # a state, not an output
    res = constant_speed(integrator, 5.0, [enc], stop_time=0.02)
    assert "xs" in res.trace.dtype.names
    np.testing.assert_array_equal(res.trace["xs"], res.trace["x"])


def test_bad_sensor_arguments():
    with pytest.raises(ValueError, match="cpr"):
        QuadratureEncoder("phi_m", cpr=0, name="e")
    with pytest.raises(ValueError, match="cpr"):
        QuadratureEncoder("phi_m", cpr=2.5, name="e")
    with pytest.raises(ValueError, match="method"):
        QuadratureEncoder("phi_m", cpr=10, name="e", method="X")
    with pytest.raises(ValueError, match="noise"):
        QuadratureEncoder("phi_m", cpr=10, name="e", noise=-1)
    with pytest.raises(ValueError, match="clock"):
        QuadratureEncoder("phi_m", cpr=10, name="e", clock=0)
    with pytest.raises(ValueError, match="bits"):
        AbsoluteEncoder("phi_m", bits=0, name="a")
    with pytest.raises(ValueError, match="name"):
        QuadratureEncoder("phi_m", cpr=10, name="")
    enc = QuadratureEncoder("phi_m", 500, "enc")
    assert enc.outputs == ("enc.count", "enc.angle", "enc.velocity")
    assert enc.resolution == pytest.approx(2 * np.pi / 2000)

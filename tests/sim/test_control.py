"""servolab.control: PID forms, saturation, anti-windup, transfer functions, cascade.

The transfer-function checks are independent of the time-domain code:
python-control's forced_response of PID.transfer_function() is compared
with PID.update() on random sequences.
"""

import math

import control as ct
import numpy as np
import pytest

from servolab.control import PD, PI, PID, Cascade, P, position_velocity_cascade

T = 1e-3


def run(pid, r, y):
    pid.reset()
    return np.array([pid.update(rk, yk) for rk, yk in zip(r, y)])


def random_sequences(n=400, seed=0):
    rng = np.random.default_rng(seed)
    r = rng.standard_normal(n)
    y = rng.standard_normal(n)
    r[0] = y[0] = 0.0        # zero history, as the transfer function assumes
    return r, y


CONFIGS = [
    dict(kp=2.0, ki=30.0, kd=0.05),
    dict(kp=2.0, ki=30.0, kd=0.05, derivative_filter=5e-4),
    dict(kp=2.0, ki=30.0, kd=0.05, derivative_filter=2e-3, derivative="error"),
    dict(kp=1.5, ki=0.0, kd=0.02),
    dict(kp=0.0, ki=10.0, kd=0.0),
    dict(kp=3.0, ki=0.0, kd=0.0),
]


@pytest.mark.parametrize("cfg", CONFIGS)
def test_positional_and_incremental_agree_unsaturated(cfg):
    r, y = random_sequences()
    pos = PID(sample_period=T, form="positional", **cfg)
    inc = PID(sample_period=T, form="incremental", **cfg)
    np.testing.assert_allclose(run(inc, r, y), run(pos, r, y), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("cfg", CONFIGS)
def test_transfer_function_matches_time_domain(cfg):
    r, y = random_sequences(seed=1)
    pid = PID(sample_period=T, **cfg)
    u = run(pid, r, y)
    both = pid.transfer_function("both")
    assert both.dt == T and both.ninputs == 2 and both.noutputs == 1
    t = np.arange(len(r)) * T
    pred = ct.forced_response(both, T=t, U=np.vstack([r, y])).outputs.ravel()
    np.testing.assert_allclose(pred, u, rtol=1e-8, atol=1e-8)
    # feedback part alone (setpoint 0): u = -C_y y
    c_y = pid.transfer_function()
    assert c_y.dt == T and c_y.ninputs == 1
    pred = ct.forced_response(c_y, T=t, U=-y).outputs
    np.testing.assert_allclose(pred, run(pid, np.zeros_like(y), y), rtol=1e-8, atol=1e-8)
    # setpoint part alone (measurement 0): u = C_r r
    c_r = pid.transfer_function("setpoint")
    pred = ct.forced_response(c_r, T=t, U=r).outputs
    np.testing.assert_allclose(pred, run(pid, r, np.zeros_like(r)), rtol=1e-8, atol=1e-8)


def test_transfer_function_formula():
    kp, ki, kd, tf_ = 2.0, 30.0, 0.05, 5e-4
    pid = PID(kp, ki, kd, T, derivative_filter=tf_)
    z = ct.tf([1, 0], [1], dt=T)
    a = tf_ / (tf_ + T)
    expected = kp + ki * T * z / (z - 1) + kd / (tf_ + T) * (z - 1) / (z - a)
    for w in (1.0, 100.0, 1000.0):
        zz = np.exp(1j * w * T)
        assert pid.transfer_function()(zz) == pytest.approx(expected(zz), rel=1e-10)
        assert pid.transfer_function("setpoint")(zz) == pytest.approx(
            (kp + ki * T * z / (z - 1))(zz), rel=1e-10)
    with pytest.raises(ValueError):
        pid.transfer_function("nope")


def test_derivative_on_measurement_has_no_setpoint_kick():
    pd_m = PD(1.0, 0.1, T)
    pd_e = PD(1.0, 0.1, T, derivative="error")
    r = np.r_[0.0, np.ones(5)]
    y = np.zeros(6)
    um, ue = run(pd_m, r, y), run(pd_e, r, y)
    np.testing.assert_allclose(um, r)                      # P only
    assert ue[1] == pytest.approx(1.0 + 0.1 / T)           # kick kd / T
    # no derivative kick at the first sample from a nonzero measurement either
    assert run(PD(1.0, 0.1, T), [0.0], [0.7])[0] == pytest.approx(-0.7)


def test_derivative_filter_time_constant():
    tf_ = 4e-3
    pd = PD(0.0, 1.0, T, derivative_filter=tf_)
    y = np.r_[0.0, np.ones(50)]                            # unit step of the measurement
    u = run(pd, np.zeros_like(y), y)
    a = tf_ / (tf_ + T)
    np.testing.assert_allclose(u[1:], -1.0 / (tf_ + T) * a ** np.arange(50), rtol=1e-12)


def test_special_cases():
    assert (P(2.0, T).ki, P(2.0, T).kd) == (0.0, 0.0)
    assert PI(2.0, 3.0, T).kd == 0.0 and PI(2.0, 3.0, T).ki == 3.0
    assert PD(2.0, 0.1, T).ki == 0.0 and PD(2.0, 0.1, T).kd == 0.1
    p = P(2.0, T, setpoint=1.5, measurement="m", command="c")
    assert p(0.0, {"m": 0.5}) == {"c": 2.0}
    assert p.transfer_function().num[0][0].tolist() == [2.0]


def test_saturation_and_callable_setpoint():
    pid = PID(10.0, 0.0, 0.0, T, setpoint=lambda t: 1.0 if t >= 0.005 else 0.0,
              measurement="y", command="u", u_min=-2.0, u_max=3.0)
    out = [pid(k * T, {"y": 0.0})["u"] for k in range(10)]
    assert out[:5] == [0.0] * 5 and out[5:] == [3.0] * 5
    assert pid(0.01, {"y": 5.0}) == {"u": -2.0}
    assert all(type(v) is float for v in out)


def first_order_loop(pid, n=3000, setpoint=1.0, gain=1.0, tau=0.05, disturbance=0.0):
    """Discrete plant y+ = a y + (1-a) gain (u + d) under `pid`; returns (y, u)."""
    a = math.exp(-T / tau)
    pid.reset()
    y, ys, us = 0.0, [], []
    for _ in range(n):
        u = pid.update(setpoint, y)
        ys.append(y)
        us.append(u)
        y = a * y + (1 - a) * gain * (u + disturbance)
    return np.array(ys), np.array(us)


@pytest.mark.parametrize("form, anti_windup", [("positional", "clamping"),
                                                ("positional", "back-calculation"),
                                                ("incremental", "clamping")])
def test_anti_windup_reduces_overshoot(form, anti_windup):
    kw = dict(kp=0.5, ki=40.0, kd=0.0, sample_period=T, u_min=-1.1, u_max=1.1, form=form)
    y_aw, u_aw = first_order_loop(PID(anti_windup=anti_windup, **kw))
    y_no, u_no = first_order_loop(PID(anti_windup="none", **{**kw, "form": "positional"}))
    assert np.all(np.abs(u_aw) <= 1.1) and np.all(np.abs(u_no) <= 1.1)
    over_aw, over_no = y_aw.max() - 1.0, y_no.max() - 1.0
    assert over_no > 0.05                    # windup: a large overshoot
    assert over_aw < 0.5 * over_no
    assert y_aw[-1] == pytest.approx(1.0, abs=1e-3) and y_no[-1] == pytest.approx(1.0, abs=1e-3)


def test_clamping_freezes_integral_while_saturated():
    pid = PI(1.0, 100.0, T, u_min=-1.0, u_max=1.0)
    for _ in range(100):
        pid.update(10.0, 0.0)                 # error 10, output saturated at 1
    assert pid.integral == 0.0
    none = PI(1.0, 100.0, T, u_min=-1.0, u_max=1.0, anti_windup="none")
    for _ in range(100):
        none.update(10.0, 0.0)
    assert none.integral == pytest.approx(100 * 100.0 * T * 10.0)


def test_incremental_none_winds_up_and_clamping_recovers_at_once():
    inc = PI(1.0, 100.0, T, u_min=-1.0, u_max=1.0, form="incremental")
    for _ in range(100):
        inc.update(10.0, 0.0)
    assert inc.update(-0.5, 0.0) < 1.0        # error changes sign: leaves the limit at once
    with pytest.raises(ValueError, match="back-calculation"):
        PI(1.0, 1.0, T, form="incremental", anti_windup="back-calculation")


def test_reset_and_call_interface():
    pid = PID(1.0, 10.0, 0.01, T, setpoint=1.0, measurement="phi_l", command="u")
    a = [pid(k * T, {"phi_l": 0.1 * k})["u"] for k in range(20)]
    pid.reset()
    b = [pid(k * T, {"phi_l": 0.1 * k})["u"] for k in range(20)]
    assert a == b
    assert pid.sample_period == T


def test_bad_arguments():
    with pytest.raises(ValueError, match="sample_period"):
        PID(1, 0, 0, 0.0)
    with pytest.raises(ValueError, match="form"):
        PID(1, 0, 0, T, form="velocityy")
    with pytest.raises(ValueError, match="anti_windup"):
        PID(1, 0, 0, T, anti_windup="x")
    with pytest.raises(ValueError, match="u_min"):
        PID(1, 0, 0, T, u_min=2, u_max=1)
    with pytest.raises(ValueError, match="kp"):
        PID(math.nan, 0, 0, T)
    with pytest.raises(ValueError, match="derivative"):
        PID(1, 0, 0, T, derivative="y")


def test_cascade_runs_outer_loop_at_its_own_rate():
    outer = P(2.0, 4 * T, setpoint=1.0, measurement="pos", command="w_ref")
    inner = P(1.0, T, measurement="vel", command="u")
    cas = Cascade(outer, inner)
    assert cas.sample_period == T and cas.ratio == 4
    refs = []
    for k in range(8):
        out = cas(k * T, {"pos": 0.1 * k, "vel": 0.0})
        refs.append(cas.last_reference)
        assert set(out) == {"u"} and out["u"] == pytest.approx(cas.last_reference)
    assert refs[:4] == [2.0] * 4 and refs[4:] == [pytest.approx(2.0 * (1 - 0.4))] * 4
    with pytest.raises(ValueError, match="multiple"):
        Cascade(P(1.0, 1.5 * T), P(1.0, T))
    ex = position_velocity_cascade()
    assert isinstance(ex, Cascade) and ex.inner.command == "u" and ex.outer.measurement == "phi_l"

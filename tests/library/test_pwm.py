"""Acceptance tests of issue 4: the switch-level PWM H-bridge plants.

PWMDrive, AveragedDrive and GateDrive are built from modelica/ServoLab by the
session fixture ``fmu`` and driven by explicit step loops through
:class:`servolab.Plant`.  Expected values are closed
forms written here: the exact RL ripple of a square wave, the mean voltage
m·Vdc, the dead-time error 2·t_dead·f·Vdc, the analytic switching instants of
the carrier, the diode clamp Vdc + Vknee, the RL current decay.
"""

import math
import time

import numpy as np
import pytest

from servolab import FMUError, Plant

PWM, AVG, GATE = ("ServoLab.Plants.PWMDrive", "ServoLab.Plants.AveragedDrive",
                  "ServoLab.Plants.GateDrive")
VDC, R, L0, RON = 12.0, 1.9, 65e-6, 1e-3
N = 400        # samples per PWM period; every edge of the chosen duties is on this grid


def exact_ripple(dV, delta, Tv, R_tot, L):
    tau = L / R_tot
    return (dV / R_tot) * (1 - math.exp(-delta * Tv / tau)) * (1 - math.exp(-(1 - delta) * Tv / tau)) \
        / (1 - math.exp(-Tv / tau))


def wave(m, mode, carrier, f):
    """(ΔV, δ, T_v) of the armature voltage: bipolar ±Vdc at f with δ = (1+m)/2; unipolar
    0/±Vdc with δ = |m| at f (sawtooth) or 2f (triangle: the legs' pulses interleave)."""
    if mode == 1:
        return 2 * VDC, (1 + m) / 2, 1 / f
    return VDC, abs(m), 1 / f if carrier == 1 else 1 / (2 * f)


def settle(L, R_tot, T):
    return max(5, int(math.ceil(14 * L / R_tot / T)))


def period_samples(d, t0, T, names, n=N, midpoints=False):
    """Step (one doStep per point) over [t0, t0 + T]: n end points, or the n midpoints."""
    d.step_to(t0)
    off = 0.5 if midpoints else 1.0
    times = t0 + T * (np.arange(n) + off) / n
    return times, d.sample(times, names)


# ---- ripple --------------------------------------------------------------------------

RIPPLE_CASES = [  # (pwm_mode, carrier, m, f_pwm, L)
    (1, 1, 0.5, 20e3, 65e-6),
    (1, 1, -0.3, 5e3, 1e-3),
    (1, 2, 0.2, 10e3, 200e-6),
    (2, 1, 0.5, 20e3, 65e-6),
    (2, 1, -0.7, 2e3, 65e-6),
    (2, 2, 0.2, 20e3, 65e-6),
    (2, 2, 0.6, 50e3, 20e-6),
    (2, 2, -0.4, 1e3, 650e-6),
]


@pytest.mark.parametrize("mode,carrier,m,f,L", RIPPLE_CASES)
def test_locked_rotor_ripple_matches_exact_rl_form(fmu, mode, carrier, m, f, L):
    T = 1 / f
    R_tot = R + 2 * RON
    with Plant.open(fmu(PWM), dict(Il=1e9, m=m, pwm_mode=mode, carrier=carrier, f_pwm=f, L=L, R=R,
                              Ron=RON)) as d:
        k0 = settle(L, R_tot, T)
        d.step_to(k0 * T)
        _, y = period_samples(d, k0 * T, T, ["i", "w_m"])
    measured = np.ptp(y[:, 0])
    expected = exact_ripple(*wave(m, mode, carrier, f), R_tot, L)
    assert abs(y[:, 1]).max() < 1e-3, "rotor not locked"
    assert measured == pytest.approx(expected, rel=1e-2), (measured, expected)


# ---- mean armature voltage ---------------------------------------------------------------

def mean_over_period(d, k, T, names):
    """Midpoint-rule means over PWM period k (edges lie on the T/N grid, never at a midpoint)."""
    _, y = period_samples(d, k * T, T, names, midpoints=True)
    return y.mean(axis=0), y


@pytest.mark.parametrize("mode,carrier,m", [(1, 1, 0.5), (1, 2, -0.3), (2, 1, 0.7),
                                            (2, 2, -0.45), (1, 1, 0.05), (2, 2, 0.9)])
def test_mean_armature_voltage_is_m_vdc(fmu, mode, carrier, m):
    f = 20e3
    T = 1 / f
    # Ron = 1e-6: the on-state drops (< 2·Ron·|i|) stay below 1e-5 V
    with Plant.open(fmu(PWM), dict(Il=1e9, m=m, pwm_mode=mode, carrier=carrier, f_pwm=f,
                              Ron=1e-6)) as d:
        k = settle(L0, R, T)
        d.step_to(k * T)
        mean, _ = mean_over_period(d, k, T, ["v_arm"])
    assert mean[0] == pytest.approx(m * VDC, rel=1e-3), (mean[0], m * VDC)


@pytest.mark.parametrize("mode,carrier,m,t_dead,f", [
    (1, 1, 0.5, 1e-6, 20e3), (1, 1, -0.5, 1e-6, 20e3), (1, 2, 0.4, 0.5e-6, 20e3),
    (2, 1, 0.5, 1e-6, 20e3), (2, 2, -0.6, 2e-6, 10e3), (2, 1, -0.5, 0.5e-6, 20e3)])
def test_dead_time_error_opposes_current(fmu, mode, carrier, m, t_dead, f):
    T = 1 / f
    with Plant.open(fmu(PWM), dict(Il=1e9, m=m, pwm_mode=mode, carrier=carrier, f_pwm=f,
                              t_dead=t_dead, Ron=1e-6, Vknee=0)) as d:
        k = settle(L0, R, T)
        d.step_to(k * T)
        mean, y = mean_over_period(d, k, T, ["v_arm", "i"])
    i = y[:, 1]
    assert i.min() > 0 or i.max() < 0, "operating point must keep the current's sign"
    error = mean[0] - m * VDC
    expected = 2 * t_dead * f * VDC
    assert np.sign(error) == -np.sign(i[0]), (error, i[0])
    assert abs(error) == pytest.approx(expected, rel=0.05), (error, expected)


# ---- switched vs averaged ---------------------------------------------------------------------

@pytest.mark.parametrize("mode,carrier,m,tau_ext", [(1, 1, 0.6, -1.0), (2, 2, -0.4, 0.5),
                                                    (1, 2, 0.3, 0.0)])
def test_switched_and_averaged_agree_on_means(fmu, mode, carrier, m, tau_ext):
    f = 20e3
    T = 1 / f
    p = dict(m=m, tau_ext=tau_ext, pwm_mode=mode, carrier=carrier, f_pwm=f)
    k = int(round(0.1 / T))
    means = []
    for model in (PWM, AVG):
        with Plant.open(fmu(model), p) as d:
            d.step_to(k * T)
            times, y = period_samples(d, k * T, T, ["i", "w_l"], midpoints=True)
            means.append(y.mean(axis=0))
    (i_sw, w_sw), (i_av, w_av) = means
    assert i_sw == pytest.approx(i_av, rel=1e-2, abs=1e-4)
    assert w_sw == pytest.approx(w_av, rel=1e-2)


# ---- a duty change reaches both legs in the period that samples it ------------------------------

@pytest.mark.parametrize("mode", [1, 2])
def test_duty_step_applies_to_both_legs_in_the_same_period(fmu, mode):
    f = 20e3
    T = 1 / f
    with Plant.open(fmu(PWM), dict(Il=1e9, m=-0.8, pwm_mode=mode, f_pwm=f, Ron=1e-6)) as d:
        d.step_to(20.5 * T)              # change m mid-period: sampled at the start of period 21
        d.set("m", 0.8)
        mean, _ = mean_over_period(d, 21, T, ["v_arm"])
    assert mean[0] == pytest.approx(0.8 * VDC, rel=1e-3)


def test_first_period_uses_the_initial_duty(fmu):
    T = 1 / 20e3
    with Plant.open(fmu(PWM), dict(Il=1e9, m=1.0, Ron=1e-6)) as d:
        mean, _ = mean_over_period(d, 0, T, ["v_arm"])
    assert mean[0] == pytest.approx(VDC, rel=1e-3)


# ---- events -------------------------------------------------------------------------------------

def _level(v, expected, tol=0.05):
    return abs(v - expected) < tol * VDC


@pytest.mark.parametrize("mode,carrier,m,t_dead", [(1, 1, 0.5, 0.0), (1, 2, -0.3, 0.0),
                                                   (2, 2, 0.3, 0.0), (1, 1, 0.5, 1e-6)])
def test_switching_instants_located_to_1ns_inside_large_steps(fmu, mode, carrier, m, t_dead):
    """Step with ~1 ms doSteps (20 PWM periods each) to 1 ns before / after analytic edges."""
    f = 20e3
    T = 1 / f
    d1 = (1 + m) / 2
    d2 = d1 if mode == 1 else (1 - m) / 2
    if carrier == 1:
        legs = [(0.0, d1 * T), (0.0, d2 * T)]
    else:
        legs = [((1 - d1) * T / 2, (1 + d1) * T / 2), ((1 - d2) * T / 2, (1 + d2) * T / 2)]

    def v_expected(tau, i_sign):
        """Armature voltage at offset tau in the period (dead bands: diodes by current sign)."""
        out = []
        for leg, (a, b) in enumerate(legs):
            inside = a <= tau < b
            high = inside if (leg == 0 or mode == 2) else not inside
            in_dead = t_dead > 0 and (a <= tau < a + t_dead or b <= tau < b + t_dead)
            if in_dead:   # both switches off: the diode carrying the current sets the leg
                high = (i_sign < 0) if leg == 0 else (i_sign > 0)
            out.append(VDC if high else 0.0)
        return out[0] - out[1]

    ed = sorted({e for a, b in legs for e in (a, b, a + t_dead, b + t_dead)} - {T})
    with Plant.open(fmu(PWM), dict(Il=1e9, m=m, pwm_mode=mode, carrier=carrier, f_pwm=f,
                              t_dead=t_dead)) as d:
        d.step_to(30 * T)
        i_sign = np.sign(d.get(["i"])[0])
        checked = 0
        for j, e in enumerate(ed):
            k = 30 + 20 * (j + 1)                  # each check point ~1 ms after the previous
            for s in (-1e-9, 1e-9):
                t = k * T + e + s
                d.step_to(t)
                v = d.get(["v_arm"])[0]
                tau = (e + s) % T
                assert _level(v, v_expected(tau, i_sign)), (e, s, v, v_expected(tau, i_sign))
                checked += 1
    assert checked >= 4


def test_one_ms_steps_equal_one_us_steps(fmu):
    """20 PWM periods per doStep give the trace of 1 µs steps; an edge misplaced by 1 ns would
    change i by (2·Vdc/L)·1e-9 = 3.7e-4 A."""
    names = ["i", "w_m", "phi_m"]
    p = dict(m=0.5, f_pwm=20e3)
    with Plant.open(fmu(PWM), p) as a:
        big = a.sample(np.arange(1, 6) * 1e-3, names)
    with Plant.open(fmu(PWM), p) as b:
        small = b.sample(np.arange(1, 5001) * 1e-6, names)
    assert np.max(np.abs(big[:, 0] - small[999::1000, 0])) < 1e-5
    assert np.max(np.abs(big[:, 1] - small[999::1000, 1]) / np.abs(small[999::1000, 1])) < 1e-6

    # FMU state: restore the 2 ms state of a 1 ms-step run, continue with 1 µs steps
    with Plant.open(fmu(PWM), p) as c:
        c.step_to(1e-3)
        c.step_to(2e-3)
        state = c.get_fmu_state()
        c.step_to(3e-3)
        c.set_fmu_state(state)
        assert c.time == 2e-3
        fine = c.sample(2e-3 + np.arange(1, 101) * 1e-6, names)
        c.free_fmu_state(state)
    assert np.max(np.abs(fine[:, 0] - small[2000:2100, 0])) < 1e-5


def test_coast_discontinuous_conduction_no_chattering(fmu):
    """Forward, then coast with the free-wheeling diodes: the current falls through the diodes
    against Vdc + 2·Vknee (state event: diodes on), reaches zero at the analytic instant, the
    diodes block (state event) and it stays zero through one long doStep."""
    Vk = 0.7
    with Plant.open(fmu(GATE), dict(Il=1e9, gates=1, Vknee=Vk)) as d:
        t_off = 5e-4
        d.step_to(t_off)
        i0 = d.get(["i"])[0]
        d.set("gates", 3)
        d.step_to(t_off + 1e-6)
        i1, v_A = d.get(["i", "v_A"])
        assert v_A == pytest.approx(VDC + Vk + RON * i1, abs=1e-6)   # clamp at Vdc + Vknee
        R_tot, V = R + 2 * RON, VDC + 2 * Vk
        t_zero = L0 / R_tot * math.log((i0 + V / R_tot) / (V / R_tot))
        d.step_to(t_off + t_zero - 1e-8)
        assert d.get(["i"])[0] > 1e-4
        d.step_to(t_off + t_zero + 1e-8)
        i2, v_A2 = d.get(["i", "v_A"])
        assert abs(i2) < 1e-9 and v_A2 == pytest.approx(VDC / 2, abs=1e-3)
        start = time.perf_counter()
        d.step_to(t_off + 0.05)                  # one 50 ms step in discontinuous conduction
        elapsed = time.perf_counter() - start
        assert abs(d.get(["i"])[0]) < 1e-9
    assert elapsed < 0.5, f"coasting 50 ms took {elapsed:.3g} s (chattering?)"


def test_outputs_follow_an_input_change_before_the_next_step(fmu):
    """Reading outputs right after switching to coast: the diodes already carry the current
    (no 1e6 V artefact from an open switch with a stale diode state)."""
    with Plant.open(fmu(GATE), dict(Il=1e9, gates=1, Vknee=0.7)) as d:
        d.step_to(5e-4)
        d.set("gates", 3)
        i, v_A = d.get(["i", "v_A"])
        assert i > 1.0
        assert v_A == pytest.approx(VDC + 0.7 + RON * i, abs=1e-6)


def test_coast_spinning_motor_current_dies_out(fmu):
    """Coasting a spinning motor: back EMF < Vdc + 2·Vknee, the current dies out and only the
    off-state leakage (~Goff·E) remains; 0.2 s of coasting in a few doSteps is fast."""
    with Plant.open(fmu(GATE), dict(gates=1)) as d:
        d.step_to(0.1)
        d.set("gates", 3)
        start = time.perf_counter()
        for k in range(1, 5):
            d.step_to(0.1 + 0.05 * k)
            assert abs(d.get(["i"])[0]) < 1e-4
        elapsed = time.perf_counter() - start
    assert elapsed < 1.0


def test_switch_off_without_diodes_inductive_kick(fmu):
    Goff = 1e-6
    with Plant.open(fmu(GATE), dict(Il=1e9, gates=1, freewheeling=False, Goff=Goff)) as d:
        d.step_to(5e-4)
        i0 = d.get(["i"])[0]
        d.set("gates", 3)
        d.step_to(5e-4 + 1e-14)
        v_A = d.get(["v_A"])[0]
        d.step_to(5e-4 + 1e-7)
        i_after = d.get(["i"])[0]
    # all switches open: loop conductance 2·Goff, arm_p at Vdc/2 - i0/(4·Goff)
    assert v_A == pytest.approx(VDC / 2 + i0 / (4 * Goff), rel=1e-3)
    assert abs(i_after) < 1e-6


# ---- validation ---------------------------------------------------------------------------------

@pytest.mark.parametrize("model", [PWM, AVG, GATE])
def test_validate_fmu(fmu, model):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmu(model))) == []


# ---- bad input ----------------------------------------------------------------------------------

@pytest.mark.parametrize("model", [PWM, AVG])
@pytest.mark.parametrize("m", [1.5, -2.0])
def test_duty_outside_range_is_clamped_and_logged(fmu, model, m):
    T = 1 / 20e3
    with Plant.open(fmu(model), dict(Il=1e9, m=m, Ron=1e-6)) as d:
        k = 10
        d.step_to(k * T)
        mean, _ = mean_over_period(d, k, T, ["v_arm"])
        log = list(d.log)
    assert mean[0] == pytest.approx(math.copysign(VDC, m), rel=1e-3)
    warnings = [msg for msg in log if msg.startswith("[WARNING]")]
    assert any("clamped" in msg and "m" in msg for msg in warnings), log


BAD = [("f_pwm", 0.0, "f_pwm"), ("f_pwm", -1e3, "f_pwm"), ("t_dead", 25e-6, "t_dead"),
       ("t_dead", 40e-6, "t_dead"), ("t_dead", -1e-6, "t_dead"), ("L", -1e-3, "inductance L"),
       ("L", 0.0, "inductance L"), ("R", -1.0, "resistance R"), ("Vdc", -12.0, "Vdc"),
       ("Kt", 0.0, "torque constant Kt"), ("Kt", -13.4e-3, "torque constant Kt")]


def init_failure(path, params):
    """The FMUError of an initialization with `params` that is expected to fail (None if not)."""
    try:
        Plant.open(path, params).free()
    except FMUError as exc:
        return exc
    return None


@pytest.mark.parametrize("model", [PWM, AVG, GATE])
@pytest.mark.parametrize("name,value,named", BAD)
def test_bad_parameter_rejected_at_initialization(fmu, model, name, value, named):
    if model == GATE and name in ("f_pwm", "t_dead"):
        pytest.skip("GateDrive has no PWM parameters")
    exc = init_failure(fmu(model), {name: value})
    assert isinstance(exc, FMUError), exc
    assert exc.status == 3 and exc.function == "fmi2EnterInitializationMode"     # fmi2Error
    errors = [msg for msg in exc.log if msg.startswith(("[ERROR]", "[FATAL]"))]
    assert any(named in msg for msg in errors), exc.log

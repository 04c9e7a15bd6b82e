"""Acceptance tests of issue 11: PWMDrive against an exact reference of its circuit.

The reference (``pwm_reference.py`` next to this file) is written from the Modelica sources,
independent of servolab: closed-form 2x2 exponentials of the (i, w_m) system per switching
interval, gate edges at their exact instants, diode switchings at the roots of the exact
solution, Modelica's event iteration for the diode states.  It is checked here first (the
Modelica bridge equations, scipy's solve_ivp with events, the energy balance, the averaged
steady state), then the FMU is compared with it after 0.2 s, and the FMU's step size is shown
not to change its values.  The compiled reference of ``benchmarks/pwm_speed.py`` (the same
method written in C, ``benchmarks/pwm_reference.c``), against which the FMU's speed is judged,
is checked against this one.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from servolab import Plant

PWM = "ServoLab.Plants.PWMDrive"
STOP = 0.2
NAMES = ["i", "w_m", "phi_m"]
CASES = [(1, 0.5), (1, -0.3), (2, 0.5), (2, -0.3)]     # (pwm_mode, m)
IDS = ["bipolar-0.5", "bipolar-m0.3", "unipolar-0.5", "unipolar-m0.3"]


def _load(name, path):
    """A helper module, loaded from its file (works under every pytest import mode)."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module          # dataclasses look their module up while the class is made
        spec.loader.exec_module(module)
    return sys.modules[name]


ref = _load("servolab_test_pwm_reference", Path(__file__).with_name("pwm_reference.py"))
bench = _load("servolab_bench_pwm_reference", Path(__file__).parents[2] / "benchmarks" / "pwm_reference.py")


@pytest.fixture(scope="module")
def exact():
    """exact(pwm_mode, m) -> (final (i, w_m, phi_m), trace of pieces, Reference), computed once."""
    cache = {}

    def get(mode, m):
        if (mode, m) not in cache:
            r = ref.Reference(ref.Circuit(pwm_mode=mode))
            trace = []
            x, _ = r.simulate(STOP, m, trace=trace)
            cache[mode, m] = (np.array(x), trace, r)
        return cache[mode, m]

    return get


# ---- the reference itself ------------------------------------------------------------------

@pytest.mark.parametrize("mode,m", CASES, ids=IDS)
def test_reference_bridge_solves_the_modelica_equations(exact, mode, m):
    """Every mode the run met: v_arm and the diodes' s from the Thevenin form equal the
    solution of the element laws of IdealSwitch.mo/IdealDiode.mo plus KCL (10x10)."""
    _, _, r = exact(mode, m)
    for mo in r._modes.values():
        for i in (-2.0, -2.4e-5, 0.0, 3e-5, 1.5):
            v_arm, s = ref.modelica_bridge(r.c, mo.gates, mo.diodes, i)
            assert mo.V_th - mo.R_th * i == pytest.approx(v_arm, rel=1e-12, abs=1e-12)
            assert np.array(mo.s0) + np.array(mo.s1) * i == pytest.approx(s, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("mode,m", CASES, ids=IDS)
@pytest.mark.parametrize("start", [0.0, 0.1], ids=["from-rest", "steady"])
def test_reference_matches_solve_ivp(exact, mode, m, start):
    """20 PWM periods, from rest and from the reference's state at 0.1 s (where the current
    crosses zero twice per period): exponentials and roots against DOP853 at rtol 1e-13."""
    r = ref.Reference(ref.Circuit(pwm_mode=mode))
    x0, d0 = r.simulate(start, m)
    n = 20
    x_exp, _ = r.simulate(start + n * r.c.T, m, x0=x0, t_start=start, diodes=d0)
    x_ivp = ref.solve_ivp_reference(r, m, x0, d0, n)
    scale = np.abs([x_exp[0], x_exp[1], x_exp[2] - x0[2]])
    err = np.abs(np.subtract(x_ivp, x_exp)) / scale
    assert err.max() < 1e-11, err


@pytest.mark.parametrize("mode,m", CASES, ids=IDS)
def test_reference_energy_balance(exact, mode, m):
    """Over 0.2 s: int v_arm*i = magnetic + kinetic energy + int R*i^2 + int damper; and the
    supply's energy = the bridge's losses + the armature's."""
    x, trace, r = exact(mode, m)
    c = r.c
    q = ref.gauss_integrals(trace, c)
    stored = 0.5 * c.L * x[0] ** 2 + 0.5 * c.J * x[1] ** 2
    motor = q["arm"] - stored - q["R"] - q["damper"]
    bridge = q["supply"] - q["bridge"] - q["arm"]
    assert abs(motor) < 1e-10 * q["R"], (motor, q)
    assert abs(bridge) < 1e-10 * q["supply"], (bridge, q)
    assert q["time"] == pytest.approx(STOP, rel=1e-14)


@pytest.mark.parametrize("mode,m", CASES, ids=IDS)
def test_reference_averaged_steady_state(exact, mode, m):
    """Last 2 ms (40 periods, steady state): mean v_arm = m*Vdc up to the bridge's Ron drops;
    mean i = (mean v_arm - Kt*mean w)/R; the averaged drive's speed Kt*v/(Kt^2 + R*b/r^2)."""
    _, trace, r = exact(mode, m)
    c = r.c
    q = ref.gauss_integrals([p for p in trace if p[0] >= STOP - 2e-3 - 1e-12], c)
    i, w, v = q["i"] / q["time"], q["w"] / q["time"], q["v_arm"] / q["time"]
    damping = c.b / c.r**2
    assert q["time"] == pytest.approx(2e-3, rel=1e-9)
    assert v == pytest.approx(m * c.Vdc, abs=4 * c.Ron * 2.5)          # |i| < 2.5 A, 2 Ron in the path
    assert i == pytest.approx((v - c.Kt * w) / c.R, rel=1e-7)           # residual: L*(i(end) - i(start))
    assert c.Kt * i == pytest.approx(damping * w, rel=1e-5)             # residual: J*dw/dt of the decay
    assert w == pytest.approx(c.Kt * v / (c.Kt**2 + c.R * damping), rel=1e-6)
    assert w == pytest.approx(c.Kt * m * c.Vdc / (c.Kt**2 + c.R * damping), rel=1e-3)


@pytest.mark.parametrize("mode,m", CASES, ids=IDS)
def test_compiled_benchmark_reference_agrees(exact, mode, m):
    """benchmarks/pwm_reference.c (the speed benchmark's floor) after 0.2 s, in one call and in
    1 ms calls, within 1e-10 relative of this reference."""
    x, _, _ = exact(mode, m)
    stepped = bench.Reference(pwm_mode=mode)
    for k in range(1, 201):
        stepped.advance_to(k * 1e-3, m)
    for y in (bench.simulate(STOP, m, pwm_mode=mode), stepped.states()):
        err = np.abs(np.array(y) - x) / np.abs(x)
        assert err.max() < 1e-10, f"relative errors (i, w_m, phi_m): {err}"


def test_compiled_benchmark_reference_with_dead_time_and_triangle_carrier():
    """The C reference's gate schedule with a triangle carrier and 1 us dead time per leg."""
    x, _ = ref.Reference(ref.Circuit(carrier=2, t_dead=1e-6)).simulate(0.05, 0.4)
    y = bench.simulate(0.05, 0.4, carrier=2, t_dead=1e-6)
    err = np.abs(np.array(y) - np.array(x)) / np.abs(np.array(x))
    assert err.max() < 1e-10, f"relative errors (i, w_m, phi_m): {err}"


# ---- the FMU against the reference ---------------------------------------------------------

@pytest.mark.parametrize("mode,m", CASES, ids=IDS)
def test_fmu_matches_exact_reference_after_0_2_s(fmu, exact, mode, m):
    """i, w_m, phi_m at t = 0.2 s (4000 PWM periods, constant m) within 1e-8 relative."""
    with Plant.open(fmu(PWM), dict(m=m, pwm_mode=mode)) as d:
        d.step_to(STOP)
        y = d.get(NAMES)
    x, _, _ = exact(mode, m)
    err = np.abs(y - x) / np.abs(x)
    assert err.max() < 1e-8, f"relative errors (i, w_m, phi_m): {err}, FMU {y}, exact {x}"


def test_fmu_edges_do_not_depend_on_the_step_size(fmu):
    """The values at every 1 ms over 5 ms from 1 ms steps and from 1 us steps agree to 1e-10."""
    coarse_times = [k / 1e3 for k in range(1, 6)]
    fine_times = [n / 1e6 for n in range(1, 5001)]          # n/1e6 at n = 1000k is the float k/1e3
    with Plant.open(fmu(PWM), dict(m=0.5)) as d:
        coarse = d.sample(coarse_times, NAMES)
    with Plant.open(fmu(PWM), dict(m=0.5)) as d:
        fine = d.sample(fine_times, NAMES)[999::1000]
    err = np.abs(coarse - fine) / np.abs(fine)
    assert err.max() < 1e-10, f"relative differences (rows: 1..5 ms; i, w_m, phi_m): {err}"

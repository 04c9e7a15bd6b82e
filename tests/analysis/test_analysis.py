"""servolab.analysis: step metrics, linearization, exact discretization with delay,
predicted vs co-simulated sampled loops.

Expected values never come from servolab.analysis itself:

* step metrics: ``control.step_info`` on the same data;
* linearization: the closed-form VoltageDrive model written here from the plant
  equations (README):  L di/dt = u - R i - Kt w_m,
  (Im + Il/r^2) dw_m/dt = Kt i - (b/r^2) w_m + tau_ext/r, dphi_m/dt = w_m;
* discretization with delay: ``control.c2d`` (ZOH) at a finer period that
  divides both Ts and the delay, run as a multirate recursion written here;
* sampled loops: that closed-form plant, ``control.c2d`` and the controller's
  difference equation written here (cross-checked against the controller's
  ``transfer_function()``), closed with ``control.feedback``.
"""

import math

import control
import numpy as np
import pytest

from servolab import analysis

MODEL = "ServoLab.Plants.VoltageDrive"
P = dict(R=1.9, L=65e-6, Kt=13.4e-3, Im=5.8e-7, r=66.0, Il=2e-3, b=1e-2)


def closed_form_plant(**changes):
    """Continuous VoltageDrive, states (i, w_m, phi_m), inputs (u, tau_ext),
    outputs (phi_l, w_m, i, w_l)."""
    p = dict(P, **changes)
    R, L, Kt, Im, r, Il, b = (p[k] for k in ("R", "L", "Kt", "Im", "r", "Il", "b"))
    J = Im + Il / r**2
    A = np.array([[-R / L, -Kt / L, 0.0],
                  [Kt / J, -b / r**2 / J, 0.0],
                  [0.0, 1.0, 0.0]])
    B = np.array([[1 / L, 0.0], [0.0, 1 / (r * J)], [0.0, 0.0]])
    C = np.array([[0.0, 0.0, 1 / r], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1 / r, 0.0]])
    return control.ss(A, B, C, np.zeros((4, 2)), inputs=["u", "tau_ext"],
                      outputs=["phi_l", "w_m", "i", "w_l"])


def pos_plant(**changes):
    """u -> phi_l of the closed form."""
    return closed_form_plant(**changes)[0, 0]


# ------------------------------------------------------------------ step metrics

def _underdamped(dt=None):
    sys = control.tf([100.0], [1.0, 6.0, 100.0])      # zeta = 0.3
    if dt:
        sys = control.c2d(sys, dt)
    return sys


@pytest.mark.parametrize("case", ["continuous", "discrete", "offset", "negative", "overdamped"])
def test_step_metrics_consistent_with_step_info(case):
    t = np.linspace(0, 3, 3001)
    y0, scale = 0.0, 1.0
    if case == "discrete":
        t = np.arange(0, 3, 0.01)
        y = control.step_response(_underdamped(0.01), t).outputs
    elif case == "overdamped":
        y = control.step_response(control.tf([4.0], [1.0, 5.0, 4.0]), t).outputs
    else:
        y = control.step_response(_underdamped(), t).outputs
    if case == "offset":
        y0, scale = 0.7, 2.5
    if case == "negative":
        scale = -0.3
    y = y0 + scale * np.asarray(y)
    ref = y0 + scale
    for thr, lim in [(0.02, (0.1, 0.9)), (0.05, (0.05, 0.95))]:
        m = analysis.step_metrics(t, y, reference=ref, initial_value=y0,
                                  settling_threshold=thr, rise_limits=lim)
        info = control.step_info(y - y0, t, SettlingTimeThreshold=thr, RiseTimeLimits=lim)
        assert m.rise_time == pytest.approx(info["RiseTime"], rel=1e-12, abs=1e-15)
        assert m.settling_time == pytest.approx(info["SettlingTime"], rel=1e-12)
        assert m.overshoot == pytest.approx(info["Overshoot"], rel=1e-9, abs=1e-12)
        assert m.undershoot == pytest.approx(info["Undershoot"], rel=1e-9, abs=1e-12)
        assert m.peak_time == pytest.approx(info["PeakTime"], rel=1e-12)
        assert m.peak == pytest.approx(info["Peak"], rel=1e-12)
        assert m.settling_min - y0 == pytest.approx(info["SettlingMin"], rel=1e-12)
        assert m.settling_max - y0 == pytest.approx(info["SettlingMax"], rel=1e-12)
        assert m.steady_state_error == pytest.approx(ref - y[-1], abs=1e-15)
    if case in ("continuous", "discrete"):
        # zeta = 0.3: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 37.2 %
        assert m.overshoot == pytest.approx(100 * math.exp(-math.pi * 0.3 / math.sqrt(0.91)),
                                            rel=2e-3)


def test_step_metrics_given_final_value_and_unsettled():
    t = np.linspace(0, 1, 101)
    y = 1 - np.exp(-3 * t)          # not settled at t = 1 relative to final value 1
    m = analysis.step_metrics(t, y, reference=1.0, final_value=1.0)
    info = control.step_info(y, t, yfinal=1.0)
    assert m.rise_time == pytest.approx(info["RiseTime"])
    assert math.isnan(m.settling_time) and math.isnan(info["SettlingTime"])
    assert m.steady_state_error == pytest.approx(0.0)
    flat = analysis.step_metrics(t, np.zeros_like(t))
    assert math.isnan(flat.rise_time) and math.isnan(flat.overshoot)


# ------------------------------------------------------------------ linearization

@pytest.mark.parametrize("changes", [{}, {"R": 1.2, "Il": 5e-3}])
def test_linearize_matches_closed_form(fmu, changes):
    path = fmu(MODEL)
    outs = ["phi_l", "w_m", "i", "w_l"]
    lin = analysis.linearize(path, ["u", "tau_ext"], outs, start_values=changes)
    assert lin.isctime(strict=True)
    assert set(lin.state_labels) == {"load.phi", "load.w", "motor.inductor.i"}
    ref = closed_form_plant(**changes)
    p = dict(P, **changes)
    # eigenvalues: 0 and the two of the electro-mechanical 2-state model
    R, L, Kt, Im, r, Il, b = (p[k] for k in ("R", "L", "Kt", "Im", "r", "Il", "b"))
    J = Im + Il / r**2
    tr, det = -(R / L + b / r**2 / J), (R * b / r**2 + Kt**2) / (L * J)
    disc = math.sqrt(tr**2 - 4 * det)
    expected = np.sort([0.0, (tr - disc) / 2, (tr + disc) / 2])
    got = np.sort(np.linalg.eigvals(lin.A).real)
    assert np.max(np.abs(np.linalg.eigvals(lin.A).imag)) < 1e-9
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-6)
    # DC gains of the speed and current channels (phi integrates; not in these channels)
    den = R * b / r**2 + Kt**2
    expected_dc = {("w_m", 0): Kt / den, ("i", 0): (b / r**2) / den,
                   ("w_l", 1): R / (r**2 * den), ("i", 1): -Kt / (r * den)}
    iphi = list(lin.state_labels).index("load.phi")
    keep = [k for k in range(3) if k != iphi]
    assert np.all(lin.A[:, iphi] == 0)              # nothing depends on the angle
    Ar, Br = lin.A[np.ix_(keep, keep)], lin.B[keep, :]
    for (name, ii), value in expected_dc.items():
        Cr = lin.C[outs.index(name), keep]
        dc = -(Cr @ np.linalg.solve(Ar, Br[:, ii]))
        assert dc == pytest.approx(value, rel=1e-7), (name, ii)
    # frequency responses of every channel (basis independent)
    f = np.array([0.3, 3.0, 30.0, 300.0, 3000.0, 30000.0])
    for io in range(len(outs)):
        for ii in range(2):
            g = analysis.evaluate_frequency_response(lin[io, ii], f)[2]
            e = analysis.evaluate_frequency_response(ref[io, ii], f)[2]
            np.testing.assert_allclose(g, e, rtol=1e-7, atol=1e-12 * np.max(np.abs(e)))


def test_linearize_operating_point_and_errors(fmu):
    path = fmu(MODEL)
    lin = analysis.linearize(path, ["u"], ["phi_l"],
                             operating_point={"load.w": 2.0, "motor.inductor.i": 0.5, "u": 3.0})
    ref = pos_plant()
    f = np.array([1.0, 100.0])
    np.testing.assert_allclose(analysis.evaluate_frequency_response(lin, f)[2],
                               analysis.evaluate_frequency_response(ref, f)[2], rtol=1e-7)
    with pytest.raises(analysis.AnalysisError, match="nosuch"):
        analysis.linearize(path, ["nosuch"], ["phi_l"])
    with pytest.raises(analysis.AnalysisError, match="phi_l"):
        analysis.linearize(path, ["phi_l"], ["phi_l"])
    with pytest.raises(analysis.AnalysisError, match="directional"):
        analysis.linearize(path, ["u"], ["phi_l"], method="directional")


# ------------------------------------------------------------------ discretization

def _fine_sim(plant_c, Ts, n_sub, d_sub, u):
    """Independent: ZOH c2d at Ts/n_sub, input u[k] acting from t_k + d_sub*Ts/n_sub on."""
    fine = control.c2d(plant_c, Ts / n_sub, "zoh")
    A, B, C = (np.atleast_2d(np.asarray(M, float)) for M in (fine.A, fine.B, fine.C))
    x = np.zeros(A.shape[0])
    held = 0.0
    y = []
    N = len(u)
    # fine-step j covers [j h, (j+1) h); command k applies at fine index k*n_sub + d_sub
    apply = {k * n_sub + d_sub: u[k] for k in range(N)}
    for j in range(N * n_sub):
        if j % n_sub == 0:
            y.append((C @ x).item())
        if j in apply:
            held = apply[j]
        x = A @ x + B[:, 0] * held
    return np.array(y)


@pytest.mark.parametrize("Ts,delay_frac,n_sub,d_sub", [
    (1e-3, 0.0, 1, 0), (1e-3, 1.0, 1, 1), (1e-3, 0.5, 2, 1), (1e-3, 0.3, 10, 3),
    (0.25e-3, 0.5, 2, 1), (4e-3, 1.5, 2, 3), (1e-3, 2.0, 1, 2),
])
def test_discretize_with_delay_matches_fine_zoh(Ts, delay_frac, n_sub, d_sub):
    plant = pos_plant()
    Pd = analysis.discretize(plant, Ts, delay_frac * Ts)
    assert Pd.dt == pytest.approx(Ts) and not np.any(Pd.D)
    rng = np.random.default_rng(3)
    u = rng.normal(size=60)
    k = np.arange(60)
    y = control.forced_response(Pd, timepts=k * Ts, inputs=u).outputs
    y_ref = _fine_sim(plant, Ts, n_sub, d_sub, u)
    scale = np.max(np.abs(y_ref))
    np.testing.assert_allclose(y, y_ref, atol=1e-9 * scale)


def test_discretize_one_sample_delay_is_pure_shift():
    plant = pos_plant()
    Ts = 1e-3
    zoh = control.c2d(plant, Ts, "zoh")
    d1 = analysis.discretize(plant, Ts, Ts)
    f = np.array([1.0, 50.0, 400.0])
    z = np.exp(2j * np.pi * f * Ts)
    np.testing.assert_allclose(analysis.evaluate_frequency_response(d1, f)[2],
                               analysis.evaluate_frequency_response(zoh, f)[2] / z, rtol=1e-9)
    np.testing.assert_allclose(analysis.evaluate_frequency_response(
        analysis.discretize(plant, Ts, 0.0), f)[2],
        analysis.evaluate_frequency_response(zoh, f)[2], rtol=1e-9)


# ------------------------------------------------------------------ sampled loops vs co-simulation

KP, KD, TF = 350.0, 1.6, 2e-4
STEP = 0.02


def _pd(Ts, setpoint=STEP):
    from servolab.control import PD
    return PD(KP, KD, Ts, setpoint=setpoint, measurement="phi_l", command="u",
              derivative_filter=TF)


def _hand_pd_tfs(Ts):
    """C_r, C_y of the PD as documented (derivative on measurement, backward difference
    with filter): u = kp (r - y) - kd/(Tf+T) (z-1)/(z-a) y."""
    a = TF / (TF + Ts)
    bd = KD / (TF + Ts)
    c_r = control.tf([KP], [1.0], dt=Ts)
    c_y = control.tf([KP], [1.0], dt=Ts) + control.tf([bd, -bd], [1.0, -a], dt=Ts)
    return c_r, c_y


def _independent_plant_d(Ts, frac):
    """u[k] -> y[k] of the closed-form plant for delay frac*Ts, frac in {0, 1/2, 1},
    from control.c2d (ZOH) at Ts/2: the half-period input u[k-1] then u[k]."""
    fine = control.c2d(pos_plant(), Ts / 2, "zoh")
    Ph, Gh, C = (np.asarray(M, float) for M in (fine.A, fine.B, fine.C))
    n = Ph.shape[0]
    if frac == 0.0:
        A, B, Cd = Ph @ Ph, Ph @ Gh + Gh, C
    else:
        G0, G1 = (Gh, Ph @ Gh) if frac == 0.5 else (np.zeros_like(Gh), Ph @ Gh + Gh)
        A = np.block([[Ph @ Ph, G1], [np.zeros((1, n)), np.zeros((1, 1))]])
        B = np.vstack([G0, [[1.0]]])
        Cd = np.hstack([C, [[0.0]]])
    return control.ss(A, B, Cd, [[0.0]], Ts)


def _simulate_pd_loop(Ts, frac, n):
    """Independent sampled-loop recursion: fine ZOH model at Ts/2, the PD difference
    equation of the controller's documentation, command of t_k applied at t_k + frac*Ts."""
    fine = control.c2d(pos_plant(), Ts / 2, "zoh")
    Ph, Gh, C = (np.asarray(M, float) for M in (fine.A, fine.B, fine.C))
    a, bd = TF / (TF + Ts), KD / (TF + Ts)
    x = np.zeros(Ph.shape[0])
    held, pending = 0.0, None
    d_prev, y_prev = 0.0, None
    ys, us = [], []
    shift = int(round(2 * frac))                # apply after `shift` half periods
    for _ in range(n):
        y = float((C @ x)[0])
        y_prev = y if y_prev is None else y_prev
        d = a * d_prev - bd * (y - y_prev)
        u = KP * (STEP - y) + d
        d_prev, y_prev = d, y
        ys.append(y)
        us.append(u)
        for half in range(2):
            if half == shift:
                held = u
            elif shift == 2 and half == 0 and pending is not None:
                held = pending
            x = Ph @ x + Gh[:, 0] * held
        pending = u
    return np.array(ys), np.array(us)


def test_pd_transfer_function_is_the_documented_difference_equation():
    Ts = 1e-3
    c_r, c_y = _hand_pd_tfs(Ts)
    pd = _pd(Ts)
    z = np.exp(2j * np.pi * np.array([1.0, 30.0, 300.0]) * Ts)
    np.testing.assert_allclose(pd.transfer_function("feedback")(z), c_y(z), rtol=1e-12)
    np.testing.assert_allclose(pd.transfer_function("setpoint")(z), c_r(z), rtol=1e-12)


@pytest.mark.parametrize("frac", [0.0, 0.5, 1.0])
def test_prediction_matches_independent_construction(frac):
    """analysis.predict_loop / predict_step vs the independent recursion and the
    independent c2d-at-Ts/2 plant closed with control.feedback."""
    Ts, n = 1e-3, 200
    y_ref, u_ref = _simulate_pd_loop(Ts, frac, n)
    pred = analysis.predict_loop(pos_plant(), _pd(Ts), Ts, frac * Ts)
    t, y, u = analysis.predict_step(pred, n, STEP)
    np.testing.assert_allclose(y, y_ref, atol=1e-9 * STEP)
    np.testing.assert_allclose(u, u_ref, atol=1e-9 * KP * STEP)
    # the same loop closed by python-control from the independent plant
    c_r, c_y = _hand_pd_tfs(Ts)
    Pd = _independent_plant_d(Ts, frac)
    T = control.feedback(Pd, c_y) * c_r
    y_pc = control.forced_response(T, timepts=t, inputs=np.full(n, STEP)).outputs
    np.testing.assert_allclose(y_ref, y_pc, atol=1e-9 * STEP)


@pytest.mark.parametrize("frac", [0.0, 0.5, 1.0])
def test_cosimulated_samples_match_prediction(fmu, frac):
    """Acceptance: ideal sensing, PD position loop on VoltageDrive: result.samples
    within 0.5 % of the step of the python-control discrete prediction at every sample,
    for delay = 0, Ts/2, Ts."""
    from servolab.sim import cosim

    Ts, stop = 1e-3, 0.2
    res = cosim.cosimulate(fmu(MODEL), _pd(Ts), stop_time=stop, delay=frac * Ts)
    s = res.samples
    n = len(s)
    assert n == int(round(stop / Ts)) + 1
    np.testing.assert_allclose(s["time"], np.arange(n) * Ts, atol=1e-12)
    # expected: closed-form plant, c2d at Ts/2, the documented PD (independent of analysis)
    c_r, c_y = _hand_pd_tfs(Ts)
    T = control.feedback(_independent_plant_d(Ts, frac), c_y) * c_r
    y_exp = control.forced_response(T, timepts=s["time"], inputs=np.full(n, STEP)).outputs
    err = np.max(np.abs(s["phi_l"] - y_exp)) / STEP
    print(f"delay = {frac:g} Ts: max sample error {100 * err:.3g} % of the step")
    assert err < 0.005
    # the tolerance separates the delays: predictions for other delays are far off
    for other in (0.0, 0.5, 1.0):
        if other != frac:
            T_o = control.feedback(_independent_plant_d(Ts, other), c_y) * c_r
            y_o = control.forced_response(T_o, timepts=s["time"], inputs=np.full(n, STEP)).outputs
            assert np.max(np.abs(s["phi_l"] - y_o)) / STEP > 0.02
    # step metrics of the co-simulated samples agree with control.step_info
    m = analysis.step_metrics(s["time"], s["phi_l"], reference=STEP)
    info = control.step_info(s["phi_l"], s["time"])
    assert m.overshoot == pytest.approx(info["Overshoot"], rel=1e-9)
    assert m.rise_time == pytest.approx(info["RiseTime"])
    assert m.settling_time == pytest.approx(info["SettlingTime"])
    assert m.overshoot > 1.0 and abs(m.steady_state_error) < 1e-4 * STEP


def test_cosimulated_bode_matches_prediction(fmu):
    """Acceptance: co-simulated closed-loop and loop-gain points within 0.5 dB / 3 deg of
    the prediction below a third of the Nyquist frequency (Ts = 1 ms, delay Ts/2)."""
    Ts, frac = 1e-3, 0.5
    f = np.array([2.0, 10.0, 30.0, 80.0, 160.0])
    assert f.max() < 0.5 / Ts / 3
    meas = analysis.measure_frequency_response(
        fmu(MODEL), _pd(Ts, setpoint=0.0), f, measured="phi_l", command="u",
        delay=frac * Ts, reference_amplitude=0.01, injection_amplitude=0.5)
    c_r, c_y = _hand_pd_tfs(Ts)
    Pd = _independent_plant_d(Ts, frac)
    z = np.exp(2j * np.pi * f * Ts)
    T = (control.feedback(Pd, c_y) * c_r)(z)
    L = (c_y * Pd)(z)
    worst_db, worst_deg = 0.0, 0.0
    for got, exp in ((meas.closed_loop_complex, T), (meas.loop_gain_complex, L)):
        db = np.abs(20 * np.log10(np.abs(got) / np.abs(exp)))
        deg = np.abs(np.degrees(np.angle(got / exp)))
        worst_db, worst_deg = max(worst_db, db.max()), max(worst_deg, deg.max())
    print(f"Bode: max deviation {worst_db:.3g} dB, {worst_deg:.3g} deg")
    assert worst_db < 0.5 and worst_deg < 3.0
    # and the analysis prediction of the same loop agrees with the independent one
    pred = analysis.predict_loop(pos_plant(), _pd(Ts), Ts, frac * Ts)
    np.testing.assert_allclose(analysis.evaluate_frequency_response(
        pred.closed_loop[0, 0], f)[2], T, rtol=1e-8)
    np.testing.assert_allclose(analysis.evaluate_frequency_response(pred.loop_gain, f)[2],
                               L, rtol=1e-8)
    # magnitude/phase arrays are consistent with the complex values
    np.testing.assert_allclose(meas.loop_gain_mag, np.abs(meas.loop_gain_complex))
    assert meas.closed_loop_mag[0] == pytest.approx(1.0, abs=0.01)


def test_margins_and_stability_against_independent_loop():
    """Phase margin / stability of the prediction vs python-control on the independent loop."""
    for Ts, frac in ((1e-3, 0.0), (1e-3, 1.0), (4e-3, 1.0)):
        c_r, c_y = _hand_pd_tfs(Ts)
        Pd = _independent_plant_d(Ts, frac)
        pred = analysis.predict_loop(pos_plant(), _pd(Ts), Ts, frac * Ts)
        T = control.feedback(Pd, c_y)
        stable = bool(np.all(np.abs(T.poles()) < 1))
        assert pred.stable == stable
        gm, pm, *_ = control.stability_margins(c_y * Pd)
        assert pred.margins()[1] == pytest.approx(pm, abs=0.05)
    assert not analysis.predict_loop(pos_plant(), _pd(4e-3), 4e-3, 4e-3).stable


def test_pid_loop_prediction_minimal_and_matches_cosimulation(fmu):
    """PID (integrator shared by C_r and C_y): the controller state space is minimal
    (integrator + derivative filter), the predicted loop is stable, and the
    co-simulated samples follow it; expected values from the independent loop
    (closed-form plant, c2d at Ts/2, hand-written PID transfer functions)."""
    from servolab.control import PID
    from servolab.sim import cosim

    Ts, frac, ki = 1e-3, 0.5, 7000.0
    pid = PID(KP, ki, KD, Ts, setpoint=STEP, measurement="phi_l", command="u",
              derivative_filter=TF)
    K = analysis.controller_state_space(pid, Ts)
    assert K.nstates == 2
    c_r, c_y = _hand_pd_tfs(Ts)
    integ = control.tf([ki * Ts, 0.0], [1.0, -1.0], dt=Ts)
    c_r, c_y = c_r + integ, c_y + integ
    z = np.exp(2j * np.pi * np.array([0.5, 20.0, 200.0]) * Ts)
    np.testing.assert_allclose(K[0, 0](z), c_r(z), rtol=1e-9)
    np.testing.assert_allclose(K[0, 1](z), -c_y(z), rtol=1e-9)
    pred = analysis.predict_loop(pos_plant(), pid, Ts, frac * Ts)
    assert pred.stable
    res = cosim.cosimulate(fmu(MODEL), pid, stop_time=0.3, delay=frac * Ts)
    s = res.samples
    T = control.feedback(_independent_plant_d(Ts, frac), c_y) * c_r
    y_exp = control.forced_response(T, timepts=s["time"], inputs=np.full(len(s), STEP)).outputs
    assert np.max(np.abs(s["phi_l"] - y_exp)) / STEP < 0.005
    t, y, _ = analysis.predict_step(pred, len(s), STEP)
    np.testing.assert_allclose(y, y_exp, atol=1e-8 * STEP)

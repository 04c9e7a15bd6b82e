"""Behaviour of the FMUs of the small test models in tests/models/.

For every model: Model Exchange (fmpy CVode, tight tolerance) and
Co-Simulation (embedded solver of the FMU) agree with the closed form written
here from the model's equations, and with rumoca 0.10.2's own simulation
(tests/reference/*.csv); parameters set through start_values propagate to
the derived parameters and start values; validate_fmu finds nothing.

Expected values never come from servolab: closed forms (numpy/scipy) or
rumoca's independent simulator.
"""

import math
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.linalg import expm
from scipy.special import lambertw

ME_RTOL = 1e-8
CS_RTOL = 1e-6


# ---------------------------------------------------------------------------
# closed forms: f(t, p) -> {variable: array}; p holds the parameter values
# ---------------------------------------------------------------------------

def cf_aliases(t, p):
    x = p["x0"] * np.exp(-t / p["tau"])
    return {"x": x, "a": x, "b": -x, "c": -p["k"] * x, "d": np.full_like(t, 3.0), "e": -x,
            "y1": x, "y2": -p["k"] * x, "y3": 3.0 - (p["k"] + 1.0) * x}


def cf_geared(t, p):
    r, J1, J2, d, T = p["ratio"], p["J1"], p["J2"], p["d"], p["T"]
    te = (J2 + r**2 * J1) / d          # reflected to the output: J*dw2/dt = r*T - d*w2
    wf = r * T / d
    w2 = wf * (1.0 - np.exp(-t / te))
    phi2 = wf * (t - te * (1.0 - np.exp(-t / te)))
    return {"w2": w2, "phi2": phi2, "w1": r * w2}


def cf_bridge(t, p):
    V0, C4 = p["V0"], p["C4"]
    R1, R2, R3, R4, R5 = (p[f"r{k}.R"] for k in range(1, 6))
    G1, G2, G3, G4, G5 = 1 / R1, 1 / R2, 1 / R3, 1 / R4, 1 / R5
    # steady state, capacitor open: nodal analysis of nodes B and C
    vB_ss, vC_ss = np.linalg.solve([[G1 + G2 + G5, -G5], [-G5, G3 + G4 + G5]],
                                   [G1 * V0, G3 * V0])
    par = lambda *rs: 1.0 / sum(1.0 / r for r in rs)  # noqa: E731
    Rth = par(R3, R4, R5 + par(R1, R2))                # seen by the capacitor
    te = C4 * Rth
    vC = vC_ss * (1.0 - np.exp(-t / te))
    vB = (G1 * V0 + G5 * vC) / (G1 + G2 + G5)
    return {"vB": vB, "vC": vC, "i5": (vB - vC) / R5, "_vB_ss": vB_ss, "_vC_ss": vC_ss}


def cf_diode(t, p):
    Is, Vt, R = p["Is"], p["Vt"], p["R"]
    vs = p["V1"] + (p["V2"] - p["V1"]) * t
    # Is*(exp(vd/Vt) - 1) = (vs - vd)/R solved with the Lambert W function
    i = Vt / R * np.real(lambertw(Is * R / Vt * np.exp((vs + Is * R) / Vt))) - Is
    return {"i": i, "v_d": vs - R * i}


def cf_switched_rc(t, p):
    U, t_on, RC = p["U"], p["t_on"], p["R"] * p["C"]
    on = t >= t_on
    v = np.where(on, U * (1.0 - np.exp(-np.maximum(t - t_on, 0.0) / RC)), 0.0)
    u = np.where(on, U, 0.0)
    return {"v": v, "i": (u - v) / p["R"]}


def cf_noevent(t, p):
    x0, c, a = p["x0"], p["c"], p["a"]
    t1 = (x0 - c) / a
    x = np.where(t <= t1, x0 - a * t, c * np.exp(-a * np.maximum(t - t1, 0.0) / c))
    return {"x_out": x, "y_out": np.minimum(t, t1), "s": np.where(x > c, 1.0, -1.0)}


def cf_vector_matrix(t, p):
    A = np.array([[p["A[1,1]"], p["A[1,2]"]], [p["A[2,1]"], p["A[2,2]"]]])
    B = np.array([p["B[1]"], p["B[2]"]])
    C = np.array([[p["C[1,1]"], p["C[1,2]"]], [p["C[2,1]"], p["C[2,2]"]]])
    x0 = np.array([p["x0[1]"], p["x0[2]"]])
    Ainv_B = np.linalg.solve(A, B * p["u"])
    X = np.array([expm(A * tk) @ x0 + (expm(A * tk) - np.eye(2)) @ Ainv_B for tk in t])
    Y = X @ C.T
    return {"x[1]": X[:, 0], "x[2]": X[:, 1], "y[1]": Y[:, 0], "y[2]": Y[:, 1],
            "n2": np.sum(X * X, axis=1)}


def pb_derived(p):
    p1, n = p["p1"], p["n"]
    p2 = 2 * p1
    p3 = p2 + p1
    p4 = n * p3 / p2
    return {"p2": p2, "p3": p3, "p4": p4, "p5": p4 - p1}


def cf_bindings(t, p):
    q = pb_derived(p)
    p1 = p["p1"]
    x = q["p2"] / p1 + (q["p3"] - q["p2"] / p1) * np.exp(-p1 * t)
    return {"y1": x, "y2": q["p5"] * x + q["p4"]}


# name: closed form, default parameters, stop time, ME output interval (mostly
# the dt of the rumoca reference; both are chosen so that no output instant
# falls on a state event, where the closed form of a discontinuous output is
# ambiguous), CS communication step (likewise), variables compared, parameter
# changes for the start_values test
MODELS = {
    "Aliases": dict(
        cf=cf_aliases, T=2.0, dt=0.005, cs=0.1,
        params=dict(tau=0.5, k=2.5, x0=1.0),
        vars=["y1", "y2", "y3", "x", "a", "b", "c", "d", "e"],
        change=[dict(tau=0.25, k=1.5, x0=2.0), dict(k=-1.0)]),
    "GearedInertias": dict(
        cf=cf_geared, T=3.0, dt=0.01, cs=0.1,
        params=dict(J1=0.01, J2=0.5, ratio=10.0, d=1.5, T=1.0),
        vars=["w1", "w2", "phi2"],
        change=[dict(ratio=5.0), dict(J1=0.02, J2=0.3, d=0.7, T=-2.0, ratio=3.0)]),
    "ResistorBridge": dict(
        cf=cf_bridge, T=1.0, dt=0.0025, cs=0.02,
        params={"V0": 10.0, "C4": 1e-3, "r1.R": 100.0, "r2.R": 200.0, "r3.R": 300.0,
                "r4.R": 400.0, "r5.R": 500.0},
        vars=["vB", "vC", "i5"],
        change=[{"V0": 20.0, "C4": 2e-3, "r5.R": 250.0},
                # r3.R also sets the initial value of the selected state r3.i (vC(0) = 0)
                {"r1.R": 150.0, "r2.R": 120.0, "r3.R": 80.0, "r4.R": 900.0, "V0": -3.0}]),
    "DiodeResistor": dict(
        cf=cf_diode, T=1.0, dt=0.0025, cs=0.05,
        params=dict(Is=1e-12, Vt=0.025, R=100.0, V1=-2.0, V2=2.0),
        vars=["i", "v_d"],
        change=[dict(R=50.0, Vt=0.03), dict(Is=1e-9, V1=-1.0, V2=3.0)]),
    "SwitchedRC": dict(
        cf=cf_switched_rc, T=0.2, dt=0.0005, cs=0.1,
        params=dict(U=5.0, t_on=0.05, R=1000.0, C=2e-5),
        vars=["v", "i"], jumps=["i"],
        change=[dict(t_on=0.07), dict(U=-2.0, R=500.0, C=1e-4)]),
    "NoEvent": dict(
        cf=cf_noevent, T=3.0, dt=0.006, cs=0.15,
        params=dict(x0=2.0, c=1.0, a=1.0),
        vars=["x_out", "y_out", "s"], jumps=["s"],
        change=[dict(x0=3.0, c=0.5, a=2.0)]),
    "VectorMatrix": dict(
        cf=cf_vector_matrix, T=5.0, dt=0.01, cs=0.1,
        params={"A[1,1]": 0.0, "A[1,2]": 1.0, "A[2,1]": -4.0, "A[2,2]": -0.8,
                "B[1]": 0.0, "B[2]": 4.0, "C[1,1]": 1.0, "C[1,2]": 0.0,
                "C[2,1]": 0.5, "C[2,2]": 1.0, "x0[1]": 0.0, "x0[2]": 1.0, "u": 1.0},
        vars=["y[1]", "y[2]", "n2", "x[1]", "x[2]"],
        change=[{"u": 2.0, "x0[1]": 1.0, "A[2,1]": -9.0, "C[2,1]": -1.0},
                {"B[1]": 1.0, "C[1,2]": 2.0, "A[1,1]": -0.5, "x0[2]": -2.0}]),
    "ParameterBindings": dict(
        cf=cf_bindings, T=2.0, dt=0.005, cs=0.1,
        params=dict(p1=2.0, n=3),
        vars=["y1", "y2"],
        change=[dict(p1=3.0, n=4), dict(p1=0.5)]),
}


def closed_form(model, t, changes=None):
    """Closed form of `model` at the times t; at a repeated time (an event
    recorded twice) the first sample gets the value just before it."""
    spec = MODELS[model]
    p = dict(spec["params"], **(changes or {}))
    t = np.asarray(t, dtype=float)
    te = t.copy()
    dup = np.nonzero(np.diff(t) == 0.0)[0]
    te[dup] = np.nextafter(t[dup], -np.inf)
    return spec["cf"](te, p)


_RESULTS = {}


def simulate(fmu, model, fmi_type, changes=None):
    """Cached fmpy simulate_fmu of `model` (ME: CVode rtol 1e-8 on the
    reference grid; CS: fmpy's step loop with the model's CS step)."""
    key = (model, fmi_type, tuple(sorted((changes or {}).items())))
    if key not in _RESULTS:
        spec = MODELS[model]
        me = fmi_type == "ModelExchange"
        _RESULTS[key] = fmpy.simulate_fmu(
            str(fmu(model)), fmi_type=fmi_type, stop_time=spec["T"],
            output_interval=spec["dt"] if me else spec["cs"],
            relative_tolerance=ME_RTOL if me else CS_RTOL,
            start_values=dict(changes or {}), output=spec["vars"])
    return _RESULTS[key]


def kind(model, var, what):
    """Summary group of a comparison; outputs with jumps are kept apart."""
    return what + (" (jump signal)" if var in MODELS[model].get("jumps", ()) else "")


def check_against_closed_form(tube, model, res, label, changes=None, group=None):
    t = res["time"]
    ref = closed_form(model, t, changes)
    for var in MODELS[model]["vars"]:
        tube(model, f"{label} {var} vs closed form", t, ref[var], t, res[var],
             kind=kind(model, var, f"{group or label}/closed form"))


# ---------------------------------------------------------------------------
# generic tests over all models
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("model", list(MODELS))
def test_validate_fmu(fmu, model):
    problems = validate_fmu(str(fmu(model)))
    assert problems == [], problems


@pytest.mark.parametrize("model", list(MODELS))
def test_model_exchange_matches_closed_form(fmu, tube, model):
    res = simulate(fmu, model, "ModelExchange")
    assert res["time"][-1] == pytest.approx(MODELS[model]["T"])
    check_against_closed_form(tube, model, res, "ME")


@pytest.mark.parametrize("model", list(MODELS))
def test_co_simulation_matches_closed_form(fmu, tube, model):
    res = simulate(fmu, model, "CoSimulation")
    spec = MODELS[model]
    assert len(res) == round(spec["T"] / spec["cs"]) + 1
    check_against_closed_form(tube, model, res, "CS")


@pytest.mark.parametrize("model", list(MODELS))
def test_model_exchange_matches_rumoca(fmu, tube, reference, model):
    ref = reference(model)
    res = simulate(fmu, model, "ModelExchange")
    assert ref["time"][-1] == pytest.approx(MODELS[model]["T"])
    for var in MODELS[model]["vars"]:
        if var in ref:
            tube(model, f"ME {var} vs rumoca", ref["time"], ref[var], res["time"], res[var],
                 kind=kind(model, var, "ME/rumoca"))


@pytest.mark.parametrize("model", list(MODELS))
def test_co_simulation_matches_rumoca(fmu, tube, reference, model):
    ref = reference(model)
    res = simulate(fmu, model, "CoSimulation")
    # compare at the communication points (the CS trace is coarse)
    t = res["time"]
    for var in MODELS[model]["vars"]:
        if var in ref:
            y_ref = np.interp(t, ref["time"], ref[var])
            tube(model, f"CS {var} vs rumoca", t, y_ref, t, res[var],
                 kind=kind(model, var, "CS/rumoca"))


@pytest.mark.parametrize("model", list(MODELS))
def test_rumoca_reference_matches_closed_form(tube, reference, model):
    """The rumoca traces are themselves checked against the closed forms, so a
    disagreement elsewhere points at the FMU, not at the reference."""
    ref = reference(model)
    cf = closed_form(model, ref["time"])
    for var in MODELS[model]["vars"]:
        if var in ref:
            tube(model, f"rumoca {var} vs closed form", ref["time"], cf[var],
                 ref["time"], ref[var], kind=kind(model, var, "rumoca/closed form"))


CHANGES = [(m, k) for m in MODELS for k in range(len(MODELS[m]["change"]))]


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
@pytest.mark.parametrize("model,index", CHANGES, ids=[f"{m}-{k}" for m, k in CHANGES])
def test_changed_parameters_follow(fmu, tube, model, index, fmi_type):
    """Parameters set through start_values propagate to bound parameters and
    to start values bound to parameters (closed form with the new values)."""
    changes = MODELS[model]["change"][index]
    res = simulate(fmu, model, fmi_type, changes)
    short = "ME" if fmi_type == "ModelExchange" else "CS"
    check_against_closed_form(tube, model, res, f"{short} with {changes}", changes,
                              group=f"{short} changed params")
    # the change really changed the response (the test is not vacuous)
    default = closed_form(model, res["time"])
    moved = max(np.max(np.abs(res[v] - default[v])) / max(np.max(np.abs(default[v])), 1e-300)
                for v in MODELS[model]["vars"])
    assert moved > 0.01, moved


# ---------------------------------------------------------------------------
# model-specific checks
# ---------------------------------------------------------------------------

def test_aliases_final_value(fmu):
    res = simulate(fmu, "Aliases", "ModelExchange")
    # fmpy's CVode uses atol = rtol*nominal = 1e-8 for x (from 1 down to 0.018):
    # its global error is a few atol, so compare absolutely
    x_end = math.exp(-4.0)                       # documented: 0.0183156389
    assert res["y1"][-1] == pytest.approx(x_end, abs=1e-7)
    assert res["y2"][-1] == pytest.approx(-2.5 * x_end, abs=2.5e-7)
    assert res["y3"][-1] == pytest.approx(3.0 - 3.5 * x_end, abs=3.5e-7)
    assert np.all(res["d"] == 3.0)


def test_resistor_bridge_static_values(fmu):
    """Initial (capacitor shorted) and steady (capacitor open) node values."""
    res = simulate(fmu, "ResistorBridge", "ModelExchange")
    cf = closed_form("ResistorBridge", np.array([0.0]))
    # documented values, re-derived independently here
    assert cf["_vB_ss"] == pytest.approx(6.5806452, rel=1e-7)
    assert cf["_vC_ss"] == pytest.approx(5.9354839, rel=1e-7)
    assert res["vC"][0] == pytest.approx(0.0, abs=1e-12)
    assert res["vB"][0] == pytest.approx(100 / 17, rel=1e-9)  # V0*G1/(G1+G2+G5), vC = 0
    assert res["i5"][0] == pytest.approx(0.2 / 17, rel=1e-9)  # vB/R5
    # long after the transient (te = 0.1316 s, t = 1 s: exp(-7.6) = 5e-4)
    te = 1e-3 * (1 / (1 / 300 + 1 / 400 + 1 / (500 + 200 / 3)))
    assert te == pytest.approx(0.13161290, rel=1e-7)
    decay = math.exp(-1.0 / te)
    assert res["vC"][-1] == pytest.approx(cf["_vC_ss"] * (1 - decay), rel=1e-7)


def test_diode_resistor_documented_points(fmu):
    res = simulate(fmu, "DiodeResistor", "ModelExchange")
    assert res["i"][-1] == pytest.approx(1.4156638e-2, rel=1e-6)
    assert res["v_d"][-1] == pytest.approx(0.58433624, rel=1e-7)
    assert res["i"][0] == pytest.approx(-1e-12, rel=1e-6)


def test_parameter_bindings_derived_values(fmu):
    """The calculated parameters p2..p5 as read from the FMU follow p1 and n."""
    for changes in ({}, {"p1": 3.0, "n": 4}):
        res = fmpy.simulate_fmu(str(fmu("ParameterBindings")), fmi_type="ModelExchange",
                                stop_time=0.1, output_interval=0.05, start_values=changes,
                                output=["p2", "p3", "p4", "p5", "y1"])
        expected = pb_derived(dict(MODELS["ParameterBindings"]["params"], **changes))
        for name, value in expected.items():
            assert res[name][0] == pytest.approx(value, rel=1e-12), (changes, name)
        assert res["y1"][0] == pytest.approx(expected["p3"], rel=1e-12)


def test_geared_inertias_documented_values(fmu):
    res = simulate(fmu, "GearedInertias", "ModelExchange")
    t = res["time"]
    wf = 10.0 / 1.5
    np.testing.assert_allclose(res["w2"], wf * (1 - np.exp(-t)), rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(res["w1"], 10.0 * res["w2"], rtol=1e-12, atol=1e-12)


def test_noevent_indicator_switches_once(fmu):
    res = simulate(fmu, "NoEvent", "ModelExchange")
    t, s = res["time"], res["s"]
    assert set(np.unique(s)) == {1.0, -1.0}
    t_switch = t[np.argmax(s < 0)]
    assert t_switch == pytest.approx(1.0, abs=1e-6)   # t1 = (x0 - c)/a
    assert np.all(s[t < 1.0 - 1e-6] == 1.0) and np.all(s[t > 1.0 + 1e-6] == -1.0)


# ---------------------------------------------------------------------------
# SwitchedRC: time event inside a Co-Simulation step
# ---------------------------------------------------------------------------

def _rc_cs_loop(plant, tolerance, step=0.1, stop=0.2, t_on=None):
    """Explicit doStep loop; returns [(t, v)] at the communication points."""
    rc = plant("SwitchedRC")
    rc.initialize(None if t_on is None else {"t_on": t_on}, tolerance=tolerance)
    times = np.arange(round(stop / step) + 1) * step
    v = np.concatenate([rc.get(["v"]), rc.sample(times[1:], ["v"])[:, 0]])
    return list(zip(times.tolist(), v.tolist()))


def _rc_analytic(t, t_on=0.05, U=5.0, RC=0.02):
    return 0.0 if t < t_on else U * (1.0 - math.exp(-(t - t_on) / RC))


def cf_sampled_bridge(t, V0=10.0, C4=1e-4, R2=50.0, T=0.05, R1=100.0, R3=300.0, R4=400.0, R5=500.0):
    """SampledBridge's node potentials: per sampling interval the capacitor relaxes to the
    Thevenin voltage of node C, the intervals chained at their ends."""
    vC_start, vB, vC = 0.0, np.empty_like(t), np.empty_like(t)
    for k in range(1, int(t[-1] / T) + 2):
        Rs = R2 * (1 + abs(k - 10))
        gB = 1 / R1 + 1 / Rs + 1 / R5
        # node C with the capacitor open: (V0 - vC)/R3 + (vB - vC)/R5 = vC/R4, vB from node B
        Vth = (V0 / R3 + V0 / (R1 * R5 * gB)) / (1 / R3 + 1 / R4 + 1 / R5 - 1 / (R5 * R5 * gB))
        Rth = 1 / (1 / R3 + 1 / R4 + 1 / (R5 + 1 / (1 / R1 + 1 / Rs)))
        inside = (t >= (k - 1) * T) & (t < k * T)
        tau = t[inside] - (k - 1) * T
        vC[inside] = Vth + (vC_start - Vth) * np.exp(-tau / (C4 * Rth))
        vB[inside] = (V0 / R1 + vC[inside] / R5) / gB
        vC_start = Vth + (vC_start - Vth) * math.exp(-T / (C4 * Rth))
    return vB, vC


def test_matrix_of_a_discrete_real_keeps_its_factors_by_their_entries(plant, fmu):
    """SampledBridge's matrix reads a discrete Real, so its factors are kept in slots found again by
    their entries; its 10 values (down and up again) are more than the 8 slots, so slots are
    reused for other entries: the results agree with the closed form (they do not where a
    reused slot keeps the factors of its earlier matrix)."""
    source = zipfile.ZipFile(fmu("SampledBridge")).read("sources/model.c").decode()
    assert source.count("sl_lu_cache(") == 1          # the search path, not a slot per mode
    t = np.arange(0.0037, 1.0, 0.0125)                # no sample on an event (k*T)
    p = plant("SampledBridge")
    p.initialize()
    got = p.sample(t, ["vB", "vC"])
    vB, vC = cf_sampled_bridge(t)
    np.testing.assert_allclose(got[:, 0], vB, rtol=1e-7)
    np.testing.assert_allclose(got[:, 1], vC, rtol=1e-7, atol=1e-9)


def test_switched_rc_event_inside_cs_step(plant):
    """t_on = 0.05 lies inside the first 0.1 s step.  If the step ignored the
    event (switching at 0 or 0.1), v(0.1) would be 4.97 or 0 instead of 4.5896.

    The switching time is recovered from v(0.1) by inverting the analytic
    response: t_sw = 0.1 + RC*ln(1 - v/U).  Its error is the integration
    error of v amplified by dt_sw/dv = RC/(U - v) = 0.049 s/V, so the check
    |t_sw - 0.05| <= 1e-9 needs |dv| <~ 2e-8 V (4e-9 relative): it holds only
    with a tight solver tolerance (1e-10 here; with 1e-6 the bound would be
    about 2.5e-7 s, dominated by the integrator, not by the event location).
    """
    U, RC = 5.0, 0.02
    out = dict(_rc_cs_loop(plant, tolerance=1e-10))
    v1, v2 = out[0.1], out[0.2]
    assert v1 == pytest.approx(4.5895753, rel=1e-7)   # documented value
    assert v1 == pytest.approx(_rc_analytic(0.1), rel=1e-6)
    assert v2 == pytest.approx(_rc_analytic(0.2), rel=1e-6)
    t_sw = 0.1 + RC * math.log(1.0 - v1 / U)
    t_sw2 = 0.2 + RC * math.log(1.0 - v2 / U)
    print(f"SwitchedRC located switching time from v(0.1): {t_sw!r} "
          f"(error {t_sw - 0.05:.3g} s); from v(0.2): {t_sw2!r} (error {t_sw2 - 0.05:.3g} s)")
    assert abs(t_sw - 0.05) <= 1e-9, t_sw
    # v(0.2) is 1.4e-4 V from U, so dt_sw/dv = 36 s/V there: only a coarse check
    assert abs(t_sw2 - 0.05) <= 1e-6, t_sw2


def test_switched_rc_t_on_parameter_moves_the_switch(plant, fmu):
    """t_on = 0.07 set before initialization: the FMU switches at 0.07.
    (rumoca 0.10.2's simulator gets this only half right: with
    params={'t_on': 0.07} it still stops for a time event at the declared
    0.05, records no event at 0.07 - its output row at 0.07 still has u = 0
    and the first u = 5 is at the next output point 0.071 - although its
    trace of v follows the new t_on to ~2e-6.)"""
    U, RC = 5.0, 0.02
    out = dict(_rc_cs_loop(plant, tolerance=1e-10, t_on=0.07))
    assert out[0.1] == pytest.approx(_rc_analytic(0.1, t_on=0.07), rel=1e-6)
    assert out[0.2] == pytest.approx(_rc_analytic(0.2, t_on=0.07), rel=1e-6)
    t_sw = 0.1 + RC * math.log(1.0 - out[0.1] / U)
    assert abs(t_sw - 0.07) <= 1e-9, t_sw
    # ME: nothing happens before 0.07, the switch is recorded at 0.07
    res = fmpy.simulate_fmu(str(fmu("SwitchedRC")), fmi_type="ModelExchange", stop_time=0.2,
                            output_interval=0.01, relative_tolerance=1e-10,
                            start_values={"t_on": 0.07}, output=["v", "i"])
    t = res["time"]
    assert np.all(res["v"][t < 0.07] == 0.0) and np.all(res["i"][t < 0.07] == 0.0)
    k = np.argmax(res["i"] > 0)
    assert t[k] == pytest.approx(0.07, abs=1e-12)
    assert res["i"][k] == pytest.approx(U / 1000.0, rel=1e-9)
    assert res["v"][-1] == pytest.approx(_rc_analytic(0.2, t_on=0.07), rel=1e-7)


@pytest.mark.parametrize("t_on", [0.0, 0.1, 0.2])
def test_switched_rc_event_on_communication_point(plant, t_on):
    """A time event at the start, at a communication point or at the stop
    time: u = U holds from time >= t_on on, so the outputs at t = t_on are the
    values after the switch (i = U/R, v continuous)."""
    U, R, RC = 5.0, 1000.0, 0.02
    rc = plant("SwitchedRC")
    rc.initialize({"t_on": t_on}, tolerance=1e-10)
    out = [(0.0, *rc.get(["v", "i"]))]
    out += [(t, *values) for t, values in zip((0.1, 0.2), rc.sample([0.1, 0.2], ["v", "i"]))]
    for t, v, i in out:
        v_exp = _rc_analytic(t, t_on=t_on, U=U, RC=RC)
        u_exp = U if t >= t_on else 0.0
        assert v == pytest.approx(v_exp, rel=1e-8, abs=1e-12), (t, v, v_exp)
        assert i == pytest.approx((u_exp - v_exp) / R, rel=1e-6, abs=1e-12), (t, i)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_noevent_starting_below_threshold(fmu, fmi_type):
    """x0 <= c: no event ever; x = x0*exp(-a*t/c), y stays 0, s = -1."""
    res = fmpy.simulate_fmu(str(fmu("NoEvent")), fmi_type=fmi_type, stop_time=2.0,
                            output_interval=0.25, relative_tolerance=1e-8,
                            start_values={"x0": 0.5}, output=["x_out", "y_out", "s"])
    t = res["time"]
    np.testing.assert_allclose(res["x_out"], 0.5 * np.exp(-t), rtol=1e-6, atol=1e-8)
    assert np.all(res["y_out"] == 0.0)
    assert np.all(res["s"] == -1.0)

"""Behaviour of the FMU of ServoLab.Plants.VoltageDrive.

Expected values come from the closed form of the linear model written here
from the equations of the plant (not from servolab):

    L di/dt               = u - R i - Kt w_m
    (Im + Il/r^2) dw_m/dt = Kt i - (b/r^2) w_m + tau_ext/r
    dphi_m/dt             = w_m
    w_l = w_m/r, phi_l = phi_m/r, tau_m = Kt i

solved exactly with a matrix exponential of the system augmented with the
constant inputs, and from rumoca 0.10.2's own simulation of the Modelica model
(tests/reference/VoltageDrive*.csv, written by make_references.py).
"""

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.linalg import expm

MODEL = "ServoLab.Plants.VoltageDrive"
NAME = "VoltageDrive"
OUTPUTS = ["i", "phi_m", "w_m", "phi_l", "w_l", "tau_m"]
DEFAULTS = dict(R=1.9, L=65e-6, Kt=13.4e-3, Im=5.8e-7, r=66.0, Il=2e-3, b=1e-2)
T_END = 0.1
ME_RTOL = 1e-8
CS_RTOL = 1e-6          # the model's experiment Tolerance


def closed_form(t, u=0.0, tau_ext=0.0, x0=(0.0, 0.0, 0.0), t0=0.0, **changes):
    """Outputs of the plant at the times t >= t0 for constant inputs, from the
    state x0 = (i, w_m, phi_m) at t0 (default: from rest at 0)."""
    p = dict(DEFAULTS, **changes)
    R, L, Kt, Im, r, Il, b = (p[k] for k in ("R", "L", "Kt", "Im", "r", "Il", "b"))
    J = Im + Il / r**2                      # load inertia reflected to the motor
    # z = [i, w_m, phi_m, 1]: the constant inputs enter through the last column
    M = np.array([
        [-R / L, -Kt / L, 0.0, u / L],
        [Kt / J, -b / r**2 / J, 0.0, tau_ext / r / J],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
    ])
    z0 = np.array([*x0, 1.0])
    Z = np.array([expm(M * (tk - t0)) @ z0 for tk in np.asarray(t, float)])
    i, w_m, phi_m = Z[:, 0], Z[:, 1], Z[:, 2]
    return {"i": i, "phi_m": phi_m, "w_m": w_m, "phi_l": phi_m / r, "w_l": w_m / r,
            "tau_m": Kt * i}


def check(tube, what, kind, t, res, cf):
    for var in OUTPUTS:
        tube(NAME, f"{what}: {var}", t, cf[var], t, res[var], kind=kind)


def cs_loop(plant, step, stop=T_END, u=None, tau_ext=None, before_init=None,
            tolerance=CS_RTOL):
    """Explicit doStep loop.  `before_init` values are set after instantiation
    (before initialization); `u`/`tau_ext` are set after initialization, at
    t = 0 (a step at t = 0).  Returns {name: array}."""
    plant.initialize(before_init, tolerance=tolerance)
    if u is not None:
        plant.set("u", u)
    if tau_ext is not None:
        plant.set("tau_ext", tau_ext)
    times = np.arange(int(round(stop / step)) + 1) * step
    rows = np.vstack([plant.get(OUTPUTS), plant.sample(times[1:], OUTPUTS)])
    data = np.column_stack([times, rows])
    out = {"time": data[:, 0]}
    out.update({name: data[:, j + 1] for j, name in enumerate(OUTPUTS)})
    return out


_ME = {}


def me(fmu, start_values, interval=2e-4, stop=T_END):
    """Cached Model Exchange run (fmpy CVode, rtol 1e-8)."""
    key = (tuple(sorted(start_values.items())), interval, stop)
    if key not in _ME:
        _ME[key] = fmpy.simulate_fmu(str(fmu(MODEL)), fmi_type="ModelExchange",
                                     stop_time=stop, output_interval=interval,
                                     relative_tolerance=ME_RTOL,
                                     start_values=dict(start_values), output=OUTPUTS)
    return _ME[key]


def test_validate_fmu(fmu):
    problems = validate_fmu(str(fmu(MODEL)))
    assert problems == [], problems


def test_closed_form_sanity():
    """The closed form reproduces the documented steady state (874 rad/s at 12 V)."""
    p = DEFAULTS
    cf = closed_form([2.0], u=12.0)
    w_ss = p["Kt"] * 12.0 / (p["R"] * p["b"] / p["r"]**2 + p["Kt"]**2)
    assert w_ss == pytest.approx(874, rel=1e-3)
    assert cf["w_m"][0] == pytest.approx(w_ss, rel=1e-9)


# ---------------------------------------------------------------------------
# u = 12 V step from rest, tau_ext = 0
# ---------------------------------------------------------------------------

def test_step_model_exchange(fmu, tube):
    res = me(fmu, {"u": 12.0})
    t = res["time"]
    check(tube, "ME u=12", "ME/closed form", t, res, closed_form(t, u=12.0))


@pytest.mark.parametrize("step", [1e-3, 1e-2])
def test_step_co_simulation(plant, tube, step):
    res = cs_loop(plant(MODEL), step, u=12.0)
    t = res["time"]
    assert len(t) == round(T_END / step) + 1
    check(tube, f"CS {step:g} s u=12", "CS/closed form", t, res, closed_form(t, u=12.0))


def test_step_matches_rumoca(fmu, plant, tube, reference):
    ref = reference("VoltageDriveStep12V")
    res = me(fmu, {"u": 12.0})
    for var in OUTPUTS:
        tube(NAME, f"ME u=12 vs rumoca: {var}", ref["time"], ref[var], res["time"], res[var],
             kind="ME/rumoca")
    cs = cs_loop(plant(MODEL), 1e-3, u=12.0)
    for var in OUTPUTS:
        y_ref = np.interp(cs["time"], ref["time"], ref[var])
        tube(NAME, f"CS 1 ms u=12 vs rumoca: {var}", cs["time"], y_ref, cs["time"], cs[var],
             kind="CS/rumoca")


@pytest.mark.parametrize("case,u,tau_ext", [("VoltageDriveStep12V", 12.0, 0.0),
                                            ("VoltageDriveTauExt", 0.0, 0.1)])
def test_rumoca_reference_matches_closed_form(tube, reference, case, u, tau_ext):
    """The rumoca traces agree with the closed form (so the reference is sound)."""
    ref = reference(case)
    cf = closed_form(ref["time"], u=u, tau_ext=tau_ext)
    for var in OUTPUTS:
        tube(NAME, f"rumoca {case}: {var} vs closed form", ref["time"], cf[var],
             ref["time"], ref[var], kind="rumoca/closed form")


# ---------------------------------------------------------------------------
# external torque, u = 0 (armature shorted through the source)
# ---------------------------------------------------------------------------

def test_external_torque_model_exchange(fmu, tube, reference):
    res = me(fmu, {"u": 0.0, "tau_ext": 0.1})
    t = res["time"]
    cf = closed_form(t, u=0.0, tau_ext=0.1)
    check(tube, "ME tau_ext=0.1", "ME/closed form", t, res, cf)
    assert np.min(cf["i"]) < -1e-3           # generator current: the test is not vacuous
    ref = reference("VoltageDriveTauExt")
    for var in OUTPUTS:
        tube(NAME, f"ME tau_ext=0.1 vs rumoca: {var}", ref["time"], ref[var], t, res[var],
             kind="ME/rumoca")


@pytest.mark.parametrize("step", [1e-3, 1e-2])
def test_external_torque_co_simulation(plant, tube, step):
    res = cs_loop(plant(MODEL), step, u=0.0, tau_ext=0.1)
    t = res["time"]
    check(tube, f"CS {step:g} s tau_ext=0.1", "CS/closed form", t, res,
          closed_form(t, u=0.0, tau_ext=0.1))


# ---------------------------------------------------------------------------
# parameters through start_values
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("param", list(DEFAULTS))
def test_parameter_change_follows(fmu, plant, tube, param):
    """Each top-level parameter x1.5: the response is the closed form with the
    new value (bindings motor.R = R, ..., gear.ratio = r, load.J = Il,
    bearing.d = b and the reflected inertia follow).  L only shapes the
    current rise (L/R = 34 us), so it is looked at over the first 0.4 ms."""
    new = {param: DEFAULTS[param] * 1.5}
    inputs = dict(u=12.0, tau_ext=0.05)
    stop, interval, cs_step = (4e-4, 2e-6, 1e-5) if param == "L" else (T_END, 5e-4, 1e-2)
    res = me(fmu, dict(new, **inputs), interval=interval, stop=stop)
    t = res["time"]
    cf = closed_form(t, **inputs, **new)
    check(tube, f"ME {param} x1.5", "ME changed params/closed form", t, res, cf)
    # the change is visible (not a vacuous test): some output moves by > 1 % of its range
    cf0 = closed_form(t, **inputs)
    moved = max(np.max(np.abs(cf[v] - cf0[v])) / np.max(np.abs(cf0[v])) for v in OUTPUTS)
    assert moved > 0.01, moved
    cs = cs_loop(plant(MODEL), cs_step, stop=stop, before_init=dict(new, **inputs))
    check(tube, f"CS {cs_step:g} s {param} x1.5", "CS changed params/closed form",
          cs["time"], cs, closed_form(cs["time"], **inputs, **new))


def test_all_parameters_changed_together(fmu, tube):
    new = {k: v * 1.5 for k, v in DEFAULTS.items()}
    res = me(fmu, dict(new, u=12.0), interval=5e-4)
    t = res["time"]
    check(tube, "ME all x1.5", "ME changed params/closed form", t, res,
          closed_form(t, u=12.0, **new))


def test_calculated_parameters_follow(fmu):
    """The bound (final) component parameters read from the FMU follow."""
    new = {k: v * 1.5 for k, v in DEFAULTS.items()}
    bound = {"motor.R": "R", "motor.L": "L", "motor.Kt": "Kt", "motor.Im": "Im",
             "motor.resistor.R": "R", "motor.inductor.L": "L", "motor.emf.Kt": "Kt",
             "motor.rotor.J": "Im", "gear.ratio": "r", "load.J": "Il", "bearing.d": "b"}
    res = fmpy.simulate_fmu(str(fmu(MODEL)), fmi_type="ModelExchange", stop_time=1e-3,
                            output_interval=5e-4, start_values=new, output=list(bound))
    for name, top in bound.items():
        assert res[name][0] == pytest.approx(new[top], rel=1e-15), name


# ---------------------------------------------------------------------------
# inputs, reset
# ---------------------------------------------------------------------------

def test_inputs_set_before_initialization_hold(fmu, plant, tube):
    """u and tau_ext set before initialization (never set again) act over the
    whole run: the response is the closed form of the constant inputs."""
    cf_args = dict(u=12.0, tau_ext=-0.05)
    cs = cs_loop(plant(MODEL), 1e-2, before_init={"u": 12.0, "tau_ext": -0.05})
    check(tube, "CS inputs before init", "CS/closed form", cs["time"], cs,
          closed_form(cs["time"], **cf_args))
    # the same through fmpy's start_values (ME and CS), no input signals
    for fmi_type in ("ModelExchange", "CoSimulation"):
        res = fmpy.simulate_fmu(str(fmu(MODEL)), fmi_type=fmi_type, stop_time=T_END,
                                output_interval=1e-3, relative_tolerance=1e-8,
                                start_values={"u": 12.0, "tau_ext": -0.05}, output=OUTPUTS)
        t = res["time"]
        kind = ("ME" if fmi_type == "ModelExchange" else "CS") + "/closed form"
        check(tube, f"{fmi_type} inputs as start values", kind, t, res, closed_form(t, **cf_args))


def test_inputs_hold_until_changed(plant, tube):
    """u = 12 V from t = 0, changed to u = -6 V, tau_ext = 0.1 at t = 0.05 (a
    communication point): piecewise closed form, restarted from the state at 0.05."""
    drive = plant(MODEL)
    step = 1e-3
    drive.initialize({"u": 12.0}, tolerance=CS_RTOL)
    rows = [[0.0] + list(drive.get(OUTPUTS))]
    for k in range(100):
        if k == 50:
            drive.set_values({"u": -6.0, "tau_ext": 0.1})
        rows.append([(k + 1) * step] + list(drive.sample([(k + 1) * step], OUTPUTS)[0]))
    data = np.array(rows)
    res = {"time": data[:, 0], **{n: data[:, j + 1] for j, n in enumerate(OUTPUTS)}}
    t = res["time"]
    first = closed_form(t[:51], u=12.0)
    x_mid = (first["i"][-1], first["w_m"][-1], first["phi_m"][-1])
    second = closed_form(t[50:], u=-6.0, tau_ext=0.1, x0=x_mid, t0=0.05)
    cf = {v: np.concatenate([first[v], second[v][1:]]) for v in OUTPUTS}
    check(tube, "CS 1 ms u 12 -> -6 at 0.05", "CS/closed form", t, res, cf)
    assert res["w_m"][-1] < 0.5 * res["w_m"][50]      # the change acted


def test_reset_then_rerun_is_identical(plant):
    drive = plant(MODEL)
    first = cs_loop(drive, 1e-3, u=12.0, tau_ext=0.02)
    drive.reset()
    second = cs_loop(drive, 1e-3, u=12.0, tau_ext=0.02)
    for var in ["time"] + OUTPUTS:
        np.testing.assert_array_equal(first[var], second[var], err_msg=var)
    # reset restored the inputs' start values (0): a run without setting them stays at rest
    drive.reset()
    rest = cs_loop(drive, 1e-2)
    for var in OUTPUTS:
        assert np.all(rest[var] == 0.0), var
    # and a reset after changing parameters restores the defaults
    drive.reset()
    cs_loop(drive, 1e-2, before_init={"R": 3.0, "r": 30.0}, u=12.0)
    drive.reset()
    third = cs_loop(drive, 1e-3, u=12.0, tau_ext=0.02)
    for var in ["time"] + OUTPUTS:
        np.testing.assert_array_equal(first[var], third[var], err_msg=var)

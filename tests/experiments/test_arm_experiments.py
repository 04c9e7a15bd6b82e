"""The arm experiments in quick mode: their files and key numbers against expectations
written here (seed equations, K_p^-1 F, the RL ripple, a sampled double integrator),
not taken from the experiments or from servolab.robot."""

import csv
import math

import numpy as np
import pytest

ARM = "ServoLab.Plants.TwoLinkArm"
# the plants' default arm (PartialTwoLinkArm)
L1, L2, LC1, LC2, M1, M2, I1, I2, G = 0.3, 0.25, 0.15, 0.125, 1.0, 0.6, 0.0075, 0.003125, 9.81


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def columns(path):
    header, rows = read_csv(path)
    out = {}
    for i, h in enumerate(header):
        vals = [r[i] for r in rows]
        try:
            out[h] = np.array([float(v) for v in vals])
        except ValueError:
            out[h] = vals
    return out


def check_png(path):
    assert path.exists() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def H(q2):
    c2 = math.cos(q2)
    h11 = M1 * LC1 ** 2 + I1 + M2 * (L1 ** 2 + LC2 ** 2 + 2 * L1 * LC2 * c2) + I2
    h12 = M2 * (LC2 ** 2 + L1 * LC2 * c2) + I2
    return np.array([[h11, h12], [h12, M2 * LC2 ** 2 + I2]])


def gravity(q1, q2):
    g2 = M2 * G * LC2 * math.cos(q1 + q2)
    return np.array([M1 * G * LC1 * math.cos(q1) + M2 * G * (L1 * math.cos(q1)) + g2, g2])


def test_arm_free_swing(fmu, tmp_path, experiment):
    mod = experiment("arm_free_swing")
    out = mod.run(tmp_path, quick=True, fmu=fmu(ARM))
    check_png(tmp_path / "arm_free_swing.png")
    col = columns(tmp_path / "arm_free_swing.csv")
    assert len(col["pose"]) == 3 and "stretched horizontal" in col["pose"]
    # FMU vs the closed form (tolerance 1e-10, 1 s) and energy conservation
    assert out["max_angle_error"] < 1e-6
    assert out["max_tube_ratio"] < 0.01
    assert out["max_energy_drift"] < 1e-6
    tr = columns(tmp_path / "arm_free_swing_traces.csv")
    t = tr["time"]
    assert t[-1] == pytest.approx(1.0) and len(t) == 501
    # released stretched and horizontal: the initial acceleration is -H(0)^-1 G(0, 0)
    qdd0 = -np.linalg.solve(H(0.0), gravity(0.0, 0.0))
    k = 3
    w_fmu = np.array([tr["pose0_w1_fmu"][k], tr["pose0_w2_fmu"][k]])
    assert w_fmu == pytest.approx(qdd0 * t[k], rel=2e-3)
    assert tr["pose0_q1_fmu"][0] == 0.0 and tr["pose0_q2_fmu"][0] == 0.0


def test_arm_tracking(fmu, tmp_path, experiment):
    mod = experiment("arm_tracking")
    out = mod.run(tmp_path, quick=True, fmu=fmu(ARM))
    check_png(tmp_path / "arm_tracking.png")
    header, rows = read_csv(tmp_path / "arm_tracking.csv")
    assert header[0] == "time" and len(rows) == 1001
    assert "computed_torque_coriolis2" in header and "PD_gravity_gravity1" in header
    m = out["metrics"]
    assert set(m) == {"independent PID", "PD + gravity", "computed torque"}
    err = {k: max(v["max_abs_e1_rad"], v["max_abs_e2_rad"]) for k, v in m.items()}
    # computed torque with an exact model at 1 kHz (issue 8: < 1e-3 rad); the model-free
    # loops do worse, the one without gravity compensation worst
    assert err["computed torque"] < 1e-3
    assert err["computed torque"] < err["PD + gravity"] < err["independent PID"]
    # at the end (0.4 s after the move) the arm is close to rest at q_end: every controller
    # holds it with G(q_end)
    g_end = gravity(*out["q_end"])
    for name in ("PD + gravity", "computed torque"):
        assert [m[name]["final_tau1_Nm"], m[name]["final_tau2_Nm"]] == pytest.approx(g_end, rel=2e-3)
    # (the PID's integrator is still taking over the gravity load)
    assert [m["independent PID"]["final_tau1_Nm"], m["independent PID"]["final_tau2_Nm"]] == \
        pytest.approx(g_end, abs=0.25)
    # gravity each joint sees at the last sample, the coupling terms vanish at rest
    col = columns(tmp_path / "arm_tracking.csv")
    assert col["computed_torque_gravity1"][-1] == pytest.approx(g_end[0], rel=1e-6)
    assert abs(col["computed_torque_coriolis1"][-1]) < 1e-8
    assert max(m["computed torque"]["max_coriolis_1_Nm"], m["computed torque"]["max_coriolis_2_Nm"]) > 0.05


def double_integrator_rho(kp, kd, T, full_delay):
    """Largest |pole| of e'' = u, u[k] = -kp e[k] - kd e'[k] under ZOH (applied at t_k or t_k+1)."""
    Phi = np.array([[1.0, T], [0.0, 1.0]])
    Gam = np.array([[T * T / 2], [T]])
    K = np.array([[kp, kd]])
    if not full_delay:
        A = Phi - Gam @ K
    else:
        A = np.block([[Phi, Gam], [-K, np.zeros((1, 1))]])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def test_arm_sampling(fmu, tmp_path, experiment):
    mod = experiment("arm_sampling")
    out = mod.run(tmp_path, quick=True, fmu=fmu(ARM))
    check_png(tmp_path / "arm_sampling.png")
    col = columns(tmp_path / "arm_sampling.csv")
    assert len(col["controller"]) == 8 and set(col["status"]) == {"ok"}
    # prediction (linearized FMU, exact ZOH + delay) and co-simulation agree everywhere,
    # the frozen-pose prediction along the path flags the runs that saturate during the move
    assert out["agree"]
    assert list(col["stable_pred_path"]) == [1 - s for s in col["saturated_move"]]
    stable = {(c, ts, fr): s for c, ts, fr, s in zip(col["controller"], col["sample_period_s"],
                                                   col["delay_fraction"], col["stable_cosim"])}
    assert stable[("PD + gravity", 1e-3, 0.0)] == stable[("PD + gravity", 1e-3, 1.0)] == 1
    assert stable[("PD + gravity", 8e-3, 0.0)] == stable[("PD + gravity", 8e-3, 1.0)] == 0
    assert all(stable[("computed torque", ts, fr)] == 1 for ts in (1e-3, 8e-3) for fr in (0.0, 1.0))
    # computed torque with an exact model: per joint a sampled double integrator with
    # Kp = w^2, Kd = 2w; its boundary with a full-period delay, found here by bisection
    # (the gravity stiffness acting between the samples moves the arm's by a few %)
    kp, kd = mod.CT_W ** 2, 2 * mod.CT_W
    lo, hi = 5e-3, 40e-3
    assert double_integrator_rho(kp, kd, lo, True) < 1 < double_integrator_rho(kp, kd, hi, True)
    while hi - lo > 1e-7:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if double_integrator_rho(kp, kd, mid, True) < 1 else (lo, mid)
    assert out["boundary"][("computed torque", 1.0)] == pytest.approx(lo, rel=0.06)
    assert out["boundary"][("computed torque", 0.0)] is None     # never unstable without delay
    assert double_integrator_rho(kp, kd, 40e-3, False) < 1
    # the tracking error of computed torque grows about linearly with Ts (ZOH of the feedforward)
    e = {(c, ts, fr): v for c, ts, fr, v in zip(col["controller"], col["sample_period_s"],
                                              col["delay_fraction"], col["max_abs_error_move_rad"])}
    ratio = e[("computed torque", 8e-3, 0.0)] / e[("computed torque", 1e-3, 0.0)]
    assert 5 < ratio < 11


def test_arm_compliance(fmu, tmp_path, experiment):
    mod = experiment("arm_compliance")
    out = mod.run(tmp_path, quick=True, fmu=fmu(ARM))
    check_png(tmp_path / "arm_compliance.png")
    col = columns(tmp_path / "arm_compliance.csv")
    assert len(col["F_x"]) == 2
    for k in range(2):
        K = np.array([[col["Kxx"][k], col["Kxy"][k]], [col["Kxy"][k], col["Kyy"][k]]])
        F = np.array([col["F_x"][k], col["F_y"][k]])
        dp = np.array([col["dx_measured_m"][k], col["dy_measured_m"][k]])
        lin = np.linalg.solve(K, F)          # K_p^-1 F, the stiffness law
        assert np.linalg.norm(dp - lin) / np.linalg.norm(lin) < 0.04
        assert np.linalg.norm(F) == pytest.approx(3.0)
    # the exact equilibrium of the control law within the settling left after 0.6 s
    assert out["max_rel_diff_exact"] < 2e-3
    # what is left of K_p^-1 F is second order: half the force, half the relative difference
    half = mod.run(tmp_path / "half", quick=True, fmu=fmu(ARM), force=1.5, directions=[90.0])
    full = [r for r in out["rows"] if r[5] > 1.0][0]
    assert half["rows"][0][12] == pytest.approx(full[12] / 2, rel=0.15)


def rl_ripple(m, Vdc, L, R, f):
    """Peak-to-peak ripple of a bipolar square wave (+-Vdc, duty (1+m)/2) into R-L, steady state."""
    d, T, tau = (1 + m) / 2, 1 / f, L / R
    a, b = math.exp(-d * T / tau), math.exp(-(1 - d) * T / tau)
    return 2 * Vdc / R * (1 - a) * (1 - b) / (1 - a * b)


def test_arm_pwm(fmu, tmp_path, experiment):
    mod = experiment("arm_pwm")
    mod.run(tmp_path, quick=True, fmu=fmu("ServoLab.Plants.TwoAxisRobotPWM"),
            fmu_averaged=fmu("ServoLab.Plants.TwoAxisRobotAveraged"))
    check_png(tmp_path / "arm_pwm.png")
    col = columns(tmp_path / "arm_pwm.csv")
    assert list(col["f_pwm_hz"]) == [10e3, 40e3]
    for k, f in enumerate(col["f_pwm_hz"]):
        for j in ("1", "2"):
            expected = rl_ripple(col[f"duty{j}_mean"][k], 12.0, 65e-6, 1.9 + 2e-3, f)
            assert col[f"ripple_i{j}_A"][k] == pytest.approx(expected, rel=0.04)
            assert col[f"ripple_i{j}_averaged_A"][k] < 1e-3 * expected
        # the velocity jitter is the torque ripple integrated by the arm's inertia
        ratio = col["tip_velocity_jitter_m_s"][k] / col["tip_velocity_jitter_estimate_m_s"][k]
        assert 0.8 < ratio < 1.3
        assert 0 < col["tip_jitter_m"][k] < 1e-6
    # 4x the frequency: velocity jitter down by 4x the ripple ratio, position jitter by more
    r = col["ripple_i1_A"][0] / col["ripple_i1_A"][1]
    vj = col["tip_velocity_jitter_m_s"][0] / col["tip_velocity_jitter_m_s"][1]
    assert vj == pytest.approx(4 * r, rel=0.2)
    assert col["tip_jitter_m"][0] / col["tip_jitter_m"][1] > vj

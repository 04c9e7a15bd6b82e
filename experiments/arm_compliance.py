"""Endpoint stiffness of the 2-link arm under compliance control: a force step on the tip.

``TwoLinkArm`` holds its tip at ``p_d`` under ``servolab.robot.ComplianceControl``
(joint stiffness ``K_q = Jᵀ K_p J`` about ``q_d = IK(p_d)``, endpoint damping,
exact gravity compensation, 1 kHz).  At ``t_step`` a force ``F`` (inputs
``F_x``, ``F_y``, world frame) is applied to the tip; once the arm has settled,
the static tip displacement is measured and compared with

* the stiffness law ``Δp = K_p⁻¹ F`` (lecture notes eq 9.2.12, first order), and
* the exact static equilibrium of the control law, ``K_q (q - q_d) = Jᵀ(q) F``
  solved for q by Newton (scipy ``fsolve``), ``Δp = FK(q) - p_d``: the difference
  from ``K_p⁻¹ F`` is the second-order term.

Forces of the same magnitude in several directions, for an isotropic and an
anisotropic (rotated) stiffness: the measured displacements trace the
compliance ellipse ``K_p⁻¹ F``.  Writes ``arm_compliance.png`` (tip responses
and the ellipse) and ``arm_compliance.csv`` (one row per run).

    python experiments/arm_compliance.py [out_dir] [--quick]
"""

import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import fsolve

import servolab
from servolab import examples, robot
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
ARM = robot.ArmParameters()
P_D = (0.35, 0.15)        # tip target [m]


def _rotated(k_major, k_minor, angle):
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s], [s, c]])
    return R @ np.diag([k_major, k_minor]) @ R.T


#: endpoint stiffnesses K_p [N/m]
STIFFNESSES = {"isotropic 400 N/m": np.diag([400.0, 400.0]),
               "anisotropic 800/200 N/m at 30 deg": _rotated(800.0, 200.0, math.radians(30))}
FORCE = 3.0               # N
HEADER = ["stiffness", "Kxx", "Kxy", "Kyy", "F_x", "F_y", "dx_measured_m", "dy_measured_m",
          "dx_linear_m", "dy_linear_m", "dx_exact_m", "dy_exact_m", "rel_diff_linear",
          "rel_diff_exact", "residual_speed_m_s"]


class ForceStep:
    """Wraps a controller and adds the tip force ``F`` from ``t_step`` on (inputs F_x, F_y)."""

    def __init__(self, controller, force, t_step):
        self.controller, self.force, self.t_step = controller, tuple(force), float(t_step)

    @property
    def sample_period(self):
        return self.controller.sample_period

    def reset(self):
        self.controller.reset()

    def __call__(self, t, y):
        out = dict(self.controller(t, y))
        on = t >= self.t_step - 1e-12
        out["F_x"], out["F_y"] = (self.force if on else (0.0, 0.0))
        return out


def damping_for(K, mass=0.6, zeta=0.8):
    """Endpoint damping D_p = 2 zeta sqrt(K m) (per principal direction of K)."""
    w, V = np.linalg.eigh(K)
    return V @ np.diag(2 * zeta * np.sqrt(w * mass)) @ V.T


def exact_displacement(K, F, p_d=P_D, arm=ARM):
    """Tip displacement at the static equilibrium K_q (q - q_d) = Jᵀ(q) F of the control law."""
    q_d = robot.inverse_kinematics(arm, p_d)
    J_d = robot.jacobian(arm, q_d)
    K_q = J_d.T @ K @ J_d
    q = fsolve(lambda q: K_q @ (q - q_d) - robot.jacobian(arm, q).T @ np.asarray(F), q_d,
               xtol=1e-12)
    return robot.tip_position(arm, q) - np.asarray(p_d)


def run(out_dir, show=False, quick=False, fmu=None, sample_period=1e-3, force=FORCE,
        directions=None, stiffnesses=None, t_step=0.2, settle=None):
    """Run the study; returns ``{"rows": rows, "max_rel_diff_linear": ..., "max_rel_diff_exact": ...}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("TwoLinkArm", MANIFEST, fmu)
    if directions is None:
        directions = [0.0, 90.0] if quick else list(np.arange(0.0, 360.0, 45.0))
    if stiffnesses is None:
        stiffnesses = ({k: v for k, v in list(STIFFNESSES.items())[1:]} if quick
                       else dict(STIFFNESSES))
    settle = float(settle if settle is not None else (0.6 if quick else 1.0))
    stop = t_step + settle
    q_d = robot.inverse_kinematics(ARM, P_D)
    start = {"q1_0": float(q_d[0]), "q2_0": float(q_d[1])}
    plt = pyplot(show)

    fig, (ax_t, ax_e) = plt.subplots(1, 2, figsize=(13, 5.5))
    rows = []
    for j, (label, K) in enumerate(stiffnesses.items()):
        K = np.asarray(K, float)
        D = damping_for(K)
        c = f"C{j}"
        for k, deg in enumerate(directions):
            F = force * np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
            ctrl = ForceStep(robot.ComplianceControl(K, sample_period, P_D, model=ARM, damping=D,
                                                     joint_damping=0.02), F, t_step)
            res = servolab.cosimulate(fmu, ctrl, stop_time=stop, start_values=start,
                                      output_interval=sample_period)
            s = res.samples
            t = s["time"]
            tail = t >= stop - 0.05
            dp = np.array([s["x"][tail].mean(), s["y"][tail].mean()]) - np.asarray(P_D)
            speed = float(np.hypot(s["vx"][tail], s["vy"][tail]).max())
            lin = np.linalg.solve(K, F)
            exact = exact_displacement(K, F)
            rel_lin = float(np.linalg.norm(dp - lin) / np.linalg.norm(lin))
            rel_ex = float(np.linalg.norm(dp - exact) / np.linalg.norm(exact))
            rows.append([label, K[0, 0], K[0, 1], K[1, 1], float(F[0]), float(F[1]),
                         float(dp[0]), float(dp[1]), float(lin[0]), float(lin[1]),
                         float(exact[0]), float(exact[1]), rel_lin, rel_ex, speed])
            if k == 0 or deg == 90.0:
                ax_t.plot(t, (s["x"] - P_D[0]) * 1e3, color=c, ls="-" if k == 0 else "--",
                          label=f"{label}, F at {deg:g} deg: dx")
                ax_t.plot(t, (s["y"] - P_D[1]) * 1e3, color=c, ls="-" if k == 0 else "--",
                          alpha=0.5, label=f"{label}, F at {deg:g} deg: dy")
            ax_e.plot(dp[0] * 1e3, dp[1] * 1e3, "o", color=c, ms=7,
                      label=f"{label}: measured" if k == 0 else None)
            ax_e.plot(exact[0] * 1e3, exact[1] * 1e3, "+", color="k", ms=9,
                      label="exact static equilibrium" if j == k == 0 else None)
            ax_e.annotate("", (dp[0] * 1e3, dp[1] * 1e3), xytext=(0, 0),
                          arrowprops=dict(arrowstyle="-", color=c, alpha=0.3))
        phi = np.linspace(0, 2 * np.pi, 200)
        ell = np.linalg.solve(K, force * np.array([np.cos(phi), np.sin(phi)]))
        ax_e.plot(ell[0] * 1e3, ell[1] * 1e3, color=c, lw=1, label=f"{label}: K_p^-1 F, |F| = "
                                                                    f"{force:g} N")
    ax_t.axvline(t_step, color="0.6", ls=":")
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("tip displacement [mm]")
    ax_t.legend(fontsize=7)
    ax_t.grid(True, alpha=0.3)
    ax_e.set_aspect("equal")
    ax_e.set_xlabel("dx [mm]")
    ax_e.set_ylabel("dy [mm]")
    ax_e.legend(fontsize=7)
    ax_e.grid(True, alpha=0.3)
    worst_lin = max(r[12] for r in rows)
    worst_ex = max(r[13] for r in rows)
    fig.suptitle(f"TwoLinkArm under compliance control at p_d = {P_D} m, {1 / sample_period:g} Hz: "
                 f"static tip displacement vs K_p^-1 F (worst {worst_lin * 100:.2g} %) and the "
                 f"exact equilibrium (worst {worst_ex:.2g})")
    save_figure(fig, out_dir / "arm_compliance.png", show)
    write_csv(out_dir / "arm_compliance.csv", HEADER, rows)
    print_table(["stiffness", "F_x", "F_y", "dx [mm]", "dy [mm]", "K^-1F x", "K^-1F y",
                 "rel vs K^-1F", "rel vs exact"],
                [[r[0], r[4], r[5], r[6] * 1e3, r[7] * 1e3, r[8] * 1e3, r[9] * 1e3, r[12], r[13]]
                 for r in rows])
    return {"rows": rows, "max_rel_diff_linear": worst_lin, "max_rel_diff_exact": worst_ex,
            "p_d": P_D}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    run(args[0] if args else "out/arm_compliance", quick="--quick" in sys.argv)

"""Switch-level PWMDrive vs duty-averaged AveragedDrive under the same controller.

1. Speed loop: a PI on the load speed w_l at 1 kHz commanding the duty m
   (``servolab.cosimulate``, ``servolab.control.PI``, output limits ±1), setpoint
   8 rad/s, then −5 rad/s at 0.15 s.  Run on PWMDrive with a sawtooth and with a
   triangle (centre-aligned) carrier at 20 kHz and on AveragedDrive.  The
   speeds agree; the sampled currents do not: with the sawtooth the 1 kHz
   sample falls on the period start, the ripple minimum, with the triangle on
   the middle of the off interval, where the current is close to its period
   mean (exactly for T_pwm << L/R) — the reason for centre-aligned PWM with
   synchronous current sampling.  Note: the difference in the loop also
   contains PWMDrive's one-period lag of leg 2 after each duty change (a known
   defect, see tests/test_pwm.py) and the one-PWM-period latency of a duty
   written at a period boundary.  The fine trace averaged over each 1 ms control period agrees
   with the averaged model.
2. Voltage step: constant m = 0.6 with a load torque tau_ext = −1 N·m; the
   PWM-period means of i and w_l at several instants against AveragedDrive.

Writes ``switched_vs_averaged.png``, ``switched_vs_averaged.csv`` (controller
samples of the three runs), ``switched_vs_averaged_step.csv`` (period means of
the voltage step) and prints the differences.

    python experiments/switched_vs_averaged.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import Plant, examples
from servolab.analysis import ripple
from servolab.control import PI
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"

TS, KP, KI = 1e-3, 0.3, 27.0          # PI on w_l [1/(rad/s)], [1/rad]; ~60 Hz bandwidth
F_PWM = 20e3
STEP_HEADER = ["time_s", "i_mean_switched_A", "i_mean_averaged_A", "i_rel_diff",
               "w_l_mean_switched", "w_l_mean_averaged", "w_l_rel_diff"]


def setpoint(t):
    return 8.0 if t < 0.15 else -5.0


def controller():
    return PI(KP, KI, TS, setpoint=setpoint, measurement="w_l", command="m", u_min=-1.0,
              u_max=1.0)


def window_means(trace, name, Ts, stop):
    """Mean of trace[name] over each control period [k·Ts, (k+1)·Ts) (trapezoid)."""
    t, y = trace["time"], trace[name]
    out = []
    for k in range(int(round(stop / Ts))):
        sel = (t >= k * Ts - 1e-12) & (t <= (k + 1) * Ts + 1e-12)
        out.append(np.trapezoid(y[sel], t[sel]) / Ts)
    return np.arange(len(out)) * Ts + Ts / 2, np.array(out)


def period_mean(drive, t0, T, n=200, names=("i", "w_l"), extra=()):
    """Period means of `names` over [t0, t0 + T] (trapezoid on n points plus the edges)."""
    drive.step_to(t0)
    t = np.concatenate([[t0], ripple.period_grid(t0, T, n, extra)])
    y = np.vstack([drive.get(list(names)), drive.sample(t[1:], list(names))])
    return np.trapezoid(y, t, axis=0) / T


def voltage_step(pwm_fmu, avg_fmu, times, m=0.6, tau_ext=-1.0):
    params = dict(m=m, tau_ext=tau_ext, f_pwm=F_PWM)
    T = 1 / F_PWM
    rows = []
    with Plant.open(pwm_fmu, params) as sw, Plant.open(avg_fmu, params) as av:
        ed = ripple.edges(m, 1, 1, T)
        for t0 in times:
            a = period_mean(sw, t0, T, extra=ed)
            b = period_mean(av, t0, T, n=20)
            rows.append([t0, a[0], b[0], a[0] / b[0] - 1, a[1], b[1], a[1] / b[1] - 1])
    return rows


def run(out_dir, show=False, fmu=None, avg_fmu=None, quick=False):
    """Run both studies; returns ``{"loop": {...differences...}, "step": rows}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pwm_fmu = examples.plant_fmu("PWMDrive", MANIFEST, fmu)
    avg_fmu = examples.plant_fmu("AveragedDrive", MANIFEST, avg_fmu)
    plt = pyplot(show)
    stop = 0.06 if quick else 0.3
    oi = 1 / F_PWM / 10

    runs = {}
    for key, path, carrier in (("sawtooth", pwm_fmu, 1), ("triangle", pwm_fmu, 2),
                               ("averaged", avg_fmu, 1)):
        runs[key] = servolab.cosimulate(path, controller(), stop_time=stop, output_interval=oi,
                                     start_values={"f_pwm": F_PWM, "carrier": carrier})
    av = runs["averaged"]
    w_ref = np.max(np.abs(av.samples["w_l"]))
    loop = {}
    means = {k: window_means(r.trace, "i", TS, stop) for k, r in runs.items()}
    i_scale = np.max(np.abs(means["averaged"][1]))
    for key in ("sawtooth", "triangle"):
        s = runs[key].samples
        loop[key] = {
            "w_l_max_diff_pct": float(np.max(np.abs(s["w_l"] - av.samples["w_l"])) / w_ref * 100),
            "m_max_diff": float(np.max(np.abs(s["m"] - av.samples["m"]))),
            "i_sample_max_diff_pct": float(np.max(np.abs(s["i"] - av.samples["i"])) / i_scale * 100),
            "i_window_mean_max_diff_pct": float(np.max(np.abs(means[key][1] - means["averaged"][1]))
                                                / i_scale * 100),
        }
    header = ["time_s", "setpoint"] + [f"{k}_{n}" for k in runs for n in ("w_l", "i", "m")]
    s0 = av.samples
    rows = [[float(s0["time"][j]), setpoint(float(s0["time"][j]))]
            + [float(runs[k].samples[n][j]) for k in runs for n in ("w_l", "i", "m")]
            for j in range(len(s0))]
    write_csv(out_dir / "switched_vs_averaged.csv", header, rows)

    step_times = (0.02, 0.05) if quick else (0.02, 0.05, 0.1, 0.2, 0.3)
    step = voltage_step(pwm_fmu, avg_fmu, step_times)
    write_csv(out_dir / "switched_vs_averaged_step.csv", STEP_HEADER, step)

    fig, axes = plt.subplots(3, 1, figsize=(11, 11), sharex=False)
    ax_w, ax_i, ax_z = axes
    colors = {"sawtooth": "C0", "triangle": "C2", "averaged": "k"}
    labels = {"sawtooth": "PWMDrive, sawtooth", "triangle": "PWMDrive, triangle",
              "averaged": "AveragedDrive"}
    for k, r in runs.items():
        s = r.samples
        ls = "--" if k == "averaged" else "-"
        ax_w.plot(s["time"] * 1e3, s["w_l"], ls, color=colors[k], lw=1.2, label=labels[k])
        ax_i.plot(means[k][0] * 1e3, means[k][1], ls, color=colors[k], lw=1.2,
                  label=f"{labels[k]}: 1 ms mean of i")
    ax_w.step(s0["time"] * 1e3, [setpoint(t) for t in s0["time"]], where="post", color="0.6",
              lw=0.9, label="setpoint")
    ax_w.set_ylabel("w_l [rad/s]")
    ax_w.set_title(f"PI speed loop at {1 / TS:g} Hz (kp = {KP}, ki = {KI}), f_pwm = "
                   f"{F_PWM / 1e3:g} kHz — max w_l difference: "
                   + ", ".join(f"{k} {v['w_l_max_diff_pct']:.2g} %" for k, v in loop.items()),
                   fontsize=10)
    ax_w.legend(fontsize=8)
    ax_i.set_ylabel("armature current [A]")
    ax_i.set_title("Current averaged over each control period", fontsize=10)
    ax_i.legend(fontsize=8)
    # zoom: fine trace and 1 kHz samples around a constant-speed stretch
    tz0 = min(0.1, stop * 0.6)
    for k in ("sawtooth", "triangle", "averaged"):
        tr, s = runs[k].trace, runs[k].samples
        sel = (tr["time"] >= tz0) & (tr["time"] <= tz0 + 3e-3)
        ax_z.plot(tr["time"][sel] * 1e3, tr["i"][sel], color=colors[k],
                  lw=0.7 if k != "averaged" else 1.5, alpha=0.8, label=f"{labels[k]}: i (trace)")
        ss = (s["time"] >= tz0 - 1e-9) & (s["time"] <= tz0 + 3e-3 + 1e-9)
        ax_z.plot(s["time"][ss] * 1e3, s["i"][ss], "o", color=colors[k], ms=8, mfc="none",
                  label=f"{labels[k]}: 1 kHz samples")
    ax_z.set_xlabel("time [ms]")
    ax_z.set_ylabel("i [A]")
    ax_z.set_title("Sampled current: sawtooth samples the ripple minimum, triangle near the mean",
                   fontsize=10)
    ax_z.legend(fontsize=7, ncol=3)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel("time [ms]")
    save_figure(fig, out_dir / "switched_vs_averaged.png", show)
    print_table(["carrier", "w_l max diff %", "m max diff", "i sample max diff %",
                    "i 1 ms mean max diff %"],
                   [[k, v["w_l_max_diff_pct"], v["m_max_diff"], v["i_sample_max_diff_pct"],
                     v["i_window_mean_max_diff_pct"]] for k, v in loop.items()])
    print_table(STEP_HEADER, step)
    return {"loop": loop, "step": step}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/switched_vs_averaged")

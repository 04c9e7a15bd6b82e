"""Overshoot, settling time and phase margin of the PD position loop on VoltageDrive
vs sample period (0.25-4 ms) and computation delay (0, 1/2, 1 period).

For every (Ts, delay): the python-control prediction (exact discrete loop) gives
the step response at the samples, the closed-loop poles and the phase margin;
the co-simulation gives the step response (samples and fine trace) and, for
stable loops, a phase margin measured from loop-gain sine fits at five
frequencies around the predicted crossover (interpolated to |L| = 1).  The step responses
run through the sweep engine (``servolab.sweep``, one reused plant per worker).  The
stability boundary (largest |pole| = 1) is located by bisection on Ts for every
delay.  Writes ``sampling_delay.png`` and ``sampling_delay.csv``.

    python experiments/sampling_delay.py [out_dir]
"""

import math
import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import analysis, examples
from servolab.plotting import pyplot, save_figure
from servolab.sim.cases import CosimCase
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
MEASURED, COMMAND = "phi_l", "u"

SAMPLE_PERIODS = np.array([0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]) * 1e-3
DELAY_FRACTIONS = (0.0, 0.5, 1.0)
HEADER = ["sample_period_s", "delay_fraction", "delay_s", "stable_pred", "stable_cosim",
          "max_pole_abs", "overshoot_pct_pred", "overshoot_pct_cosim",
          "overshoot_pct_cosim_trace", "settling_time_s_pred", "settling_time_s_cosim",
          "settling_time_s_cosim_trace", "phase_margin_deg_pred", "phase_margin_deg_cosim",
          "crossover_hz_pred", "max_sample_diff_pct_of_step"]


def _max_pole(plant, Ts, frac):
    return float(np.max(np.abs(analysis.predict_loop(plant, examples.position_controller(Ts), Ts,
                                                     frac * Ts).poles)))


def stability_boundary(plant, frac, lo, hi, tol=1e-6):
    """Smallest Ts in [lo, hi] where the loop with delay frac*Ts goes unstable (None if none)."""
    grid = np.linspace(lo, hi, 33)
    rho = [_max_pole(plant, Ts, frac) - 1.0 for Ts in grid]
    for a, b, ra, rb in zip(grid[:-1], grid[1:], rho[:-1], rho[1:]):
        if ra < 0 <= rb:
            while b - a > tol * 1e-3:
                mid = 0.5 * (a + b)
                if _max_pole(plant, mid, frac) - 1.0 < 0:
                    a = mid
                else:
                    b = mid
            return 0.5 * (a + b)
    return None


def measured_phase_margin(fmu, Ts, delay, f_c, settle_time):
    """Phase margin from co-simulated loop-gain points around the crossover f_c."""
    f = f_c * np.array([0.7, 0.85, 1.0, 1.18, 1.4])
    f = f[f < 0.45 / Ts]
    meas = analysis.measure_frequency_response(
        fmu, examples.position_controller(Ts), f, measured=MEASURED, command=COMMAND,
        mode="loop_gain", delay=delay, settle_time=settle_time, injection_amplitude=0.5)
    mag_db = 20 * np.log10(meas.loop_gain_mag)
    ph = np.unwrap(np.radians(meas.loop_gain_phase))
    for i in range(len(f) - 1):
        if mag_db[i] >= 0 > mag_db[i + 1]:
            w = mag_db[i] / (mag_db[i] - mag_db[i + 1])
            phase = ph[i] + w * (ph[i + 1] - ph[i])
            # to (-360, 0]: the phase margin is 180 + phase
            phase = (phase + 2 * np.pi) % (2 * np.pi) - 2 * np.pi
            return float(180.0 + np.degrees(phase))
    return math.nan


def _diverging(t, e):
    n = len(e)
    q2 = np.max(np.abs(e[n // 4: n // 2]))
    q4 = np.max(np.abs(e[3 * n // 4:]))
    return bool(q4 > q2)


def cosimulations(fmu, sample_periods, delay_fractions, step, stop_time, executor="processes",
                  workers=None):
    """The step responses over delay fraction x sample period through the sweep engine:
    the table (rows in that order) with the kept samples and trace of the measurement."""
    case = CosimCase(fmu, examples.position_controller, {"setpoint": step}, stop_time=stop_time,
                     keep=[MEASURED], keep_samples=[MEASURED])
    table = servolab.sweep(case, {"delay_fraction": [float(f) for f in delay_fractions],
                                  "sample_period": [float(t) for t in sample_periods]},
                           executor=executor, workers=workers, progress=False)
    failed = table[table.status != "ok"]
    if len(failed):
        raise RuntimeError(f"co-simulations failed: {failed['error'].tolist()}")
    return table


def run(out_dir, show=False, fmu=None, sample_periods=SAMPLE_PERIODS,
        delay_fractions=DELAY_FRACTIONS, step=0.02, stop_time=0.3, measure_margin=True,
        executor="processes", workers=None):
    """Run the study; returns ``{"rows": rows, "boundary": {frac: Ts or None},
    "max_error_pct": worst sample difference over the stable runs}``.

    The co-simulated step responses run through the sweep engine (`executor`,
    `workers`: see :func:`servolab.sweep`)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("VoltageDrive", MANIFEST, fmu)
    plant = analysis.linearize(fmu, [COMMAND], [MEASURED])
    plt = pyplot(show)
    sample_periods = np.asarray(sample_periods, dtype=float)

    table = cosimulations(fmu, sample_periods, delay_fractions, step, stop_time, executor,
                          workers)
    kept = table.attrs["arrays"]
    rows, worst = [], 0.0
    for k, (frac, Ts) in enumerate((f, t) for f in delay_fractions for t in sample_periods):
        delay = frac * Ts
        ctrl = examples.position_controller(Ts, setpoint=step)
        pred = analysis.predict_loop(plant, ctrl, Ts, delay)
        rho = float(np.max(np.abs(pred.poles)))
        gm, pm, wpc, wgc = pred.margins()
        s, tr = kept[k]["samples"], kept[k]["trace"]
        t, y_pred, _ = analysis.predict_step(pred, len(s), step)
        y = s[MEASURED]
        scale = max(abs(step), float(np.max(np.abs(y_pred))))
        err = float(np.max(np.abs(y - y_pred)) / scale * 100)
        stable_c = not _diverging(s["time"], y - step)
        if pred.stable:
            worst = max(worst, err)
        m_p = analysis.step_metrics(t, y_pred, reference=step, final_value=step)
        m_c = analysis.step_metrics(s["time"], y, reference=step, final_value=step)
        m_t = analysis.step_metrics(tr["time"], tr[MEASURED], reference=step,
                                    final_value=step)
        pm_c = math.nan
        if measure_margin and pred.stable and stable_c and np.isfinite(wgc):
            sigma = -math.log(rho) / Ts if rho > 0 else 1e3
            settle = min(max(6.0 / sigma, 0.1), 1.5)
            pm_c = measured_phase_margin(fmu, Ts, delay, wgc / (2 * np.pi), settle)
        nan = math.nan
        ok_p, ok_c = pred.stable, stable_c
        rows.append([float(Ts), float(frac), float(delay), int(ok_p), int(ok_c), rho,
                     m_p.overshoot if ok_p else nan, m_c.overshoot if ok_c else nan,
                     m_t.overshoot if ok_c else nan,
                     m_p.settling_time if ok_p else nan, m_c.settling_time if ok_c else nan,
                     m_t.settling_time if ok_c else nan, pm, pm_c,
                     wgc / (2 * np.pi), err])
    boundary = {frac: stability_boundary(plant, frac, float(sample_periods.min()),
                                         float(sample_periods.max()))
                for frac in delay_fractions}

    data = np.array(rows, dtype=float)
    col = {h: data[:, i] for i, h in enumerate(HEADER)}
    fig, axes = plt.subplots(3, 1, figsize=(12, 10), sharex=True)
    for j, frac in enumerate(delay_fractions):
        sel = col["delay_fraction"] == frac
        ts_ms = col["sample_period_s"][sel] * 1e3
        c = f"C{j}"
        lab = f"delay = {frac:g} Ts"
        unstable = col["stable_pred"][sel] == 0
        for ax, kp, kc, kt in ((axes[0], "overshoot_pct_pred", "overshoot_pct_cosim",
                                "overshoot_pct_cosim_trace"),
                               (axes[1], "settling_time_s_pred", "settling_time_s_cosim",
                                "settling_time_s_cosim_trace"),
                               (axes[2], "phase_margin_deg_pred", "phase_margin_deg_cosim",
                                None)):
            k = 1e3 if ax is axes[1] else 1.0
            ax.plot(ts_ms, col[kp][sel] * k, "-", color=c, lw=1.3,
                    label=f"{lab}: predicted")
            ax.plot(ts_ms, col[kc][sel] * k, "o", color=c, mfc="none", ms=7,
                    label=f"{lab}: co-simulated" + (" (samples)" if kt else ""))
            if kt:
                ax.plot(ts_ms, col[kt][sel] * k, "x", color=c, ms=5,
                        label=f"{lab}: co-simulated (trace)")
            if unstable.any():
                if ax is axes[2]:
                    yv = col[kp][sel][unstable]
                else:
                    lo_, hi_ = np.nanmin(col[kp]) * k, np.nanmax(col[kp]) * k
                    yv = np.full(unstable.sum(), -(0.04 + 0.04 * j) * (hi_ - lo_))
                ax.plot(ts_ms[unstable], yv, "X", color=c, mec="red", mew=1.5, ms=10,
                        zorder=5, label=f"{lab}: unstable")
        b = boundary[frac]
        if b is not None:
            for ax in axes:
                ax.axvline(b * 1e3, color=c, ls="--", lw=1)
            axes[2].annotate(f"unstable for Ts > {b * 1e3:.2f} ms", (b * 1e3, 0),
                             xytext=(4, 8 + 14 * j), textcoords="offset points", color=c,
                             fontsize=8)
    axes[2].axhline(0, color="red", lw=0.8)
    axes[0].set_ylabel("overshoot [%]")
    axes[1].set_ylabel("2 % settling time [ms]")
    axes[2].set_ylabel("phase margin [deg]")
    axes[2].set_xlabel("sample period Ts [ms]  (dashed: stability boundary)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8)
    fig.suptitle(f"PD position loop on VoltageDrive (kp = {examples.KP:g} V/rad, "
                 f"kd = {examples.KD:g} V s/rad, Tf = {examples.TF * 1e3:g} ms)\n"
                 f"overshoot, settling time and phase margin vs sampling and computation delay")
    save_figure(fig, out_dir / "sampling_delay.png", show, rect=(0, 0, 0.72, 1))
    write_csv(out_dir / "sampling_delay.csv", HEADER, rows)
    short = ["Ts_ms", "delay/Ts", "stable(p/c)", "OS%_pred", "OS%_cosim", "ts_ms_pred",
             "ts_ms_cosim", "PM_pred", "PM_cosim", "diff%"]
    print_table(short, [[r[0] * 1e3, r[1], f"{r[3]}/{r[4]}", r[6], r[7], r[9] * 1e3,
                                r[10] * 1e3, r[12], r[13], r[15]] for r in rows])
    for frac, b in boundary.items():
        print(f"delay = {frac:g} Ts: " + (f"unstable for Ts > {b * 1e3:.3f} ms" if b else
                                          "stable over the whole range"))
    return {"rows": rows, "boundary": boundary, "max_error_pct": worst}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/sampling_delay")

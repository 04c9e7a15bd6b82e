"""Closed-loop and loop-gain Bode plots of the PD position loop on VoltageDrive,
co-simulated points over the python-control prediction, for two sample periods.

Closed loop: sinusoidal reference ``r[k] = A sin(w t_k)`` -> ``phi_l[k]``.
Loop gain (broken at the plant input): ``u = c + d sin(w t_k)``, ``L = -c/u``.
The measured points are sine fits over whole periods of the co-simulated
samples (servolab.analysis.measure_frequency_response); the prediction is the
discrete loop at ``z = exp(j w Ts)``, up to the Nyquist frequency.  Writes
``bode.png`` and ``bode.csv`` (one row per sample period and frequency), prints
the largest deviations below a third of the Nyquist frequency.

    python experiments/bode.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

from servolab import analysis, examples
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
MEASURED, COMMAND = "phi_l", "u"

HEADER = ["sample_period_s", "delay_s", "frequency_hz", "below_nyquist_over_3",
          "cl_mag_db_cosim", "cl_mag_db_pred", "cl_phase_deg_cosim", "cl_phase_deg_pred",
          "lg_mag_db_cosim", "lg_mag_db_pred", "lg_phase_deg_cosim", "lg_phase_deg_pred"]


def _wrap(deg):
    return (np.asarray(deg) + 180.0) % 360.0 - 180.0


def frequencies(sample_period, n, f_min=1.0, top=0.45):
    """n log-spaced frequencies from f_min to top x the sampling frequency (< Nyquist)."""
    return np.geomspace(f_min, top / sample_period, n)


def run(out_dir, show=False, fmu=None, sample_periods=(1e-3, 2.5e-3), delay_fraction=0.5,
        n_frequencies=12, f_min=1.0, periods=4, settle_time=0.1):
    """Run the experiment; returns ``{"max_db": .., "max_deg": .., "per_period": {...}}``
    with the largest closed-loop / loop-gain deviations below Nyquist/3."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("VoltageDrive", MANIFEST, fmu)
    plant = analysis.linearize(fmu, [COMMAND], [MEASURED])
    plt = pyplot(show)

    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    rows, per = [], {}
    for j, Ts in enumerate(sample_periods):
        Ts = float(Ts)
        delay = delay_fraction * Ts
        ctrl = examples.position_controller(Ts)
        pred = analysis.predict_loop(plant, ctrl, Ts, delay)
        f = frequencies(Ts, n_frequencies, f_min)
        meas = analysis.measure_frequency_response(
            fmu, ctrl, f, measured=MEASURED, command=COMMAND, delay=delay,
            periods=periods, settle_time=settle_time, reference_amplitude=0.01,
            injection_amplitude=0.5)
        cl_m, cl_p, _ = analysis.evaluate_frequency_response(pred.closed_loop[0, 0], f)
        lg_m, lg_p, _ = analysis.evaluate_frequency_response(pred.loop_gain, f)
        # measured phases placed on the branch of the prediction
        cl_pm = cl_p + _wrap(meas.closed_loop_phase - cl_p)
        lg_pm = lg_p + _wrap(meas.loop_gain_phase - lg_p)
        low = f < (0.5 / Ts) / 3
        d_db = np.abs(20 * np.log10(np.r_[meas.closed_loop_mag / cl_m, meas.loop_gain_mag / lg_m]))
        d_deg = np.abs(np.r_[cl_pm - cl_p, lg_pm - lg_p])
        lowlow = np.r_[low, low]
        per[Ts] = {"max_db": float(d_db[lowlow].max()), "max_deg": float(d_deg[lowlow].max()),
                   "max_db_all": float(d_db.max()), "max_deg_all": float(d_deg.max()),
                   "gain_margin": pred.margins()[0], "phase_margin": pred.margins()[1],
                   "stable": pred.stable}
        for i in range(f.size):
            rows.append([Ts, delay, float(f[i]), int(low[i]),
                         float(20 * np.log10(meas.closed_loop_mag[i])),
                         float(20 * np.log10(cl_m[i])), float(cl_pm[i]), float(cl_p[i]),
                         float(20 * np.log10(meas.loop_gain_mag[i])),
                         float(20 * np.log10(lg_m[i])), float(lg_pm[i]), float(lg_p[i])])
        # dense prediction
        fd = np.geomspace(min(f_min, f[0]) * 0.8, 0.5 / Ts * 0.999, 400)
        cm, cp, _ = analysis.evaluate_frequency_response(pred.closed_loop[0, 0], fd)
        lm, lp, _ = analysis.evaluate_frequency_response(pred.loop_gain, fd)
        c = f"C{j}"
        lab = f"Ts = {Ts * 1e3:g} ms, delay = {delay * 1e3:g} ms"
        for ax, yd, ym in ((axes[0, 0], 20 * np.log10(cm), 20 * np.log10(meas.closed_loop_mag)),
                           (axes[1, 0], cp, cl_pm),
                           (axes[0, 1], 20 * np.log10(lm), 20 * np.log10(meas.loop_gain_mag)),
                           (axes[1, 1], lp, lg_pm)):
            ax.semilogx(fd, yd, color=c, lw=1.2, label=f"{lab}: python-control")
            ax.semilogx(f, ym, "o", color=c, mfc="none", ms=7, label=f"{lab}: co-simulated")
            ax.axvline(0.5 / Ts / 3, color=c, ls=":", lw=1)
            ax.axvline(0.5 / Ts, color=c, ls="--", lw=0.8)
    axes[0, 0].set_title("closed loop phi_l / r")
    gm_txt = ", ".join(f"Ts {Ts * 1e3:g} ms: PM {v['phase_margin']:.1f} deg, "
                       f"GM {20 * np.log10(v['gain_margin']):.1f} dB" for Ts, v in per.items())
    axes[0, 1].set_title("loop gain C_y P (broken at the plant input)\n" + gm_txt, fontsize=9)
    axes[0, 1].axhline(0, color="0.6", lw=0.8)
    axes[1, 1].axhline(-180, color="0.6", lw=0.8)
    for ax in axes[0]:
        ax.set_ylabel("magnitude [dB]")
    for ax in axes[1]:
        ax.set_ylabel("phase [deg]")
        ax.set_xlabel("frequency [Hz]  (dotted: Nyquist/3, dashed: Nyquist)")
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("PD position loop on VoltageDrive: co-simulated Bode points vs prediction")
    save_figure(fig, out_dir / "bode.png", show)
    write_csv(out_dir / "bode.csv", HEADER, rows)
    summary = [[Ts * 1e3, v["max_db"], v["max_deg"], v["max_db_all"], v["max_deg_all"],
                v["phase_margin"]] for Ts, v in per.items()]
    print_table(["Ts_ms", "max_dB(<fN/3)", "max_deg(<fN/3)", "max_dB(all)",
                        "max_deg(all)", "PM_deg"], summary)
    return {"max_db": max(v["max_db"] for v in per.values()),
            "max_deg": max(v["max_deg"] for v in per.values()), "per_period": per}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/bode")

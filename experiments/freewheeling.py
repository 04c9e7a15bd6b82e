"""Switching off an inductive armature current with and without the free-wheeling
diodes (lecture notes Fig 2.3.6).

GateDrive, locked rotor (Il = 1e9 kg·m²): forward (A + D on) until the current
has reached Vdc/R, then all gates off (coast).

* With the free-wheeling diodes the current commutates at once into the diodes
  across B and C and is returned to the supply: the voltage across switch A
  is clamped at Vdc + Vknee (the armature at −(Vdc + 2·Vknee)), the current
  falls linearly-exponentially to zero in ~L/R·ln(1 + R·i0/(Vdc + 2·Vknee))
  and then stays at zero (discontinuous conduction: both diodes block).
* Without them the current can only flow through the off-state conductance
  Goff of the open switches: the loop conductance is 2·Goff, the voltage
  across A jumps to Vdc/2 + i0/(4·Goff) (MV for Goff = 1e-6 S; a real MOSFET
  would avalanche) and the magnetic energy L·i0²/2 is dissipated within
  ~2·L·Goff (≈ 0.1 ns).

Writes ``freewheeling.png``, ``freewheeling.csv`` (the traces) and
``freewheeling_peaks.csv`` (peak voltage across A vs Goff, with and without the
diodes, against the analytic value).

    python experiments/freewheeling.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

from servolab import Plant, examples
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"

VDC, VKNEE, R, L = 12.0, 0.7, 1.9, 65e-6
T_OFF = 5e-4                      # forward for ~15 L/R
NAMES = ["i", "v_A", "v_arm", "i_dc"]
PEAK_HEADER = ["freewheeling", "Goff_S", "i_at_switch_off_A", "v_A_peak_V",
               "v_A_expected_V", "rel_error", "current_zero_after_s"]


def switch_off(fmu, freewheeling, Goff=1e-6, after=(), before=60e-6, n_before=61):
    """Sample a forward -> coast switch-off at T_OFF; returns (t, y[:, NAMES], i0)."""
    params = dict(Il=1e9, gates=1, freewheeling=freewheeling, Goff=Goff, Vdc=VDC, Vknee=VKNEE,
                  R=R, L=L)
    with Plant.open(fmu, params) as d:
        pre = np.linspace(T_OFF - before, T_OFF, n_before)
        y_pre = d.sample(pre, NAMES)
        i0 = float(y_pre[-1, 0])
        d.set("gates", 3)
        post = T_OFF + np.asarray(after, float)
        y_post = d.sample(post, NAMES)
    return np.concatenate([pre, post]), np.vstack([y_pre, y_post]), i0


def _post_grid(span):
    return np.union1d(np.logspace(-14, np.log10(span), 221), np.linspace(0, span, 401)[1:])


def run(out_dir, show=False, fmu=None, quick=False):
    """Run the study; returns ``{"peaks": rows, "clamp_error": max |v_A − (Vdc + Vknee)|
    while the diodes conduct, "i_end": current at the end of the coast with diodes}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("GateDrive", MANIFEST, fmu)
    plt = pyplot(show)
    span = 60e-6 if quick else 200e-6
    after = _post_grid(span)

    runs = {fw: switch_off(fmu, fw, after=after) for fw in (True, False)}
    goffs = (1e-6,) if quick else (1e-6, 1e-5, 1e-4)
    peaks = []
    for Goff in goffs:
        for fw in (False, True):
            t, y, i0 = runs[fw] if Goff == 1e-6 else switch_off(fmu, fw, Goff, after=after)
            post = t > T_OFF
            peak = float(y[post, 1].max())
            expected = VDC + VKNEE if fw else VDC / 2 + i0 / (4 * Goff)
            zero = t[post][np.abs(y[post, 0]) < 1e-9 * i0]
            peaks.append([fw, Goff, i0, peak, expected, peak / expected - 1,
                          float(zero[0] - T_OFF) if len(zero) else float("nan")])
    write_csv(out_dir / "freewheeling_peaks.csv", PEAK_HEADER, peaks)

    t_fw, y_fw, i0 = runs[True]
    conducting = (t_fw > T_OFF) & (y_fw[:, 0] > 1e-6)
    clamp_error = float(np.max(np.abs(y_fw[conducting, 1] - (VDC + VKNEE))))
    i_end = float(y_fw[-1, 0])
    rows = []
    for fw in (True, False):
        t, y, _ = runs[fw]
        rows += [[int(fw), float(tt)] + [float(v) for v in yy] for tt, yy in zip(t, y)]
    write_csv(out_dir / "freewheeling.csv", ["freewheeling", "time_s"] + NAMES, rows)

    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    (ax_i, ax_v), (ax_log, ax_pk) = axes
    for fw, c, label in ((True, "C0", "with free-wheeling diodes"),
                         (False, "C3", "without diodes")):
        t, y, _ = runs[fw]
        us = (t - T_OFF) * 1e6
        ax_i.plot(us, y[:, 0], color=c, lw=1.3, label=label)
        if fw:
            ax_v.plot(us, y[:, 1], color=c, lw=1.3, label="v_A (voltage across switch A)")
            ax_v.plot(us, y[:, 2], color="C2", lw=1.0, label="v_arm")
        post = t > T_OFF
        ax_log.loglog(t[post] - T_OFF, np.abs(y[post, 1]), color=c, lw=1.3, label=f"|v_A|, {label}")
    ax_i.set_xlabel("time after switch-off [µs]")
    ax_i.set_ylabel("armature current i [A]")
    ax_i.set_title(f"Forward (A+D) -> coast at t = {T_OFF * 1e3:g} ms, locked rotor", fontsize=10)
    ax_i.legend(fontsize=8)
    ax_v.axhline(VDC + VKNEE, color="k", ls="--", lw=0.9, label="clamp Vdc + Vknee")
    ax_v.axhline(-(VDC + 2 * VKNEE), color="0.4", ls=":", lw=0.9, label="−(Vdc + 2·Vknee)")
    ax_v.set_xlabel("time after switch-off [µs]")
    ax_v.set_ylabel("voltage [V]")
    ax_v.set_title(f"With diodes: v_A clamped at Vdc + Vknee = {VDC + VKNEE:g} V "
                   f"(max deviation {clamp_error:.2g} V = Ron·i)", fontsize=10)
    ax_v.legend(fontsize=8, loc="center right")
    ax_log.axhline(VDC + VKNEE, color="k", ls="--", lw=0.9, label="Vdc + Vknee")
    ax_log.set_xlabel("time after switch-off [s]")
    ax_log.set_ylabel("|v_A| [V]")
    ax_log.set_title("Inductive kick without diodes (Goff = 1e-6 S): "
                     f"{peaks[0][3] / 1e6:.3g} MV, gone in ~2·L·Goff", fontsize=10)
    ax_log.legend(fontsize=8)
    nofw = [p for p in peaks if not p[0]]
    ax_pk.loglog([p[1] for p in nofw], [p[3] for p in nofw], "o", color="C3", mfc="none", ms=8,
                 label="without diodes: GateDrive peak")
    g = np.geomspace(min(goffs) * 0.7, max(goffs) * 1.4, 50)
    ax_pk.loglog(g, VDC / 2 + i0 / (4 * g), "-", color="C3", lw=1, label="Vdc/2 + i0/(4·Goff)")
    ax_pk.loglog([p[1] for p in peaks if p[0]], [p[3] for p in peaks if p[0]], "s", color="C0",
                 mfc="none", ms=8, label="with diodes: peak")
    ax_pk.axhline(VDC + VKNEE, color="k", ls="--", lw=0.9, label="Vdc + Vknee")
    ax_pk.set_xlabel("switch off-state conductance Goff [S]")
    ax_pk.set_ylabel("peak voltage across A [V]")
    ax_pk.set_title(f"Peak voltage across switch A after switching off i0 = {i0:.3g} A",
                    fontsize=10)
    ax_pk.legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, out_dir / "freewheeling.png", show)
    print_table(PEAK_HEADER, peaks)
    print(f"clamp error while the diodes conduct: {clamp_error:.3g} V; current at the end of "
          f"the coast: {i_end:.3g} A")
    return {"peaks": peaks, "clamp_error": clamp_error, "i_end": i_end}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/freewheeling")

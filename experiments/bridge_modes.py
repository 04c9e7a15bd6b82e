"""A spinning motor coasted vs braked through the H-bridge (lecture notes Fig 2.3.7 iii/iv).

GateDrive with the default motor, gear and load: forward (A + D on) until the
speed has settled, then either

* coast (all gates off): the armature current commutates into the
  free-wheeling diodes, dies out within microseconds because the back EMF is
  below Vdc + 2·Vknee, and the diodes block: the motor spins down on the
  bearing damping alone, time constant ``J/b_m`` with ``J = Im + Il/r²`` and
  ``b_m = b/r²``;
* brake (C + D on): the armature is short-circuited, the back EMF drives the
  braking current ``−Kt·w/(R + 2·Ron)``, time constant
  ``J/(Kt²/(R + 2·Ron) + b_m)``.

Writes ``bridge_modes.png`` and ``bridge_modes.csv`` (both runs) and prints the
measured 1/e decay times against the analytic ones.

    python experiments/bridge_modes.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

from servolab import Plant, examples
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"

R, KT, IM, RATIO, IL, B, RON = 1.9, 13.4e-3, 5.8e-7, 66.0, 2e-3, 1e-2, 1e-3
NAMES = ["i", "w_m", "w_l", "v_arm", "i_dc"]
MODES = {3: "coast (all off)", 4: "brake (C + D on)"}


def time_constants():
    J = IM + IL / RATIO**2
    bm = B / RATIO**2
    return {3: J / bm, 4: J / (KT**2 / (R + 2 * RON) + bm)}


def spin_down(fmu, gates, t_switch, t_end, n=600):
    """Forward until t_switch, then `gates`; returns (t, y[:, NAMES])."""
    with Plant.open(fmu, dict(gates=1)) as d:
        pre = np.linspace(0, t_switch, 201)[1:]
        y_pre = d.sample(pre, NAMES)
        d.set("gates", gates)
        post = t_switch + np.union1d(np.linspace(0, t_end - t_switch, n + 1)[1:],
                                     np.logspace(-7, np.log10(0.02), 120))
        y_post = d.sample(post, NAMES)
    return np.concatenate([[0.0], pre, post]), np.vstack([np.zeros(len(NAMES)), y_pre, y_post])


def decay_time(t, w, t0):
    """Time after t0 at which w has fallen to w(t0)/e (linear interpolation)."""
    sel = t >= t0
    tt, ww = t[sel], w[sel]
    target = ww[0] / np.e
    k = np.nonzero(ww <= target)[0]
    if not len(k):
        return float("nan")
    k = k[0]
    return float(tt[k - 1] + (tt[k] - tt[k - 1]) * (ww[k - 1] - target) / (ww[k - 1] - ww[k]) - t0)


def run(out_dir, show=False, fmu=None, quick=False):
    """Run the study; returns ``{"decay": {gates: (measured, analytic)}, "coast_current_end":
    armature current at the end of the coast}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("GateDrive", MANIFEST, fmu)
    plt = pyplot(show)
    t_sw = 0.08 if quick else 0.15
    t_end = t_sw + (0.1 if quick else 1.2)
    tc = time_constants()

    runs = {g: spin_down(fmu, g, t_sw, t_end) for g in MODES}
    decay = {}
    for g, (t, y) in runs.items():
        measured = decay_time(t, y[:, 2], t_sw)
        decay[g] = (measured, tc[g])
    rows = []
    for g, (t, y) in runs.items():
        rows += [[g, float(tt)] + [float(v) for v in yy] for tt, yy in zip(t, y)]
    write_csv(out_dir / "bridge_modes.csv", ["gates_after_switch", "time_s"] + NAMES, rows)

    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    (ax_w, ax_i), (ax_iz, ax_e) = axes
    for j, (g, (t, y)) in enumerate(runs.items()):
        c = f"C{j}"
        ax_w.plot(t * 1e3, y[:, 2], color=c, lw=1.3, label=f"{MODES[g]}")
        after = t >= t_sw
        w0 = y[after, 2][0]
        ta = t[after]
        ax_w.plot(ta * 1e3, w0 * np.exp(-(ta - t_sw) / tc[g]), "--", color="k" if j else "0.4",
                  lw=0.9, label=f"exp(−t/{tc[g] * 1e3:.3g} ms) (analytic)")
        ax_i.plot(t * 1e3, y[:, 0], color=c, lw=1.2, label=MODES[g])
        ax_iz.plot((t[after] - t_sw) * 1e6, y[after, 0], color=c, lw=1.2, label=MODES[g])
        ax_e.semilogy((ta - t_sw) * 1e3, np.abs(y[after, 2]), color=c, lw=1.3,
                      label=f"{MODES[g]}: 1/e time {decay[g][0] * 1e3:.4g} ms "
                            f"(analytic {tc[g] * 1e3:.4g} ms)")
    ax_w.axvline(t_sw * 1e3, color="0.6", ls=":")
    ax_w.set_xlabel("time [ms]")
    ax_w.set_ylabel("load speed w_l [rad/s]")
    ax_w.set_title("Forward (A + D), then coast or brake (Fig 2.3.7 iii / iv)", fontsize=10)
    ax_w.legend(fontsize=8)
    ax_i.axvline(t_sw * 1e3, color="0.6", ls=":")
    ax_i.set_xlabel("time [ms]")
    ax_i.set_ylabel("armature current i [A]")
    ax_i.set_title("Armature current: start-up, then braking current −Kt·w/R or zero (coast)",
                   fontsize=10)
    ax_i.legend(fontsize=8)
    ax_iz.set_xscale("symlog", linthresh=0.1)
    ax_iz.set_xlabel("time after the switch [µs]")
    ax_iz.set_ylabel("armature current i [A]")
    ax_iz.set_title("Current right after the switch (coast: diodes conduct, then block)",
                    fontsize=10)
    ax_iz.legend(fontsize=8)
    ax_e.set_xlabel("time after the switch [ms]")
    ax_e.set_ylabel("w_l [rad/s] (log)")
    ax_e.set_ylim(1e-4, 50)
    ax_e.set_title("Speed decay", fontsize=10)
    ax_e.legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, out_dir / "bridge_modes.png", show)
    coast_i = float(runs[3][1][-1, 0])
    print_table(["mode", "1/e decay measured [s]", "analytic [s]", "rel. diff"],
                   [[MODES[g], m, a, m / a - 1] for g, (m, a) in decay.items()])
    print(f"armature current at the end of the coast: {coast_i:.3g} A")
    return {"decay": decay, "coast_current_end": coast_i}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/bridge_modes")

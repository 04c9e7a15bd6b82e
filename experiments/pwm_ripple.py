"""Armature current ripple of the switch-level PWM H-bridge (lecture notes §2.3, Fig 2.3.4).

Locked rotor (PWMDrive with Il = 1e9 kg·m², so no back EMF builds up): after
the RL transient has died out, one PWM period is sampled finely (and at every
gate edge) and the peak-to-peak current ripple is measured, for

* f_pwm from 1 to 50 kHz at the motor's L = 65 µH, and
* L from 20 µH to 2 mH at 20 kHz,

in bipolar and unipolar modulation (sawtooth and triangle carriers), against the
notes' linear formulas (bipolar Δi = 2·Vdc·d(1−d)/(L·f), d = (1+m)/2; unipolar
Δi = Vdc·|m|(1−|m|)/(L·f) sawtooth, half that at 2f with the triangle) and the
exact RL form (see ``pwm_common``), the measured points through the sweep engine
(``servolab.sweep`` with a ``PlantCase``, one reused plant instance per worker).  Plus the
two current traces of Fig 2.3.4:
T_e = L/R ≫ T_pwm (smooth current) and T_e ≪ T_pwm (zigzag).

Writes ``pwm_ripple.png``, ``pwm_ripple.csv`` (every measured point with both
predictions) and ``pwm_ripple_traces.csv``.

    python experiments/pwm_ripple.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import Plant, examples
from servolab.analysis import ripple
from servolab.plotting import pyplot, save_figure
from servolab.sim.cases import PlantCase
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"

VDC, R, RON, L0, M = 12.0, 1.9, 1e-3, 65e-6, 0.5
CONFIGS = ((1, 1, "bipolar, sawtooth"), (1, 2, "bipolar, triangle"),
           (2, 1, "unipolar, sawtooth"), (2, 2, "unipolar, triangle"))
FREQS = (1e3, 2e3, 5e3, 10e3, 20e3, 50e3)
INDUCTANCES = (20e-6, 65e-6, 200e-6, 650e-6, 2e-3)
HEADER = ["sweep", "pwm_mode", "carrier", "m", "f_pwm_Hz", "L_H", "ripple_measured_A",
          "ripple_linear_A", "ripple_exact_A", "rel_error_vs_exact", "rel_error_vs_linear"]


def _measure(d, m, pwm_mode, carrier, f, L, n, R, Ron, periods):
    """(ripple, t, i, v_arm) on the initialized locked-rotor plant `d`."""
    T = 1.0 / f
    k0 = ripple.steady_periods(L, R + 2 * Ron, T)
    d.step_to(k0 * T)                           # one step across the whole transient
    ed = ripple.edges(m, pwm_mode, carrier, T)
    times = np.concatenate([ripple.period_grid((k0 + j) * T, T, n, ed) for j in range(periods)])
    y = d.sample(times, ["i", "v_arm"])
    last = times > (k0 + periods - 1) * T       # ripple of the last period
    i = y[last, 0]
    return float(i.max() - i.min()), times, y[:, 0], y[:, 1]


def measure_ripple(fmu, m, pwm_mode, carrier, f, L, n=200, R=R, Ron=RON, Vdc=VDC,
                   tolerance=1e-8, periods=1):
    """(ripple, t, i, v_arm) at the locked-rotor periodic steady state."""
    params = dict(Il=1e9, m=m, pwm_mode=pwm_mode, carrier=carrier, f_pwm=f, L=L, R=R,
                  Ron=Ron, Vdc=Vdc)
    with Plant.open(fmu, params, tolerance=tolerance) as d:
        return _measure(d, m, pwm_mode, carrier, f, L, n, R, Ron, periods)


def ripple_point(plant, point):
    """Sweep case (servolab.sim.cases.PlantCase): the measured ripple of one point."""
    p = point
    return {"ripple_measured_A": _measure(plant, p["m"], p["pwm_mode"], p["carrier"], p["f_pwm"],
                                          p["L"], 200, R, RON, 1)[0]}


def _points(configs, freqs, inds):
    pts = []
    for mode, car, _ in configs:
        pts += [{"sweep": "f_pwm", "pwm_mode": mode, "carrier": car, "m": M, "f_pwm": f, "L": L0}
                for f in freqs]
        pts += [{"sweep": "L", "pwm_mode": mode, "carrier": car, "m": M, "f_pwm": 20e3, "L": L}
                for L in inds]
    return pts


def run(out_dir, show=False, fmu=None, quick=False, executor="processes", workers=None):
    """Run the study; returns ``{"rows": rows, "max_rel_error": worst error vs the exact form}``.

    The measured points run through the sweep engine (`executor`, `workers`:
    see :func:`servolab.sweep`)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("PWMDrive", MANIFEST, fmu)
    plt = pyplot(show)
    freqs = (5e3, 20e3) if quick else FREQS
    inds = (65e-6, 650e-6) if quick else INDUCTANCES
    configs = CONFIGS[::3] if quick else CONFIGS
    Rt = R + 2 * RON

    case = PlantCase(fmu, ripple_point, dict(Il=1e9, R=R, Ron=RON, Vdc=VDC), tolerance=1e-8,
                     extra_axes=["sweep"])
    table = servolab.sweep(case, points=_points(configs, freqs, inds), executor=executor,
                           workers=workers, progress=False)
    failed = table[table.status != "ok"]
    if len(failed):
        raise RuntimeError(f"ripple points failed: {failed['error'].tolist()}")
    rows = [[r.sweep, int(r.pwm_mode), int(r.carrier), r.m, r.f_pwm, r.L, r.ripple_measured_A]
            for r in table.itertuples()]
    for r in rows:
        _, mode, car, m, f, L, meas = r
        lin = ripple.ripple_linear(m, mode, car, VDC, L, f)
        ex = ripple.ripple_exact(m, mode, car, VDC, L, f, Rt)
        r += [lin, ex, meas / ex - 1, meas / lin - 1]
    write_csv(out_dir / "pwm_ripple.csv", HEADER, rows)
    worst = max(abs(r[9]) for r in rows)

    # Fig 2.3.4: unipolar sawtooth, m = 0.5, T_e >> T_pwm and T_e << T_pwm
    cases = [("T_e = L/R >> T_pwm (smooth)", 2e-3, 20e3), ("T_e = L/R << T_pwm (zigzag)", 65e-6, 1e3)]
    traces = []
    for title, L, f in cases:
        rip, t, i, v = measure_ripple(fmu, M, 2, 1, f, L, n=400, periods=4)
        traces.append((title, L, f, rip, t, i, v))

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    ax_f, ax_l = axes[0]
    fgrid = np.geomspace(min(freqs) * 0.8, max(freqs) * 1.25, 200)
    lgrid = np.geomspace(min(inds) * 0.8, max(inds) * 1.25, 200)
    for j, (mode, car, label) in enumerate(configs):
        c = f"C{j}"
        sel = [r for r in rows if r[1] == mode and r[2] == car]
        for ax, key, grid, x_of in ((ax_f, "f_pwm", fgrid, 4), (ax_l, "L", lgrid, 5)):
            pts = [r for r in sel if r[0] == key]
            if key == "f_pwm":
                ex = [ripple.ripple_exact(M, mode, car, VDC, L0, g, Rt) for g in grid]
                li = [ripple.ripple_linear(M, mode, car, VDC, L0, g) for g in grid]
            else:
                ex = [ripple.ripple_exact(M, mode, car, VDC, g, 20e3, Rt) for g in grid]
                li = [ripple.ripple_linear(M, mode, car, VDC, g, 20e3) for g in grid]
            scale = 1e-3 if key == "f_pwm" else 1e6
            ax.plot(grid * scale, ex, "-", color=c, lw=1.2, label=f"{label}: exact RL")
            ax.plot(grid * scale, li, "--", color=c, lw=0.9, label=f"{label}: linear (notes)")
            ax.plot([r[x_of] * scale for r in pts], [r[6] for r in pts], "osD^"[j], color=c,
                    mfc="none", ms=(9, 5, 7, 7)[j], label=f"{label}: PWMDrive")
    for ax, xl, title in ((ax_f, "f_pwm [kHz]", f"vs PWM frequency (L = {L0 * 1e6:g} µH)"),
                          (ax_l, "L [µH]", "vs armature inductance (f_pwm = 20 kHz)")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel("peak-to-peak ripple Δi [A]")
        ax.set_title(f"Locked-rotor current ripple {title}, m = {M}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    ax_f.legend(fontsize=7, ncol=2)
    ax_f.text(0.02, 0.02, f"worst |measured/exact − 1| = {worst:.2e}", transform=ax_f.transAxes,
              fontsize=8)
    for ax, (title, L, f, rip, t, i, v) in zip(axes[1], traces):
        T = 1 / f
        x = (t - t[0]) / T + 1.0 / 400
        ax.plot(x, i, color="C0", lw=1.2, label="i")
        ax.set_xlabel("t / T_pwm")
        ax.set_ylabel("armature current i [A]", color="C0")
        axv = ax.twinx()
        axv.plot(x, v, color="C3", lw=0.8, alpha=0.7, drawstyle="steps-pre")
        axv.set_ylabel("v_arm [V]", color="C3")
        axv.set_ylim(-1, 3 * VDC)
        ax.set_title(f"Fig 2.3.4 {title}\nL/R = {L / Rt * 1e6:.3g} µs, T_pwm = {T * 1e6:.3g} µs, "
                     f"unipolar m = {M}, Δi = {rip:.3g} A", fontsize=9)
        ax.set_ylim(min(0.0, 1.1 * i.min()) - 0.05 * i.max(), 1.35 * i.max())
        ax.grid(True, alpha=0.3)
    save_figure(fig, out_dir / "pwm_ripple.png", show)

    n = max(len(tr[4]) for tr in traces)
    header, cols = [], []
    for title, _L, _f, _rip, t, i, v in traces:
        tag = "smooth" if "smooth" in title else "zigzag"
        for name, arr in (("time_s", t), ("i_A", i), ("v_arm_V", v)):
            header.append(f"{tag}_{name}")
            cols.append(np.concatenate([arr, np.full(n - len(arr), np.nan)]))
    write_csv(out_dir / "pwm_ripple_traces.csv", header,
                 [[float(c[k]) for c in cols] for k in range(n)])
    print_table(["sweep", "mode", "carrier", "f", "L", "meas", "linear", "exact", "err"],
                   [[r[0], r[1], r[2], r[4], r[5], r[6], r[7], r[8], r[9]] for r in rows])
    print(f"worst relative error vs the exact RL form: {worst:.3g}")
    return {"rows": rows, "max_rel_error": worst}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/pwm_ripple")

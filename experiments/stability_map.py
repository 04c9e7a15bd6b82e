"""Overshoot and stability of the PD position loop on VoltageDrive over sample period ×
computation delay × kp, co-simulated through the sweep engine, with the stability boundary
predicted by ``analysis.predict_loop`` drawn on top.

For every (delay fraction, kp, Ts) a 0.02 rad step is co-simulated (``CosimCase`` with
``servolab.control.PID``, kd = 1.6 V·s/rad, Tf = 0.2 ms); the metrics are the sampled step
metrics and the envelope stability check.  The predicted boundary: for each delay fraction
and kp, the smallest Ts where the largest closed-loop pole reaches |z| = 1 (bisection on the
exact discrete loop).  Writes ``stability_map.png`` (one heatmap of the overshoot per delay
fraction over Ts × kp, unstable points marked, the boundary on top) and
``stability_map.csv`` (the table with the predicted stability per point).

    python experiments/stability_map.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import analysis, examples
from servolab.control import PID
from servolab.plotting import pyplot, save_figure, sweep_heatmap
from servolab.sim.cases import CosimCase, Stability, StepMetrics
from servolab.tables import print_table

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
STEP = 0.02
SAMPLE_PERIODS = [float(v) for v in np.linspace(0.5e-3, 5e-3, 10)]
DELAY_FRACTIONS = (0.0, 0.5, 1.0)
GAINS = (150.0, 250.0, 350.0, 500.0, 700.0)


def controller(kp, sample_period):
    """The PD of the study (the examples' kd and derivative filter) with gain `kp`."""
    return PID(kp, 0.0, examples.KD, sample_period, setpoint=STEP, measurement="phi_l",
               command="u", derivative_filter=examples.TF)


def _unstable(plant, kp, Ts, frac):
    pred = analysis.predict_loop(plant, controller(kp, Ts), Ts, frac * Ts)
    return float(np.max(np.abs(pred.poles))) >= 1.0


def boundary(plant, kp, frac, lo, hi, tol=1e-7):
    """Smallest Ts in [lo, hi] with a pole on or outside the unit circle (None if none)."""
    grid = np.linspace(lo, hi, 46)
    flags = [_unstable(plant, kp, Ts, frac) for Ts in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], flags[:-1], flags[1:]):
        if not fa and fb:
            while b - a > tol:
                mid = 0.5 * (a + b)
                a, b = (a, mid) if _unstable(plant, kp, mid, frac) else (mid, b)
            return 0.5 * (a + b)
    return None


def run(out_dir, show=False, fmu=None, sample_periods=SAMPLE_PERIODS,
        delay_fractions=DELAY_FRACTIONS, gains=GAINS, stop_time=0.3, executor="processes",
        workers=None):
    """Run the map; returns ``{"table": the sweep table, "boundary": {(frac, kp): Ts or
    None}, "agreement": share of points where co-simulation and prediction agree on
    stability}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("VoltageDrive", MANIFEST, fmu)
    case = CosimCase(fmu, controller, {"kp": examples.KP}, stop_time=stop_time,
                     metrics=[StepMetrics("phi_l", STEP), Stability("phi_l", STEP)])
    grid = {"delay_fraction": [float(f) for f in delay_fractions],
            "kp": [float(k) for k in gains], "sample_period": [float(t) for t in sample_periods]}
    table = servolab.sweep(case, grid, executor=executor, workers=workers, progress=False)
    plant = analysis.linearize(fmu, ["u"], ["phi_l"])
    table["stable_pred"] = [not _unstable(plant, kp, Ts, fr) for fr, kp, Ts in
                            zip(table.delay_fraction, table.kp, table.sample_period)]
    table.loc[~table.stable.astype(bool), "overshoot"] = np.nan
    table["Ts_ms"] = table.sample_period * 1e3
    lo, hi = min(sample_periods), max(sample_periods)
    bounds = {(fr, kp): boundary(plant, kp, fr, lo, hi) for fr in grid["delay_fraction"]
              for kp in grid["kp"]}
    agree = float(np.mean(table.stable.astype(bool) == table.stable_pred))
    _plot(table, bounds, grid, show, out_dir / "stability_map.png")
    table.drop(columns=["Ts_ms"]).to_csv(out_dir / "stability_map.csv", float_format="%.10g")
    print_table(["delay/Ts", "kp", "predicted boundary Ts [ms]"],
                [[fr, kp, b * 1e3 if b else "none in range"] for (fr, kp), b in bounds.items()])
    print(f"co-simulation and prediction agree on stability at {agree:.0%} of "
          f"{len(table)} points")
    return {"table": table, "boundary": bounds, "agreement": agree}


def _plot(table, bounds, grid, show, path):
    plt = pyplot(show)
    fracs = grid["delay_fraction"]
    fig, axes = plt.subplots(1, len(fracs), figsize=(6 * len(fracs), 5.2), squeeze=False)
    xs = sorted(table.Ts_ms.unique())
    ys = sorted(table.kp.unique())
    for ax, fr in zip(axes[0], fracs):
        part = table[table.delay_fraction == fr]
        sweep_heatmap(part, "Ts_ms", "kp", "overshoot", ax=ax, cmap="magma",
                      label="overshoot [%] (co-simulated)",
                      title=f"delay = {fr:g} Ts: overshoot, x = unstable (co-simulated)")
        bad = part[~part.stable.astype(bool)]
        ax.plot([xs.index(v) for v in bad.Ts_ms], [ys.index(v) for v in bad.kp], "x",
                color="cyan", ms=9, mew=2)
        bx = [np.interp(bounds[(fr, kp)] * 1e3, xs, range(len(xs)))
              if bounds[(fr, kp)] is not None else np.nan for kp in ys]
        ax.plot(bx, range(len(ys)), "w--", lw=2, label="predicted boundary (|z| = 1)")
        ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel("sample period Ts [ms]")
    fig.suptitle("PD position loop on VoltageDrive: co-simulated overshoot and stability vs "
                 "sample period, delay and kp; dashed: predicted stability boundary")
    save_figure(fig, path, show)


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/stability_map")

"""Map of the measured PWM current ripple of PWMDrive over f_pwm 1–50 kHz × L 20 µH–1 mH,
locked and free rotor, against the exact RL form (lecture notes §2.3).

Every point runs through the sweep engine (a ``PlantCase`` on PWMDrive, unipolar sawtooth
modulation, m = 0.5): the plant is stepped across the RL transient (14 L/R), one PWM period
is sampled finely and at every gate edge, and the peak-to-peak current is measured.

* locked rotor: Il = 1e9 kg·m² (no back EMF);
* free rotor: the default load, run from rest for 0.1 s (~9 mechanical time constants) so
  the back EMF is (nearly) steady -- the ripple then follows the same RL form, the back EMF
  only shifting the mean current.

Writes ``ripple_map.png`` (heatmaps of measured/exact − 1 for both rotors, and the measured
ripple) and ``ripple_map.csv`` (the sweep table with the exact and linear predictions).

    python experiments/ripple_map.py [out_dir]
"""

import math
import sys
from pathlib import Path

import servolab
from servolab import examples
from servolab.analysis import ripple
from servolab.plotting import pyplot, save_figure, sweep_heatmap
from servolab.sim.cases import PlantCase
from servolab.sim.samplers import log_axis
from servolab.tables import print_table

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"

VDC, R, RON, M, MODE, CARRIER = 12.0, 1.9, 1e-3, 0.5, 2, 1
FREE_SETTLE = 0.1      # s: ~9 mechanical time constants of the free rotor (J R / Kt² ≈ 11 ms)
FREQS = log_axis(1e3, 50e3, 10)
INDUCTANCES = log_axis(20e-6, 1e-3, 10)


def map_point(plant, point):
    """Sweep case (PlantCase): the measured ripple of one point on the initialized plant."""
    f, L = point["f_pwm"], point["L"]
    T = 1.0 / f
    k0 = ripple.steady_periods(L, R + 2 * RON, T)
    if point["rotor"] == "free":
        k0 = max(k0, math.ceil(FREE_SETTLE / T))
    plant.step_to(k0 * T)
    times = ripple.period_grid(k0 * T, T, 200, ripple.edges(M, MODE, CARRIER, T))
    i = plant.sample(times, ["i"])[:, 0]
    return {"ripple_A": float(i.max() - i.min()), "mean_current_A": float(i.mean())}


def points(freqs, inductances):
    """Locked then free rotor; L varies fastest."""
    return [{"rotor": name, "Il": Il, "f_pwm": f, "L": L}
            for name, Il in (("locked", 1e9), ("free", 2e-3)) for f in freqs for L in inductances]


def run(out_dir, show=False, fmu=None, quick=False, executor="processes", workers=None):
    """Run the map; returns ``{"table": the sweep table, "max_rel_error": {rotor: worst
    |measured/exact − 1|}}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("PWMDrive", MANIFEST, fmu)
    freqs = FREQS[::4] if quick else FREQS
    inds = INDUCTANCES[::4] if quick else INDUCTANCES
    case = PlantCase(fmu, map_point, dict(m=M, pwm_mode=MODE, carrier=CARRIER, R=R, Ron=RON,
                                          Vdc=VDC), tolerance=1e-8, extra_axes=["rotor"])
    table = servolab.sweep(case, points=points(freqs, inds), executor=executor,
                           workers=workers, progress=False)
    rt = R + 2 * RON
    table["ripple_exact_A"] = [ripple.ripple_exact(M, MODE, CARRIER, VDC, L, f, rt)
                               for f, L in zip(table.f_pwm, table.L)]
    table["ripple_linear_A"] = [ripple.ripple_linear(M, MODE, CARRIER, VDC, L, f)
                                for f, L in zip(table.f_pwm, table.L)]
    table["rel_error_vs_exact"] = table.ripple_A / table.ripple_exact_A - 1
    table["f_kHz"] = table.f_pwm / 1e3
    table["L_uH"] = table.L * 1e6
    worst = {r: float(part.rel_error_vs_exact.abs().max()) for r, part in table.groupby("rotor")}

    plt = pyplot(show)
    fig, axes = plt.subplots(2, 2, figsize=(13, 10))
    for col, rotor in enumerate(("locked", "free")):
        part = table[table.rotor == rotor]
        sweep_heatmap(part, "f_kHz", "L_uH", "rel_error_vs_exact", ax=axes[0, col], cmap="coolwarm",
                      label="measured / exact − 1",
                      title=f"{rotor} rotor: measured / exact RL − 1 (worst {worst[rotor]:.1e})")
        sweep_heatmap(part, "f_kHz", "L_uH", "ripple_A", ax=axes[1, col], log_color=True,
                      label="Δi [A]", title=f"{rotor} rotor: measured peak-to-peak ripple")
    fig.suptitle(f"PWMDrive current ripple, unipolar sawtooth, m = {M}, Vdc = {VDC:g} V, "
                 f"R = {R} Ω (sweep engine, {len(table)} points)")
    save_figure(fig, out_dir / "ripple_map.png", show)
    table.drop(columns=["f_kHz", "L_uH"]).to_csv(out_dir / "ripple_map.csv", float_format="%.10g")
    print_table(["rotor", "points", "failed", "worst |meas/exact-1|"],
                [[r, int((table.rotor == r).sum()), int(((table.rotor == r) &
                                                         (table.status != "ok")).sum()), w]
                 for r, w in worst.items()])
    return {"table": table, "max_rel_error": worst}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/ripple_map")

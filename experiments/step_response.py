"""Position step on VoltageDrive with a PD and a PID at 1 kHz: co-simulated vs predicted.

The co-simulation (servolab.cosimulate, ideal sensing of phi_l) is compared with
the python-control prediction (linearized plant, exact ZOH discretization with
the computation delay, the controller's discrete transfer function).  Writes
``step_response.png``, ``step_response.csv`` (samples of both) and
``step_response_metrics.csv`` (rise time, overshoot, settling time and
steady-state error of each, and the largest sample difference), and prints the
metrics table.

    python experiments/step_response.py [out_dir]
"""

import sys
from pathlib import Path

import numpy as np

import servolab
from servolab import analysis, examples
from servolab.plotting import pyplot, save_figure
from servolab.tables import print_table, write_csv

MANIFEST = Path(__file__).resolve().parents[1] / "fmus" / "manifest.toml"
MEASURED, COMMAND = "phi_l", "u"

METRIC_HEADER = ["controller", "source", "rise_time_s", "overshoot_pct", "settling_time_s",
                 "steady_state_error_rad", "max_sample_diff_pct_of_step"]


def run(out_dir, show=False, fmu=None, sample_period=1e-3, delay=0.0, step=0.02,
        stop_time=0.3, controllers=("PD", "PID")):
    """Run the experiment; returns ``{"metrics": rows, "max_error_pct": {kind: err}}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = examples.plant_fmu("VoltageDrive", MANIFEST, fmu)
    plant = analysis.linearize(fmu, [COMMAND], [MEASURED])
    plt = pyplot(show)
    Ts = float(sample_period)

    fig, (ax, axu) = plt.subplots(2, 1, figsize=(8, 7), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    rows, columns, errors = [], {}, {}
    for j, kind in enumerate(controllers):
        ctrl = examples.position_controller(Ts, setpoint=step, kind=kind)
        res = servolab.cosimulate(fmu, ctrl, stop_time=stop_time, delay=delay,
                               output_interval=Ts / 10)
        s, tr = res.samples, res.trace
        pred = analysis.predict_loop(plant, ctrl, Ts, delay)
        t, y_pred, u_pred = analysis.predict_step(pred, len(s), step)
        err = float(np.max(np.abs(s[MEASURED] - y_pred)) / abs(step) * 100)
        errors[kind] = err
        m_c = analysis.step_metrics(s["time"], s[MEASURED], reference=step)
        m_p = analysis.step_metrics(t, y_pred, reference=step)
        m_t = analysis.step_metrics(tr["time"], tr[MEASURED], reference=step)
        for src, m, e in (("co-simulated (samples)", m_c, err), ("predicted (samples)", m_p, 0.0),
                          ("co-simulated (trace)", m_t, float("nan"))):
            rows.append([kind, src, m.rise_time, m.overshoot, m.settling_time,
                         m.steady_state_error, e])
        columns[f"{kind}_cosim"] = s[MEASURED]
        columns[f"{kind}_predicted"] = y_pred
        columns[f"{kind}_u_cosim"] = s[COMMAND]
        columns[f"{kind}_u_predicted"] = u_pred
        columns.setdefault("time", s["time"])
        c = f"C{j}"
        ax.plot(tr["time"] * 1e3, tr[MEASURED], color=c, lw=1.2,
                label=f"{kind} co-simulated (trace)")
        ax.plot(s["time"] * 1e3, s[MEASURED], ".", color=c, ms=4,
                label=f"{kind} co-simulated samples")
        ax.plot(t * 1e3, y_pred, "o", mfc="none", color="k" if j == 0 else "0.5", ms=6,
                markevery=max(1, len(t) // 60), label=f"{kind} python-control prediction")
        axu.step(s["time"] * 1e3, s[COMMAND], where="post", color=c, lw=1,
                 label=f"{kind} u co-simulated")
        axu.plot(t * 1e3, u_pred, "o", mfc="none", color="k" if j == 0 else "0.5", ms=4,
                 markevery=max(1, len(t) // 60))
    ax.axhline(step, color="0.6", ls=":", lw=1)
    ax.set_ylabel("joint angle phi_l [rad]")
    ax.set_title(f"VoltageDrive position step {step} rad, Ts = {Ts * 1e3:g} ms, "
                 f"delay = {delay * 1e3:g} ms\nmax sample difference: "
                 + ", ".join(f"{k} {e:.2g} % of step" for k, e in errors.items()))
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    axu.set_ylabel("armature voltage u [V]")
    axu.set_xlabel("time [ms]")
    axu.grid(True, alpha=0.3)
    save_figure(fig, out_dir / "step_response.png", show)

    names = ["time"] + [k for k in columns if k != "time"]
    write_csv(out_dir / "step_response.csv", names,
                     [[float(columns[n][i]) for n in names] for i in range(len(columns["time"]))])
    write_csv(out_dir / "step_response_metrics.csv", METRIC_HEADER, rows)
    print_table(METRIC_HEADER, rows)
    return {"metrics": rows, "max_error_pct": errors}


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "out/step_response")

"""Examples, written as functions so the tests run them."""

from pathlib import Path

import numpy as np

from .plotting import pyplot, save_figure

__all__ = ["voltage_drive_step"]


def voltage_drive_step(fmu, out_dir, u=12.0, stop_time=0.1, step=1e-4, show=False):
    """Open-loop voltage step on the VoltageDrive FMU, co-simulated with fmpy.

    Parameters
    ----------
    fmu : str or pathlib.Path
        ``VoltageDrive.fmu``.
    out_dir : str or pathlib.Path
        Receives ``voltage_drive_step.csv`` and ``voltage_drive_step.png``.
    u : float
        Armature voltage step [V].
    stop_time, step : float
        Simulated time and communication step [s].
    show : bool
        Show the figure interactively.

    Returns
    -------
    numpy.ndarray
        Structured result array (time, i, w_m, w_l, phi_l, tau_m).
    """
    import fmpy

    plt = pyplot(show)

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = ["i", "w_m", "w_l", "phi_l", "tau_m"]
    result = fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop_time, output_interval=step,
                               start_values={"u": u}, output=names)
    fmpy.write_csv(str(out_dir / "voltage_drive_step.csv"), result)

    fig, (ax_i, ax_w) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    t_ms = result["time"] * 1e3
    ax_i.plot(t_ms, result["i"])
    ax_i.set_ylabel("armature current i [A]")
    ax_i.set_title(f"VoltageDrive: {u:g} V step from rest (FMU co-simulation)")
    ax_w.plot(t_ms, result["w_l"])
    ax_w.set_ylabel("joint speed w_l [rad/s]")
    ax_w.set_xlabel("time [ms]")
    for ax in (ax_i, ax_w):
        ax.grid(True, alpha=0.3)
    save_figure(fig, out_dir / "voltage_drive_step.png", show)
    return np.asarray(result)

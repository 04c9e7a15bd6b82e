"""Examples, written as functions so the tests run them, and the set-up the
experiments share: the manifest's FMUs and the joint position controller.

The position controller (joint angle ``phi_l`` -> armature voltage ``u`` of
``VoltageDrive``): kp = 350 V/rad, kd = 1.6 V·s/rad, derivative filter
Tf = 0.2 ms (PID: ki = 3500 V/(rad·s)); about 30 ms settling and 5 % overshoot
at 1 kHz, phase margin 58 deg.  Without saturation a 0.02 rad step keeps the
loop linear (7 V at the first sample), so the python-control prediction is
exact.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .plotting import pyplot, save_figure
from .sim.plant import Plant

__all__ = ["KP", "KD", "KI", "TF", "plant_fmu", "position_controller", "voltage_drive_step",
           "SPLIT_ROBOT_CONNECTIONS", "SPLIT_ROBOT_POWER", "split_robot"]

#: Position-loop gains: kp [V/rad], kd [V·s/rad], ki [V/(rad·s)], derivative filter Tf [s].
KP, KD, KI, TF = 350.0, 1.6, 3500.0, 2e-4


def plant_fmu(name: str, manifest: str | os.PathLike | None = None,
              fmu: str | os.PathLike | None = None) -> Path:
    """The FMU of a plant of the manifest (built if its inputs changed), or `fmu` if given.

    Parameters
    ----------
    name : str
        The FMU's name without ``.fmu`` (``"VoltageDrive"``).
    manifest : str or pathlib.Path, optional
        ``fmus/manifest.toml``; found from the working directory if omitted.
    fmu : str or pathlib.Path, optional
        An FMU to use instead (returned as it is).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    servolab.ConfigurationError
        The manifest lists no such plant.
    """
    from .compiler.manifest import build_all
    from .errors import ConfigurationError

    if fmu is not None:
        return Path(fmu)
    for path in build_all(manifest, log=lambda line: None):
        if path.name == f"{name}.fmu":
            return path
    raise ConfigurationError(f"the manifest lists no plant {name!r}", name=name)


def position_controller(sample_period: float, setpoint: float = 0.0, kind: str = "PD", **kw):
    """The PD (or, with ``kind="PID"``, PID) joint position controller of the module docstring.

    Parameters
    ----------
    sample_period : float
        Ts [s].
    setpoint : float
        Joint angle reference [rad].
    kind : {"PD", "PID"}
    **kw
        More arguments of :class:`servolab.control.PID`.

    Returns
    -------
    servolab.control.PID
    """
    from .control import PID

    ki = KI if kind == "PID" else 0.0
    return PID(KP, ki, KD, sample_period, setpoint=setpoint, measurement="phi_l", command="u",
               derivative_filter=TF, **kw)


def voltage_drive_step(fmu: str | os.PathLike, out_dir: str | os.PathLike, u: float = 12.0,
                       stop_time: float = 0.1, step: float = 1e-4,
                       show: bool = False) -> np.ndarray:
    """Open-loop voltage step on the VoltageDrive FMU, co-simulated step by step.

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
    from .tables import write_csv

    plt = pyplot(show)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = ["i", "w_m", "w_l", "phi_l", "tau_m"]
    times = np.arange(int(round(stop_time / step)) + 1) * step
    with Plant.open(fmu, {"u": u}) as plant:
        values = np.vstack([plant.get(names), plant.sample(times[1:], names)])
    result = np.rec.fromarrays([times, *values.T], names=["time", *names])
    write_csv(out_dir / "voltage_drive_step.csv", result.dtype.names, result.tolist())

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


#: Connections of the split robot: two compliant drives and the arm carrying drive 2.
SPLIT_ROBOT_CONNECTIONS = (
    "drive1.tau -> arm.tau1", "drive2.tau -> arm.tau2", "drive2.tau_r -> arm.tau_r2",
    "arm.q1 -> drive1.phi_load", "arm.w1 -> drive1.w_load",
    "arm.q2 -> drive2.phi_load", "arm.w2 -> drive2.w_load", "arm.a1 -> drive2.a_support",
)
#: Power bonds of the split robot: the joint torque times the joint speed, both sides.
SPLIT_ROBOT_POWER = {
    "joint1": ("drive1.tau", "drive1.w_load", "arm.tau1", "arm.w1"),
    "joint2": ("drive2.tau", "drive2.w_load", "arm.tau2", "arm.w2"),
}


def split_robot(drive: str | os.PathLike, arm: str | os.PathLike, start_values=None):
    """The split two-axis robot: instances ``drive1``, ``drive2`` of a compliant drive FMU
    and ``arm`` of ``SplitTwoLinkArm``, connected as ``CompliantTwoAxisRobot`` is inside.

    Parameters
    ----------
    drive : str or pathlib.Path
        FMU of ``CompliantVoltageDrive`` (or the averaged or PWM variant).
    arm : str or pathlib.Path
        FMU of ``SplitTwoLinkArm``.
    start_values : dict of str to dict, optional
        Per instance start values.

    Returns
    -------
    servolab.sim.system.System
    """
    from .sim.system import System

    return System({"drive1": drive, "drive2": drive, "arm": arm}, SPLIT_ROBOT_CONNECTIONS,
                  start_values, SPLIT_ROBOT_POWER)

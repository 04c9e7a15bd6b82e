"""Shared set-up of the experiments: the VoltageDrive FMU, its linearization and
the PD/PID position controllers (joint angle phi_l, armature voltage u).

Gains (V/rad, V·s/rad): kp = 350, kd = 1.6, derivative filter Tf = 0.2 ms; about
30 ms settling and 5 % overshoot at 1 kHz, phase margin 58 deg.  No saturation:
the steps (0.02 rad -> 7 V at the first sample) keep the loop linear, so the
python-control prediction is exact.
"""

import csv
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
try:
    import servolab  # noqa: F401
except ImportError:  # plain checkout
    sys.path.insert(0, str(ROOT / "python"))
    import servolab  # noqa: F401

from servolab import analysis  # noqa: E402
from servolab.control import PID  # noqa: E402
from servolab.plotting import pyplot  # noqa: E402,F401  (re-exported for the experiments)

KP, KD, KI, TF = 350.0, 1.6, 3500.0, 2e-4
MEASURED, COMMAND = "phi_l", "u"


def voltage_drive_fmu(fmu=None):
    """Path of VoltageDrive.fmu: `fmu` if given, else fmus/VoltageDrive.fmu (built if stale)."""
    if fmu is not None:
        return Path(fmu)
    from servolab.compiler.manifest import build_all
    for path in build_all(ROOT / "fmus" / "manifest.toml", log=lambda line: None):
        if path.name == "VoltageDrive.fmu":
            return path
    raise FileNotFoundError("fmus/manifest.toml does not list VoltageDrive")


def plant(fmu):
    """Linearized u -> phi_l (3 states: angle, speed, current), from the FMU's ME side."""
    return analysis.linearize(fmu, [COMMAND], [MEASURED])


def controller(sample_period, setpoint=0.0, kind="PD", **kw):
    """The PD (or PID with ki = KI) position controller at `sample_period`."""
    ki = KI if kind == "PID" else 0.0
    return PID(KP, ki, KD, sample_period, setpoint=setpoint, measurement=MEASURED,
               command=COMMAND, derivative_filter=TF, **kw)


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in rows:
            w.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])
    return path


def print_table(header, rows):
    cells = [[f"{v:.4g}" if isinstance(v, float) else str(v) for v in r] for r in rows]
    width = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(header)]
    print("  ".join(h.rjust(w) for h, w in zip(header, width)))
    for c in cells:
        print("  ".join(x.rjust(w) for x, w in zip(c, width)))

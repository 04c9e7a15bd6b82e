"""Write the rumoca reference traces used by the tests (tests/reference/*.csv).

The traces come from rumoca 0.10.2's own simulator (``Model.simulate``),
which is independent of the servolab back-end (it shares only rumoca's
front-end).  The tests read the CSVs, so they do not need rumoca's simulator
at run time.  Run from anywhere:

    python tests/reference/make_references.py

Each CSV starts with ``#`` comment lines naming the source, the model and the
simulation settings, then a header row (``time`` and variable names) and at
most ~500 rows.  Event instants appear twice (values before and after).
"""

import csv
import sys
from pathlib import Path

import numpy as np
import rumoca

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent
ROOT = TESTS.parent
SOURCE = "rumoca 0.10.2 Model.simulate"

# name -> (model source text, model name, T, dt, {csv column: rumoca variable})
CASES = {}


def _test_model(name, T, dt, columns):
    src = (TESTS / "models" / f"{name}.mo").read_text()
    CASES[name] = (src, name, T, dt, {c: c for c in columns})


_test_model("Aliases", 2.0, 0.005, ["x", "y1", "y2", "y3", "a", "b", "c", "d", "e"])
_test_model("GearedInertias", 3.0, 0.01, ["w1", "w2", "phi2"])
_test_model("ResistorBridge", 1.0, 0.0025, ["vB", "vC", "i5"])
_test_model("DiodeResistor", 1.0, 0.0025, ["i", "v_d"])
_test_model("SwitchedRC", 0.2, 0.0005, ["v", "i"])
_test_model("NoEvent", 3.0, 0.006, ["x_out", "y_out", "s"])
_test_model("VectorMatrix", 5.0, 0.01, ["x[1]", "x[2]", "y[1]", "y[2]", "n2"])
_test_model("ParameterBindings", 2.0, 0.005, ["y1", "y2"])

_VD_OUT = ["i", "phi_m", "w_m", "phi_l", "w_l", "tau_m"]


def _voltage_drive(name, u, tau_ext, T=0.1, dt=2e-4):
    src = (f"model {name}\n"
           f"  ServoLab.Plants.VoltageDrive p(u = {u!r}, tau_ext = {tau_ext!r});\n"
           f"end {name};\n")
    CASES[name] = (src, name, T, dt, {c: f"p.{c}" for c in _VD_OUT})


# step u = 12 V from rest, no load torque
_voltage_drive("VoltageDriveStep12V", 12.0, 0.0)
# external torque on the load shaft, armature shorted (u = 0)
_voltage_drive("VoltageDriveTauExt", 0.0, 0.1)


def make(name):
    src, model, T, dt, columns = CASES[name]
    session = rumoca.Session(roots=[str(ROOT / "modelica")])
    m = session.loads(src, model=model, filename=f"{model}.mo")
    res = m.simulate(t=(0.0, T), dt=dt)
    d = res.to_dict()
    t = np.asarray(d["time"], dtype=float)
    data = d["data"]
    missing = [v for v in columns.values() if v not in data]
    if missing:
        raise KeyError(f"{name}: rumoca result lacks {missing}; has {sorted(data)}")
    out = HERE / f"{name}.csv"
    with open(out, "w", newline="") as f:
        f.write(f"# source: {SOURCE}\n")
        f.write(f"# model: {model}" + (f" = {' '.join(src.split())}"
                                       if name.startswith("VoltageDrive") else "") + "\n")
        f.write(f"# simulate(t=(0, {T!r}), dt={dt!r}); rows: {len(t)}\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["time"] + list(columns))
        for k in range(len(t)):
            w.writerow([repr(float(t[k]))] + [repr(float(np.asarray(data[v])[k]))
                                              for v in columns.values()])
    print(f"{out.relative_to(ROOT)}: {len(t)} rows")


def main(argv):
    names = argv or list(CASES)
    for name in names:
        make(name)


if __name__ == "__main__":
    main(sys.argv[1:])

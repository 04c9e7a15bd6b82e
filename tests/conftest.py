"""Shared fixtures of the servolab test suite.

* ``fmu``: builds each FMU once per session (cache keyed by model name).
* ``fmu_slave``: a manual fmpy ``FMU2Slave`` for Co-Simulation step loops.
* ``tube``: ``tube_check`` (rel = 0.002, as in MSL regression tests) that asserts
  with the TubeResult in the message and records the worst
  ``max_relative_error`` per model, printed in the terminal summary.
* ``reference``: reads the rumoca reference traces in ``tests/reference/``.

Expected values never come from the code under test: closed forms written
in the tests, or the traces rumoca 0.10.2's own simulator wrote (see
``tests/reference/make_references.py``).
"""

import csv
import os
import sys
from pathlib import Path

import numpy as np
import pytest

# Test this checkout's servolab, also in subprocesses, whatever else is installed.
_PYTHON_DIR = str(Path(__file__).resolve().parents[1] / "python")
sys.path.insert(0, _PYTHON_DIR)
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (_PYTHON_DIR, os.environ.get("PYTHONPATH")) if p)
import servolab  # noqa: E402,F401

from servolab.tube import tube_check

TESTS_DIR = Path(__file__).resolve().parent
MODELS_DIR = TESTS_DIR / "models"
REFERENCE_DIR = TESTS_DIR / "reference"
LIBRARY_DIR = TESTS_DIR.parent / "modelica" / "ServoLab"

TUBE_REL = 0.002

# worst max_relative_error seen per model (key -> (error, description))
_WORST = {}


def model_source(model):
    """(path, qualified name) to build `model` from."""
    if model.startswith("ServoLab."):
        return LIBRARY_DIR, model
    return MODELS_DIR / f"{model}.mo", model


@pytest.fixture(scope="session")
def fmu(tmp_path_factory):
    """fmu(model) -> path of the FMU of `model`, built once per session."""
    cache = {}
    out = tmp_path_factory.mktemp("fmus")

    def get(model):
        if model not in cache:
            path, name = model_source(model)
            cache[model] = servolab.build_fmu(path, name, out / model.replace(".", "_"))
        return cache[model]

    return get


@pytest.fixture(scope="session")
def fmu_slave(fmu, tmp_path_factory):
    """fmu_slave(model) -> a new, instantiated FMU2Slave of `model` (extracted once)."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    extracted = {}
    slaves = []

    def make(model):
        if model not in extracted:
            path = fmu(model)
            unzip = tmp_path_factory.mktemp("unzip_" + model.replace(".", "_"))
            fmpy.extract(str(path), str(unzip))
            extracted[model] = (fmpy.read_model_description(str(path)), str(unzip))
        md, unzip = extracted[model]
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"{model}_{len(slaves)}")
        slave.instantiate()
        slave.vr = {v.name: v.valueReference for v in md.modelVariables}
        slaves.append(slave)
        return slave

    yield make
    for s in slaves:
        try:
            s.freeInstance()
        except Exception:
            pass


def _tube_assert(model, what, t_ref, y_ref, t, y, rel=TUBE_REL, kind="other"):
    res = tube_check(np.asarray(t_ref, float), np.asarray(y_ref, float),
                     np.asarray(t, float), np.asarray(y, float), rel=rel)
    err = res.max_relative_error
    key = (model, kind)
    if key not in _WORST or not (err <= _WORST[key][0]):
        _WORST[key] = (err, what)
    assert res, f"{model}: {what} outside the tube (rel={rel}): {res!r}"
    return res


@pytest.fixture
def tube():
    """tube(model, what, t_ref, y_ref, t, y, kind=...) asserts that (t, y) is
    inside the tube around (t_ref, y_ref); `kind` groups the recorded worst
    max_relative_error in the terminal summary (e.g. "ME/closed form")."""
    return _tube_assert


def read_reference(name):
    """(header comment lines, {column: array}) of tests/reference/<name>.csv."""
    path = REFERENCE_DIR / f"{name}.csv"
    header = []
    with open(path, newline="") as f:
        lines = []
        for line in f:
            if line.startswith("#"):
                header.append(line[1:].strip())
            else:
                lines.append(line)
    rows = list(csv.reader(lines))
    cols = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]], dtype=float)
    return header, {c: data[:, k] for k, c in enumerate(cols)}


@pytest.fixture(scope="session")
def reference():
    """reference(name) -> {column: array} of a rumoca reference CSV (checks its source header)."""
    def get(name):
        header, data = read_reference(name)
        assert any("rumoca 0.10.2 Model.simulate" in h for h in header), header
        return data
    return get


def pytest_terminal_summary(terminalreporter):
    """Worst max_relative_error per model and comparison (signals with jumps,
    whose error at the jump instant is the jump height, are listed apart)."""
    if _WORST:
        terminalreporter.write_sep("-", "worst tube max_relative_error per model and comparison")
        for (model, kind) in sorted(_WORST):
            err, what = _WORST[(model, kind)]
            terminalreporter.write_line(f"{model:26s} {kind:28s} {err:10.3g}   ({what})")

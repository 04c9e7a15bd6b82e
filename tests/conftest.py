"""Shared fixtures of the servolab test suite.

* ``fmu``: builds each FMU once per session (cache keyed by model name).
* ``plant``: a new :class:`servolab.Plant` (instantiated, not initialized) for
  explicit Co-Simulation step loops.
* ``tube``: ``tube_check`` (rel = 0.002, as in MSL regression tests) that asserts
  with the TubeResult in the message and records the worst
  ``max_relative_error`` per model, printed in the terminal summary.
* ``experiment``: loads ``experiments/<name>.py`` as a module.
* ``reference``: reads the rumoca reference traces in ``tests/reference/``.

Expected values never come from the code under test: closed forms written
in the tests, or the traces rumoca 0.10.2's own simulator wrote (see
``tests/reference/make_references.py``).
"""

import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest

import servolab
from servolab.regression import tube_check

TESTS_DIR = Path(__file__).resolve().parent
# the tests (and their subprocesses) must run this checkout's servolab: `pip install -e .`
if Path(servolab.__file__).resolve().parents[2] != TESTS_DIR.parent:
    raise pytest.UsageError(f"servolab is imported from {servolab.__file__}, not from this checkout "
                            f"{TESTS_DIR.parent}: run `python3 -m pip install -e .[test]` here")
MODELS_DIR = TESTS_DIR / "models"
REFERENCE_DIR = TESTS_DIR / "reference"
LIBRARY_DIR = TESTS_DIR.parent / "modelica" / "ServoLab"
EXPERIMENTS_DIR = TESTS_DIR.parent / "experiments"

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


@pytest.fixture
def plant(fmu):
    """plant(model) -> a new, instantiated :class:`servolab.Plant` of `model`, freed after the test."""
    plants = []

    def make(model):
        plants.append(servolab.Plant(fmu(model), instance_name=f"{model}_{len(plants)}"))
        return plants[-1]

    yield make
    for p in plants:
        p.free()


@pytest.fixture(scope="session")
def experiment():
    """experiment(name) -> the module experiments/<name>.py, loaded from its file."""
    def load(name):
        spec = importlib.util.spec_from_file_location(f"experiment_{name}", EXPERIMENTS_DIR / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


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

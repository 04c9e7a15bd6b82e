"""The generated C code (issue 7, item 7): readable, lean, safe, defined once.

* every generated assignment names its variable in a comment, and names reach
  the C code only sanitized (comments) or escaped (strings);
* start values come from one static table;
* outputs and aliases nothing reads during integration are computed only when
  they are read, and are current whenever an FMI getter returns them;
* solver ids and log categories have one definition (the Python one) and the
  built library exports only the FMI API;
* the Modelica library carries servolab's version.
"""

import ctypes
import math
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.fmi2 import FMU2Model, FMU2Slave

import servolab
from servolab.compiler.codegen import SOLVER_METHODS, c_comment, split_evaluation
from servolab.compiler.frontend import load_flat_model
from servolab.compiler.model_description import LOG_CATEGORIES
from servolab.compiler.pipeline import compile_flat_model

ROOT = Path(__file__).resolve().parents[2]
RUNTIME = ROOT / "python" / "servolab" / "compiler" / "runtime"

# Outputs that nothing in the integration reads: y, z (assignments), w (alias of a),
# s (reads only a frozen relation), q (alias of the input).  der(x) = u - x.
LAZY = """
model Lazy "outputs computed when read"
  input Real u(start = 1);
  Real x(start = 2, fixed = true);
  output Real y;
  output Real z;
  output Real w;
  output Real s;
  output Real q;
  Real a;
equation
  der(x) = u - x;
  y = 3*x + u;
  z = y*y;
  a = sin(time);
  w = a;
  s = if x > 1.5 then 1 else -1;
  q = u;
end Lazy;
"""

# Names that try to break out of C comments and strings.
NASTY = """
model Nasty
  Real 'x*/ evil /*'(start = 1, fixed = true);
  output Real 'y??/';
  output Real 'z\\\\ "q"';
equation
  der('x*/ evil /*') = -'x*/ evil /*';
  'y??/' = 2*'x*/ evil /*';
  'z\\\\ "q"' = 3*'x*/ evil /*';
end Nasty;
"""


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("generated")
    cache = {}

    def get(name, text=None):
        """A test model given by its text, or a plant of the library by its short name."""
        if name not in cache:
            if text is not None:
                path = out / f"{name}.mo"
                path.write_text(text)
                fmu = servolab.build_fmu(path, name, out / name)
            else:
                fmu = servolab.build_fmu(ROOT / "modelica" / "ServoLab", f"ServoLab.Plants.{name}", out / name)
            with zipfile.ZipFile(fmu) as zf:
                files = {n: zf.read(n) for n in zf.namelist()}
            cache[name] = (fmu, files)
        return cache[name]
    return get


def _function(model_c, name):
    m = re.search(r"^\S[^\n]*\b" + name + r"\(SLModel \*m\)\n\{\n(.*?)\n\}\n", model_c, re.S | re.M)
    assert m, name
    return m.group(1)


def _names_by_vr(files):
    root = ET.fromstring(files["modelDescription.xml"])
    return {int(sv.get("valueReference")): sv.get("name") for sv in root.iter("ScalarVariable")}


# ---- comments and sanitizing -------------------------------------------------

@pytest.mark.parametrize("text", ["a*/b", "/*", "*/*/", "x*/ evil /*", "a\nb", "??/", "tab\there", "é€",
                                  "back\\slash", "*" * 300 + "/", "/" * 5 + "*" * 5])
def test_c_comment_cannot_end_or_nest_a_comment(text):
    safe = c_comment(text)
    assert "*/" not in safe and "/*" not in safe
    assert all(" " <= ch <= "~" for ch in safe) and "?" not in safe
    assert len(safe) <= 160 + 4 * 3 * 160   # bounded even if every character is escaped
    # a comment built from it closes exactly once
    assert (f"/* {safe} */").count("*/") == 1


def test_every_assignment_names_its_variable(built):
    _, files = built("PWMDrive")
    model_c = files["sources/model.c"].decode()
    names = _names_by_vr(files)
    assigned = re.findall(r"^\s+V\((\d+)\) = [^\n]*;  /\* (.*) \*/$", model_c, re.M)
    bare = re.findall(r"^\s+V\(\d+\) = [^\n]*;$", model_c, re.M)
    assert bare == []
    assert len(assigned) > 200
    for vr, comment in assigned:
        assert comment == c_comment(names[int(vr)]) or comment.startswith("pre("), (vr, comment)


def test_hostile_names_stay_in_comments_and_strings(built, tmp_path):
    fmu, files = built("Nasty", NASTY)
    model_c = files["sources/model.c"].decode()
    # compiles cleanly (the translation unit fmu.c includes model.c) even with warnings about
    # nested comments and trigraphs as errors
    src = tmp_path / "src"
    src.mkdir()
    for name, data in files.items():
        if name.startswith("sources/"):
            (src / Path(name).name).write_bytes(data)
    cc = shutil.which("cc") or shutil.which("gcc")
    proc = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Wcomment", "-Wtrigraphs", "-Werror", "-fsyntax-only",
                           "fmu.c"], cwd=src, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "'x* / evil / *'" in model_c
    md = fmpy.read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    y, z = "'y??/'", "'z\\\\ \"q\"'"    # the second keeps the Modelica escape: 'z\\ "q"'
    assert {y, z} <= set(vr)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="nasty")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, tolerance=1e-10)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    try:
        slave.doStep(0.0, 1.0)
        assert slave.getReal([vr[y], vr[z]]) == pytest.approx([2 * math.exp(-1.0), 3 * math.exp(-1.0)], rel=1e-7)
    finally:
        slave.terminate()
        slave.freeInstance()


# ---- start values ------------------------------------------------------------

def test_start_values_are_one_static_table(built):
    fmu, files = built("PWMDrive")
    model_c = files["sources/model.c"].decode()
    assert "static const double sl_start_value[SL_DIM(NR)]" in model_c
    body = _function(model_c, "model_set_start_values")
    assert body.strip() == "memcpy(m->r, sl_start_value, sizeof m->r);"
    # the values a fresh instance reports are the start values of modelDescription.xml
    md = fmpy.read_model_description(str(fmu))
    starts = [v for v in md.modelVariables if v.type == "Real" and v.start is not None]
    assert len(starts) > 20
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="starts")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        values = slave.getReal([v.valueReference for v in starts])
    finally:
        slave.freeInstance()
    checked = 0
    for v, value in zip(starts, values):
        # (discrete variables with an exact start may change at initialization: when initial())
        if v.causality in ("parameter", "input") or (v.initial == "exact" and v.variability == "continuous"):
            assert value == float(v.start), v.name
            checked += 1
    assert checked > 10


# ---- outputs computed when read ----------------------------------------------

def test_outputs_nothing_integrates_are_deferred(tmp_path):
    path = tmp_path / "Lazy.mo"
    path.write_text(LAZY)
    model = compile_flat_model(load_flat_model(path, "Lazy"), "Lazy")
    eager, deferred = split_evaluation(model)
    name = {v.symbol: v.name for v in model.variables}

    def targets(steps):
        return {name[t] for st in steps for t in ([st.target] if hasattr(st, "target") else st.unknowns)}
    assert {"y", "z", "w", "s", "q"} <= targets(deferred)
    assert "der(x)" in targets(eager)
    assert not targets(eager) & targets(deferred)
    assert len(eager) + len(deferred) == len(model.steps) + len(model.alias_steps)


def _x(t, x0, u):
    return u + (x0 - u) * math.exp(-t)


def _expected(x, u, t):
    y = 3 * x + u
    return {"y": y, "z": y * y, "w": math.sin(t), "q": u}


def test_co_simulation_outputs_current_after_steps_and_input_changes(built):
    fmu, files = built("Lazy", LAZY)
    md = fmpy.read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = ["x", "y", "z", "w", "s", "q"]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="lazy_cs")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, tolerance=1e-10)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    try:
        t, u = 0.0, 1.0
        for k, (h, new_u) in enumerate([(0.25, 1.0), (0.25, 5.0), (0.5, -3.0), (0.0, 0.5), (0.5, 0.5)]):
            if new_u != u:
                slave.setReal([vr["u"]], [new_u])
                u = new_u
                got = dict(zip(outs, slave.getReal([vr[n] for n in outs])))
                for n, value in _expected(got["x"], u, t).items():   # before any doStep: the new input shows
                    assert got[n] == pytest.approx(value, rel=1e-14, abs=1e-14), (k, n)
            slave.doStep(t, h)
            t += h
            got = dict(zip(outs, slave.getReal([vr[n] for n in outs])))
            for n, value in _expected(got["x"], u, t).items():
                assert got[n] == pytest.approx(value, rel=1e-14, abs=1e-14), (k, n)
            assert got["s"] == (1.0 if got["x"] > 1.5 else -1.0)
        # x crossed 1.5 (an event) on the way down: x0 = 2, u = 1 then 5 then -3
        assert got["s"] == -1.0 and got["x"] < 1.5
    finally:
        slave.terminate()
        slave.freeInstance()


def _array(values):
    return (ctypes.c_double * len(values))(*values)


def test_model_exchange_outputs_current_after_states_time_and_events(built):
    fmu, _ = built("Lazy", LAZY)
    md = fmpy.read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = ["y", "z", "w", "s", "q"]
    model = FMU2Model(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu)),
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="lazy_me")
    model.instantiate()
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    try:
        model.newDiscreteStates()
        model.enterContinuousTimeMode()
        for t, x in [(0.1, 2.5), (0.7, 1.8), (1.3, 4.0)]:
            model.setTime(t)
            model.setContinuousStates(_array([x]), 1)
            dx = _array([0.0])
            model.getDerivatives(dx, 1)          # derivative part only, then the outputs on demand
            assert dx[0] == 1.0 - x
            got = dict(zip(outs, model.getReal([vr[n] for n in outs])))
            for n, value in _expected(x, 1.0, t).items():
                assert got[n] == pytest.approx(value, rel=1e-15), (t, n)
            assert got["s"] == 1.0               # relation frozen at its last event value (x > 1.5)
        model.setReal([vr["u"]], [2.0])
        assert model.getReal([vr["y"], vr["q"]]) == [3 * 4.0 + 2.0, 2.0]
        # cross x = 1.5: the indicator changes sign, the event switches s
        model.setContinuousStates(_array([1.0]), 1)
        z = _array([0.0])
        model.getEventIndicators(z, 1)
        assert z[0] == pytest.approx(-0.5)
        model.enterEventMode()
        while model.newDiscreteStates()[0]:      # newDiscreteStatesNeeded
            pass
        assert model.getReal([vr["s"], vr["y"]]) == [-1.0, 3 * 1.0 + 2.0]
    finally:
        model.terminate()
        model.freeInstance()


def test_derivative_evaluation_does_not_compute_deferred_outputs(built):
    _, files = built("Lazy", LAZY)
    model_c = files["sources/model.c"].decode()
    derivatives = _function(model_c, "model_evaluate_derivatives")
    outputs = _function(model_c, "model_evaluate_outputs")
    for name in ("y", "z", "w", "s", "q"):
        assert f"/* {name} */" in outputs and f"/* {name} */" not in derivatives
    assert "/* der(x) */" in derivatives


# ---- one definition of solver ids, log categories, version; exports ----------

def test_solver_ids_and_log_categories_come_from_python(built):
    _, files = built("PWMDrive")
    config = files["sources/config.h"].decode()
    defined = dict(re.findall(r"#define (SL_METHOD_\w+) (\d+)", config))
    assert sorted(int(v) for v in defined.values()) == sorted(SOLVER_METHODS.values())
    assert f"#define SL_SOLVER_METHOD {SOLVER_METHODS['exponential']}  /* SL_METHOD_EXPONENTIAL */" in config
    assert int(defined["SL_METHOD_EXPONENTIAL"]) == SOLVER_METHODS["exponential"]
    assert re.findall(r'X\(LOG_\w+, "(\w+)"\)', config) == list(LOG_CATEGORIES)
    xml = ET.fromstring(files["modelDescription.xml"])
    assert [c.get("name") for c in xml.iter("Category")] == list(LOG_CATEGORIES)
    # the fixed runtime spells neither out
    runtime = "".join((RUNTIME / n).read_text() for n in ("fmi2.c", "solver.c", "solver.h", "model.h"))
    for name in LOG_CATEGORIES:
        assert f'"{name}"' not in runtime
    assert not re.search(r"#define SL_METHOD_\w+ \d", runtime)


_KEEP_ALIVE = []


def test_runtime_accepts_exactly_the_declared_log_categories(built):
    from fmpy.fmi2 import (
        calloc,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        free,
    )

    fmu, files = built("PWMDrive")
    md = fmpy.read_model_description(str(fmu))
    messages = []

    def log(env, name, status, category, message):   # formatted by fmpy's printf proxy
        messages.append((status, category.decode(), message.decode()))

    # own callbacks through fmpy's process-wide printf proxy (the runtime passes "%s" and the
    # text); kept alive for the process, since the proxy may still point at them later
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(callbacks))
    _KEEP_ALIVE.append((callbacks, log))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="categories")
    slave.instantiate(callbacks=callbacks)
    try:
        for category in md.logCategories:
            slave.setDebugLogging(True, [category.name])
        assert messages == []
        with pytest.raises(fmpy.fmi1.FMICallException):
            slave.setDebugLogging(True, ["logNoSuchCategory"])
        # the error is reported under the error category of the generated table
        assert [(c, "logNoSuchCategory" in m) for _, c, m in messages] == [("logStatusError", True)]
    finally:
        slave.freeInstance()


def _exported(library):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm not available")
    out = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True, text=True,
                         check=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


def test_library_exports_only_the_fmi_api(built, tmp_path):
    fmu, files = built("PWMDrive")
    [binary] = [n for n in files if n.startswith("binaries/")]
    (tmp_path / "built.so").write_bytes(files[binary])
    exported = _exported(tmp_path / "built.so")
    assert exported and all(name.startswith("fmi2") for name in exported), exported
    # also when sources/ are compiled elsewhere without -fvisibility=hidden
    src = tmp_path / "src"
    src.mkdir()
    for name, data in files.items():
        if name.startswith("sources/"):
            (src / Path(name).name).write_bytes(data)
    cc = shutil.which("cc") or shutil.which("gcc")
    subprocess.run([cc, "-std=c99", "-O1", "-fPIC", "-shared", "-I.", "fmu.c", "-o", "plain.so", "-lm"],
                   cwd=src, check=True, capture_output=True)
    plain = _exported(src / "plain.so")
    assert plain == exported
    assert "fmi2DoStep" in plain and "fmi2GetReal" in plain


def test_library_version_is_servolab_version():
    text = (ROOT / "modelica" / "ServoLab" / "package.mo").read_text()
    versions = re.findall(r'\bversion\s*=\s*"([^"]*)"', text)
    assert versions == [servolab.__version__]

"""Fuzzing (issue 12, "keep it fixed"): mutated library sources and random FMI call sequences.

* ``servolab build`` on a mutated copy of the library (token deletions, swaps,
  truncations, random bytes) either builds the FMU or exits 1 with one line
  naming a ``.mo`` file — never a traceback, never a signal.
* Random FMI 2.0 call sequences (in and out of order) on every plant, in a
  subprocess: wrong-order calls must fail with a status, not crash.

Example counts are bounded (``max_examples``) so the module stays under a minute
or two on the shared CI machine.
"""

import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ROOT / "modelica" / "ServoLab"
TARGETS = ["Plants/VoltageDrive.mo", "Machines/DCMotor.mo", "Electrical/Inductor.mo",
           "Rotational/IdealGear.mo", "Drives/VoltageFed.mo"]
TOKEN = re.compile(rb"\w+|\"(?:\\.|[^\"\\])*\"|\S")


def _mutate(data, source):
    tokens = [m.span() for m in TOKEN.finditer(source)]
    kind = data.draw(st.sampled_from(["delete", "swap", "truncate", "bytes"]), label="kind")
    if kind == "delete":
        a, b = tokens[data.draw(st.integers(0, len(tokens) - 1), label="token")]
        return source[:a] + source[b:]
    if kind == "swap":
        i, j = sorted(data.draw(st.lists(st.integers(0, len(tokens) - 1), min_size=2, max_size=2,
                                         unique=True), label="tokens"))
        (a, b), (c, d) = tokens[i], tokens[j]
        return source[:a] + source[c:d] + source[b:c] + source[a:b] + source[d:]
    if kind == "truncate":
        return source[:data.draw(st.integers(0, len(source)), label="length")]
    at = data.draw(st.integers(0, len(source)), label="at")
    return source[:at] + data.draw(st.binary(min_size=1, max_size=8), label="bytes") + source[at:]


@pytest.fixture(scope="module")
def library_copy(tmp_path_factory):
    base = tmp_path_factory.mktemp("fuzz")
    shutil.copytree(LIBRARY, base / "ServoLab")
    return base / "ServoLab"


@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_library_builds_or_fails_with_one_line(library_copy, data):
    target = data.draw(st.sampled_from(TARGETS), label="file")
    original = (LIBRARY / target).read_bytes()
    mutated = _mutate(data, original)
    out = library_copy.parent / "out"
    (library_copy / target).write_bytes(mutated)
    try:
        proc = subprocess.run([sys.executable, "-m", "servolab", "build", str(library_copy),
                               "--model", "ServoLab.Plants.VoltageDrive", "--out", str(out)],
                              capture_output=True, text=True, timeout=300)
    finally:
        (library_copy / target).write_bytes(original)
    assert proc.returncode >= 0, f"killed by signal {-proc.returncode}"
    assert "Traceback" not in proc.stderr, proc.stderr
    if proc.returncode == 0:
        assert (out / "VoltageDrive.fmu").is_file()
        return
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("servolab: error: "), proc.stderr
    assert ".mo" in lines[0], lines[0]


FMI_SCRIPT = textwrap.dedent("""
    import random, sys
    from fmpy import read_model_description, extract
    from fmpy.fmi2 import FMU2Model, FMU2Slave

    path, seed, sequences = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    md = read_model_description(path)
    unzip = extract(path)
    reals = [v for v in md.modelVariables if v.type == "Real"]
    rng = random.Random(seed)
    calls = errors = 0
    for n in range(sequences):
        cs = n % 2 == 0
        cls = FMU2Slave if cs else FMU2Model
        side = md.coSimulation if cs else md.modelExchange
        fmu = cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=side.modelIdentifier,
                  instanceName="fuzz")
        fmu.instantiate()
        state, t = None, 0.0
        ops = ["setup", "enter", "exit", "set", "get", "step", "reset", "getstate", "setstate",
               "terminate", "event", "states", "derivatives"]
        for _ in range(rng.randint(1, 40)):
            op = rng.choice(ops)
            calls += 1
            try:
                if op == "setup":
                    fmu.setupExperiment(startTime=t)
                elif op == "enter":
                    fmu.enterInitializationMode()
                elif op == "exit":
                    fmu.exitInitializationMode()
                elif op == "set":
                    v = rng.choice(reals)
                    fmu.setReal([v.valueReference], [rng.choice([0.0, -1e300, 1e300, 1.0, rng.uniform(-50, 50)])])
                elif op == "get":
                    fmu.getReal([v.valueReference for v in rng.sample(reals, min(5, len(reals)))])
                elif op == "step" and cs:
                    h = rng.choice([0.0, 1e-9, 1e-5, 1e-3, 0.05, -1e-3])
                    fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                    t += max(h, 0.0)
                elif op == "reset":
                    fmu.reset()
                    t = 0.0
                elif op == "getstate":
                    state = fmu.getFMUState()
                elif op == "setstate" and state is not None:
                    fmu.setFMUState(state)
                elif op == "terminate":
                    fmu.terminate()
                elif op == "event" and not cs:
                    fmu.enterEventMode()
                elif op == "states" and not cs:
                    fmu.getContinuousStates()
                elif op == "derivatives" and not cs:
                    fmu.getDerivatives()
            except Exception:
                errors += 1       # an error status: the wanted answer to a call out of order
        if state is not None:
            try:
                fmu.freeFMUState(state)
            except Exception:
                errors += 1
        fmu.freeInstance()
        fmu.freeLibrary()
    print("RESULT", calls, errors)
""")


def _plants():
    manifest = tomllib.loads((ROOT / "fmus" / "manifest.toml").read_text())
    return [entry["model"] for entry in manifest["fmu"]]


@pytest.mark.parametrize("model", _plants())
def test_random_fmi_call_sequences_do_not_crash(fmu, tmp_path, model):
    proc = subprocess.run([sys.executable, "-c", FMI_SCRIPT, str(fmu(model)), "12", "30"],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode >= 0, f"{model}: killed by signal {-proc.returncode}\n{proc.stderr[-2000:]}"
    assert proc.returncode == 0, proc.stderr[-2000:]
    calls, errors = map(int, proc.stdout.strip().splitlines()[-1].split()[1:])
    assert calls > 300 and 0 < errors < calls        # out-of-order calls were made and refused

"""FMU sources are one translation unit: only the fmi2* API is global, FMI2_FUNCTION_PREFIX
works, and the sources of two FMUs link into one program that runs both (issue 12, item 11)."""

import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from servolab import Plant

PLANTS = {"ServoLab.Plants.VoltageDrive": ("u", 12.0), "ServoLab.Plants.PWMDrive": ("m", 0.5)}
OUTPUTS = ["i", "w_m", "phi_l"]
STEPS, H = 20, 1e-3

# Runs each FMU's CS interface through its prefixed API: 20 steps of 1 ms, prints the outputs.
MAIN_C = r"""
#include <stdio.h>
#include <stdlib.h>
#include "fmi2TypesPlatform.h"
#include "fmi2FunctionTypes.h"
#define DECLARE(P) \
    fmi2InstantiateTYPE P##fmi2Instantiate; fmi2SetupExperimentTYPE P##fmi2SetupExperiment; \
    fmi2EnterInitializationModeTYPE P##fmi2EnterInitializationMode; \
    fmi2ExitInitializationModeTYPE P##fmi2ExitInitializationMode; fmi2SetRealTYPE P##fmi2SetReal; \
    fmi2GetRealTYPE P##fmi2GetReal; fmi2DoStepTYPE P##fmi2DoStep; fmi2FreeInstanceTYPE P##fmi2FreeInstance;
DECLARE(A_) DECLARE(B_)
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)
{ (void)e; (void)n; (void)s; (void)c; (void)m; }
#define RUN(P, GUID, IN, VALUE, OUT)  do { \
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL}; \
    fmi2ValueReference in = IN, out[3] = OUT; fmi2Real v = VALUE, y[3]; int k; \
    fmi2Component c = P##fmi2Instantiate(#P, fmi2CoSimulation, GUID, "", &cb, fmi2False, fmi2False); \
    if (!c) return 1; \
    P##fmi2SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0); \
    P##fmi2EnterInitializationMode(c); P##fmi2SetReal(c, &in, 1, &v); P##fmi2ExitInitializationMode(c); \
    for (k = 0; k < STEPS; k++) if (P##fmi2DoStep(c, k * H, H, fmi2True) != fmi2OK) return 2; \
    P##fmi2GetReal(c, out, 3, y); printf("%.17g %.17g %.17g\n", y[0], y[1], y[2]); \
    P##fmi2FreeInstance(c); } while (0)
int main(void)
{
    RUN(A_, GUID_A, IN_A, VALUE_A, OUT_A);
    RUN(B_, GUID_B, IN_B, VALUE_B, OUT_B);
    return 0;
}
"""


def _cc():
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    return cc


def _run(cmd, cwd):
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))}:\n{out.stderr[-3000:]}"
    return out.stdout


def _unzip(fmu, where):
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(where)
    return where, read_model_description(str(where / "modelDescription.xml"))


def test_only_the_api_is_global(fmu, tmp_path):
    cc = _cc()
    where, md = _unzip(fmu("ServoLab.Plants.PWMDrive"), tmp_path / "pwm")
    sources = where / "sources"
    _run([cc, "-std=c99", "-O2", "-fPIC", "-c", "fmu.c", "-o", str(tmp_path / "unit.o")], sources)
    symbols = _run(["nm", "-g", "--defined-only", str(tmp_path / "unit.o")], tmp_path).split()
    names = [s for s in symbols if s.startswith(("fmi2", "sl_", "model_"))]
    assert names and all(n.startswith("fmi2") for n in names), names
    _run([cc, "-std=c99", "-c", "-DFMI2_FUNCTION_PREFIX=PWMDrive_", "fmu.c", "-o", str(tmp_path / "p.o")],
         sources)
    prefixed = _run(["nm", "-g", "--defined-only", str(tmp_path / "p.o")], tmp_path)
    assert "PWMDrive_fmi2DoStep" in prefixed and " fmi2DoStep" not in prefixed


def test_two_fmus_link_into_one_program(fmu, tmp_path):
    cc = _cc()
    defines, objects, expected = [], [], []
    for tag, (model, (name, value)) in zip("AB", PLANTS.items(), strict=True):
        where, md = _unzip(fmu(model), tmp_path / tag)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        obj = tmp_path / f"{tag}.o"
        _run([cc, "-std=c99", "-O2", "-c", f"-DFMI2_FUNCTION_PREFIX={tag}_", "fmu.c", "-o", str(obj)],
             where / "sources")
        objects.append(str(obj))
        outs = ", ".join(str(vr[o]) for o in OUTPUTS)
        defines += [f'-DGUID_{tag}="{md.guid}"', f"-DIN_{tag}={vr[name]}", f"-DVALUE_{tag}={value!r}",
                    f"-DOUT_{tag}={{{outs}}}"]
        with Plant.open(fmu(model), {name: value}) as p:   # the shipped binary, through fmpy
            for k in range(1, STEPS + 1):
                p.step_to(k * H)
            expected.append(p.get(OUTPUTS))
    (tmp_path / "main.c").write_text(MAIN_C)
    headers = tmp_path / "A" / "sources"
    _run([cc, "-std=c99", f"-I{headers}", f"-DSTEPS={STEPS}", f"-DH={H!r}", *defines, "main.c", *objects,
          "-lm", "-o", "both"], tmp_path)
    lines = _run([str(tmp_path / "both")], tmp_path).splitlines()
    got = np.array([[float(x) for x in line.split()] for line in lines])
    np.testing.assert_allclose(got, np.array(expected), rtol=1e-12)
    assert got[0, 1] != got[1, 1]   # each program part ran its own model

"""Build time of the VoltageDrive FMU (target: <= 5 s) and of a 2000-state RC chain
(tests/models/RCChain.mo, target <= 20 s), split by stage.

Run: python benchmarks/build_time.py [repeats]
Prints the wall time of each stage of `servolab.build_fmu` and the total, best of `repeats`
(the chain once: it takes a while).
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from servolab.compiler.codegen import generate_model_c
from servolab.compiler.frontend import load_flat_model
from servolab.compiler.packaging import build_fmu
from servolab.compiler.pipeline import compile_flat_model

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ROOT / "modelica" / "ServoLab"
MODEL = "ServoLab.Plants.VoltageDrive"
TARGET_SECONDS = 5.0
CHAIN, CHAIN_TARGET_SECONDS = ROOT / "tests" / "models" / "RCChain.mo", 20.0


def measure(path=LIBRARY, model=MODEL):
    """Wall time of each stage and of the whole build_fmu of `model`."""
    sys.setrecursionlimit(50000)   # as build_fmu's deep-stack thread
    t0 = time.perf_counter()
    flat = load_flat_model(path, model)
    t1 = time.perf_counter()
    compiled = compile_flat_model(flat, model.rsplit(".", 1)[-1])
    t2 = time.perf_counter()
    generate_model_c(compiled)
    t3 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        build_fmu(path, model, out)
        total = time.perf_counter() - start
    return {"front-end (rumoca + translation)": t1 - t0, "back-end (alias, index, BLT)": t2 - t1,
            "C generation": t3 - t2, "total build_fmu (incl. gcc, zip)": total}


def cold_build():
    """Wall time of a build in a fresh interpreter (imports and caches cold), as `servolab build` sees it."""
    code = ("import sys, tempfile, time; t = time.perf_counter(); import servolab; "
            "servolab.build_fmu(sys.argv[1], sys.argv[2], tempfile.mkdtemp()); print(time.perf_counter() - t)")
    out = subprocess.run([sys.executable, "-c", code, str(LIBRARY), MODEL], check=True,
                         capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(repeats=3):
    import sympy  # noqa: F401  -- import cost is not part of a build

    best = None
    for _ in range(repeats):
        result = measure()
        best = result if best is None else {k: min(best[k], v) for k, v in result.items()}
    for name, seconds in best.items():
        print(f"{name:36s} {seconds:7.3f} s")
    cold = min(cold_build() for _ in range(repeats))
    print(f"{'cold build in a fresh process':36s} {cold:7.3f} s")
    total = max(best["total build_fmu (incl. gcc, zip)"], cold)
    print(f"target {TARGET_SECONDS:.1f} s: total/target = {total / TARGET_SECONDS:.2f} "
          f"({'OK' if total <= TARGET_SECONDS else 'TOO SLOW'})")
    chain = measure(CHAIN, "RCChain")
    print("RCChain, 2000 states:")
    for name, seconds in chain.items():
        print(f"  {name:34s} {seconds:7.3f} s")
    c_share = chain["total build_fmu (incl. gcc, zip)"] - sum(list(chain.values())[:3])
    print(f"  rumoca's share (with servolab's translation of its DAE) "
          f"{chain['front-end (rumoca + translation)'] / chain['total build_fmu (incl. gcc, zip)']:.0%}; "
          f"gcc and zip ~{c_share:.1f} s; target {CHAIN_TARGET_SECONDS:.0f} s: total/target = "
          f"{chain['total build_fmu (incl. gcc, zip)'] / CHAIN_TARGET_SECONDS:.2f}")
    return 0 if total <= TARGET_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 3))

"""Build time of the VoltageDrive FMU (target: <= 5 s), split by stage.

Run: python benchmarks/build_time.py [repeats]
Prints the wall time of each stage of `servolab.build_fmu` and the total, best of `repeats`.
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

LIBRARY = Path(__file__).resolve().parents[1] / "modelica" / "ServoLab"
MODEL = "ServoLab.Plants.VoltageDrive"
TARGET_SECONDS = 5.0


def measure():
    t0 = time.perf_counter()
    flat = load_flat_model(LIBRARY, MODEL)
    t1 = time.perf_counter()
    compiled = compile_flat_model(flat, "VoltageDrive")
    t2 = time.perf_counter()
    generate_model_c(compiled)
    t3 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        build_fmu(LIBRARY, MODEL, out)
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
    return 0 if total <= TARGET_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 3))

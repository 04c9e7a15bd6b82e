"""Start-up cost of ``import servolab`` in a fresh process, side by side.

Each line is the median wall time of `repeats` fresh interpreters running one
statement; the interpreter's own start-up (``pass``) is subtracted.  A sweep
worker that only co-simulates pays ``import servolab``; before the light-import
layout it paid what ``import servolab.compiler`` costs now (sympy, the passes).

    python benchmarks/import_time.py [repeats]
"""

import statistics
import subprocess
import sys
import time

STATEMENTS = {
    "import numpy": "import numpy",
    "import fmpy.fmi2": "import fmpy.fmi2",
    "import servolab": "import servolab",
    "import servolab + Plant layer (fmpy)": "import servolab, fmpy.fmi2",
    "import servolab.analysis (scipy, control)": "import servolab.analysis",
    "import servolab.compiler (sympy, rumoca)": "import servolab.compiler",
}


def run_once(statement):
    """Wall time [s] of a fresh interpreter running `statement`."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", statement], check=True)
    return time.perf_counter() - start


def main(repeats=9):
    times = {name: [] for name in ["pass", *STATEMENTS]}
    for _ in range(repeats):             # interleaved: load changes hit all alike
        times["pass"].append(run_once("pass"))
        for name, statement in STATEMENTS.items():
            times[name].append(run_once(statement))
    base = statistics.median(times["pass"])
    cost = {name: statistics.median(times[name]) - base for name in STATEMENTS}
    light = cost["import servolab"]
    print(f"median of {repeats} fresh processes; interpreter start-up ({base * 1e3:.0f} ms) "
          f"subtracted")
    for name, t in cost.items():
        print(f"{name:44s} {t * 1e3:7.1f} ms   {t / light:5.2f}x import servolab")
    return light


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))

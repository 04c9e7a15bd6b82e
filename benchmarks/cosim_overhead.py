"""Overhead of servolab's co-simulation master (targets: <= 1.3x a bare fmpy loop, >= 20x real time).

Run: python benchmarks/cosim_overhead.py [stop_time] [repeats]

Both runs drive fmus/VoltageDrive.fmu (built with `servolab build` if missing or stale)
with the same 1 kHz PID position controller (servolab.control.PID), output at every sample:

* bare:     a hand-written fmpy FMU2Slave loop (getReal of the outputs, controller,
            setReal, doStep, rows appended to a list), as users write it today;
* servolab: servolab.cosimulate(..., delay=0, output_interval=sample period).

Prints the wall time of each (best of `repeats`), the overhead ratio servolab / bare,
and the real-time factor (simulated time / wall time) of servolab's run; also the
real-time factor with the default output_interval (Ts/10) and with delay = Ts/2.
"""

import sys
import time
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

import servolab
from servolab.compiler.manifest import build_all
from servolab.control import PID

ROOT = Path(__file__).resolve().parents[1]
TS = 1e-3
OVERHEAD_TARGET = 1.3
RTF_TARGET = 20.0
OUTPUTS = ["i", "phi_m", "w_m", "phi_l", "w_l", "tau_m"]


def make_pid():
    return PID(kp=20.0, ki=5.0, kd=0.5, sample_period=TS, setpoint=1.0, measurement="phi_l",
               command="u", u_min=-12.0, u_max=12.0, derivative_filter=2e-4)


def bare_loop(fmu, stop_time):
    """Hand-written fmpy Co-Simulation loop; returns (wall time, CPU time, final phi_l)."""
    md = fmpy.read_model_description(str(fmu))
    unzip = fmpy.extract(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    refs = [vr[n] for n in OUTPUTS]
    u_ref = [vr["u"]]
    pid = make_pid()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bare")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    n = int(round(stop_time / TS))
    rows = []
    start, cpu = time.perf_counter(), time.process_time()
    for k in range(n + 1):
        t = k * TS
        y = slave.getReal(refs)
        rows.append([t] + y)
        u = pid(t, dict(zip(OUTPUTS, y)))["u"]
        slave.setReal(u_ref, [u])
        if k < n:
            slave.doStep(t, TS)
    result = np.array(rows)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    slave.terminate()
    slave.freeInstance()
    return elapsed, cpu, result[-1, 1 + OUTPUTS.index("phi_l")]


def servolab_run(fmu, stop_time, output_interval=TS, delay=0.0):
    """servolab.cosimulate; returns (wall time, CPU time, final phi_l)."""
    servolab.cosimulate(fmu, make_pid(), stop_time=0.01)   # warm the extraction cache
    start, cpu = time.perf_counter(), time.process_time()
    res = servolab.cosimulate(fmu, make_pid(), stop_time=stop_time, delay=delay,
                              output_interval=output_interval)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    return elapsed, cpu, res.samples["phi_l"][-1]


def main(stop_time=2.0, repeats=7):
    fmu = build_all(ROOT / "fmus" / "manifest.toml", log=lambda line: None)[0]
    print(f"FMU {fmu}, 1 kHz PID, {stop_time:g} s simulated, best of {repeats} "
          f"(runs interleaved; wall and CPU time)")
    runs = {
        "bare fmpy doStep loop": lambda: bare_loop(fmu, stop_time),
        "servolab, output Ts": lambda: servolab_run(fmu, stop_time),
        "servolab, output Ts/10": lambda: servolab_run(fmu, stop_time, output_interval=None),
        "servolab, delay Ts/2": lambda: servolab_run(fmu, stop_time, delay=TS / 2),
    }
    wall = {name: [] for name in runs}
    cpu = {name: [] for name in runs}
    final = {}
    for _ in range(repeats):               # interleaved: load changes hit all alike
        for name, fn in runs.items():
            w, c, phi = fn()
            wall[name].append(w)
            cpu[name].append(c)
            final[name] = phi
    bare, sl = "bare fmpy doStep loop", "servolab, output Ts"
    assert abs(final[bare] - final[sl]) <= 1e-9 * max(1.0, abs(final[bare])), final
    n = int(round(stop_time / TS))
    for name in runs:
        w, c = min(wall[name]), min(cpu[name])
        print(f"{name:26s} wall {w:7.4f} s ({w / n * 1e6:5.1f} us/sample, "
              f"{stop_time / w:5.1f}x real time)   CPU {c:7.4f} s")
    ratio = min(wall[sl]) / min(wall[bare])
    ratio_cpu = min(cpu[sl]) / min(cpu[bare])
    rtf = stop_time / min(wall[sl])
    print(f"overhead ratio servolab / bare: {ratio:.3f}x wall, {ratio_cpu:.3f}x CPU "
          f"(target <= {OVERHEAD_TARGET})  {'OK' if ratio <= OVERHEAD_TARGET else 'MISSED'}")
    print(f"real-time factor, 1 kHz PID, output_interval = Ts: {rtf:.1f}x "
          f"(target >= {RTF_TARGET:g})  {'OK' if rtf >= RTF_TARGET else 'MISSED'}")
    return ratio, rtf


if __name__ == "__main__":
    args = [float(a) for a in sys.argv[1:]]
    main(*(args[:1] or [2.0]), *([int(args[1])] if len(args) > 1 else []))

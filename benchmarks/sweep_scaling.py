"""Scaling of the sweep engine (targets: >= 1.8x on 2 cores with processes, >= 1.6x on a Dask
LocalCluster, engine overhead <= 10 % of a bare co-simulation per point).

Run: OPENBLAS_NUM_THREADS=1 python benchmarks/sweep_scaling.py [points] [stop_time] [repeats]

The sweep: `points` (default 200) co-simulations of fmus/AveragedDrive.fmu (built with
`servolab build` if missing or stale) under a 1 kHz PI speed loop, `stop_time` (0.5 s) each,
over a kp x ki grid; metrics RMS error, final speed, current ripple.  Timed, side by side:

* bare:       servolab.cosimulate on the FMU file, point after point (a new instance each),
              on every 5th point of the grid (the same mix of gains);
* serial:     servolab.sweep(executor="serial") -- one reused instance;
* processes:  servolab.sweep(executor="processes", workers=2), worker start-up included;
* dask:       servolab.sweep(executor=Client(LocalCluster(2 workers x 1 thread))), the
              cluster's start-up excluded (printed apart), first (cold workers) and best run.

Every configuration runs `repeats` times (default 3), interleaved, and the best wall time
counts (the machine is shared; the best run is the least disturbed).  Prints wall times,
points per second, the speed-ups over serial and the engine's overhead per point: serial
sweep vs bare, and vs a bare loop that also reuses one instance; and, robust to the load,
the case and a bare reused-plant cosimulate alternating point by point plus the sweep loop's
own time per point.
"""

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import servolab  # noqa: E402
from servolab.compiler.manifest import build_all  # noqa: E402
from servolab.control import PI  # noqa: E402
from servolab.sim.cases import CosimCase, Final, Ripple, RMSError  # noqa: E402
from servolab.sim.sweep import sweep_points  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PROCESS_TARGET, DASK_TARGET, OVERHEAD_TARGET = 1.8, 1.6, 0.10
BASE = dict(kp=0.02, ki=0.5, sample_period=1e-3, setpoint=10.0, measurement="w_l",
            command="m", u_min=-1.0, u_max=1.0)


def grid(n):
    n_ki = 10 if n % 10 == 0 else 1
    return {"kp": [float(v) for v in np.geomspace(0.005, 0.2, n // n_ki)],
            "ki": [float(v) for v in np.geomspace(0.1, 5.0, n_ki)]}


def bare(fmu, points, stop_time, reuse):
    plant = servolab.Plant(fmu) if reuse else None
    start = time.perf_counter()
    for p in points:
        servolab.cosimulate(plant or fmu, PI(**{**BASE, **p}), stop_time)
    wall = time.perf_counter() - start
    if plant is not None:
        plant.free()
    return wall


def interleaved_overhead(case, fmu, points, stop_time, repeats):
    """Median time of the engine's case vs a bare cosimulate on a reused plant, alternating
    point by point (load changes hit both alike); and the serial sweep's own loop (wall
    minus the points' `seconds`) per point, pandas already imported."""
    plant = servolab.Plant(fmu)
    bare_t, case_t = [], []
    for _ in range(repeats):
        for p in points:
            t = time.perf_counter()
            servolab.cosimulate(plant, PI(**{**BASE, **p}), stop_time)
            bare_t.append(time.perf_counter() - t)
            t = time.perf_counter()
            case({**p, "seed": 0})
            case_t.append(time.perf_counter() - t)
    plant.free()
    start = time.perf_counter()
    table = servolab.sweep(case, points=points, executor="serial", progress=False)
    loop = (time.perf_counter() - start - table["seconds"].sum()) / len(points)
    return float(np.median(case_t) / np.median(bare_t) - 1), loop, float(np.median(bare_t))


def timed(case, g, **kw):
    start = time.perf_counter()
    table = servolab.sweep(case, g, progress=False, **kw)
    return time.perf_counter() - start, table


def main(n=200, stop_time=0.5, repeats=3):
    from distributed import Client, LocalCluster

    fmu = next(p for p in build_all(ROOT / "fmus" / "manifest.toml", log=lambda line: None)
               if p.name == "AveragedDrive.fmu")
    g = grid(n)
    case = CosimCase(fmu, PI, BASE, stop_time=stop_time,
                     metrics=[RMSError("w_l", 10.0, after=0.25), Final("w_l"), Ripple("i")])
    pts = sweep_points(g)
    sub = pts[::max(1, len(pts) // 40)]       # every 5th point: the same mix of gains
    n_bare = len(sub)
    best = {}

    def keep(name, wall):
        best[name] = min(best.get(name, float("inf")), wall)

    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        t_cluster = time.perf_counter() - t0
        t_dask_cold, dask = timed(case, g, executor=client)
        for _ in range(repeats):
            keep("bare", bare(fmu, sub, stop_time, reuse=False) / n_bare)
            keep("reuse", bare(fmu, sub, stop_time, reuse=True) / n_bare)
            wall, serial = timed(case, g, executor="serial")
            keep("serial", wall)
            wall, procs = timed(case, g, executor="processes", workers=2)
            keep("processes", wall)
            keep("dask", timed(case, g, executor=client)[0])
    case_over, loop, t_point = interleaved_overhead(case, fmu, sub, stop_time, repeats)
    t_bare, t_reuse, t_serial = best["bare"], best["reuse"], best["serial"]
    t_proc, t_dask2, t_dask = best["processes"], best["dask"], t_dask_cold
    cols = [c for c in serial.columns if c != "seconds"]
    identical = serial[cols].equals(procs[cols]) and serial[cols].equals(dask[cols])
    n = len(pts)
    per_point = t_serial / n
    print(f"{n} points of AveragedDrive + PI (1 kHz), {stop_time:g} s each, {os.cpu_count()} "
          f"cores (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}), best of "
          f"{repeats}; load average at the end {os.getloadavg()[0]:.2f}")
    print(f"  bare cosimulate (new instance):  {t_bare * 1e3:7.2f} ms/point")
    print(f"  bare cosimulate (reused plant):  {t_reuse * 1e3:7.2f} ms/point")
    rows = [("serial", t_serial, 1.0, None), ("processes (2)", t_proc, t_serial / t_proc,
                                              PROCESS_TARGET),
            ("dask LocalCluster (2), first", t_dask, t_serial / t_dask, DASK_TARGET),
            ("dask LocalCluster (2), best", t_dask2, t_serial / t_dask2, DASK_TARGET)]
    print(f"  {'executor':30s} {'wall [s]':>9s} {'points/s':>9s} {'speed-up':>9s}  target")
    for name, wall, speedup, target in rows:
        verdict = "" if target is None else (f">= {target:g}x " +
                                             ("met" if speedup >= target else "MISSED"))
        print(f"  {name:30s} {wall:9.2f} {n / wall:9.1f} {speedup:8.2f}x  {verdict}")
    print(f"  (Dask cluster start-up, not included: {t_cluster:.2f} s)")
    over_bare = per_point / t_bare - 1
    over_reuse = per_point / t_reuse - 1
    total = case_over + loop / t_point
    print(f"  serial sweep {per_point * 1e3:.2f} ms/point: {over_bare * 100:+.1f} % vs bare "
          f"cosimulate, {over_reuse * 100:+.1f} % vs a bare loop on a reused plant (best-of "
          f"timings, load-sensitive)")
    print(f"  engine overhead per point, interleaved: case {case_over * 100:+.2f} % + sweep loop "
          f"{loop * 1e3:.3f} ms ({loop / t_point * 100:.2f} %) = {total * 100:+.2f} % of a bare "
          f"co-simulation on a reused plant (target <= {OVERHEAD_TARGET * 100:g} %: "
          f"{'met' if total <= OVERHEAD_TARGET else 'MISSED'})")
    print(f"  tables identical (serial = processes = dask, all columns but seconds): {identical}")
    return {"bare": t_bare, "reuse": t_reuse, "serial": t_serial, "processes": t_proc,
            "dask": t_dask, "dask_warm": t_dask2, "identical": identical}


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 200, float(args[1]) if len(args) > 1 else 0.5,
         int(args[2]) if len(args) > 2 else 3)

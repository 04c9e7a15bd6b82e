"""The sweep engine: points and samplers, identical tables on every executor, plant reuse,
fault isolation, axis checks, picklability, store and resume (kill -9 in a subprocess)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import servolab
from servolab.control import PI, PID
from servolab.errors import ConfigurationError
from servolab.sensors import QuadratureEncoder
from servolab.sim import samplers
from servolab.sim.cases import CosimCase, Energy, Final, Ripple, RMSError, Stability, StepMetrics
from servolab.sim.sweep import sweep_points

AVG, VOLT = "ServoLab.Plants.AveragedDrive", "ServoLab.Plants.VoltageDrive"
SPEED_PI = dict(kp=0.02, ki=0.5, sample_period=1e-3, setpoint=10.0, measurement="w_l",
                command="m", u_min=-1.0, u_max=1.0)


def speed_case(fmu, stop_time=0.05, **kw):
    return CosimCase(fmu(AVG), PI, SPEED_PI, stop_time=stop_time,
                     metrics=[RMSError("w_l", 10.0), Ripple("i"), Final("w_l"),
                              Stability("w_l", 10.0), Energy()], **kw)


def same(a, b):
    """Tables equal bit for bit in every column but the timing."""
    a, b = a.drop(columns="seconds"), b.drop(columns="seconds")
    assert list(a.columns) == list(b.columns)
    assert a.equals(b), (a.compare(b) if a.shape == b.shape else (a.shape, b.shape))


# ---- points ---------------------------------------------------------------------------------

def test_grid_is_full_factorial_last_axis_fastest():
    pts = samplers.grid_points({"a": [1, 2], "b": [10.0, 20.0, 30.0]})
    assert pts == [{"a": 1, "b": 10.0}, {"a": 1, "b": 20.0}, {"a": 1, "b": 30.0},
                   {"a": 2, "b": 10.0}, {"a": 2, "b": 20.0}, {"a": 2, "b": 30.0}]
    assert samplers.log_axis(1e3, 1e5, 3) == pytest.approx([1e3, 1e4, 1e5], rel=1e-15)
    assert samplers.lin_axis(0, 1, 5) == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert sweep_points(points=[{"x": np.float64(2.5)}]) == [{"x": 2.5}]


@pytest.mark.parametrize("cls", [samplers.RandomSampler, samplers.LatinHypercube, samplers.Sobol])
def test_samplers_are_reproducible_and_inside_their_ranges(cls):
    ranges = {"kp": (1.0, 3.0), "L": samplers.Range(1e-5, 1e-3, log=True)}
    a, b = cls(ranges, 16).points(seed=7), cls(ranges, 16).points(seed=7)
    assert a == b and a != cls(ranges, 16).points(seed=8) and len(a) == 16
    kp = np.array([p["kp"] for p in a])
    L = np.array([p["L"] for p in a])
    assert np.all((kp >= 1) & (kp < 3)) and np.all((L >= 1e-5) & (L < 1e-3))
    assert cls(ranges, 16, seed=3).points(seed=0) == cls(ranges, 16).points(seed=3)
    if cls is not samplers.RandomSampler:      # stratified: one point per 1/16 of each axis
        strata = np.floor((np.log(L) - np.log(1e-5)) / (np.log(1e-3) - np.log(1e-5)) * 16)
        assert sorted(strata) == list(range(16))


def test_point_seeds_depend_on_sweep_seed_and_index_only():
    seeds = [samplers.point_seed(0, k) for k in range(100)]
    assert len(set(seeds)) == 100 and seeds[5] == samplers.point_seed(0, 5)
    assert samplers.point_seed(1, 5) != seeds[5]
    table = servolab.sweep(_square, {"k": [0, 1, 2]}, executor="serial", seed=4, progress=False)
    assert list(table["seed"]) == [samplers.point_seed(4, k) for k in range(3)]
    assert list(table["echo_seed"]) == list(table["seed"])


def test_bad_points_are_configuration_errors():
    with pytest.raises(ConfigurationError, match="either grid= or points="):
        sweep_points()
    with pytest.raises(ConfigurationError, match="reserved"):
        sweep_points({"status": [1]})
    with pytest.raises(ConfigurationError, match="point 1 has the axes"):
        sweep_points(points=[{"a": 1}, {"b": 2}])
    with pytest.raises(ConfigurationError, match="no values"):
        sweep_points({"a": []})
    with pytest.raises(ConfigurationError, match="timeout"):
        servolab.sweep(_square, {"k": [1]}, timeout=-1)


# ---- cases used by the tests (top level: they pickle) ----------------------------------------

def _square(point):
    return {"sq": point["k"] ** 2, "echo_seed": point["seed"]}


def _faulty(point):
    k = point["k"]
    if k == 2:
        raise ValueError("point two is bad")
    if k == 4:
        os._exit(1)
    if k == 6:
        time.sleep(30)
    return {"sq": k * k}


def _flaky(point):
    """Fails the first time it sees a point (a marker file remembers), then succeeds."""
    marker = Path(point["dir"]) / f"seen{point['k']}"
    if not marker.exists():
        marker.write_text("x")
        raise RuntimeError("first attempt fails")
    return {"k2": point["k"] * 2}


# ---- executors ------------------------------------------------------------------------------

def test_serial_processes_dask_and_fresh_cosimulations_agree_bit_for_bit(fmu):
    """The same sweep serially (one reused plant), in 2 processes, on a Dask LocalCluster
    (2 worker processes) and on a thread pool gives the same table; each row's metrics are
    those of a plain cosimulate on a new instance."""
    from concurrent.futures import ThreadPoolExecutor

    from distributed import Client, LocalCluster

    case = speed_case(fmu)
    grid = {"kp": [0.01, 0.04], "ki": [0.2, 1.0], "L": [2e-5, 2e-4]}
    serial = servolab.sweep(case, grid, executor="serial", progress=False)
    procs = servolab.sweep(case, grid, executor="processes", workers=2, progress=False)
    with ThreadPoolExecutor(2) as pool:
        threads = servolab.sweep(case, grid, executor=pool, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dask = servolab.sweep(case, grid, executor=client, progress=False)
    for other in (procs, threads, dask):
        same(serial, other)
    assert len(serial) == 8 and set(serial["status"]) == {"ok"}
    assert list(serial.columns[:4]) == ["kp", "ki", "L", "seed"]
    assert list(serial.columns[-3:]) == ["status", "error", "seconds"]
    for k in (0, 5, 7):
        row = serial.loc[k]
        ctrl = PI(**{**SPEED_PI, "kp": row.kp, "ki": row.ki})
        res = servolab.cosimulate(fmu(AVG), ctrl, 0.05, {"L": row.L})
        assert row.final_w_l == res.samples["w_l"][-1]          # bit for bit
        assert row.rms_error == RMSError("w_l", 10.0)(res)
        assert row.energy == Energy()(res) and row.ripple == Ripple("i")(res)
    assert serial.attrs["sweep"]["case"]["fmu_sha256"] == case.fmu.sha256


def test_sensor_delay_and_controller_axes_and_kept_traces(fmu):
    case = CosimCase(fmu(VOLT), PID, dict(kp=20.0, ki=0.0, kd=0.4, sample_period=1e-3,
                                         setpoint=0.1, command="u", measurement="enc.angle"),
                     sensors={"enc": (QuadratureEncoder, {"signal": "phi_l", "cpr": 100})},
                     stop_time=0.05, metrics=[StepMetrics("phi_l", 0.1)], keep=["phi_l"],
                     keep_every=5, keep_samples=["enc.angle"])
    grid = {"enc.cpr": [50, 500], "delay_fraction": [0.0, 1.0], "kd": [0.4]}
    table = servolab.sweep(case, grid, executor="serial", progress=False)
    assert set(table["status"]) == {"ok"}, table["error"].tolist()
    arrays = table.attrs["arrays"]
    assert sorted(arrays) == [0, 1, 2, 3]
    for k, row in table.iterrows():
        ctrl = PID(20.0, 0.0, row.kd, 1e-3, setpoint=0.1, command="u", measurement="enc.angle")
        res = servolab.cosimulate(fmu(VOLT), ctrl, 0.05, delay=row.delay_fraction * 1e-3,
                                  sensors=[QuadratureEncoder("phi_l", int(row["enc.cpr"]), "enc")])
        assert np.array_equal(arrays[k]["samples"]["enc.angle"], res.samples["enc.angle"])
        assert np.array_equal(arrays[k]["trace"]["phi_l"], res.trace["phi_l"][::5])
        assert row.overshoot == StepMetrics("phi_l", 0.1)(res)["overshoot"]
    assert not np.array_equal(arrays[0]["samples"]["enc.angle"],         # cpr matters
                              arrays[2]["samples"]["enc.angle"])


def test_unknown_and_ambiguous_axes_are_rejected_before_any_run(fmu, tmp_path):
    case = speed_case(fmu)
    with pytest.raises(ConfigurationError) as err:
        servolab.sweep(case, {"kp": [1.0], "Lx": [1e-4], "kq": [2.0]}, store=tmp_path / "s")
    msg = str(err.value)
    assert "'Lx'" in msg and "'kq'" in msg and "'kp'" not in msg.split("unknown")[0]
    assert "did you mean 'L'" in msg and "delay" in msg
    assert not (tmp_path / "s").exists()            # nothing ran, no store
    with pytest.raises(ConfigurationError, match="unknown sweep axis 'nope'"):
        servolab.sweep(case, points=[{"nope": 1.0}], executor="processes")
    for axis in ("fmu.L", "controller.kp", "delay", "sample_period", "u_max", "Vdc"):
        case.check_axes([axis])                     # controller class args through PI(**kw)


def test_non_picklable_case_with_processes_says_how_to_fix_it():
    import threading

    lock = threading.Lock()

    def locked(point):
        with lock:
            return {"x": point["k"]}

    with pytest.raises(ConfigurationError, match=r"cannot be sent to worker processes .*lock.*"
                                                 r"create those inside the case.*"
                                                 r"executor='serial'"):
        servolab.sweep(locked, {"k": [1]}, executor="processes")
    assert servolab.sweep(locked, {"k": [1]}, executor="serial", progress=False).loc[0, "x"] == 1
    # lambdas and nested functions travel by value (cloudpickle)
    table = servolab.sweep(lambda p: {"x": 2 * p["k"]}, {"k": [1, 2]}, executor="processes",
                           workers=2, progress=False)
    assert list(table["x"]) == [2, 4]


def test_raising_dying_and_hanging_points_fail_while_the_others_complete():
    table = servolab.sweep(_faulty, {"k": list(range(10))}, executor="processes", workers=2,
                           timeout=1.5, progress=False, chunksize=3)
    status = dict(zip(table["k"], table["status"]))
    assert [k for k, s in status.items() if s == "failed"] == [2, 4, 6]
    err = dict(zip(table["k"], table["error"]))
    assert err[2] == "ValueError: point two is bad"
    assert "worker process died (exit code 1)" in err[4]
    assert "timed out after 1.5 s" in err[6]
    ok = table[table.status == "ok"]
    assert list(ok["sq"]) == [k * k for k in ok["k"]] and len(ok) == 7
    serial = servolab.sweep(_faulty, {"k": [1, 2, 3]}, executor="serial", progress=False)
    assert list(serial["status"]) == ["ok", "failed", "ok"]


class _CountingPool:
    """A thread pool that counts the chunks submitted to it."""

    def __init__(self, workers):
        from concurrent.futures import ThreadPoolExecutor
        self._pool, self._max_workers, self.submitted = ThreadPoolExecutor(workers), workers, []

    def submit(self, fn, case, chunk):
        self.submitted.append(len(chunk))
        return self._pool.submit(fn, case, chunk)


def _short(p):
    time.sleep(0.002)
    return {"y": 3 * p["k"]}


def test_short_points_go_to_an_executor_in_chunks_of_about_a_tenth_of_a_second():
    """The guided chunks (<= 8 points) grow once the points done show they take ~2 ms each:
    a task costs a Dask scheduler more than such a point.  The table is the same."""
    pool = _CountingPool(2)
    table = servolab.sweep(_short, {"k": list(range(200))}, executor=pool, progress=False)
    assert list(table["y"]) == [3 * k for k in range(200)] and set(table["status"]) == {"ok"}
    assert sum(pool.submitted) == 200 and pool.submitted[:4] == [8, 8, 8, 8]
    assert max(pool.submitted) > 8 and len(pool.submitted) <= 14, pool.submitted
    pool._pool.shutdown()
    fixed = _CountingPool(2)        # an explicit chunksize is kept
    servolab.sweep(_short, {"k": list(range(40))}, executor=fixed, progress=False, chunksize=4)
    assert fixed.submitted == [4] * 10
    fixed._pool.shutdown()


def test_timeout_in_serial_and_retries(tmp_path):
    t0 = time.perf_counter()
    table = servolab.sweep(_faulty, {"k": [5, 6]}, executor="serial", timeout=0.3, progress=False)
    assert time.perf_counter() - t0 < 5 and list(table["status"]) == ["ok", "failed"]
    assert table.loc[1, "error"] == "timed out after 0.3 s"
    pts = [{"k": k, "dir": str(tmp_path)} for k in range(4)]
    once = servolab.sweep(_flaky, points=pts, executor="processes", workers=2, progress=False)
    assert set(once["status"]) == {"failed"}
    for f in tmp_path.glob("seen*"):
        f.unlink()
    again = servolab.sweep(_flaky, points=pts, executor="processes", workers=2, retries=1,
                           progress=False)
    assert set(again["status"]) == {"ok"} and list(again["k2"]) == [0, 2, 4, 6]


def test_progress_bar_on_stderr(capsys):
    servolab.sweep(_square, {"k": [1, 2, 3]}, executor="serial", progress="always")
    err = capsys.readouterr().err
    assert "sweep" in err and "3/3" in err and "failed=0" in err


# ---- store and resume -------------------------------------------------------------------------

def test_store_resume_refusal_and_files(fmu, tmp_path):
    case = speed_case(fmu, stop_time=0.02)
    grid = {"kp": [0.01, 0.02, 0.04]}
    store = tmp_path / "store"
    first = servolab.sweep(case, grid, store=store, executor="serial", progress=False)
    files = sorted(p.name for p in (store / "points").iterdir())
    assert files == ["000000.json", "000001.json", "000002.json"]
    csv = pd.read_csv(store / "results.csv", index_col="index")
    assert np.array_equal(csv["final_w_l"].to_numpy(), first["final_w_l"].to_numpy())
    same(pd.read_parquet(store / "results.parquet"), first)
    (store / "points" / "000001.json").unlink()          # as if killed before it finished
    again = servolab.sweep(case, grid, store=store, executor="processes", workers=2,
                           progress=False)
    same(first, again)
    assert first.loc[0, "seconds"] == again.loc[0, "seconds"]      # read back, not re-run
    spec = json.loads((store / "sweep.json").read_text())["spec"]
    assert spec["case"]["fmu_sha256"] == case.fmu.sha256 and len(spec["points"]) == 3
    with pytest.raises(ConfigurationError, match=r"different sweep: points differ"):
        servolab.sweep(case, {"kp": [0.01, 0.03]}, store=store, executor="serial")
    other = CosimCase(fmu(VOLT), PI, {**SPEED_PI, "command": "u"}, stop_time=0.02,
                      metrics=[Final("w_l")])
    with pytest.raises(ConfigurationError, match=r"case differ \(case: .*fmu_sha256"):
        servolab.sweep(other, grid, store=store, executor="serial")
    with pytest.raises(ConfigurationError, match="--resume"):
        servolab.sweep(case, grid, store=store, executor="serial", resume=False)
    fresh = servolab.sweep(other, grid, store=store, executor="serial", fresh=True,
                           progress=False)
    assert list(fresh.columns) == ["kp", "seed", "final_w_l", "status", "error", "seconds"]


KILL_SCRIPT = r"""
import sys, time
import servolab
from servolab.control import PI
from servolab.sim.cases import CosimCase, Final, RMSError

class Logged:
    # the co-simulation case, slowed down and logging every point it completes
    def __init__(self, inner, log):
        self.inner, self.log = inner, log
    def check_axes(self, names):
        self.inner.check_axes(names)
    def fingerprint(self):
        return self.inner.fingerprint()
    def __call__(self, point):
        out = self.inner(point)
        time.sleep(0.04)
        with open(self.log, "a") as f:
            f.write(f"{point['seed']}\n")
        return out

fmu, store, log = sys.argv[1:4]
case = Logged(CosimCase(fmu, PI, dict(kp=0.02, ki=0.5, sample_period=1e-3, setpoint=10.0,
                                      measurement="w_l", command="m", u_min=-1, u_max=1),
                        stop_time=0.02, metrics=[Final("w_l"), RMSError("w_l", 10.0)]), log)
servolab.sweep(case, {"kp": [0.01, 0.02, 0.03, 0.05, 0.08], "L": [2e-5, 4e-5, 6.5e-5, 1e-4,
               2e-4, 3e-4, 5e-4, 1e-3]}, store=store, executor="processes", workers=2,
               chunksize=2, progress=False)
"""


def _run_script(*args):
    # its own process group: the workers it leaves orphaned are killed with it after the test
    return subprocess.Popen([sys.executable, "-c", KILL_SCRIPT, *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)


def _kill_group(proc):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _seeds(log):
    return [int(x) for x in log.read_text().split()] if log.exists() else []


def test_kill_9_mid_sweep_then_resume_runs_each_point_exactly_once(fmu, tmp_path):
    fmu_path = fmu(AVG)
    store, log1, log2 = tmp_path / "store", tmp_path / "run1.log", tmp_path / "run2.log"
    proc = _run_script(fmu_path, store, log1)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list((store / "points").glob("*.json"))) >= 12:
            break
        time.sleep(0.01)
    assert proc.poll() is None, proc.stderr.read()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = sorted(int(p.stem) for p in (store / "points").glob("[0-9]*.json"))
    assert 12 <= len(done) < 40
    time.sleep(0.3)                                 # orphaned workers finish their point
    _kill_group(proc)                               # then they go, as a job's kill would take them
    resumed = _run_script(fmu_path, store, log2)
    assert resumed.wait(120) == 0, resumed.stderr.read()
    records = sorted((store / "points").glob("[0-9]*.json"))
    assert [int(p.stem) for p in records] == list(range(40))
    assert not list(store.rglob(".tmp-*"))
    # the resumed run ran exactly the points without a record, each once
    seed_of = {samplers.point_seed(0, k): k for k in range(40)}
    second = [seed_of[s] for s in _seeds(log2)]
    assert sorted(second) == sorted(set(range(40)) - set(done))
    full = _run_script(fmu_path, tmp_path / "full", tmp_path / "full.log")
    assert full.wait(120) == 0, full.stderr.read()
    same(pd.read_parquet(store / "results.parquet"),
         pd.read_parquet(tmp_path / "full" / "results.parquet"))
    assert len(_seeds(tmp_path / "full.log")) == 40

"""Running a sweep's points: in this process, in worker processes, on any executor or Dask.

A *task* is ``(index, point, seed)``; running it gives a *record* (a dict:
``index``, ``point``, ``seed``, ``status`` ``"ok"``/``"failed"``, ``error``,
``seconds``, ``metrics``, optionally ``arrays``).  :func:`run_point` never
raises for a failing case: the exception becomes a failed record.

The runners are generators of records, in completion order:

* :func:`run_serial` -- here; ``timeout`` through ``SIGALRM`` (main thread,
  POSIX), so a point stuck in C code is only interrupted when it returns to
  Python; a point that kills the process kills the sweep.
* :func:`run_processes` -- ``workers`` processes of its own (not a
  ``multiprocessing.Pool``, which hangs when a worker dies): each gets the
  pickled case once, then chunks of tasks through a pipe, and answers with one
  record per point.  A worker that dies (segfault, ``os._exit``) or exceeds
  ``timeout`` on a point is killed and replaced; that point is recorded as
  failed, the rest of its chunk goes back to the queue.
* :func:`run_futures` -- a ``dask.distributed.Client`` or any
  ``concurrent.futures.Executor``: chunks submitted as tasks (the case
  scattered once to every Dask worker), at most a few per worker in flight.
  A chunk whose worker died (Dask's ``KilledWorker`` after its retries) is
  split into single points, so only the point that kills its worker fails.
  ``timeout``: points are submitted one by one, at most one per worker
  thread, and one not done ``timeout`` after submission is cancelled and
  recorded as failed (Dask cannot stop a running task: its thread finishes
  it and the result is dropped).
"""

from __future__ import annotations

import collections
import math
import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from ..errors import ConfigurationError

__all__ = ["run_point", "run_chunk", "run_serial", "run_processes", "run_futures",
           "check_picklable", "failed_record"]


class _Timeout(Exception):
    pass


def _value(name, v):
    if isinstance(v, np.generic):
        v = v.item()
    if v is None:
        return math.nan
    if isinstance(v, (bool, int, float, str)):
        return v
    raise TypeError(f"metric {name!r} is {type(v).__name__} {v!r}, not a number, bool or string")


def _split_output(out):
    if not isinstance(out, dict):
        raise TypeError(f"the case returned {type(out).__name__}, not a dict of metrics")
    metrics, arrays = {}, {}
    for name, v in out.items():
        if isinstance(v, np.ndarray) and v.ndim >= 1:
            arrays[str(name)] = v
        else:
            metrics[str(name)] = _value(name, v)
    return metrics, arrays


def failed_record(index: int, point: dict, seed: int, error: str,
                  seconds: float = math.nan) -> dict[str, Any]:
    """The record of a point that failed.

    Parameters
    ----------
    index : int
        The point's index.
    point : dict
        Its axis values.
    seed : int
        Its seed.
    error : str
        The message.
    seconds : float
        Time spent on it.

    Returns
    -------
    dict
    """
    return {"index": index, "point": point, "seed": seed, "status": "failed", "error": error,
            "seconds": seconds, "metrics": {}}


def run_point(case: Any, index: int, point: dict, seed: int) -> dict[str, Any]:
    """Run `case` on one point; exceptions become a failed record.

    Parameters
    ----------
    case : callable
        ``case(point) -> dict``; the point passed holds the axis values and ``seed``.
    index : int
        The point's index.
    point : dict
        Its axis values.
    seed : int
        Its seed.

    Returns
    -------
    dict
        The record (see the module docstring).
    """
    start = time.perf_counter()
    try:
        metrics, arrays = _split_output(case({**point, "seed": seed}))
    except _Timeout as exc:
        return failed_record(index, point, seed, str(exc), time.perf_counter() - start)
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        return failed_record(index, point, seed, message, time.perf_counter() - start)
    record = {"index": index, "point": point, "seed": seed, "status": "ok", "error": "",
              "seconds": time.perf_counter() - start, "metrics": metrics}
    if arrays:
        record["arrays"] = arrays
    return record


def run_chunk(case: Any, chunk: Sequence[tuple[int, dict, int]]) -> list[dict[str, Any]]:
    """Run the tasks of a chunk, one record each (the task function of :func:`run_futures`).

    Parameters
    ----------
    case : callable
        The case.
    chunk : sequence of (index, point, seed)
        The tasks.

    Returns
    -------
    list of dict
    """
    return [run_point(case, *task) for task in chunk]


def check_picklable(case: Any) -> bytes:
    """The pickled case, or a ConfigurationError telling how to make it picklable.

    Tries :mod:`pickle` first (functions and classes by reference), then
    cloudpickle (by value: lambdas, nested functions, modules loaded from a
    file that the workers cannot import); what neither can pickle (a lock, an
    open file, a live :class:`~servolab.Plant`, a generator) is an error.

    Parameters
    ----------
    case : callable
        The sweep's case.

    Returns
    -------
    bytes
    """
    try:
        return pickle.dumps(case, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        pass
    try:
        import cloudpickle

        return cloudpickle.dumps(case, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:
        name = getattr(case, "__qualname__", type(case).__name__)
        raise ConfigurationError(
            f"the case {name!r} cannot be sent to worker processes ({type(exc).__name__}: "
            f"{exc}). Make it picklable: keep no open files, locks, threads, generators or "
            f"live Plant/FMU instances in it or in the variables it uses -- create those inside "
            f"the case for each point (servolab.sim.cases.CosimCase/PlantCase carry the FMU as "
            f"bytes and reuse one plant per worker) -- or run it with executor='serial'",
            name="case") from exc


# ---- serial ------------------------------------------------------------------------------

def run_serial(case: Any, tasks: Sequence[tuple[int, dict, int]],
               timeout: float | None = None) -> Iterator[dict[str, Any]]:
    """Run the tasks here, one after the other.

    Parameters
    ----------
    case : callable
        The case.
    tasks : sequence of (index, point, seed)
        The tasks.
    timeout : float, optional
        Seconds per point (``SIGALRM``; only in the main thread on POSIX).

    Yields
    ------
    dict
        One record per task.
    """
    alarm = (timeout is not None and hasattr(signal, "setitimer")
             and threading.current_thread() is threading.main_thread())
    for task in tasks:
        if not alarm:
            yield run_point(case, *task)
            continue

        def expire(signum, frame):
            raise _Timeout(f"timed out after {timeout:g} s")

        previous = signal.signal(signal.SIGALRM, expire)
        signal.setitimer(signal.ITIMER_REAL, timeout)
        try:
            record = run_point(case, *task)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        yield record


# ---- worker processes ----------------------------------------------------------------------

def _worker_main(conn, case_bytes):
    """A worker process: unpickle the case, run chunks of tasks until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)        # the parent handles Ctrl-C
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    case = pickle.loads(case_bytes)
    while True:
        try:
            chunk = conn.recv()
        except (EOFError, OSError):
            return
        if chunk is None:
            return
        for task in chunk:
            record = run_point(case, *task)
            try:
                conn.send(record)
            except (BrokenPipeError, OSError):
                return


class _Worker:
    def __init__(self, ctx, case_bytes):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, case_bytes), daemon=True,
                                name="servolab-sweep-worker")
        self.proc.start()
        child.close()
        self.assigned = collections.deque()     # tasks sent, not yet answered (first: running)
        self.started = time.monotonic()         # when the first assigned task started

    def send(self, chunk):
        if not self.assigned:
            self.started = time.monotonic()
        self.assigned.extend(chunk)
        self.conn.send(chunk)

    def stop(self, kill=False):
        if kill:
            self.proc.kill()
        else:
            try:
                self.conn.send(None)
            except OSError:
                pass
        self.proc.join(1.0 if not kill else None)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def _context(start_method):
    if start_method is None:
        methods = multiprocessing.get_all_start_methods()
        start_method = "fork" if "fork" in methods else "spawn"
    return multiprocessing.get_context(start_method)


def _chunk_size(chunksize, remaining, workers):
    if chunksize is not None:
        return max(1, int(chunksize))
    return max(1, min(8, remaining // (4 * workers)))


#: Least work [s] of a chunk on an executor once the points' cost is known: a task costs a
#: Dask scheduler and worker ~10 ms on a loaded 2-core machine, more than a short point.
MIN_CHUNK_SECONDS = 0.1


def _work_sized(guided, remaining, slots, seconds_per_point):
    """The guided chunk size, grown to MIN_CHUNK_SECONDS of work where the points are short,
    but never beyond an equal share of the remaining points per slot."""
    if not seconds_per_point > 0:
        return guided
    wanted = math.ceil(MIN_CHUNK_SECONDS / seconds_per_point)
    return max(guided, min(wanted, math.ceil(remaining / slots)))


def run_processes(case_bytes: bytes, tasks: Sequence[tuple[int, dict, int]], workers: int,
                  timeout: float | None = None, chunksize: int | None = None,
                  start_method: str | None = None) -> Iterator[dict[str, Any]]:
    """Run the tasks in worker processes (see the module docstring).

    Parameters
    ----------
    case_bytes : bytes
        The pickled case (:func:`check_picklable`).
    tasks : sequence of (index, point, seed)
        The tasks.
    workers : int
        Number of processes.
    timeout : float, optional
        Seconds per point; the worker is killed and replaced.
    chunksize : int, optional
        Tasks sent at once; default: guided (smaller towards the end), <= 8.
    start_method : str, optional
        ``multiprocessing`` start method; default ``"fork"`` where available.

    Yields
    ------
    dict
        One record per task, in completion order.
    """
    ctx = _context(start_method)
    pending = collections.deque(tasks)
    n_workers = max(1, min(int(workers), len(pending)))
    pool = [_Worker(ctx, case_bytes) for _ in range(n_workers)]
    try:
        while pending or any(w.assigned for w in pool):
            for j, w in enumerate(pool):
                size = _chunk_size(chunksize, len(pending), n_workers)
                if pending and len(w.assigned) <= max(1, size // 2):
                    if not w.assigned and not w.proc.is_alive():
                        pool[j] = w = _replace(w, ctx, case_bytes, kill=False)
                    chunk = [pending.popleft() for _ in range(min(size, len(pending)))]
                    try:
                        w.send(chunk)
                    except OSError:         # died since: its death is collected below
                        w.assigned = collections.deque(t for t in w.assigned if t not in chunk)
                        pending.extendleft(reversed(chunk))
            yield from _collect(pool, pending, timeout, ctx, case_bytes)
    finally:
        for w in pool:
            w.stop(kill=bool(w.assigned))


def _collect(pool, pending, timeout, ctx, case_bytes):
    """Wait for records, deaths or time-outs of the workers in `pool`; yield records."""
    busy = [w for w in pool if w.assigned]
    wait_for = None
    if timeout is not None and busy:
        wait_for = max(0.0, min(w.started + timeout for w in busy) - time.monotonic()) + 1e-3
    objects = [w.conn for w in busy] + [w.proc.sentinel for w in busy]
    ready = set(multiprocessing.connection.wait(objects, wait_for))
    for j, w in enumerate(pool):
        if not w.assigned:
            continue
        died = False
        if w.conn in ready or w.proc.sentinel in ready:
            try:
                while w.assigned and w.conn.poll():
                    record = w.conn.recv()
                    w.assigned.popleft()
                    w.started = time.monotonic()
                    yield record
            except (EOFError, OSError):
                died = True
            died = died or (w.proc.sentinel in ready and not w.proc.is_alive())
        if died and w.assigned:
            w.proc.join()
            code = w.proc.exitcode
            how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
            yield _lost(w, pending, f"the worker process died ({how}) while running this point")
            pool[j] = _replace(w, ctx, case_bytes, kill=False)
        elif timeout is not None and w.assigned and time.monotonic() - w.started > timeout:
            yield _lost(w, pending, f"timed out after {timeout:g} s (worker process killed)")
            pool[j] = _replace(w, ctx, case_bytes, kill=True)


def _lost(worker, pending, message):
    index, point, seed = worker.assigned.popleft()
    pending.extendleft(reversed(worker.assigned))
    worker.assigned.clear()
    return failed_record(index, point, seed, message, time.monotonic() - worker.started)


def _replace(worker, ctx, case_bytes, kill):
    worker.stop(kill=kill)
    return _Worker(ctx, case_bytes)


# ---- concurrent.futures executors and Dask -------------------------------------------------

def _is_dask(executor):
    return type(executor).__module__.split(".")[0] == "distributed"


def _wait_first(futures, timeout, dask):
    if dask:
        from distributed import wait

        try:
            return wait(futures, timeout=timeout, return_when="FIRST_COMPLETED").done
        except TimeoutError:
            return set()
    import concurrent.futures

    return concurrent.futures.wait(futures, timeout=timeout,
                                   return_when=concurrent.futures.FIRST_COMPLETED).done


def _slots(executor, dask, workers):
    if dask:
        return max(1, sum(executor.nthreads().values()))
    return max(1, int(workers or getattr(executor, "_max_workers", None) or os.cpu_count() or 1))


def run_futures(executor: Any, case: Any, tasks: Sequence[tuple[int, dict, int]],
                workers: int | None = None, timeout: float | None = None,
                chunksize: int | None = None) -> Iterator[dict[str, Any]]:
    """Run the tasks on a Dask ``Client`` or a ``concurrent.futures.Executor``.

    Parameters
    ----------
    executor : distributed.Client or concurrent.futures.Executor
        Where to run.
    case : callable
        The case (scattered once to every Dask worker).
    tasks : sequence of (index, point, seed)
        The tasks.
    workers : int, optional
        Parallel slots of a plain executor (default its ``_max_workers``);
        a Dask client's are its workers' threads.
    timeout : float, optional
        Seconds per point from submission (see the module docstring).
    chunksize : int, optional
        Tasks per submitted chunk; default: guided (<= 8, smaller towards the end), grown to
        :data:`MIN_CHUNK_SECONDS` of work once the points done show their cost (1 with
        `timeout`).

    Yields
    ------
    dict
        One record per task, in completion order.
    """
    dask = _is_dask(executor)
    slots = _slots(executor, dask, workers)
    case_ref = executor.scatter(case, broadcast=True, hash=False) if dask else case
    rest = collections.deque(tasks)
    retry = collections.deque()     # chunks put back, one task each (see _chunk_records)
    done_seconds, done_points = 0.0, 0
    limit = slots if timeout is not None else 2 * slots
    in_flight = {}
    while rest or retry or in_flight:
        while (rest or retry) and len(in_flight) < limit:
            if retry:
                chunk = retry.popleft()
            else:
                size = 1 if timeout is not None else _chunk_size(chunksize, len(rest), slots)
                if timeout is None and chunksize is None:
                    size = _work_sized(size, len(rest), slots,
                                       done_seconds / done_points if done_points else 0.0)
                chunk = [rest.popleft() for _ in range(min(size, len(rest)))]
            kw = {"pure": False} if dask else {}
            try:
                fut = executor.submit(run_chunk, case_ref, chunk, **kw)
            except Exception as exc:        # e.g. a broken ProcessPoolExecutor
                for task in chunk:
                    yield failed_record(*task, f"the executor refused the point: "
                                               f"{type(exc).__name__}: {exc}")
                continue
            in_flight[fut] = (chunk, time.monotonic())
        wait_for = None
        if timeout is not None:
            wait_for = max(0.0, min(t0 for _, t0 in in_flight.values()) + timeout
                           - time.monotonic()) + 1e-3
        for fut in _wait_first(list(in_flight), wait_for, dask):
            chunk, t0 = in_flight.pop(fut)
            for record in _chunk_records(fut, chunk, t0, retry):
                done_seconds += record["seconds"]
                done_points += 1
                yield record
        if timeout is not None:
            now = time.monotonic()
            for fut, (chunk, t0) in list(in_flight.items()):
                if now - t0 > timeout and not fut.done():
                    del in_flight[fut]
                    fut.cancel()
                    yield failed_record(*chunk[0], f"timed out after {timeout:g} s", now - t0)


def _chunk_records(fut, chunk, t0, queue):
    try:
        records = fut.result()
    except Exception as exc:
        if len(chunk) > 1:          # find the point that failed: run them one by one
            queue.extendleft([task] for task in reversed(chunk))
            return
        records = [failed_record(*chunk[0], f"{type(exc).__name__}: {exc}",
                                 time.monotonic() - t0)]
    yield from records

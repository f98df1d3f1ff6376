"""Where sweeps and multistarts run: the serial executor, the local pool of our own (its size
and its workers known without private attributes), the worker count of any executor, and
stopping at once."""
from __future__ import annotations

import concurrent.futures as cf
import os
import time

import pytest

from thrustvec_opt.studies import executors
from thrustvec_opt.studies.executors import SerialExecutor, abandon, local_pool, worker_count, worker_processes


def _pid(seconds: float = 0.0) -> int:
    time.sleep(seconds)
    return os.getpid()


def test_serial_executor_runs_at_submission_and_hands_errors_to_the_future():
    ex = SerialExecutor()
    order = []
    fut = ex.submit(order.append, 1)
    assert fut.done() and order == [1] and fut.result() is None
    bad = ex.submit(int, "x")
    assert bad.done() and isinstance(bad.exception(), ValueError)
    with pytest.raises(KeyboardInterrupt):  # an interruption is not a result
        ex.submit(_raise_interrupt)
    assert worker_count(ex) == 1


def _raise_interrupt():
    raise KeyboardInterrupt


def test_a_local_pool_knows_its_size_and_its_workers():
    assert isinstance(local_pool(1), SerialExecutor)
    pool = local_pool(2)
    try:
        assert isinstance(pool, cf.ProcessPoolExecutor) and worker_count(pool) == 2
        # the processes the tasks ran in are the pool's workers, children of this process
        ran = {f.result() for f in [pool.submit(_pid, 0.2) for _ in range(4)]}
        workers = worker_processes(pool)
        assert ran <= {p.pid for p in workers} and len(workers) == 2 and os.getpid() not in ran
        assert all(p.is_alive() for p in workers)
    finally:
        pool.shutdown()
    assert worker_processes(pool) == []  # shut down: no live worker is listed any more


def test_a_callers_executor_counts_the_local_cores_and_knows_no_workers():
    with cf.ThreadPoolExecutor(max_workers=3) as ex:
        # the size of a pool made elsewhere is not public API: the local cores stand in
        assert worker_count(ex) == (os.cpu_count() or 1)
        assert worker_processes(ex) == []


def test_abandon_terminates_the_workers_of_our_own_pool_at_once():
    pool = local_pool(2)
    busy = [pool.submit(_pid, 30.0) for _ in range(2)]
    queued = [pool.submit(_pid, 30.0) for _ in range(4)]
    deadline = time.monotonic() + 30
    while len(worker_processes(pool)) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = worker_processes(pool)
    assert len(workers) == 2
    t0 = time.monotonic()
    abandon(pool, busy + queued, own=True)
    # the 30-s tasks in flight were not awaited, the queued ones never ran
    assert time.monotonic() - t0 < 10
    assert not any(p.is_alive() for p in workers)
    assert all(f.cancelled() or f.exception() is not None for f in queued)


def test_abandon_leaves_a_callers_executor_running_what_had_started():
    with cf.ThreadPoolExecutor(max_workers=1) as ex:
        running = ex.submit(time.sleep, 0.3)
        waiting = ex.submit(time.sleep, 0.3)
        time.sleep(0.05)
        abandon(ex, [running, waiting], own=False)
        assert waiting.cancelled() and not running.cancelled()
        assert running.result(timeout=5) is None


def test_the_probe_of_a_dask_cluster_is_the_only_remote_call(monkeypatch):
    # an executor of the distributed package is asked for its cluster's threads by one task;
    # a cluster that cannot answer in time counts as this machine
    class Probe(cf.Executor):
        def __init__(self, answer):
            self.answer, self.submitted = answer, []

        def submit(self, fn, /, *args, **kwargs):
            self.submitted.append(fn)
            fut = cf.Future()
            if isinstance(self.answer, BaseException):
                fut.set_exception(self.answer)
            elif self.answer is not None:
                fut.set_result(self.answer)
            return fut

    Probe.__module__ = "distributed.cfexecutor"
    ok = Probe(6)
    assert worker_count(ok) == 6 and len(ok.submitted) == 1
    assert worker_count(Probe(0)) == 1
    monkeypatch.setattr(executors, "_PROBE_SECONDS", 0.05)
    assert worker_count(Probe(None)) == (os.cpu_count() or 1)
    assert worker_count(Probe(OSError("scheduler gone"))) == (os.cpu_count() or 1)

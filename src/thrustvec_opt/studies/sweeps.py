"""The sweep engine: a bounded stream of tasks over a lazy grid, on any executor, into a sink.

:func:`thrustvec_opt.studies.design.sweep` evaluates design points with it; nothing here knows what
a point computes. The pieces, one module each:

* :class:`~thrustvec_opt.studies.grid.Grid` (:mod:`.grid`) -- the points, never expanded.
* :func:`run` (here) -- submits tasks (a few consecutive missing points each) to a
  ``concurrent.futures.Executor`` with a bounded number in flight, hands every finished
  task's rows to a sink as it arrives, and stops within about a second on Ctrl-C / SIGTERM
  (pending futures cancelled, a pool of its own terminated, never awaited).
* :mod:`.executors` -- the executors it runs on: in this process, a local pool of its own,
  or a caller's (a Dask cluster), and how to stop them.
* :class:`~thrustvec_opt.studies.sweep_store.SweepStore` (:mod:`.sweep_store`) -- the
  append-only folder a sweep streams into and resumes from.
"""
from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import time

import numpy as np

from ..errors import InputError, SweepError
from ..util.interrupt import received as _interrupts_received
from ..util.resources import progress_bar
from .executors import abandon, local_pool, worker_count
from .grid import Grid

__all__ = ["run", "SweepError", "ERROR_CHARS"]

#: Length of the error text kept per failed point ("Type: message", cut there).
ERROR_CHARS = 200


def run(grid: Grid, task, context, sink, *, todo: np.ndarray, executor: cf.Executor | None = None,
        max_workers: int | None = None, points_per_task: int | None = None, max_in_flight: int | None = None,
        flush_seconds: float = 1.0, flush_rows: int = 4096, progress: bool = True, done_before: int = 0,
        on_estimate=None) -> None:
    """Evaluate points ``todo`` of ``grid`` with ``task(context, index, points) -> rows``.

    Parameters
    ----------
    grid : Grid
        The points.
    task : callable
        Module-level function (it is pickled); ``index`` is an int64 array, ``points`` the
        (n, k) parameter values; returns a structured array of n rows with ``index``.
    context : object
        Picklable first argument of every task (base design, options).
    sink : callable
        ``sink(rows)`` is called in this process with the rows of finished tasks, at least
        every ``flush_seconds`` [s] or ``flush_rows`` rows.
    todo : ndarray of int64
        Indices of the points to evaluate, ascending.
    executor : concurrent.futures.Executor, optional
        Default: a :func:`~thrustvec_opt.studies.executors.local_pool` of ``max_workers`` (default
        all cores, never more than tasks); ``max_workers == 1`` runs in this process
        (:class:`~thrustvec_opt.studies.executors.SerialExecutor`).
    points_per_task : int, optional
        Consecutive points per task. Default 1 on a local pool of our own (a point costs far
        more than its task); on a caller's executor (a cluster) enough to make 8 tasks per
        worker, at most 8 points each: the per-task overhead of the scheduler is shared,
        the end of the sweep stays balanced.
    max_in_flight : int, optional
        Tasks submitted and not finished at any time (default twice the worker count).
    max_workers : int, optional
        Processes of the default pool (default all cores).
    flush_seconds, flush_rows : float, int
        Hand the rows to ``sink`` at least this often [s], or once this many have arrived.
    progress : bool
        tqdm bar and, after the first flush, the estimated total time (stderr).
    done_before : int
        Points already stored (the bar's start).
    on_estimate : callable, optional
        ``on_estimate(seconds_total)`` after the first flush (tests, the CLI).

    Raises
    ------
    InputError
        ``points_per_task`` is not an integer >= 1.
    KeyboardInterrupt, SystemExit
        Interrupted: pending tasks cancelled, an own pool terminated (not awaited).
    SweepError
        The executor failed a task (a worker process died, a Dask task lost too many workers,
        a worker without this package); what was handed to ``sink`` stays.
    """
    todo = np.asarray(todo, dtype=np.int64)
    if todo.size == 0:
        return
    own = executor is None
    if own:
        workers = max_workers or os.cpu_count() or 1
    else:
        workers = worker_count(executor)
    if points_per_task is None:
        points_per_task = 1 if own else int(min(8, max(1, todo.size // (8 * workers))))
    if isinstance(points_per_task, bool) or not isinstance(points_per_task, int) or points_per_task < 1:
        raise InputError(f"points_per_task must be an integer >= 1, got {points_per_task!r}")
    n_tasks = -(-todo.size // points_per_task)
    if own:
        workers = min(workers, n_tasks)  # never more workers than tasks
        executor = local_pool(workers)
    in_flight = max_in_flight or 2 * workers
    starts = iter(range(0, todo.size, points_per_task))
    pending: set = set()
    buffer: list = []
    buffered = 0
    computed = 0  # points handed to the sink (a disabled tqdm bar does not count)
    t0 = last_flush = time.monotonic()
    estimated = False
    bar = progress_bar(total=grid.size, initial=done_before, desc="sweep", unit="pt", expected_seconds=0.0,
                       progress=bool(progress))

    def flush():
        nonlocal buffer, buffered, last_flush, estimated, computed
        if buffer:
            sink(np.concatenate(buffer))
            computed += buffered
            # the first chunk with a point per worker: one point alone includes the workers' start
            if not estimated and computed >= min(workers, todo.size):
                estimated = True
                total = (time.monotonic() - t0) / computed * todo.size
                if on_estimate is not None:
                    on_estimate(total)
                if progress:
                    bar.write(f"sweep: {todo.size} points on {workers} worker(s), ~{_duration(total)} estimated "
                              f"from the first {computed}", file=sys.stderr)
        buffer, buffered, last_flush = [], 0, time.monotonic()

    try:
        while True:
            while len(pending) < in_flight:
                s = next(starts, None)
                if s is None:
                    break
                idx = todo[s:s + points_per_task]
                pending.add(executor.submit(task, context, idx, grid.points(idx)))
            if not pending:
                break
            done, pending = cf.wait(pending, timeout=max(0.05, flush_seconds - (time.monotonic() - last_flush)),
                                    return_when=cf.FIRST_COMPLETED)
            if _interrupts_received:
                raise KeyboardInterrupt  # a signal some library swallowed
            failed = None
            for fut in done:
                try:
                    rows = fut.result()
                except (KeyboardInterrupt, SystemExit):
                    raise
                except BaseException as exc:  # noqa: BLE001 - the executor's failure, reported below
                    failed = failed or exc
                    continue
                buffer.append(rows)
                buffered += rows.size
                bar.update(rows.size)
            if failed is not None:
                flush()  # the results that did arrive are kept
                raise SweepError(f"the executor failed a task ({type(failed).__name__}: {failed}); "
                                 f"{computed} new point(s) were stored: run the same sweep again to compute "
                                 f"only the rest") from failed
            if buffered >= flush_rows or (buffer and time.monotonic() - last_flush >= flush_seconds):
                flush()
        flush()
    except BaseException:
        abandon(executor, pending, own=own)
        bar.close()
        raise
    bar.close()
    if own:
        executor.shutdown()


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"

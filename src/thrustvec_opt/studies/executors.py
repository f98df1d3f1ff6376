"""Where sweeps and multistarts run: in this process, on a local pool of our own, or on a caller's executor.

* :class:`SerialExecutor` runs each task at submission (``--workers 1``, the serial reference).
* :func:`local_pool` is the pool a sweep or a multistart makes when given no executor: its
  workers ignore Ctrl-C and die with their parent (:func:`worker_init`), and it remembers its
  size and its worker processes, so that :func:`worker_count` and :func:`abandon` need no
  private attribute of ``concurrent.futures``.
* :func:`worker_count` says how many tasks an executor runs at once; :func:`abandon` stops at
  once on an interruption, never waiting for queued work.

Any other :class:`concurrent.futures.Executor` is accepted, e.g. a Dask cluster's
``distributed.Client(ADDRESS).get_executor()``; nothing here imports such an engine in this
process.
"""
from __future__ import annotations

import concurrent.futures as cf
import ctypes
import ctypes.util
import functools
import multiprocessing
import os
import signal
import sys
import weakref

__all__ = ["SerialExecutor", "local_pool", "worker_count", "worker_init", "worker_processes", "abandon"]

#: How long :func:`worker_count` waits for a Dask cluster to report its threads [s].
_PROBE_SECONDS = 30.0
# pool of local_pool -> [its worker count, the queue its workers report their pids on, the pids seen]
_POOLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class SerialExecutor(cf.Executor):
    """Runs each task at submission, in this process (the serial reference; ``--workers 1``).

    An interruption raised by the task propagates from :meth:`submit` at once.
    """

    def submit(self, fn, /, *args, **kwargs):
        """Run a task now, in this process.

        Parameters
        ----------
        fn : callable
            The task.
        *args, **kwargs
            Its arguments.

        Returns
        -------
        concurrent.futures.Future
            Finished, with the task's result or exception.
        """
        fut = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - handed to the caller through the future
            fut.set_exception(exc)
        return fut


def worker_init(pids=None) -> None:
    """Initializer of local pool workers.

    Ctrl-C is the parent's business (it terminates the workers; no traceback per worker), and
    a worker dies with its parent (Linux PR_SET_PDEATHSIG), so a sweep killed with SIGKILL
    leaves no orphan computing on.

    Parameters
    ----------
    pids : multiprocessing.SimpleQueue, optional
        Where the worker reports its process id (the pools of :func:`local_pool`).
    """
    if pids is not None:
        pids.put(os.getpid())
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
            if os.getppid() == 1:  # the parent died before prctl took effect
                os._exit(1)
        except (OSError, AttributeError):
            pass


def local_pool(workers: int) -> cf.Executor:
    """The executor of our own for ``workers`` parallel tasks on this machine.

    Parameters
    ----------
    workers : int
        Worker processes, >= 1.

    Returns
    -------
    concurrent.futures.Executor
        A :class:`SerialExecutor` for one worker, else a ``ProcessPoolExecutor`` of ``workers``
        processes initialised by :func:`worker_init`, known to :func:`worker_count` and
        :func:`worker_processes`.
    """
    if workers == 1:
        return SerialExecutor()
    pids = multiprocessing.SimpleQueue()
    pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=functools.partial(worker_init, pids))
    _POOLS[pool] = [workers, pids, set()]
    return pool


def worker_processes(executor: cf.Executor) -> list:
    """The live worker processes of a pool made by :func:`local_pool`.

    Parameters
    ----------
    executor : concurrent.futures.Executor
        The pool.

    Returns
    -------
    list of multiprocessing.Process
        Its workers that have started and are still running (children of this process); empty
        for any other executor.
    """
    known = _POOLS.get(executor)
    if known is None:
        return []
    _, pids, seen = known
    while not pids.empty():
        seen.add(pids.get())
    # only children still alive: a pid of a worker that has exited may already be another process's
    return [p for p in multiprocessing.active_children() if p.pid in seen]


def _cluster_threads() -> int:
    """Total threads of the Dask cluster this task runs on (a task of :func:`worker_count`)."""
    # the executor's client is not public API of distributed, but a task's own client is
    from distributed import get_client  # noqa: PLC0415 - optional dependency (extra "cluster"): on a Dask worker
    return int(sum(get_client().nthreads().values()))


def worker_count(executor: cf.Executor) -> int:
    """Parallel slots of an executor.

    Parameters
    ----------
    executor : concurrent.futures.Executor
        A :class:`SerialExecutor`, a pool of :func:`local_pool`, a Dask ``ClientExecutor`` or
        another executor.

    Returns
    -------
    int
        1 for a :class:`SerialExecutor`, the size of a :func:`local_pool`, a Dask cluster's
        total threads (asked by a task on the cluster), else the local core count.
    """
    if isinstance(executor, SerialExecutor):
        return 1
    known = _POOLS.get(executor)
    if known is not None:
        return known[0]
    if type(executor).__module__.partition(".")[0] == "distributed":
        fut = executor.submit(_cluster_threads)
        try:
            return max(1, int(fut.result(timeout=_PROBE_SECONDS)))
        except Exception:  # noqa: BLE001 - a cluster that cannot answer: assume one machine
            fut.cancel()
    return os.cpu_count() or 1


def abandon(executor: cf.Executor, futures, *, own: bool) -> None:
    """Stop now, never waiting for queued work.

    Parameters
    ----------
    executor : concurrent.futures.Executor
        Where the futures run.
    futures : iterable of concurrent.futures.Future
        Cancelled (what has not started never will).
    own : bool
        The executor is ours: a local process pool has its workers terminated (the points in
        flight are not awaited), another is shut down without waiting. A caller's executor
        keeps running only what had started.
    """
    for fut in futures:
        fut.cancel()
    if own and isinstance(executor, cf.ProcessPoolExecutor):
        # Terminated workers break the pool: its manager fails every pending point, terminates
        # the workers left and exits, so the shutdown below returns at once.
        terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
        if terminate is not None:
            terminate()
        else:
            for proc in worker_processes(executor):
                proc.terminate()
        executor.shutdown(wait=True)
    elif own:
        executor.shutdown(wait=False, cancel_futures=True)

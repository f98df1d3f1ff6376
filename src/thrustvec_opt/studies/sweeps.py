"""The sweep engine: a lazy grid, a bounded stream of tasks on any executor, an append-only store.

:func:`thrustvec_opt.studies.design.sweep` evaluates design points with it; nothing here knows what
a point computes. The pieces:

* :class:`Grid` -- the Cartesian product of named value lists, never expanded: point ``i``
  is found by index arithmetic (``numpy.unravel_index``, the order of ``itertools.product``),
  so a 10^6-point grid costs its value lists, not 10^6 dicts.
* :func:`run` -- submits tasks (a few consecutive missing points each) to a
  ``concurrent.futures.Executor`` with a bounded number in flight, hands every finished
  task's rows to a sink as it arrives, and stops within about a second on Ctrl-C / SIGTERM
  (pending futures cancelled, a pool of its own terminated, never awaited).
* :class:`SweepStore` -- a folder of NPY chunks plus ``manifest.json``. A chunk is written
  atomically (:func:`~thrustvec_opt.util.fileio.atomic_write`) and only then listed in the
  manifest, itself replaced atomically; a chunk the manifest does not list is never read.
  So a sweep stopped at any moment (Ctrl-C, SIGTERM, kill -9, a lost worker) leaves a store
  that says exactly which points are done, and a resumed sweep computes only the others.

Why NPY chunks and not Parquet: NPY round-trips the float64 metrics bit for bit with numpy
alone (no pyarrow in the core dependencies), a structured chunk is one ``np.save``, and a
reader memory-maps any chunk to gather rows in grid order with bounded memory.
"""
from __future__ import annotations

import concurrent.futures as cf
import ctypes
import ctypes.util
import hashlib
import io
import json
import math
import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..errors import InputError, SweepError, SweepStoreError
from ..util.fileio import atomic_write, atomic_write_text
from ..util.interrupt import received as _interrupts_received
from ..util.resources import ResourceLimitError, check_memory

__all__ = ["Grid", "SweepStore", "SweepStoreError", "SweepError", "SerialExecutor", "run", "worker_count",
           "ERROR_CHARS"]

#: Length of the error text kept per failed point ("Type: message", cut there).
ERROR_CHARS = 200
_MANIFEST = "manifest.json"
#: A store up to this size [bytes] is read into memory at once; a larger one is memory-mapped.
_IN_MEMORY_BYTES = 256 * 1024**2
_FORMAT = "thrustvec-sweep-store"


# ---------------------------------------------------------------------- the grid
@dataclass(frozen=True)
class Grid:
    """The Cartesian product of ``values[k]`` for ``names[k]``, in ``itertools.product`` order.

    The constructor's parameters are the attributes; :meth:`from_dict` checks the values.

    Parameters
    ----------
    names : tuple of str
        Parameter names, slowest-varying first.
    values : tuple of ndarray
        float64 values of each parameter (SI), each non-empty and finite.
    """

    names: tuple
    values: tuple

    @classmethod
    def from_dict(cls, grid: dict) -> Grid:
        """Grid of ``{name: values}``.

        Parameters
        ----------
        grid : dict
            Parameter name -> a number or a non-empty sequence of finite numbers (SI).

        Returns
        -------
        Grid
            The grid, names in the dict's order (the first varies slowest).

        Raises
        ------
        InputError
            An empty dict, or values that are empty or not finite.
        """
        if not grid:
            raise InputError("a sweep needs at least one parameter with values")
        vals = []
        for name, v in grid.items():
            a = np.atleast_1d(np.asarray(v, dtype=float)).ravel()
            if a.size == 0 or not np.all(np.isfinite(a)):
                raise InputError(f"sweep values of {name!r} must be a non-empty list of finite numbers, got {v!r}")
            vals.append(a)
        return cls(tuple(grid), tuple(vals))

    @property
    def shape(self) -> tuple:
        """Number of values per parameter."""
        return tuple(a.size for a in self.values)

    @property
    def size(self) -> int:
        """Number of points."""
        return math.prod(self.shape)

    def points(self, index: np.ndarray) -> np.ndarray:
        """Parameter values of some points.

        Parameters
        ----------
        index : array of int, shape (n,)
            Point numbers in ``[0, size)``.

        Returns
        -------
        ndarray, shape (n, k)
            The values of the k parameters at each point (SI).
        """
        idx = np.unravel_index(np.asarray(index, dtype=np.int64), self.shape)
        return np.stack([a[i] for a, i in zip(self.values, idx)], axis=-1)

    def key(self, context: str = "") -> str:
        """Identity of a sweep over this grid.

        Parameters
        ----------
        context : str
            What else fixes the result of a point (base design, options, version).

        Returns
        -------
        str
            SHA-256 (hex) of the names, the exact values (their bytes) and ``context``: equal
            keys mean equal sweeps.
        """
        h = hashlib.sha256(context.encode())
        for name, a in zip(self.names, self.values):
            h.update(name.encode() + b"\0" + a.astype("<f8").tobytes() + b"\1")
        return h.hexdigest()

    def describe(self) -> str:
        """Describe the grid for messages.

        Returns
        -------
        str
            One line, e.g. ``r: 121 values 0.06..0.09 x cone_limit: 1 value 0.785``.
        """
        parts = []
        for name, a in zip(self.names, self.values):
            span = f"{a[0]:.6g}" if a.size == 1 else f"{a.min():.6g}..{a.max():.6g}"
            parts.append(f"{name}: {a.size} value{'s' if a.size > 1 else ''} {span}")
        return " x ".join(parts)


# ---------------------------------------------------------------------- the store
class SweepStore:
    """Append-only folder of result chunks of one sweep (see the module docstring).

    Open with :meth:`open` (creates or resumes); rows are structured arrays with an ``index``
    field (the point's position in the grid) and the fields of the sweep's table.

    Parameters
    ----------
    path : Path
        The store folder.
    manifest : dict
        Its manifest (format, key, size, description, row dtype, listed chunks).
    """

    def __init__(self, path: Path, manifest: dict):
        self.path = path
        self.manifest = manifest
        self.dtype = np.dtype([tuple(f) for f in manifest["dtype"]])
        self._cache: dict = {}  # chunk file -> rows read (a chunk never changes once listed)
        self._headers: dict = {}

    @classmethod
    def open(cls, path, *, key: str, size: int, dtype: np.dtype, description: str,
             resume: bool | None = None) -> SweepStore:
        """Open the store at folder ``path`` for the sweep identified by ``key``.

        Parameters
        ----------
        path : path-like
            Store folder (created if missing).
        key, size, dtype, description : the sweep's :meth:`Grid.key`, point count, row dtype
            (with ``index``) and a one-line description (for messages).
        resume : bool or None
            True: the store must exist (else :class:`SweepStoreError`); False: it must not;
            None: resume it when it exists.

        Returns
        -------
        SweepStore
            The store, with the chunks already listed (none when new).

        Raises
        ------
        SweepStoreError
            The folder holds another sweep (other grid or base design), is not a store, or a
            listed chunk is missing or damaged.
        """
        path = Path(path)
        mpath = path / _MANIFEST
        if path.exists() and not path.is_dir():
            raise SweepStoreError(f"sweep store {str(path)!r} is a file, not a folder")
        if mpath.exists():
            if resume is False:
                raise SweepStoreError(f"sweep store {str(path)!r} exists: resume it or remove it")
            try:
                manifest = json.loads(mpath.read_text())
            except (OSError, ValueError) as exc:
                raise SweepStoreError(f"sweep store {str(path)!r}: unreadable manifest ({exc})") from None
            if manifest.get("format") != _FORMAT:
                raise SweepStoreError(f"{str(path)!r} is not a sweep store (manifest format "
                                      f"{manifest.get('format')!r})")
            if manifest.get("key") != key:
                theirs = manifest.get("description")
                what = (f"the same grid ({description}) around another base design, limits, resolution or "
                        f"package version" if theirs == description else
                        f"another grid ({theirs}; this one is {description})")
                raise SweepStoreError(f"sweep store {str(path)!r} holds {what}: remove {str(path)!r} or name "
                                      f"another output")
            store = cls(path, manifest)
            if store.dtype != np.dtype(dtype):
                raise SweepStoreError(f"sweep store {str(path)!r} has other fields than this sweep: remove it")
            return store
        if resume:
            raise SweepStoreError(f"nothing to resume: {str(path)!r} holds no sweep store")
        if path.exists() and any(path.iterdir()):
            raise SweepStoreError(f"{str(path)!r} is a folder that is not a sweep store: name another output")
        path.mkdir(parents=True, exist_ok=True)
        manifest = {"format": _FORMAT, "version": 1, "key": key, "size": int(size), "description": description,
                    "dtype": [list(f) for f in np.dtype(dtype).descr], "chunks": []}
        store = cls(path, manifest)
        store._write_manifest()
        return store

    def _write_manifest(self) -> None:
        atomic_write_text(self.path / _MANIFEST, json.dumps(self.manifest, indent=1))

    @property
    def size(self) -> int:
        """Points of the sweep."""
        return int(self.manifest["size"])

    def append(self, rows: np.ndarray) -> None:
        """Write rows as a new chunk (atomically), then list it in the manifest (atomically).

        Parameters
        ----------
        rows : structured ndarray
            Rows of the store's dtype (with ``index``); nothing is written when empty.
        """
        if rows.size == 0:
            return
        n = len(self.manifest["chunks"])
        name = f"chunk-{n:06d}.npy"
        with atomic_write(self.path / name, "wb") as fh:
            np.save(fh, np.ascontiguousarray(rows, dtype=self.dtype), allow_pickle=False)
        self.manifest["chunks"].append({"file": name, "rows": int(rows.size)})
        self._write_manifest()

    def _header(self, rows: int) -> bytes:
        """The exact NPY header ``np.save`` writes for ``rows`` rows of this store."""
        if rows not in self._headers:
            bio = io.BytesIO()
            np.save(bio, np.zeros(rows, dtype=self.dtype), allow_pickle=False)
            self._headers[rows] = bio.getvalue()[:len(bio.getvalue()) - rows * self.dtype.itemsize]
        return self._headers[rows]

    def _chunk(self, entry: dict, mmap: bool = False) -> np.ndarray:
        name, rows = entry["file"], entry["rows"]
        if not mmap and name in self._cache:
            return self._cache[name]
        try:
            if mmap:
                a = np.load(self.path / name, mmap_mode="r", allow_pickle=False)
            else:
                # Parsing an NPY header costs ~0.1-0.5 ms (a literal_eval): for thousands of small
                # chunks compare the bytes with the header this store writes instead, and fall
                # back to np.load for anything else.
                data = (self.path / name).read_bytes()
                head = self._header(rows)
                if data.startswith(head) and len(data) == len(head) + rows * self.dtype.itemsize:
                    a = np.frombuffer(data, dtype=self.dtype, offset=len(head))
                else:
                    a = np.load(io.BytesIO(data), allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise SweepStoreError(f"sweep store {str(self.path)!r}: chunk {name} listed in the manifest "
                                  f"cannot be read ({exc}): remove the store and run again") from None
        if a.dtype != self.dtype or a.shape != (rows,):
            raise SweepStoreError(f"sweep store {str(self.path)!r}: chunk {name} does not match the "
                                  f"manifest: remove the store and run again")
        if not mmap:
            self._cache[name] = a
        return a

    def _chunks(self) -> list:
        """Every listed chunk: read into memory when the store is small (and kept), memory-mapped
        when it is large (bounded memory)."""
        total = sum(e["rows"] for e in self.manifest["chunks"]) * self.dtype.itemsize
        mmap = total > _IN_MEMORY_BYTES
        return [self._chunk(e, mmap=mmap) for e in self.manifest["chunks"]]

    def locations(self, chunks: list | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Where every point is stored.

        Parameters
        ----------
        chunks : list of ndarray, optional
            The listed chunks, already read (default: read them).

        Returns
        -------
        chunk_of, row_of : ndarray of int32, shape (size,)
            Chunk number and row of each point, -1 where it is not stored yet.

        Raises
        ------
        SweepStoreError
            A chunk is unreadable, does not match the manifest or has indices outside the grid.
        """
        chunks = self._chunks() if chunks is None else chunks
        chunk_of = np.full(self.size, -1, dtype=np.int32)
        row_of = np.full(self.size, -1, dtype=np.int32)
        if not chunks:
            return chunk_of, row_of
        idx = np.concatenate([np.asarray(a["index"]) for a in chunks])
        if idx.size and (idx.min() < 0 or idx.max() >= self.size):
            raise SweepStoreError(f"sweep store {str(self.path)!r}: a chunk has indices outside the grid: "
                                  f"remove the store and run again")
        # a point stored twice (a task re-run after a lost worker) is the same result: the
        # last copy wins, which changes nothing
        chunk_of[idx] = np.repeat(np.arange(len(chunks), dtype=np.int32), [a.size for a in chunks])
        row_of[idx] = np.concatenate([np.arange(a.size, dtype=np.int32) for a in chunks])
        return chunk_of, row_of

    def done(self) -> np.ndarray:
        """Which points are stored.

        Returns
        -------
        ndarray of bool, shape (size,)
            True where the point is stored.
        """
        return self.locations()[0] >= 0

    def windows(self, rows: int = 65536):
        """The stored table in grid order, window by window (large stores are memory-mapped).

        Parameters
        ----------
        rows : int
            Points per window.

        Yields
        ------
        structured ndarray
            The next window of the table (the ``index`` field dropped).

        Raises
        ------
        SweepStoreError
            A point is missing, or a chunk is unreadable.
        """
        chunks = self._chunks()
        chunk_of, row_of = self.locations(chunks)
        if np.any(chunk_of < 0):
            raise SweepStoreError(f"sweep store {str(self.path)!r} is incomplete: "
                                  f"{int(np.sum(chunk_of < 0))} of {self.size} points missing")
        names = [n for n in self.dtype.names if n != "index"]
        out_dtype = np.dtype([(n, self.dtype[n]) for n in names])
        if self.size * self.dtype.itemsize <= _IN_MEMORY_BYTES:
            # small: one scatter per field of all rows (the last copy of a point wins, as above)
            allrows = np.concatenate(chunks)
            table = np.empty(self.size, dtype=out_dtype)
            for n in names:
                table[n][allrows["index"]] = allrows[n]
            for start in range(0, self.size, rows):
                yield table[start:start + rows]
            return
        for start in range(0, self.size, rows):
            stop = min(start + rows, self.size)
            part = np.empty(stop - start, dtype=out_dtype)
            c, r = chunk_of[start:stop], row_of[start:stop]
            for k in np.unique(c):
                sel = c == k
                src = chunks[k][r[sel]]
                for n in names:
                    part[n][sel] = src[n]
            yield part

    def table(self) -> np.ndarray:
        """The whole table in grid order.

        Returns
        -------
        structured ndarray
            One row per point (the ``index`` field dropped).

        Raises
        ------
        ResourceLimitError
            The table would not fit in memory (checked before reading).
        SweepStoreError
            A point is missing, or a chunk is unreadable.
        """
        itemsize = self.dtype.itemsize
        check_memory(float(self.size) * itemsize, f"the sweep table ({self.size} points)",
                     lambda budget: f"a sweep of at most {int(budget // itemsize)} points, or read the store "
                                    f"{str(self.path)!r} window by window")
        parts = list(self.windows(rows=max(self.size, 1)))
        return parts[0]


# ---------------------------------------------------------------------- executors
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


def worker_count(executor: cf.Executor) -> int:
    """Parallel slots of an executor.

    Parameters
    ----------
    executor : concurrent.futures.Executor
        A pool, a Dask ``ClientExecutor``, a :class:`SerialExecutor` or another executor.

    Returns
    -------
    int
        A pool's ``max_workers``, a Dask client's total threads, 1 for a
        :class:`SerialExecutor`, else the local core count.
    """
    if isinstance(executor, SerialExecutor):
        return 1
    client = getattr(executor, "_client", None)  # distributed.cfexecutor.ClientExecutor
    if client is not None:
        try:
            return max(1, int(sum(client.nthreads().values())))
        except Exception:  # noqa: BLE001 - a client that cannot answer: assume one machine
            return os.cpu_count() or 1
    n = getattr(executor, "_max_workers", None)
    return int(n) if isinstance(n, int) and n > 0 else (os.cpu_count() or 1)


def worker_init() -> None:
    """Initializer of local pool workers: Ctrl-C is the parent's business (it terminates the
    workers; no traceback per worker), and a worker dies with its parent (Linux
    PR_SET_PDEATHSIG), so a sweep killed with SIGKILL leaves no orphan computing on."""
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
        # Terminated workers break the pool: its manager fails every pending point and exits,
        # so the shutdown below returns at once.
        terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
        if terminate is not None:
            terminate()
        else:
            for proc in list((getattr(executor, "_processes", None) or {}).values()):
                proc.terminate()
        executor.shutdown(wait=True)
    elif own:
        executor.shutdown(wait=False, cancel_futures=True)


# ---------------------------------------------------------------------- the loop
def check_disk(path, size_bytes: float) -> None:
    """Refuse a store that would not fit on the disk (with 10 % slack).

    Parameters
    ----------
    path : path-like
        The store folder (or a path on the same disk).
    size_bytes : float
        What the store will need [bytes].

    Raises
    ------
    ResourceLimitError
        Not enough free space.
    """
    p = Path(path)
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        free = shutil.disk_usage(p).free
    except OSError:
        return
    if 1.1 * size_bytes > free:
        raise ResourceLimitError(f"the sweep store would need ~{size_bytes / 1e9:.3g} GB on disk but only "
                                 f"{free / 1e9:.3g} GB are free at {str(p)!r}: use fewer points")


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
        Default: a ``ProcessPoolExecutor`` of ``max_workers`` (default all cores, never more
        than tasks); ``max_workers == 1`` runs in this process (:class:`SerialExecutor`).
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
        executor = (SerialExecutor() if workers == 1 else
                    cf.ProcessPoolExecutor(max_workers=workers, initializer=worker_init))
    in_flight = max_in_flight or 2 * workers
    starts = iter(range(0, todo.size, points_per_task))
    pending: set = set()
    buffer: list = []
    buffered = 0
    computed = 0  # points handed to the sink (a disabled tqdm bar does not count)
    t0 = last_flush = time.monotonic()
    estimated = False
    bar = tqdm(total=grid.size, initial=done_before, disable=not progress, desc="sweep", unit="pt")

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

"""The resumable store of a sweep: a folder of NPY chunks plus ``manifest.json``.

A chunk is written atomically (:func:`~thrustvec_opt.util.fileio.atomic_write`) and only then
listed in the manifest, itself replaced atomically; a chunk the manifest does not list is
never read. So a sweep stopped at any moment (Ctrl-C, SIGTERM, kill -9, a lost worker) leaves
a store that says exactly which points are done, and a resumed sweep computes only the others.

One run writes a store at a time: :meth:`SweepStore.open` takes an OS-level lock on the file
``lock`` in the folder (recording its process id there) and holds it until the store is
closed or the process ends, so a second run of the same store is refused up front, naming the
run that holds it, instead of overwriting its chunks. The lock is the operating system's: a
writer killed with SIGKILL or lost with its machine leaves no lock behind (the file stays, the
lock does not).

Why NPY chunks and not Parquet: NPY round-trips the float64 metrics bit for bit with numpy
alone (no pyarrow in the core dependencies), a structured chunk is one ``np.save``, and a
reader memory-maps any chunk to gather rows in grid order with bounded memory.
"""
from __future__ import annotations

import errno
import io
import json
import os
import shutil
import socket
import threading
import warnings
import weakref
from pathlib import Path

import numpy as np

from ..errors import SweepStoreError
from ..util.fileio import atomic_write, atomic_write_text
from ..util.resources import ResourceLimitError, check_memory

__all__ = ["SweepStore", "SweepStoreError", "check_disk"]

try:
    import fcntl
except ImportError:  # not POSIX (Windows): stores are not locked there
    fcntl = None

_MANIFEST = "manifest.json"
_LOCK = "lock"
# POSIX record locks (lockf), not flock: a flock is shared with every process forked while it is
# held (the sweep's pool workers), which would keep a store locked after its run ended; a record
# lock belongs to this process alone and dies with it. It is also released when this process
# closes *any* descriptor of the file, so the file is opened once per process: folder -> [fd,
# users, the manifest the users share (one writer's view, so that two stores of this process
# never name the same chunk)].
_HELD: dict = {}
_HELD_LOCK = threading.Lock()
#: A store up to this size [bytes] is read into memory at once; a larger one is memory-mapped.
_IN_MEMORY_BYTES = 256 * 1024**2
_FORMAT = "thrustvec-sweep-store"


def _read_manifest(path: Path) -> dict:
    """The manifest of the store at ``path``, refused when it is not one of a sweep store."""
    try:
        manifest = json.loads((path / _MANIFEST).read_text())
    except (OSError, ValueError) as exc:
        raise SweepStoreError(f"sweep store {str(path)!r}: unreadable manifest ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != _FORMAT:
        found = manifest.get("format") if isinstance(manifest, dict) else None
        raise SweepStoreError(f"{str(path)!r} is not a sweep store (manifest format {found!r})")
    return manifest


def _check_empty(path: Path) -> None:
    """Refuse a folder with other files than a lock (a store whose creator died before its manifest)."""
    if path.exists() and any(p.name != _LOCK for p in path.iterdir()):
        raise SweepStoreError(f"{str(path)!r} is a folder that is not a sweep store: name another output")


def _holder(fd: int) -> str:
    """Who holds the lock, from what the holder wrote into the lock file ("pid 123" or "pid 123 on host")."""
    try:
        pid, _, host = os.pread(fd, 256, 0).decode("utf-8", "replace").strip().partition(" ")
        pid = int(pid)
        if not host or host == socket.gethostname():
            # a holder that has locked but not yet written its pid leaves the last writer's there
            os.kill(pid, 0)
            return f"another sweep (pid {pid})"
    except PermissionError:
        return f"another sweep (pid {pid})"  # somebody else's live process
    except (OSError, ValueError):
        return "another sweep"
    return f"another sweep (pid {pid} on {host})"


def _acquire(path: Path) -> dict:
    """Hold the lock of the store folder ``path`` for one more user of this process.

    Returns the entry shared by this process's users of the store (``key``, ``manifest``).
    Refuses with :class:`SweepStoreError` when another process holds it.
    """
    key = os.path.realpath(path)
    with _HELD_LOCK:
        held = _HELD.get(key)
        if held is not None:
            held["users"] += 1
            return held
        try:
            fd = os.open(path / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise SweepStoreError(f"sweep store {str(path)!r}: cannot open its lock file "
                                  f"{str(path / _LOCK)!r} ({exc.strerror})") from None
        try:
            if fcntl is not None:
                try:
                    fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError as exc:
                    if exc.errno not in (errno.EACCES, errno.EAGAIN):
                        raise
                    raise SweepStoreError(f"sweep store {str(path)!r} is being written by {_holder(fd)}: wait "
                                          f"for it to finish (then run again to resume it), or name another "
                                          f"output") from None
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()} {socket.gethostname()}\n".encode(), 0)
        except OSError as exc:
            if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
                os.close(fd)
                raise
            # a file system without locks (some network and FUSE mounts): the store still works
            warnings.warn(f"sweep store {str(path)!r}: the file system cannot lock it ({exc.strerror}); make sure "
                          f"no other sweep writes it at the same time", RuntimeWarning, stacklevel=3)
        except BaseException:
            os.close(fd)
            raise
        held = _HELD[key] = {"key": key, "fd": fd, "users": 1, "manifest": None}
        return held


def _release(key: str) -> None:
    """One user of the store's lock fewer; the last one closes the file, which unlocks it."""
    with _HELD_LOCK:
        held = _HELD.get(key)
        if held is None:
            return
        held["users"] -= 1
        if held["users"] <= 0:
            del _HELD[key]
            os.close(held["fd"])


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
        self._release = None

    def close(self) -> None:
        """Release this store's hold on the folder's lock (the last holder of the process unlocks it).

        The store can still be read; :meth:`append` refuses. Also called when the store is
        garbage-collected and when the ``with`` block of the store ends.
        """
        if self._release is not None:
            self._release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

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
            Another run (process) holds the store's lock (its pid named); the folder holds another
            sweep (other grid or base design), is not a store, or a listed chunk is missing or
            damaged.
        """
        path = Path(path)
        mpath = path / _MANIFEST
        if path.exists() and not path.is_dir():
            raise SweepStoreError(f"sweep store {str(path)!r} is a file, not a folder")
        # what can be refused without touching the folder is refused before it gets a lock file
        if mpath.exists():
            _read_manifest(path)
        else:
            if resume:
                raise SweepStoreError(f"nothing to resume: {str(path)!r} holds no sweep store")
            _check_empty(path)
            path.mkdir(parents=True, exist_ok=True)
        shared = _acquire(path)
        try:
            # under the lock: what another run may have written meanwhile is on disk now
            if shared.get("manifest") is not None:
                manifest = shared["manifest"]
            elif mpath.exists():
                manifest = _read_manifest(path)
            else:
                if resume:
                    raise SweepStoreError(f"nothing to resume: {str(path)!r} holds no sweep store")
                _check_empty(path)
                manifest = None
            if manifest is not None:
                if resume is False:
                    raise SweepStoreError(f"sweep store {str(path)!r} exists: resume it or remove it")
                if manifest.get("key") != key:
                    theirs = manifest.get("description")
                    what = (f"the same grid ({description}) around another base design, limits, resolution, "
                            f"metrics or package version" if theirs == description else
                            f"another grid ({theirs}; this one is {description})")
                    raise SweepStoreError(f"sweep store {str(path)!r} holds {what}: remove {str(path)!r} or name "
                                          f"another output")
                store = cls(path, manifest)
                if store.dtype != np.dtype(dtype):
                    raise SweepStoreError(f"sweep store {str(path)!r} has other fields than this sweep: remove it")
            else:
                manifest = {"format": _FORMAT, "version": 1, "key": key, "size": int(size),
                            "description": description, "dtype": [list(f) for f in np.dtype(dtype).descr],
                            "chunks": []}
                store = cls(path, manifest)
                store._write_manifest()
        except BaseException:
            _release(shared["key"])
            raise
        shared["manifest"] = store.manifest
        store._release = weakref.finalize(store, _release, shared["key"])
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

        Raises
        ------
        SweepStoreError
            The store was closed (its lock released: another run may be writing).
        """
        if rows.size == 0:
            return
        if self._release is None or not self._release.alive:
            raise SweepStoreError(f"sweep store {str(self.path)!r} was closed: open it again to write to it")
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

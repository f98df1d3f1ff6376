"""Atomic file writing: a file appears complete or not at all, never truncated.

Temporaries are hidden siblings of the target named ``.NAME.<pid>-<random>.tmp``. A writer
killed hard (SIGKILL, power loss) cannot remove its temporary; the next write of the same
target removes every temporary of that target whose process is gone. Replacing an existing
file keeps its permission bits; a read-only file is refused, not replaced. A folder (the
report) is written as one set by :func:`atomic_directory`: complete or the old one.

Symbolic links are written through, never replaced: when the output path itself is a link,
every writer here (and :func:`check_writable`) works on the file or folder it points to
(:func:`output_target`), so the link stays and its target gets the new content. A link inside
a file set (:func:`atomic_files`) must point into the set's own folder (the set is replaced by
renames within one folder); any other is refused before the work.
"""
from __future__ import annotations

import contextlib
import csv
import ctypes
import ctypes.util
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
import time
from pathlib import Path

from ..errors import OutputPathError
from .interrupt import checkpoint

__all__ = ["OutputPathError", "atomic_write", "atomic_write_text", "atomic_write_bytes", "atomic_write_csv",
           "atomic_savefig", "atomic_directory", "atomic_files", "atomic_paths", "check_writable",
           "remove_stale_temporaries", "output_target"]

#: Temporaries without a parseable writer pid (older versions) are removed after this age [s].
_ORPHAN_AGE_S = 600.0
#: The part of a temporary's name after ".NAME.": "<pid>-<random>.tmp" (also "<pid>-old<random>.tmp"
#: of a folder swap), or the 8 random characters of tempfile.mkstemp in older versions.
_TEMP_NAME = re.compile(r"(?:(?P<pid>\d+)-[A-Za-z0-9_]*|[A-Za-z0-9_]{8})\.tmp")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # somebody else's live process
    return True


def remove_stale_temporaries(path) -> list[Path]:
    """Remove the temporaries ``.NAME.<pid>-*.tmp`` of target ``path`` left by dead writers.

    Temporaries of a live process (a concurrent writer) are kept; ones without a pid (older
    versions) are removed once older than 10 minutes. Never raises over a file it cannot remove.

    Parameters
    ----------
    path : str or pathlib.Path
        The target file or folder whose temporaries are meant.

    Returns
    -------
    list of pathlib.Path
        The paths removed.
    """
    path = Path(path)
    prefix, removed = f".{path.name}.", []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        name = entry.name
        if not name.startswith(prefix):
            continue
        # exactly this target's: ".NAME.<pid>-<random>.tmp", or mkstemp's ".NAME.<8 chars>.tmp" of
        # older versions (not ".NAME.json.<pid>-...tmp", which belongs to the target NAME.json)
        ours = _TEMP_NAME.fullmatch(name[len(prefix):])
        if ours is None:
            continue
        try:
            if ours["pid"] is not None:
                if _pid_alive(int(ours["pid"])):
                    continue
            elif time.time() - entry.stat(follow_symlinks=False).st_mtime < _ORPHAN_AGE_S:
                continue
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            continue  # gone already, or not ours to remove: never fail a write over it
    return removed


def output_target(path) -> Path:
    """The path a writer replaces: ``path``, or what a symbolic link at ``path`` points to.

    Links are written through (the rule of this module): the link stays, its target gets the
    new content. A dangling link's target is created.

    Parameters
    ----------
    path : str or pathlib.Path
        An output file or folder.

    Returns
    -------
    pathlib.Path
        ``path`` when it is not a symbolic link, else the absolute path of its final target.
    """
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def _existing_ancestor(path: Path) -> Path:
    p = path.parent
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_writable(path, *, directory: bool = False) -> Path:
    """Check before any work that ``path`` can be written.

    Refuses a folder where a file is expected (and the reverse), a read-only existing file,
    a parent that is a file, and a folder that cannot be written. Creates nothing. A symbolic
    link is checked as its target (:func:`output_target`).

    Parameters
    ----------
    path : str or pathlib.Path
        A file, or a folder with ``directory=True``; need not exist.
    directory : bool, optional
        ``path`` is meant as a folder (default False: a file).

    Returns
    -------
    pathlib.Path
        ``path`` as a Path.

    Raises
    ------
    OutputPathError
        Naming the path and the reason, if it cannot be written.
    """
    if str(path) == "":
        raise OutputPathError("the output path is empty")
    given, path = Path(path), output_target(path)
    if path.exists():
        if directory and not path.is_dir():
            raise OutputPathError(f"output folder {str(path)!r} is an existing file, not a folder")
        if not directory and path.is_dir():
            raise OutputPathError(f"output file {str(path)!r} is an existing folder")
        if not directory:
            _refuse_read_only(path)
        writable_dir = path if directory else path.parent
    else:
        writable_dir = _existing_ancestor(path)
        if not writable_dir.is_dir():
            raise OutputPathError(f"cannot create {str(path)!r}: {str(writable_dir)!r} is a file, not a folder")
    if not os.access(writable_dir, os.W_OK | os.X_OK):
        raise OutputPathError(f"cannot write {str(path)!r}: folder {str(writable_dir)!r} is not writable")
    return given


def _refuse_read_only(path: Path) -> None:
    mode = stat.S_IMODE(os.stat(path).st_mode)
    if not os.access(path, os.W_OK) or not mode & 0o222:
        raise OutputPathError(f"output file {str(path)!r} is read-only (mode {mode:#o}); not replacing it: "
                              f"make it writable or choose another path")


@contextlib.contextmanager
def atomic_write(path, mode: str = "w", **kwargs):
    """Open a temporary file beside ``path``; on success rename it over ``path``.

    On any exception the temporary file is removed and ``path`` is left untouched. An existing
    ``path`` keeps its permission bits; a new one gets 0o666 minus the umask. Missing parent
    folders are created. A signal recorded by :mod:`~thrustvec_opt.util.interrupt` stops the rename.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file.
    mode : str, optional
        ``"w"`` (text, UTF-8 and untranslated newlines by default) or ``"wb"``.
    **kwargs
        Passed to :func:`os.fdopen` (``encoding``, ``newline``, ...).

    Yields
    ------
    file object
        The open temporary file.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder or a read-only file.
    KeyboardInterrupt
        If a signal was recorded (:func:`~thrustvec_opt.util.interrupt.checkpoint`); nothing is
        replaced.
    """
    path = output_target(path)
    if path.is_dir():
        raise OutputPathError(f"output file {str(path)!r} is an existing folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    try:
        file_mode = stat.S_IMODE(os.stat(path).st_mode)
        _refuse_read_only(path)
    except FileNotFoundError:
        file_mode = 0o666 & ~_umask()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}-", suffix=".tmp", dir=path.parent)
    try:
        if "b" not in mode:
            kwargs.setdefault("encoding", "utf-8")
            kwargs.setdefault("newline", "")
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, file_mode)
        checkpoint()  # an interrupt some library swallowed: commit nothing computed after it
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


@contextlib.contextmanager
def atomic_directory(path):
    """Write a folder as one set: yields a temporary sibling folder that then replaces ``path``.

    On success it replaces ``path`` (atomically where the OS can swap two folders, else by two
    renames), so ``path`` holds either the complete new content or the old one. On any
    exception the temporary is removed and ``path`` is untouched. The old folder's content is
    discarded as a whole.

    Parameters
    ----------
    path : str or pathlib.Path
        Target folder; need not exist (its parents are created).

    Yields
    ------
    pathlib.Path
        The temporary folder to fill.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing file.
    """
    path = output_target(Path(path).absolute())
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"output folder {str(path)!r} is an existing file, not a folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.{os.getpid()}-", suffix=".tmp", dir=path.parent))
    try:
        dir_mode = stat.S_IMODE(os.stat(path).st_mode) if path.exists() else 0o777 & ~_umask()
        os.chmod(tmp, dir_mode)
        yield tmp
        checkpoint()
        if not path.exists():
            os.rename(tmp, path)
        elif _exchange(tmp, path):
            shutil.rmtree(tmp)  # now the old content
        else:
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.{os.getpid()}-old", suffix=".tmp", dir=path.parent))
            os.rmdir(old)
            os.rename(path, old)
            os.rename(tmp, path)
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_files(directory, names):
    """Write several files of one folder as a set (:func:`atomic_paths` for one folder).

    For the formats of one export, the sources of one code generation: yields a temporary
    folder beside them to write ``names`` into; on success each is moved into place with
    SIGINT/SIGTERM held back until all are, so that an interrupted run leaves all the old files
    or all the new ones. Existing targets keep their permission bits; a read-only one is
    refused before anything moves. Other files of ``directory`` are not touched. On any
    exception the temporary folder is removed.

    Parameters
    ----------
    directory : str or pathlib.Path
        Target folder (created if missing).
    names : iterable of str
        Plain file names (no folders) of the set.

    Yields
    ------
    pathlib.Path
        The temporary folder; every name must be written into it.

    Raises
    ------
    OutputPathError
        If ``names`` is empty, not plain names or names a file twice, a target cannot be written
        or is a link out of ``directory`` (checked before anything), or a name was not written
        into the temporary folder.
    """
    names = list(names)
    if not names or any(Path(n).name != n or n in (".", "..") for n in names):
        raise OutputPathError(f"a file set needs plain file names, got {names!r}")
    with atomic_paths([Path(directory) / n for n in names]) as temps:
        yield next(iter(temps.values())).parent


@contextlib.contextmanager
def atomic_paths(paths):
    """Write files of any folders as one set: all the new ones appear, or none.

    Yields a temporary path per target, in a hidden temporary folder beside it (one per target
    folder) and with the target's own file name, so a writer that picks its format by the
    suffix works unchanged. On success every file is renamed into place with SIGINT/SIGTERM
    held back until all are; on any exception (an interrupt included) the temporaries are
    removed and every target is as before. Existing targets keep their permission bits; a
    read-only one is refused before anything moves. A target that is a symbolic link is written
    through (:func:`output_target`) and must point into its own folder.

    Parameters
    ----------
    paths : iterable of str or pathlib.Path
        The target files (folders are created when missing).

    Yields
    ------
    dict of pathlib.Path to pathlib.Path
        Target (as given, as a Path) -> the temporary file to write it to.

    Raises
    ------
    OutputPathError
        If ``paths`` is empty, names a file twice, a target cannot be written or is a link out
        of its folder (checked before anything), or a temporary was not written.
    """
    given = [Path(p) for p in paths]
    if not given:
        raise OutputPathError("a file set needs at least one file")
    twice = sorted({str(p) for p in given if given.count(p) > 1})
    if twice:
        raise OutputPathError(f"a file set names {', '.join(map(repr, twice))} more than once")
    dest = {}  # given path -> the file it replaces (a link's target, in the link's own folder)
    for p in given:
        folder = output_target(p.parent) if str(p.parent) else Path(".")
        target = output_target(folder / p.name)
        if target != folder / p.name and target.parent.resolve() != folder.resolve():
            raise OutputPathError(f"{str(p)!r} is a symbolic link to {str(target)!r}, outside the folder of its "
                                  f"file set: write the set elsewhere or remove the link")
        check_writable(target)
        dest[p] = target
    if len({d.resolve() if d.exists() else d.absolute() for d in dest.values()}) != len(dest):
        raise OutputPathError(f"the file set {[str(p) for p in given]!r} names one file twice (through a link)")
    folders: dict[Path, Path] = {}
    try:
        for target in dest.values():
            folder = target.parent
            folder.mkdir(parents=True, exist_ok=True)
            remove_stale_temporaries(target)  # a killed run's set folder is named after its first file
            if folder not in folders:
                folders[folder] = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}-set", suffix=".tmp",
                                                        dir=folder))
        temps = {p: folders[dest[p].parent] / p.name for p in given}
        yield temps
        checkpoint()
        missing = [p.name for p, t in temps.items() if not t.is_file()]
        if missing:
            raise OutputPathError(f"the file set lacks {missing} (nothing was replaced)")
        for p, t in temps.items():
            try:
                os.chmod(t, stat.S_IMODE(os.stat(dest[p]).st_mode))
                _refuse_read_only(dest[p])
            except FileNotFoundError:
                pass
        held = {signal.SIGINT, signal.SIGTERM}
        main = threading.current_thread() is threading.main_thread()
        if main:
            signal.pthread_sigmask(signal.SIG_BLOCK, held)
        try:
            for p, t in temps.items():
                os.replace(t, dest[p])
        finally:
            if main:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, held)  # a held signal is delivered now
    finally:
        for tmp in folders.values():
            shutil.rmtree(tmp, ignore_errors=True)


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file.
    text : str
        Content.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder or a read-only file.
    """
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file.
    data : bytes
        Content.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder or a read-only file.
    """
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_csv(path, header, rows, *, comments=()) -> Path:
    r"""Write ``# comment`` lines, a header row and ``rows`` as CSV ("\n" line ends) atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file.
    header : sequence of str
        Column names.
    rows : iterable of sequence
        Data rows (written by :func:`csv.writer`).
    comments : iterable of str, optional
        Lines written first, each as ``# line``.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder or a read-only file.
    """
    with atomic_write(path) as fh:
        for line in comments:
            fh.write(f"# {line}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    return Path(path)


def atomic_savefig(fig, path, **kwargs) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix of ``path``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or pathlib.Path
        Target file; its suffix gives the format (png when there is none).
    **kwargs
        Passed to ``fig.savefig`` (defaults ``dpi=150``, ``bbox_inches="tight"``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder or a read-only file.
    """
    path = Path(path)
    kwargs.setdefault("dpi", 150)
    kwargs.setdefault("bbox_inches", "tight")
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path

"""The C toolchain of the compiled paths: which compiler, where the cache is, how a library is
built, keyed and loaded.

Every compiled library of the package -- the per-geometry batch kinematics
(:mod:`thrustvec_opt.native.batch`, behind :class:`~thrustvec_opt.kinematics.compiled.CompiledKinematics`), the
geometry-independent planner kernels (:mod:`thrustvec_opt.native.kernels`) and the per-geometry
dynamics kernels (:mod:`thrustvec_opt.dynamics`) -- goes through :func:`load_library` (one cache
key, one lock, one failure rule); the functions here know nothing about kinematics.

* Cache key (:func:`library_key`): the sources, the compiler's path and ``--version``,
  :data:`CFLAGS`, the machine and platform, the CasADi and package versions, and what the
  caller adds (a geometry baked into the code): a change of any of them builds a new library.
* Failure rule: a cached library that does not load (a foreign machine's file, a truncated
  one) is rebuilt once; what still fails -- or a compiler that fails -- is one
  :class:`CompiledFallbackWarning` per process, and the caller runs its Python fallback.

* Cache directory: ``$THRUSTVEC_CACHE_DIR``, else ``$XDG_CACHE_HOME/thrustvec_opt``, else
  ``~/.cache/thrustvec_opt``. A library is published with an atomic rename, so concurrent
  processes never see a half-written file (at worst both compile, and one rename wins).
* Compiler: ``$THRUSTVEC_CC`` (set it to ``none`` to disable compilation), else ``$CC``, else
  ``cc``, ``gcc`` or ``clang`` on the PATH.
* Without a working compiler the callers fall back to Python (the CasADi VM), after one
  :class:`CompiledFallbackWarning` per process.
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path

import casadi as ca

from ..errors import CompiledFallbackWarning, CompilerError
from ..util.fileio import remove_stale_temporaries
from ..util.version import __version__

__all__ = ["CFLAGS", "CompiledFallbackWarning", "find_compiler", "cache_directory", "compiler_version",
           "build_library", "warn_fallback", "library_key", "load_library", "open_library"]

#: Flags of the cached library. -fno-math-errno lets sqrt compile to one instruction; it does
#: not change any result (IEEE sqrt is correctly rounded either way), only errno.
CFLAGS = ("-std=c99", "-O3", "-fno-math-errno", "-fPIC", "-shared")


_warned = False
_warn_lock = threading.Lock()


def warn_fallback(reason: str, advice: str = "Install a C compiler (cc/gcc/clang) or set THRUSTVEC_CC "
                                              "to enable the compiled path.") -> None:
    """Issue the process's one :class:`CompiledFallbackWarning` (later calls do nothing).

    Parameters
    ----------
    reason : str
        Why the compiled path is not used (e.g. ``"no C compiler found"``).
    advice : str
        What the user can do about it (default: install a compiler or set ``THRUSTVEC_CC``).
    """
    global _warned
    with _warn_lock:
        if _warned:
            return
        _warned = True
    warnings.warn(f"thrustvec_opt: {reason}; the compiled kernels are off: using the CasADi virtual machine "
                  f"and Python (same results to the documented tolerances, slower: roughly 30-50x for large "
                  f"batches). {advice}", CompiledFallbackWarning, stacklevel=3)


def find_compiler() -> str | None:
    """Path of the C compiler to use, or None (``THRUSTVEC_CC=none`` disables compilation).

    Returns
    -------
    str or None
        ``$THRUSTVEC_CC`` resolved on the PATH (or as a file), else the first of ``$CC``, ``cc``,
        ``gcc``, ``clang`` found on the PATH; None if there is none or ``THRUSTVEC_CC`` is
        empty, ``none``, ``0`` or ``off``.
    """
    explicit = os.environ.get("THRUSTVEC_CC")
    if explicit is not None:
        if explicit.strip().lower() in ("", "none", "0", "off"):
            return None
        return shutil.which(explicit) or (explicit if os.path.isfile(explicit) else None)
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cand:
            path = shutil.which(cand)
            if path:
                return path
    return None


def cache_directory() -> Path:
    """Per-user cache directory of compiled libraries (see the module docstring).

    Returns
    -------
    pathlib.Path
        ``<base>/compiled`` with base ``$THRUSTVEC_CACHE_DIR``, else
        ``$XDG_CACHE_HOME/thrustvec_opt``, else ``~/.cache/thrustvec_opt``; not created here.
    """
    env = os.environ.get("THRUSTVEC_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "thrustvec_opt"
    return base / "compiled"


@functools.lru_cache(maxsize=8)
def compiler_version(compiler: str) -> str:
    """The compiler's ``--version`` text (part of every cache key), or ``"unknown (...)"``.

    Parameters
    ----------
    compiler : str
        Path or command of the C compiler.

    Returns
    -------
    str
        Its first output of ``--version`` (stdout, else stderr), stripped; ``"unknown (why)"``
        when it cannot be run within 30 s.
    """
    try:
        out = subprocess.run([compiler, "--version"], capture_output=True, text=True, timeout=30)
        return out.stdout.strip() or out.stderr.strip()
    except (OSError, subprocess.SubprocessError) as exc:
        return f"unknown ({exc})"


def build_library(sources: dict[str, str], compiler: str, target: Path, flags: tuple | None = None) -> None:
    """Compile C ``sources`` into the shared library ``target`` atomically.

    The build runs in a private directory next to ``target`` (named like
    :mod:`~thrustvec_opt.util.fileio`'s temporaries, so that the folders of killed builds are
    removed later) and the library is published with one rename: concurrent processes never
    load a half-written file.

    Parameters
    ----------
    sources : dict of str to str
        File name -> text; every ``*.c`` is compiled (headers are found in the same folder).
    compiler : str
        Path or command of the C compiler (run with :data:`CFLAGS` and ``-lm``).
    target : pathlib.Path
        Where the library goes; its folder is created if needed.
    flags : tuple of str, optional
        Compiler flags (default :data:`CFLAGS`; large generated code may ask for a lower
        optimisation level, whose build is several times faster).

    Raises
    ------
    CompilerError
        The compiler cannot be run (or does not finish within 300 s), or fails (its output,
        up to 2000 characters, in the message).
    OSError
        The target folder cannot be created or written.
    """
    flags = CFLAGS if flags is None else tuple(flags)
    target.parent.mkdir(parents=True, exist_ok=True)
    # named like fileio's temporaries, so that the build folders of killed builds are removed
    remove_stale_temporaries(target)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}-", suffix=".tmp", dir=target.parent))
    try:
        for name, text in sources.items():
            (tmp / name).write_text(text)
        out = tmp / target.name
        cfiles = [str(tmp / n) for n in sources if n.endswith(".c")]
        try:
            proc = subprocess.run([compiler, *flags, "-I", str(tmp), "-o", str(out), *cfiles, "-lm"],
                                  capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise CompilerError(f"cannot run the C compiler {compiler}: {exc}") from None
        if proc.returncode != 0:
            raise CompilerError(f"C compiler {compiler} failed (exit {proc.returncode}): "
                                f"{(proc.stderr or proc.stdout).strip()[:2000]}")
        os.replace(out, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def library_key(sources: dict[str, str], compiler: str, parts: Iterable[str] = (), flags: tuple | None = None) -> str:
    """Cache key of a compiled library: a digest of everything its binary depends on.

    Parameters
    ----------
    sources : dict of str to str
        The library's C sources (file name -> text).
    compiler : str
        Path or command of the C compiler (its ``--version`` text enters the key too).
    parts : iterable of str, optional
        What else the caller baked into the code (e.g. a geometry's parameters).
    flags : tuple of str, optional
        The compiler flags (default :data:`CFLAGS`).

    Returns
    -------
    str
        32 hexadecimal digits of a SHA-256 over ``parts``, the CasADi and package versions, the
        compiler and its version, :data:`CFLAGS`, the machine and platform, and the sources.
    """
    flags = CFLAGS if flags is None else tuple(flags)
    h = hashlib.sha256()
    for part in (*parts, ca.__version__, __version__, compiler, compiler_version(compiler), repr(flags),
                 platform.machine(), sys.platform):
        h.update(str(part).encode())
        h.update(b"\0")
    for name in sorted(sources):
        h.update(name.encode())
        h.update(b"\0")
        h.update(sources[name].encode())
        h.update(b"\0")
    return h.hexdigest()[:32]


_loaded: dict[str, ctypes.CDLL] = {}
_failed: dict[str, str] = {}
_load_lock = threading.Lock()


def _open(path: Path, declare: Callable[[ctypes.CDLL], None]) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    try:
        declare(lib)
    except AttributeError as exc:  # a symbol is missing: not the library these sources build
        raise OSError(f"{path.name} lacks a symbol ({exc})") from None
    return lib


def load_library(stem: str, sources: dict[str, str], declare: Callable[[ctypes.CDLL], None], *,
                 compiler: str, cache_dir=None, parts: Iterable[str] = (),
                 flags: tuple | None = None) -> tuple[ctypes.CDLL, Path]:
    """The shared library of ``sources``: from the process, the disk cache, or built now.

    One lock serialises the builds of a process (processes racing on one cache are safe: a
    library is published by one atomic rename). A cached file that does not load, or lacks a
    symbol, is rebuilt once.

    Parameters
    ----------
    stem : str
        File-name stem (``<stem>_<key>.so`` in the cache).
    sources : dict of str to str
        C sources (file name -> text); headers are found in the same folder.
    declare : callable
        ``declare(lib)`` sets the ctypes signatures (``argtypes``/``restype``) of the symbols the
        caller uses; an ``AttributeError`` (missing symbol) counts as a library that does not load.
    compiler : str
        Path or command of the C compiler.
    cache_dir : path, optional
        Default :func:`cache_directory`.
    parts : iterable of str, optional
        Extra parts of the cache key (:func:`library_key`).
    flags : tuple of str, optional
        Compiler flags (default :data:`CFLAGS`; part of the key).

    Returns
    -------
    lib : ctypes.CDLL
        The loaded library, declared.
    path : Path
        Its file in the cache.

    Raises
    ------
    CompilerError
        The compiler cannot be run or fails.
    OSError
        The cache directory cannot be written, or the library does not load after a rebuild.
    """
    cache = Path(cache_dir) if cache_dir is not None else cache_directory()
    key = library_key(sources, compiler, tuple(parts), flags)
    path = cache / f"{stem}_{key}{'.dll' if os.name == 'nt' else '.so'}"
    with _load_lock:
        if str(path) in _loaded:
            return _loaded[str(path)], path
        if path.exists():
            try:
                lib = _open(path, declare)
            except OSError:
                # a library from a foreign machine sharing the home directory, or a damaged file
                build_library(sources, compiler, path, flags)
                lib = _open(path, declare)
        else:
            build_library(sources, compiler, path, flags)
            lib = _open(path, declare)
        _loaded[str(path)] = lib
        return lib, path


def open_library(stem: str, sources: Callable[[], dict[str, str]], declare: Callable[[ctypes.CDLL], None], *,
                 what: str, compiler: str | None = None, cache_dir=None,
                 parts: Iterable[str] = (), flags: tuple | None = None,
                 build: bool = True) -> tuple[ctypes.CDLL, Path] | None:
    """:func:`load_library`, or None with the process's one :class:`CompiledFallbackWarning`.

    Parameters
    ----------
    stem : str
        File-name stem of the library.
    sources : callable
        ``sources() -> dict`` of the C sources; called only when there is a compiler (generating
        them can take a second).
    declare : callable
        As in :func:`load_library`.
    what : str
        What the library is, for the warning (e.g. ``"the planner kernels"``).
    compiler : str, optional
        Default :func:`find_compiler`.
    cache_dir : path, optional
        Default :func:`cache_directory`.
    parts : iterable of str, optional
        Extra parts of the cache key.
    flags : tuple of str, optional
        Compiler flags (default :data:`CFLAGS`).
    build : bool, optional
        False: only a library already in the process or the disk cache (None, silently, when
        there is none: the caller goes on without it).

    Returns
    -------
    (ctypes.CDLL, Path) or None
        None when there is no compiler, it fails, the cache directory is unusable, or the
        library does not load after a rebuild; the warning says which. A failure is
        remembered for the process (no second build of the same library).
    """
    compiler = compiler if compiler is not None else find_compiler()
    if compiler is None:
        warn_fallback("no C compiler found")
        return None
    cache = Path(cache_dir) if cache_dir is not None else cache_directory()
    parts = tuple(parts)
    memo = f"{stem}\0{compiler}\0{cache}\0{parts}"
    if memo in _failed:
        return None
    try:
        text = sources()
        if not build:
            key = library_key(text, compiler, parts, flags)
            if not (cache / f"{stem}_{key}{'.dll' if os.name == 'nt' else '.so'}").exists():
                return None
        return load_library(stem, text, declare, compiler=compiler, cache_dir=cache, parts=parts, flags=flags)
    except CompilerError as exc:
        reason = f"could not build {what} ({exc})"
        advice = "Check the compiler, or set THRUSTVEC_CC to another one (THRUSTVEC_CC=none silences this)."
    except OSError as exc:
        # the compiler is fine; the cache directory or the loader is not (read-only, full, noexec)
        reason = f"cannot use {what} in the cache directory {cache} ({exc})"
        advice = "Set THRUSTVEC_CACHE_DIR to a writable directory."
    _failed[memo] = reason
    warn_fallback(reason, advice)
    return None

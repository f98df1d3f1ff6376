"""The C toolchain of the compiled paths: which compiler, where the cache is, how a library is built.

Both compiled libraries of the package -- the per-geometry batch kinematics
(:mod:`thrustvec_opt.batchlib`, behind :class:`~thrustvec_opt.compiled.CompiledKinematics`) and
the geometry-independent planner kernels (:mod:`thrustvec_opt.native`) -- are built with the
functions here, which know nothing about kinematics.

* Cache directory: ``$THRUSTVEC_CACHE_DIR``, else ``$XDG_CACHE_HOME/thrustvec_opt``, else
  ``~/.cache/thrustvec_opt``. A library is published with an atomic rename, so concurrent
  processes never see a half-written file (at worst both compile, and one rename wins).
* Compiler: ``$THRUSTVEC_CC`` (set it to ``none`` to disable compilation), else ``$CC``, else
  ``cc``, ``gcc`` or ``clang`` on the PATH.
* Without a working compiler the callers fall back to Python (the CasADi VM), after one
  :class:`CompiledFallbackWarning` per process.
"""
from __future__ import annotations

import functools
import os
import shutil
import subprocess
import tempfile
import threading
import warnings
from pathlib import Path

from .errors import CompiledFallbackWarning, CompilerError
from .fileio import remove_stale_temporaries

__all__ = ["CFLAGS", "CompiledFallbackWarning", "find_compiler", "cache_directory", "compiler_version",
           "build_library", "warn_fallback"]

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
    warnings.warn(f"thrustvec_opt.compiled: {reason}; using the CasADi virtual machine instead "
                  f"(same results, roughly 30-50x slower for large batches). {advice}",
                  CompiledFallbackWarning, stacklevel=3)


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


def build_library(sources: dict[str, str], compiler: str, target: Path) -> None:
    """Compile C ``sources`` into the shared library ``target`` atomically.

    The build runs in a private directory next to ``target`` (named like
    :mod:`~thrustvec_opt.fileio`'s temporaries, so that the folders of killed builds are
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

    Raises
    ------
    CompilerError
        The compiler cannot be run (or does not finish within 300 s), or fails (its output,
        up to 2000 characters, in the message).
    OSError
        The target folder cannot be created or written.
    """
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
            proc = subprocess.run([compiler, *CFLAGS, "-I", str(tmp), "-o", str(out), *cfiles, "-lm"],
                                  capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise CompilerError(f"cannot run the C compiler {compiler}: {exc}") from None
        if proc.returncode != 0:
            raise CompilerError(f"C compiler {compiler} failed (exit {proc.returncode}): "
                                f"{(proc.stderr or proc.stdout).strip()[:2000]}")
        os.replace(out, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

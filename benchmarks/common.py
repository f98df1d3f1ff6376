"""Shared pieces of the benchmark runner: the result row, timing, machine description, C builds.

A benchmark is a module ``benchmarks/bench_<name>.py`` exposing

* ``NAME`` -- short identifier (used by ``run.py --only``);
* ``DESCRIPTION`` -- one line;
* ``run(size: str) -> list[Row]`` -- ``size`` is one of :data:`SIZES`; ``"tiny"`` must finish in
  a few seconds (the smoke test runs it), ``"full"`` is the size the issue asks for.

Each row times the project and a baseline in the same process, on the same inputs, and reports
``speedup = baseline time / project time`` (> 1: the project is faster).
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from thrustvec_opt.util.fileio import atomic_write_text

SIZES = ("tiny", "small", "full")


@dataclass
class Row:
    """One line of the results table. Times are seconds per item (point, call or solve)."""

    benchmark: str
    case: str
    items: int
    project: str
    project_s: float
    baseline: str
    baseline_s: float
    goal: float | None = None  # required speedup, if the issue sets one
    note: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def speedup(self) -> float:
        return self.baseline_s / self.project_s if self.project_s > 0 else float("inf")

    @property
    def met(self) -> str:
        if self.goal is None:
            return ""
        return "yes" if self.speedup >= self.goal else "**no**"


def best_time(fn, repeat: int = 5, number: int = 1) -> float:
    """Smallest wall time [s] of ``number`` calls of ``fn`` over ``repeat`` runs, per call."""
    best = float("inf")
    for _ in range(max(repeat, 1)):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def fmt_time(seconds: float) -> str:
    """Seconds as a short string with a sensible unit."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if seconds >= scale or unit == "ns":
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.3g} s"  # pragma: no cover


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "cpu model")):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_info() -> dict[str, str]:
    """What the numbers were measured on."""
    import casadi
    import numpy

    info = {
        "cpu": cpu_model(),
        "cores (os.cpu_count)": str(os.cpu_count()),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "casadi": casadi.__version__,
    }
    try:
        import scipy
        info["scipy"] = scipy.__version__
    except ImportError:
        info["scipy"] = "not installed"
    try:
        from thrustvec_opt import __version__
        info["thrustvec_opt"] = __version__
    except ImportError:
        pass
    cc = c_compiler()
    if cc:
        ver = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()
        info["C compiler"] = f"{cc}: {ver[0] if ver else '?'}"
    else:
        info["C compiler"] = "none"
    try:
        load = os.getloadavg()
        info["load average at start"] = " ".join(f"{x:.2f}" for x in load)
    except OSError:
        pass
    return info


def c_compiler() -> str | None:
    """The same compiler the project would use (thrustvec_opt.kinematics.compiled.find_compiler)."""
    from thrustvec_opt.kinematics.compiled import find_compiler

    return find_compiler()


def c_flags() -> tuple[str, ...]:
    """The project's flags for its cached library, so that baselines compile on equal terms."""
    from thrustvec_opt.kinematics.compiled import CFLAGS

    return CFLAGS


_BUILD_DIR = Path(tempfile.gettempdir()) / f"thrustvec_bench_{os.getuid() if hasattr(os, 'getuid') else 'u'}"


def _build(files: dict[str, str], target: str, flags) -> Path:
    """Compile ``files`` (file name -> text) with ``flags`` into ``_BUILD_DIR/target_<hash>``,
    cached by content and published by rename (concurrent runs never see a partial file)."""
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler")
    key = hashlib.sha256(repr(sorted(files.items())).encode() + repr(flags).encode() + cc.encode()).hexdigest()[:16]
    stem, dot, ext = target.partition(".")
    out = _BUILD_DIR / f"{stem}_{key}{dot}{ext}"
    if not out.exists():
        _BUILD_DIR.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=_BUILD_DIR))
        try:
            for fname, text in files.items():
                (tmp / fname).write_text(text)
            cfiles = [str(tmp / f) for f in files if f.endswith(".c")]
            subprocess.run([cc, *flags, "-I", str(tmp), "-o", str(tmp / out.name), *cfiles, "-lm"],
                           check=True, capture_output=True, text=True)
            os.replace(tmp / out.name, out)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return out


def build_shared(source: str, name: str, extra_sources: dict[str, str] | None = None) -> ctypes.CDLL:
    """Compile C ``source`` (plus ``extra_sources``: file name -> text) into a shared library."""
    return ctypes.CDLL(str(_build({f"{name}.c": source, **(extra_sources or {})}, f"{name}.so", tuple(c_flags()))))


def build_program(files: dict[str, str], name: str, flags: tuple[str, ...] = ("-std=c99", "-O2")) -> Path:
    """Compile a stand-alone C program from ``files`` (file name -> text); returns the executable."""
    return _build(files, name, tuple(flags))


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    atomic_write_text(path, text)

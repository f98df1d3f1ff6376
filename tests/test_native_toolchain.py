"""The one loader of every compiled library (issue 23, item 3): one cache key that changes with
everything a binary depends on, a damaged cached library rebuilt once, and a failure that is
one warning and the Python fallback -- never a silent one.

The end-to-end tests drive the three libraries (batch kinematics, planner kernels, dynamics) in
child processes with a wrapper compiler whose ``--version`` and behaviour the test controls.
"""
from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import textwrap

import casadi
import pytest

from thrustvec_opt.native import toolchain

CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
needs_cc = pytest.mark.skipif(CC is None, reason="needs a C compiler")
SOURCES = {"a.c": "int f(void) { return 1; }\n"}

#: Opens the three libraries in a child process and prints which compiled paths are in use (the
#: dynamics library is seen in the cache: its forces are the same numbers either way).
_OPEN_ALL = textwrap.dedent("""
    import warnings
    warnings.simplefilter("always")
    from thrustvec_opt import Geometry, dynamics, native
    from thrustvec_opt.kinematics.compiled import CompiledKinematics
    g = Geometry.table1()
    ck = CompiledKinematics(g)
    f = dynamics.actuator_forces_chart(g, dynamics.Payload(), dynamics.PropellerLoad(), [[0.1, 0.2]] * 3)
    print(ck.backend, native.native_available(), f.shape)
""")


def _child(tmp_path, compiler, **env):
    full = {**os.environ, "THRUSTVEC_CACHE_DIR": str(tmp_path / "cache"), "THRUSTVEC_CC": str(compiler), **env}
    proc = subprocess.run([sys.executable, "-c", _OPEN_ALL], capture_output=True, text=True, env=full, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout.split(), [ln for ln in proc.stderr.splitlines() if "Warning" in ln]


def _libraries(tmp_path) -> dict[str, list[str]]:
    found: dict[str, list[str]] = {}
    for p in sorted((tmp_path / "cache" / "compiled").glob("*.so")):
        found.setdefault(p.name.rsplit("_", 1)[0], []).append(p.name)
    return found


def _wrapper(tmp_path, version: str):
    """A compiler that reports ``version`` and compiles with the real one unless WRAP_FAIL is set."""
    path = tmp_path / f"cc-{version.replace(' ', '_')}"
    path.write_text(f'#!/bin/sh\nif [ "$1" = "--version" ]; then echo "{version}"; exit 0; fi\n'
                    f'if [ -n "$WRAP_FAIL" ]; then echo "refusing to compile" >&2; exit 1; fi\nexec {CC} "$@"\n')
    path.chmod(0o755)
    return path


def test_the_key_changes_with_everything_the_binary_depends_on(monkeypatch):
    monkeypatch.setattr(toolchain, "compiler_version", lambda c: "cc 1.0")
    base = toolchain.library_key(SOURCES, "/usr/bin/cc", ("geometry",))
    assert toolchain.library_key(SOURCES, "/usr/bin/cc", ("geometry",)) == base   # deterministic
    changed = {
        "sources": lambda: toolchain.library_key({"a.c": "int f(void) { return 2; }\n"}, "/usr/bin/cc", ("geometry",)),
        "caller's parts": lambda: toolchain.library_key(SOURCES, "/usr/bin/cc", ("other geometry",)),
        "compiler path": lambda: toolchain.library_key(SOURCES, "/usr/bin/gcc", ("geometry",)),
    }
    for what, key in changed.items():
        assert key() != base, what
    variants = [
        ("compiler version", toolchain, "compiler_version", lambda c: "cc 2.0"),
        ("flags", toolchain, "CFLAGS", (*toolchain.CFLAGS, "-ffast-math")),
        ("package version", toolchain, "__version__", "99.0"),
        ("CasADi version", casadi, "__version__", "9.9.9"),
        ("machine", platform, "machine", lambda: "riscv128"),
        ("platform", sys, "platform", "plan9"),
    ]
    for what, owner, name, value in variants:
        with monkeypatch.context() as m:
            m.setattr(owner, name, value)
            assert toolchain.library_key(SOURCES, "/usr/bin/cc", ("geometry",)) != base, what


@needs_cc
def test_a_new_compiler_version_rebuilds_every_library(tmp_path):
    v1, v2 = _wrapper(tmp_path, "wrapcc 1.0"), _wrapper(tmp_path, "wrapcc 2.0")
    out, warned = _child(tmp_path, v1)
    assert out[:2] == ["c", "True"] and not warned
    first = _libraries(tmp_path)
    assert set(first) == {"thrustvec_batch", "thrustvec_native", "thrustvec_dyn"}
    assert all(len(v) == 1 for v in first.values())
    _child(tmp_path, v1)
    assert _libraries(tmp_path) == first   # same compiler: reused
    out, warned = _child(tmp_path, v2)
    assert out[:2] == ["c", "True"] and not warned
    second = _libraries(tmp_path)
    assert all(len(second[k]) == 2 for k in first), second   # each library once more, for the new version


@needs_cc
def test_a_damaged_library_is_rebuilt_once_and_a_failed_rebuild_is_one_warning(tmp_path):
    cc = _wrapper(tmp_path, "wrapcc 1.0")
    _child(tmp_path, cc)
    libs = sorted((tmp_path / "cache" / "compiled").glob("*.so"))
    sizes = {p: p.stat().st_size for p in libs}
    for p in libs:
        p.write_bytes(b"not a shared library")
    out, warned = _child(tmp_path, cc)
    assert out[:2] == ["c", "True"] and not warned
    assert {p: p.stat().st_size for p in libs} == sizes   # all three rebuilt in place
    for p in libs:
        p.write_bytes(b"not a shared library")
    out, warned = _child(tmp_path, cc, WRAP_FAIL="1")
    # every compiled path falls back, and the process says so once (not silently, not thrice)
    assert out[:2] == ["casadi", "False"]
    assert len(warned) == 1 and "could not build" in warned[0], warned
    assert all(p.read_bytes() == b"not a shared library" for p in libs)   # nothing loaded or replaced


def test_no_compiler_is_one_warning_for_all_libraries(tmp_path):
    out, warned = _child(tmp_path, "none")
    assert out[:2] == ["casadi", "False"]
    assert len(warned) == 1 and "no C compiler" in warned[0], warned
    assert not (tmp_path / "cache").exists()

"""Batch inverse kinematics through CasADi's own loader against the package's ctypes loop (issue 25).

Issue 25 asks whether CasADi's ``external`` (loading the generated kernel from the compiled
library), ``Function.map`` (the loop over N points) and ``FunctionBuffer`` (calling it on numpy
memory without copies) could replace the hand-written ctypes loop of
:mod:`thrustvec_opt.native.batch` for the batch IK. Both run the same CasADi-generated C of one
geometry from the same shared library, so the strokes must be bit-identical; the question is the
cost per point. This script measures both in one process, interleaved (best of ``--repeat`` runs
of each), and prints the ratios:

* ``ctypes loop``: ``tvc_batch_ik_euler`` -- the loop in C with the input, closure and stroke-range
  checks inside it, stopping at the first failure (what ``CompiledKinematics.inverse`` calls);
* ``external + map``: ``external("tvc_cg_ik_euler").map(N)`` through a ``FunctionBuffer``; it
  returns the strokes and the margins, so the same checks then run in numpy (timed with it);
* ``external + map, no checks``: the CasADi call alone (a lower bound);
* ``CompiledKinematics.inverse``: the package's array API around the ctypes loop (its input
  checks and broadcasting in numpy), for scale.

Run: ``python benchmarks/casadi_external.py [--n 1000000] [--repeat 7]``. Needs a C compiler.
"""
from __future__ import annotations

import argparse
import ctypes
import math
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from thrustvec_opt import Geometry
from thrustvec_opt.kinematics.compiled import CompiledKinematics
from thrustvec_opt.native.toolchain import build_library, find_compiler


def attitudes(n: int, seed: int = 0):
    """Uniform attitudes inside the paper's workspace (beta <= 36.6 deg) [rad]."""
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 2 * np.pi, n), np.radians(36.6) * np.sqrt(rng.uniform(0.0, 1.0, n))


def external_library(ck: CompiledKinematics, folder: Path) -> Path:
    """The mechanism's ``ik_euler`` generated with CasADi's default options and compiled as the
    package compiles its libraries (same compiler and flags)."""
    fn = ck.mechanism.functions.ik_euler
    args = fn.sx_in()
    # the name and the common-subexpression merge of the package's kernel (codegen._renamed)
    kernel = ca.Function("tvc_cg_ik_euler", args, fn.call(args), fn.name_in(), fn.name_out(), {"cse": True})
    cg = ca.CodeGenerator("ext_ik.c", {"casadi_real": "double"})
    cg.add(kernel)
    cg.generate(str(folder) + "/")
    target = folder / "ext_ik.so"
    build_library({"ext_ik.c": (folder / "ext_ik.c").read_text()}, find_compiler(), target)
    return target


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="attitudes per call")
    parser.add_argument("--repeat", type=int, default=7, help="timed runs of each (best counts)")
    args = parser.parse_args(argv)
    n = args.n
    g = Geometry.paper()
    ck = CompiledKinematics(g)
    if ck.backend != "c":
        print("needs a C compiler: both paths load the compiled library", file=sys.stderr)
        return 1
    lib = ck.mechanism.compiled().lib
    a, b = attitudes(n)
    with tempfile.TemporaryDirectory(prefix="thrustvec_ext_") as tmp:
        return measure(ck, lib, a, b, Path(tmp), args.repeat)


def measure(ck: CompiledKinematics, lib, a: np.ndarray, b: np.ndarray, tmp: Path, repeat: int) -> int:
    """Time both paths on the attitudes (a, b) [rad] and print the ratios; 0 when the strokes agree."""
    n, g = a.size, ck.geometry

    # ctypes: the package's loop
    d_ct = np.empty((n, 2))
    mbad, kind = np.empty(3), ctypes.c_int(0)

    def ctypes_loop():
        return lib.tvc_batch_ik_euler(a.ctypes.data, b.ctypes.data, n, d_ct.ctypes.data, mbad.ctypes.data,
                                      ctypes.byref(kind), 1)

    # CasADi: the same closed form, loaded and looped by CasADi. The package's generated C uses a
    # 32-bit casadi_int (the firmware code), which CasADi's loader cannot read (it expects its own
    # 64-bit one): ``external`` needs a second generated copy with CasADi's defaults.
    ext = ca.external("tvc_cg_ik_euler", str(external_library(ck, tmp)))
    mapped = ext.map(n)
    buf, evaluate = mapped.buffer()
    d_ex = np.empty((n, 2))   # 2 x n column-major = n x 2 row-major
    m_ex = np.empty((n, 3))
    for i, arr in enumerate((a, b)):
        buf.set_arg(i, memoryview(arr))
    buf.set_res(0, memoryview(d_ex))
    buf.set_res(1, memoryview(m_ex))
    lo, hi = g.stroke_min, g.stroke_max

    def external_map():
        evaluate()
        # the checks of the ctypes loop, in numpy: valid input, every bar closes, strokes in range
        return (np.all(np.isfinite(a)) and np.all(np.abs(b) < math.pi / 2) and np.all(m_ex >= 0.0)
                and np.all((d_ex >= lo) & (d_ex <= hi)))

    assert ctypes_loop() == -1 and external_map()
    identical = np.array_equal(d_ct, d_ex)
    out = np.empty((n, 2))

    def api():
        return ck.inverse(a, b, out=out)

    assert np.array_equal(api(), d_ct)
    runs = (("ctypes loop", ctypes_loop), ("external + map", external_map), ("external + map, no checks", evaluate),
            ("CompiledKinematics.inverse", api))
    times = {name: [] for name, _ in runs}
    for _ in range(repeat):
        for name, fn in runs:
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    best = {k: min(v) / n * 1e9 for k, v in times.items()}
    print(f"batch IK of {n} attitudes (paper geometry), best of {repeat}, CasADi {ca.__version__}")
    print(f"strokes bit-identical: {identical}")
    for name, ns in best.items():
        print(f"  {name:28s} {ns:7.1f} ns/point   ratio to ctypes {ns / best['ctypes loop']:.3f}")
    return 0 if identical else 2


if __name__ == "__main__":
    sys.exit(main())

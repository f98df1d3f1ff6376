"""The compiled batch library of the inverse dynamics (:mod:`thrustvec_opt.dynamics.kernels`): its
loops are the packaged C file, its work sizes cover every kernel, and it gives the CasADi VM's
numbers (the fallback without a compiler)."""

from __future__ import annotations

import importlib.resources
import re

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics.kernels import batch_library, batch_sources, run_batch
from thrustvec_opt.dynamics.loads import Payload, PropellerLoad, vehicle_gravity
from thrustvec_opt.dynamics.model import dynamics_functions, parameter_vector
from thrustvec_opt.native.toolchain import find_compiler

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")
KINDS = ("chart", "strokes", "chart_w", "strokes_w")


def test_the_loops_are_the_packaged_c_file_with_the_kernels_work_sizes():
    g = Geometry.table1()
    sources = batch_sources(g)
    packaged = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvd_batch.c").read_text()
    assert sources["tvd_batch.c"] == packaged
    assert sorted(re.findall(r"^BATCH\((\w+)\)$", packaged, flags=re.M)) == sorted(dynamics_functions(g))
    sizes = dict(re.findall(r"^#define (SZ_\w+) (\d+)$", sources["tvd_batch_sizes.h"], flags=re.M))
    for macro in ("SZ_ARG", "SZ_RES", "SZ_IW", "SZ_W"):
        need = max(getattr(fn, macro.lower())() for fn in dynamics_functions(g).values())
        assert int(sizes[macro]) == max(need, 1), macro


def _motion(n=12, seed=4):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.3, 0.3, size=(n, 2)), rng.normal(size=(n, 2)), rng.normal(size=(n, 2)) * 10


@needs_cc
@pytest.mark.parametrize("kind", KINDS)
def test_the_compiled_loops_give_the_vm_numbers(kind):
    g = Geometry.paper()
    assert batch_library(g) is not None
    assert batch_library(g) is batch_library(g)  # loaded once per process
    u, a, b = _motion()
    p = parameter_vector(Payload(), PropellerLoad(thrust=20.0, torque=0.2, spin_rate=500.0, rotor_inertia=3e-5,
                                                  added_mass=0.1, added_inertia=1e-5), vehicle_gravity(0.2, 0.1))
    f, w, Jt = run_batch(kind, g, u, a, b, p)
    vm = dynamics_functions(g)[kind](u.T, a.T, b.T, p)
    # the same expressions; only a compiler's contraction of multiply-adds may round differently
    np.testing.assert_allclose(f, np.asarray(vm[0]).T, rtol=1e-12, atol=1e-12 * np.abs(f).max())
    np.testing.assert_allclose(w, np.asarray(vm[1]).T, rtol=1e-12, atol=1e-12 * max(np.abs(w).max(), 1.0))
    assert kind.endswith("_w") or not np.any(w)  # the force-only kernels leave the wrench zero
    np.testing.assert_allclose(Jt.transpose(0, 2, 1), Mechanism(g).jacobian_chart(u), rtol=1e-12, atol=1e-15)

"""native.margins: the compiled workspace margins (the ConstraintSet's expressions with every number
an input) and the first pass of the scan in C, against the CasADi VM of the ConstraintSet, the
mechanism's own inverse kinematics and the scan's numpy twin: inside, at the edge of and outside
the workspace and the hemisphere."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis.constraints import ConstraintSet, DeviceLimits, constraint_names, margins_function
from thrustvec_opt.analysis.device_limits import DEFAULT_BODIES, Capsule
from thrustvec_opt.native.toolchain import find_compiler
from thrustvec_opt.planning import ConingPath, WorkspaceModel

r = math.radians
needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def _points(seed=0, n=3000):
    """Chart points across the hemisphere and beyond: feasible, infeasible, unreachable, outside, NaN."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1.05, 1.05, (n, 2))
    u[: n // 3] *= 0.45  # most of the workspace lies within |u| < 0.5
    u[-3:] = [[np.nan, 0.1], [0.0, 0.0], [1.0, 0.0]]
    return u


def _vm(ws, u):
    return ws.evaluate(u, native=False)



@needs_compiler
@pytest.mark.parametrize("geometry", [Geometry.paper(), Geometry.table1()], ids=["paper", "table1"])
@pytest.mark.parametrize("limits", [None, DeviceLimits(disabled=()),
                                    DeviceLimits(bodies=(*DEFAULT_BODIES[:1], Capsule("rod", (0.0, 0.0, 0.0),
                                                                                      (0.0, 0.004, 0.03), 0.004)),
                                                 cone_limit=0.9, bar_radius=0.003, clearance=0.001,
                                                 singularity_margin=0.1, assembly_margin=0.0005),
                                    DeviceLimits(joint_axes=((0, 0, 1), (0.1, 0, 1), (0, 0.1, 1)), cone_limit=1.2)],
                         ids=["default", "every constraint", "other bodies", "joint axes"])
def test_compiled_margins_are_the_vm_margins(geometry, limits):
    mech = Mechanism(geometry)
    ws = WorkspaceModel(mech, None if limits is None else ConstraintSet(geometry, limits))
    u = _points()
    fast, slow = ws.evaluate(u, native=True), _vm(ws, u)
    assert fast.shape == slow.shape == (u.shape[0], len(ws.names))
    # the same points are undefined (-inf) in both, and the same points infeasible
    np.testing.assert_array_equal(np.isfinite(fast), np.isfinite(slow))
    np.testing.assert_array_equal(fast >= 0.0, slow >= 0.0)
    fin = np.isfinite(slow)
    np.testing.assert_allclose(fast[fin], slow[fin], rtol=1e-11, atol=1e-14)
    # and a point of every kind is in the sample
    assert np.any(np.all(slow >= 0, axis=1)) and np.any(np.any(slow < 0, axis=1) & np.all(np.isfinite(slow), axis=1))
    assert np.any(~np.isfinite(slow[:, 3]))  # strokes undefined where a bar cannot close


@needs_compiler
def test_the_kernel_is_the_constraint_sets_expressions_and_the_mechanisms_kinematics():
    geometry = Geometry.paper()
    limits = DeviceLimits(disabled=())
    cs = ConstraintSet(geometry, limits)
    f = margins_function(len(limits.bodies))
    u = _points(1, 400)[:-3]
    u = u[np.sum(u * u, axis=1) < 1.0]
    m, d, g = (np.asarray(x).T for x in f(u.T, np.repeat(cs.margin_parameters()[:, None], u.shape[0], axis=1)))
    ref = np.asarray(cs.function_chart(u.T)).T
    assert constraint_names(limits, include_disabled=True) == cs.names
    ok = np.isfinite(ref)
    np.testing.assert_array_equal(np.isfinite(g), ok)
    np.testing.assert_allclose(g[ok], ref[ok], rtol=1e-11, atol=1e-14)
    dref, mref = (np.asarray(x).T for x in Mechanism(geometry).functions.ik_chart(u.T))
    np.testing.assert_allclose(m, mref, rtol=1e-12, atol=1e-16)
    closes = np.all(mref >= 0, axis=1)
    np.testing.assert_allclose(d[closes], dref[closes], atol=1e-14)


def test_the_vm_keeps_what_the_kernel_does_not_cover():
    geometry = Geometry.paper()

    class Shifted(ConstraintSet):
        def evaluate_chart(self, u):
            return super().evaluate_chart(u) - 1.0

    mech = Mechanism(geometry)
    # a subclass may evaluate differently from its expressions; a set of another geometry
    for cons in (Shifted(geometry), ConstraintSet(Geometry.table1())):
        ws = WorkspaceModel(mech, cons)
        assert ws._compiled() is None
        u = _points(2, 50)
        np.testing.assert_array_equal(ws.evaluate(u), _vm(ws, u))
    if find_compiler() is not None:
        assert WorkspaceModel(mech, False)._compiled() is not None
        u = _points(3, 500)
        ws = WorkspaceModel(mech, False)
        fast, slow = ws.evaluate(u), _vm(ws, u)
        np.testing.assert_array_equal(np.isfinite(fast), np.isfinite(slow))
        np.testing.assert_allclose(fast[np.isfinite(slow)], slow[np.isfinite(slow)], rtol=1e-12, atol=1e-16)



def _numpy_pass(G):
    """The first pass's decisions by numpy (the VM path of WorkspaceModel.scan_points)."""
    G = np.where(np.isnan(G), -np.inf, G)
    cmin = G.min(axis=0)
    if G.shape[0] > 1 and np.all(np.isfinite(G)):
        change = np.abs(np.diff(G, axis=0)).max(axis=0)
        close = np.any(np.minimum(G[:-1], G[1:]) < 2.0 * change[None, :], axis=1)
    else:
        close = np.ones(max(G.shape[0] - 1, 0), dtype=bool)
    return float(cmin.min()), int(np.argmin(cmin)), int(np.argmin(G.min(axis=1))), close


@needs_compiler
@pytest.mark.parametrize("beta", [5.0, 25.0, 40.5, 41.0, 60.0], ids=lambda b: f"cone {b} deg")
def test_the_compiled_first_pass_decides_as_numpy(beta):
    ws = WorkspaceModel(Mechanism(Geometry.paper()))
    kernel, q, sel = ws._compiled()
    path = ConingPath(r(beta))
    for n in (1, 2, 401):
        u = path.jets(np.linspace(0.0, path.length, n))[0]
        G, best, col, row, close = kernel.scan(u, q, sel)
        np.testing.assert_array_equal(G, np.where(np.isnan(ws.evaluate(u)), -np.inf, ws.evaluate(u)))
        ref = _numpy_pass(G)
        assert (best, col, row) == ref[:3]
        np.testing.assert_array_equal(close, ref[3])
    # and the whole scan agrees with the VM's (margins equal to rounding, so the same decisions here)
    s = np.linspace(0.0, path.length, 4001)
    u = path.jets(s)[0]
    fast, fast_idx = ws.scan(u, s, with_stretches=True)
    vm = WorkspaceModel(Mechanism(Geometry.paper()))
    vm._kernel = False  # the CasADi VM and numpy
    slow, slow_idx = vm.scan(u, s, with_stretches=True)
    assert fast[1:] == slow[1:] and fast[0] == pytest.approx(slow[0], rel=1e-12, abs=1e-15)
    np.testing.assert_array_equal(fast_idx, slow_idx)

"""planning.plan.va_plan: the v/a plan against its check recomputed from the path's symbolic CasADi
composition, the same plan without a compiler, and its check points kept per path object."""
from __future__ import annotations

import gc
import math
import weakref

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.native import va as va_native
from thrustvec_opt.planning import ActuatorLimits, ConingPath, GreatCirclePath, Planner, WaypointPath
from thrustvec_opt.planning import plan as plan_module
from thrustvec_opt.planning.acceptance import LIMIT_TOLERANCE
from thrustvec_opt.planning.plan import va_plan
from thrustvec_opt.planning.start import StartState
from thrustvec_opt.planning.topp import solve_topp

r = math.radians
LIMITS = ActuatorLimits((0.05, 0.04), (0.2, 0.25), 2.0)


@pytest.mark.parametrize("path", [ConingPath(r(25)), GreatCirclePath((r(40), r(30)), (r(220), r(30))),
                                  WaypointPath([(0.0, r(10)), (r(90), r(30)), (r(200), r(20)), (r(300), r(32))])],
                         ids=["cone", "slew through home", "spline"])
def test_the_va_plan_holds_its_limits_at_its_check_points_by_the_symbolic_derivatives(path):
    mech = Mechanism(Geometry.paper())
    planner = Planner(mech, LIMITS)
    plan = planner.parameterise(path, jerk=False)
    prof = plan.profile
    sub = 8
    n = prof.s.size - 1
    seg = np.repeat(np.arange(n), sub + 1)
    s = prof.s[seg] + np.tile(np.arange(sub + 1) / sub, n) * np.diff(prof.s)[seg]
    # the independent derivatives: the CasADi composition of the path and the inverse kinematics
    out = path.bind(mech).function(s[None, :])
    dd, ddd = np.asarray(out[4]).T, np.asarray(out[5]).T
    b = np.maximum(prof.b[seg] + 2.0 * prof.a[seg] * (s - prof.s[seg]), 0.0)
    rv = np.max(np.abs(dd) * np.sqrt(b)[:, None] / np.asarray(LIMITS.v_max))
    ra = np.max(np.abs(dd * prof.a[seg][:, None] + ddd * b[:, None]) / np.asarray(LIMITS.a_max))
    assert rv == pytest.approx(plan.ratios["v_max"], rel=1e-9)
    assert ra == pytest.approx(plan.ratios["a_max"], rel=1e-9)
    assert max(rv, ra) <= 1.0 + LIMIT_TOLERANCE
    assert plan.refinements >= 1  # the between-node check did lower limits on these paths
    # a second call (its scan and check points kept) gives the same plan
    again = planner.parameterise(path, jerk=False)
    np.testing.assert_array_equal(again.profile.b, prof.b)


def test_without_a_compiler_the_va_plan_is_the_same(monkeypatch):
    mech = Mechanism(Geometry.paper())
    path = ConingPath(r(25))
    bound = path.bind(mech)
    samples = bound.sample(np.linspace(0.0, path.length, 401))
    va = solve_topp(samples, LIMITS)
    st = StartState(0.0, 0.0)
    fast = va_plan(bound, samples, va, st, LIMITS)
    monkeypatch.setattr(va_native, "_lib", False)  # as without a compiler: the VM and numpy
    monkeypatch.setattr(plan_module, "_CHECK_JETS", type(plan_module._CHECK_JETS)())
    slow = va_plan(bound, samples, va, st, LIMITS)
    assert fast[2] == slow[2]
    np.testing.assert_allclose(fast[0].b, slow[0].b, rtol=1e-12, atol=1e-18)
    for k in ("v_max", "a_max"):
        assert fast[1][k] == pytest.approx(slow[1][k], rel=1e-12)


def test_the_kept_check_points_follow_the_grid_and_die_with_the_path():
    mech = Mechanism(Geometry.paper())
    path = ConingPath(r(25.5))
    cache = plan_module._CHECK_JETS
    for grid in (400, 200):
        Planner(mech, LIMITS, grid=grid).parameterise(path, jerk=False)
    assert len(cache[path]) == 2  # one entry per grid
    coarse = Planner(mech, LIMITS, grid=200).parameterise(path, jerk=False)
    fresh = Planner(mech, LIMITS, grid=200).parameterise(ConingPath(r(25.5)), jerk=False)
    np.testing.assert_array_equal(coarse.profile.b, fresh.profile.b)
    ref = weakref.ref(path)
    n = len(cache)
    del path, coarse
    gc.collect()
    assert ref() is None and len(cache) < n


def test_the_check_points_derivatives_are_the_symbolic_ones_also_off_the_nodes():
    # nodes whose steps do not subtract exactly (s_{k+1} > 2 s_k), so that s_k + h_k is not
    # s_{k+1} in floating point at some of them: those check points are computed, not copied
    mech = Mechanism(Geometry.paper())
    path = ConingPath(r(25))
    bound = path.bind(mech)
    rng = np.random.default_rng(7)
    xs = rng.uniform(1e-4, 1e-3, 10**5)
    ys = xs * rng.uniform(5.0, 200.0, xs.size)
    k = int(np.flatnonzero(xs + (ys - xs) != ys)[0])  # a step x -> y with x + (y - x) != y
    nodes = [0.0, xs[k], ys[k]]
    nodes = np.concatenate([nodes, np.linspace(nodes[-1], path.length, 30)[1:]])
    samples = bound.sample(nodes)
    n, sub = nodes.size - 1, 8
    seg = np.repeat(np.arange(n), sub + 1)
    s = nodes[seg] + np.tile(np.arange(sub + 1) / sub, n) * np.diff(nodes)[seg]
    last = s.reshape(n, sub + 1)[:, -1]
    assert np.any(last != nodes[1:])  # the case is there
    dd, ddd = plan_module._check_jets(bound, samples, s)
    out = bound.function(s[None, :])
    np.testing.assert_allclose(dd, np.asarray(out[4]).T, rtol=1e-11, atol=1e-15)
    np.testing.assert_allclose(ddd, np.asarray(out[5]).T, rtol=1e-11, atol=1e-15)

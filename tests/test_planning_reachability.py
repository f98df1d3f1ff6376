"""The v/a stage (reachability analysis, O(N)) against its oracle, the convex NLP on the same grid.

Expected values come from a second method (IPOPT on the same discretised problem), from the
Python and the compiled passes agreeing, and from physics (a stricter scheme is never faster).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from oracles.topp_nlp import solve_topp_nlp

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import (
    ActuatorLimits,
    ConingPath,
    GreatCirclePath,
    PlanningError,
    WaypointPath,
    solve_reachability,
    solve_topp,
)
from thrustvec_opt.planning.reachability import solve_force_limited

r = math.radians
LIM = ActuatorLimits((0.05, 0.04), (0.2, 0.25), 2.0)
PATHS = [GreatCirclePath((r(40), r(30)), (r(220), r(30)), name="great circle through home"),
         ConingPath(r(25), name="coning 25 deg"),
         WaypointPath([(0.0, r(10)), (r(90), r(30)), (r(200), r(20)), (r(300), r(32))], name="spline")]


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


@pytest.mark.parametrize("scheme", ["collocation", "interpolation"])
@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.name)
def test_reachability_equals_the_nlp_oracle_on_the_same_grid(mech, path, scheme):
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 401))
    ours = solve_topp(S, LIM, scheme=scheme)
    oracle = solve_topp_nlp(S, LIM, scheme=scheme)
    assert ours.duration == pytest.approx(oracle.duration, rel=1e-6)
    # the greedy profile is the pointwise largest feasible one: never below the oracle's nodes
    assert np.all(ours.b >= oracle.b - 1e-7 * ours.b.max())


def test_compiled_and_python_passes_agree(mech):
    path = PATHS[2]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 301))
    a = solve_reachability(S.s, S.dd, S.ddd, LIM, native_kernel=None)
    b = solve_reachability(S.s, S.dd, S.ddd, LIM, native_kernel=False)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-15)


def test_interpolation_is_never_faster_than_collocation(mech):
    for path in PATHS:
        S = path.bind(mech).sample(np.linspace(0.0, path.length, 201))
        assert solve_topp(S, LIM, scheme="interpolation").duration >= solve_topp(S, LIM).duration * (1 - 1e-12)


def test_profile_respects_the_limits_at_the_nodes(mech):
    path = PATHS[1]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 401))
    res = solve_topp(S, LIM)
    v = np.abs(S.dd) * np.sqrt(res.b)[:, None]
    acc = np.abs(S.dd[:-1] * res.a[:, None] + S.ddd[:-1] * res.b[:-1, None])
    assert np.all(v <= np.asarray(LIM.v_max) * (1 + 1e-9))
    assert np.all(acc <= np.asarray(LIM.a_max) * (1 + 1e-9))
    # the node times by kinematics, not by the formula that built them: from node k at s_dot_k
    # with the constant s_ddot = a_k for tau_k = t_k+1 - t_k, the motion arrives at s_k+1 with
    # s_dot_k+1 (the first comparison fails for any other tau_k, e.g. h / s_dot_mean / 2)
    tau = np.diff(res.t)
    sd = np.sqrt(res.b)
    np.testing.assert_allclose(S.s[:-1] + sd[:-1] * tau + res.a * tau**2 / 2, S.s[1:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(sd[:-1] + res.a * tau, sd[1:], rtol=0, atol=1e-9 * sd.max())


def test_a_start_speed_over_the_limit_is_named(mech):
    path = PATHS[0]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 101))
    with pytest.raises(PlanningError, match=r"v_max\[d") as exc:
        solve_topp(S, LIM, b_start=100.0, describe=path.describe)
    assert exc.value.s == 0.0


def test_unknown_scheme_is_refused(mech):
    S = PATHS[0].bind(mech).sample(np.linspace(0.0, PATHS[0].length, 11))
    with pytest.raises(PlanningError, match="scheme"):
        solve_topp(S, LIM, scheme="trapezoid")


def _tightest_acceleration_node(S, res):
    """The node whose acceleration row is closest to a_max (active) and its axis."""
    acc = np.abs(S.dd[:-1] * res.a[:, None] + S.ddd[:-1] * res.b[:-1, None]) / np.asarray(LIM.a_max)
    k, ax = np.unravel_index(int(np.argmax(acc[5:-5])), acc[5:-5].shape)
    return int(k) + 5, int(ax), float(acc[k + 5, ax])


@pytest.mark.parametrize("per_axis", [False, True])
def test_a_scale_tightens_the_limit_at_its_own_node(mech, per_axis):
    # the planner lowers a_max node by node (refinement): a_scale[k] applies to node k's rows
    path = PATHS[1]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 201))
    free = solve_topp(S, LIM)
    k, ax, ratio = _tightest_acceleration_node(S, free)
    assert ratio == pytest.approx(1.0, abs=1e-9)       # active there
    scale = np.ones((S.s.size, 2)) if per_axis else np.ones(S.s.size)
    scale[k] = 0.5
    res = solve_topp(S, LIM, a_scale=scale)
    acc = np.abs(S.dd[:-1] * res.a[:, None] + S.ddd[:-1] * res.b[:-1, None]) / np.asarray(LIM.a_max)
    lim = np.ones_like(acc)
    lim[k] = 0.5
    assert np.all(acc <= lim * (1 + 1e-9))
    assert acc[k, ax] == pytest.approx(0.5, abs=1e-6)   # and binds at its node
    assert res.duration > free.duration


def test_v_scale_tightens_the_limit_at_its_own_node(mech):
    path = PATHS[1]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 201))
    free = solve_topp(S, LIM)
    v = np.abs(S.dd) * np.sqrt(free.b)[:, None] / np.asarray(LIM.v_max)
    k = 100
    assert v[k].max() == pytest.approx(1.0, abs=1e-9)   # cruising at v_max mid-path
    scale = np.ones(S.s.size)
    scale[k] = 0.5
    res = solve_topp(S, LIM, v_scale=scale)
    v = np.abs(S.dd) * np.sqrt(res.b)[:, None] / np.asarray(LIM.v_max)
    assert v[k].max() == pytest.approx(0.5, rel=1e-9) and np.all(v.max(axis=1) <= 1 + 1e-9)


def test_an_end_speed_over_the_limit_is_refused_not_clipped(mech):
    path = PATHS[0]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 101))
    free = solve_topp(S, LIM, b_end=0.0)
    vb_end = float(np.min(np.asarray(LIM.v_max) ** 2 / S.dd[-1] ** 2))
    with pytest.raises(PlanningError, match=r"the end speed along the path gives \|v\[d[23]\]\|") as exc:
        solve_topp(S, LIM, b_end=vb_end * 1.01, describe=path.describe)
    assert exc.value.s == pytest.approx(path.length) and exc.value.constraint.startswith("v_max[d")
    # at the bound itself it is a plan that ends at that speed
    res = solve_topp(S, LIM, b_end=vb_end)
    assert res.b[-1] == pytest.approx(vb_end, rel=1e-9) and res.duration < free.duration


def _forces(S, D):
    """Force coefficients with no motion terms: f = D at every node [N]."""
    zero = np.zeros_like(S.dd)
    return zero, zero, zero, np.asarray(D, float)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_load_over_f_max_at_vanishing_speed_is_refused_naming_the_point(mech, sign):
    path = PATHS[0]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 101))
    lim = ActuatorLimits((0.05, 0.04), (0.2, 0.25), 2.0, f_max=(3.0, 2.0))
    kin = solve_topp(S, lim)
    D = np.full_like(S.dd, sign * 1.5)
    # a constant load below f_max bounds nothing: the kinematic optimum
    x, _ = solve_force_limited(S.s, S.dd, S.ddd, lim, _forces(S, D), kin.b)
    np.testing.assert_allclose(x, kin.b, rtol=1e-9, atol=1e-12 * kin.b.max())
    D[37, 1] = sign * 2.5   # over f_max[d3] = 2 N at node 37, not over f_max[d2] = 3 N
    with pytest.raises(PlanningError, match=r"even at vanishing speed actuator d3 needs \|f\| = 2\.5 N > "
                                            r"f_max\[d3\] = 2 N at") as exc:
        solve_force_limited(S.s, S.dd, S.ddd, lim, _forces(S, D), kin.b, describe=path.describe)
    assert exc.value.constraint == "f_max[d3]" and exc.value.s == pytest.approx(S.s[37])


def test_a_start_speed_just_over_the_limit_is_refused(mech):
    path = PATHS[0]
    S = path.bind(mech).sample(np.linspace(0.0, path.length, 101))
    vb0 = float(np.min(np.asarray(LIM.v_max) ** 2 / S.dd[0] ** 2))
    with pytest.raises(PlanningError, match=r"the start speed along the path gives"):
        solve_topp(S, LIM, b_start=vb0 * 1.01)
    assert solve_topp(S, LIM, b_start=vb0).b[0] == pytest.approx(vb0, rel=1e-12)


def test_a_start_speed_that_cannot_be_braked_in_time_is_refused(mech):
    # at v_max on a path 0.2 % of the great circle long: the strokes move ~1 mm, but braking
    # from 50 mm/s at 200 mm/s^2 takes v^2 / 2a = 6 mm
    path = PATHS[0]
    S = path.bind(mech).sample(np.linspace(0.0, 0.002 * path.length, 21))
    assert np.abs(S.d[-1] - S.d[0]).max() < 2e-3
    vb0 = float(np.min(np.asarray(LIM.v_max) ** 2 / S.dd[0] ** 2))
    with pytest.raises(PlanningError, match="cannot be braked to the end within a_max") as exc:
        solve_topp(S, LIM, b_start=vb0)
    assert exc.value.constraint == "a_max" and exc.value.s == 0.0

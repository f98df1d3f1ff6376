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
from thrustvec_opt.planning.topp import node_times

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
    assert res.t[-1] == pytest.approx(node_times(S.s, res.b)[-1])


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

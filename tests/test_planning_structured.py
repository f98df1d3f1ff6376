"""planning.structured: the jerk stage's structured interior point (compiled C iteration).

Independent checks: the same algorithm written in numpy with LAPACK's banded LU (the module's
reference path) must take the same iterations to the same point; IPOPT on the same NLP must find
the same minimum time; a solve the C iteration cannot finish falls back to IPOPT and says so.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import native
from thrustvec_opt.planning import ActuatorLimits, ConingPath, GreatCirclePath, Planner, WaypointPath, structured
from thrustvec_opt.planning import jerk as jerk_mod

r = math.radians
LIM = ActuatorLimits.from_mm(50, 200, 2000)

pytestmark = pytest.mark.skipif(not native.native_available(), reason="needs a C compiler")


@pytest.fixture(scope="module")
def planner(table1_mech):
    return Planner(table1_mech, LIM)


@pytest.fixture(scope="module")
def recorded(planner):
    """The structured solves of one plan: (n, q, x0, kwargs) of every call, and the plan."""
    calls = []
    real = jerk_mod.solve_structured

    def spy(n, q, x0, **kw):
        calls.append((n, np.array(q), np.array(x0), dict(kw)))
        return real(n, q, x0, **kw)

    jerk_mod.solve_structured = spy
    try:
        plan = planner.parameterise(WaypointPath([(r(84), r(9)), (r(91), r(15)), (r(140), r(17))]))
    finally:
        jerk_mod.solve_structured = real
    return calls, plan


def test_the_plan_came_from_the_structured_solver(recorded):
    calls, plan = recorded
    assert calls, "the planner did not use the structured solver"
    assert plan.profile.status.startswith("structured")


def test_c_iteration_reproduces_the_numpy_reference(recorded):
    calls, _ = recorded
    for n, q, x0, kw in calls[:2]:  # a cold solve and a warm re-solve
        x_c, st_c, ok_c, it_c = structured.solve_structured(n, q, x0, native=True, **kw)
        x_p, st_p, ok_p, it_p = structured.solve_structured(n, q, x0, native=False, **kw)
        assert ok_c and ok_p
        # same algorithm, same arithmetic up to the order of sums: the same iterations
        assert abs(it_c - it_p) <= 1
        assert x_c[-1] == pytest.approx(x_p[-1], rel=1e-7)  # T
        np.testing.assert_allclose(x_c, x_p, atol=1e-4)
        np.testing.assert_allclose(st_c.s, st_p.s, atol=1e-4)


def test_structured_and_ipopt_find_the_same_minimum_time(planner, monkeypatch):
    path = ConingPath(r(25), alpha0=r(30), sweep=r(120))
    fast = planner.parameterise(path)
    monkeypatch.setattr(jerk_mod, "STRUCTURED", False)
    slow = planner.parameterise(path)
    assert fast.profile.status.startswith("structured") and not slow.profile.status.startswith("structured")
    # the same NLP (limits at nodes and midpoints), the same refinement: durations to the
    # solvers' tolerances and the refinement's last round
    assert fast.duration == pytest.approx(slow.duration, rel=2e-5)
    assert max(fast.ratios.values()) <= 1 + 1e-9


def test_a_solve_the_c_iteration_cannot_finish_falls_back_to_ipopt(planner, monkeypatch):
    real = structured.solve_structured

    def starved(n, q, x0, **kw):
        return real(n, q, x0, **{**kw, "max_iter": 2})

    monkeypatch.setattr(jerk_mod, "solve_structured", starved)
    path = WaypointPath([(r(84), r(9)), (r(91), r(15)), (r(140), r(17))])
    plan = planner.parameterise(path)
    assert not plan.profile.status.startswith("structured")   # IPOPT's status
    monkeypatch.setattr(jerk_mod, "solve_structured", real)
    ref = planner.parameterise(path)
    assert plan.duration == pytest.approx(ref.duration, rel=2e-5)


def test_jerk_ipm_refuses_arrays_of_the_wrong_shape():
    n = 4
    good = dict(q=np.zeros((n + 1, 16)), x=np.zeros(4 * n + 4), lam=np.zeros((n, 3)),
                y=np.zeros((n + 1, 14)), s=np.zeros((n + 1, 14)), zl=np.zeros((n + 1, 14)), zu=np.zeros((n + 1, 14)))
    bad = {**good, "lam": np.zeros((n + 1, 3))}
    with pytest.raises(ValueError, match=r"lam must be .* shape \(4, 3\)"):
        native.jerk_ipm(n, *bad.values(), mu=1e-3, tol=1e-8, max_iter=5, mu_min=1e-9, mu_factor=0.2, mu_power=1.0)
    with pytest.raises(ValueError, match="at least 2 intervals"):
        native.jerk_ipm(1, *dict(q=np.zeros((2, 16)), x=np.zeros(8), lam=np.zeros((1, 3)), y=np.zeros((2, 14)),
                                 s=np.zeros((2, 14)), zl=np.zeros((2, 14)), zu=np.zeros((2, 14))).values(),
                        mu=1e-3, tol=1e-8, max_iter=5, mu_min=1e-9, mu_factor=0.2, mu_power=1.0)
    with pytest.raises(ValueError, match="x must be"):
        native.jerk_ipm(n, *{**good, "x": np.zeros(4 * n + 4, dtype=np.float32)}.values(), mu=1e-3, tol=1e-8,
                        max_iter=5, mu_min=1e-9, mu_factor=0.2, mu_power=1.0)


def test_a_stalled_solve_ends_early_and_ipopt_takes_over(table1_mech, monkeypatch):
    # a cruise at 1 mm/s: a flat optimum on which the monotone barrier iteration drifts
    slow = Planner(table1_mech, ActuatorLimits.from_mm(1, 200, 2000))
    runs = []
    real = jerk_mod.solve_structured

    def spy(n, q, x0, **kw):
        out = real(n, q, x0, **kw)
        runs.append((out[2], out[3], kw.get("max_iter", 200)))
        return out

    monkeypatch.setattr(jerk_mod, "solve_structured", spy)
    path = GreatCirclePath((r(40), r(30)), (r(220), r(30)))   # the benchmark's slew through home
    plan = slow.parameterise(path)
    stalled = [(its, budget) for ok, its, budget in runs if not ok]
    assert stalled and all(its < budget for its, budget in stalled)   # given up before the budget
    assert not plan.profile.status.startswith("structured")           # and IPOPT solved it
    assert plan.duration >= plan.va.duration * (1 - 1e-3) and max(plan.ratios.values()) <= 1 + 1e-9



def test_the_numpy_reference_and_the_c_iteration_share_their_constants():
    import importlib.resources
    import re

    src = (importlib.resources.files("thrustvec_opt") / "csrc" / "tvn_jerk.c").read_text()
    assert int(re.search(r"#define TVJ_STALL (\d+)", src).group(1)) == structured.STALL
    assert float(re.search(r"#define TVJ_CURV (\S+)", src).group(1)) == structured.CURVATURE
    assert int(re.search(r"#define TVJ_LS_RETRIES (\d+)", src).group(1)) == structured.LS_RETRIES

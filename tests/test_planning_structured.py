"""planning.structured: the jerk stage's structured interior point (compiled C iteration).

Independent checks: the same algorithm written in numpy with LAPACK's banded LU (the oracle
``tests/oracles/structured_ipm.py``) must take the same iterations to the same point; IPOPT on the same NLP must find
the same minimum time; a solve the C iteration cannot finish falls back to IPOPT and says so.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from oracles.structured_ipm import solve_reference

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
    assert len(calls) >= 3 and any(kw.get("warm") is not None for _, _, _, kw in calls)
    for n, q, x0, kw in calls:  # cold solves, re-centred ones and the refinement's warm re-solves
        x_c, st_c, ok_c, it_c = structured.solve_structured(n, q, x0, **kw)
        x_p, st_p, ok_p, it_p = solve_reference(n, q, x0, **kw)
        assert ok_c and ok_p and st_c.status == st_p.status == 0
        # same algorithm, same arithmetic up to the order of sums: the same iterations, the same point
        assert it_c == it_p
        np.testing.assert_allclose(x_c, x_p, atol=1e-8)
        np.testing.assert_allclose(st_c.s, st_p.s, atol=1e-8)


def test_a_nan_row_is_not_convergence(recorded):
    calls, _ = recorded
    n, q, x0, kw = calls[0]
    bad = q.copy()
    bad[1, 3] = np.nan   # one node's first stroke derivative
    for solve in (structured.solve_structured, solve_reference):
        with np.errstate(invalid="ignore"):   # the numpy path computes with the NaN before it stops
            _, state, ok, _ = solve(n, bad, x0, **kw)
        assert not ok and state.status == 7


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
    n2 = 2
    rows = {k: np.zeros((n2 + 1, 14)) for k in ("y", "s", "zl", "zu")}
    small = dict(q=np.zeros((n2 + 1, 16)), x=np.zeros(4 * n2 + 4), lam=np.zeros((n2, 3)), **rows)
    with pytest.raises(ValueError, match="at least 3 intervals"):   # singular band at n = 2
        native.jerk_ipm(n2, *small.values(), mu=1e-3, tol=1e-8, max_iter=5, mu_min=1e-9, mu_factor=0.2, mu_power=1.0)
    # a barrier that cannot fall would loop inside C, where Ctrl-C cannot stop it
    with pytest.raises(ValueError, match="mu_factor=1.0"):
        native.jerk_ipm(n, *good.values(), mu=1e-3, tol=1e-8, max_iter=5, mu_min=1e-9, mu_factor=1.0, mu_power=1.0)
    with pytest.raises(ValueError, match="mu_min"):
        native.jerk_ipm(n, *good.values(), mu=1e-3, tol=1e-8, max_iter=5, mu_min=float("nan"), mu_factor=0.2,
                        mu_power=1.0)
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
        runs.append((out[2], out[3], kw.get("max_iter", 200), out[1].status, out[0]))
        return out

    ipopt_starts = []
    real_call = jerk_mod.call_solver

    def ipopt_spy(solver, **kw):
        ipopt_starts.append(np.array(kw["x0"]))
        return real_call(solver, **kw)

    monkeypatch.setattr(jerk_mod, "solve_structured", spy)
    monkeypatch.setattr(jerk_mod, "call_solver", ipopt_spy)
    path = GreatCirclePath((r(40), r(30)), (r(220), r(30)))   # the benchmark's slew through home
    plan = slow.parameterise(path)
    stalled = [(its, budget, x) for ok, its, budget, status, x in runs if status == 6]
    assert stalled and all(its < budget for its, budget, _ in stalled)   # given up before the budget
    # IPOPT starts from the stalled iterate (path parameter at the nodes, scaled by the length)
    x_stalled = stalled[0][2]
    n = (x_stalled.size - 4) // 4
    assert any(s.size == x_stalled.size and np.allclose(s[:n + 1], x_stalled[:n + 1], atol=1e-12)
               for s in ipopt_starts)
    assert not plan.profile.status.startswith("structured")           # and IPOPT solved it
    assert plan.duration >= plan.va.duration * (1 - 1e-3) and max(plan.ratios.values()) <= 1 + 1e-9



def test_the_numpy_reference_and_the_c_iteration_share_their_constants():
    import importlib.resources
    import re

    src = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvn_jerk.c").read_text()
    assert int(re.search(r"#define TVJ_STALL (\d+)", src).group(1)) == structured.STALL
    assert float(re.search(r"#define TVJ_CURV (\S+)", src).group(1)) == structured.CURVATURE
    assert int(re.search(r"#define TVJ_LS_RETRIES (\d+)", src).group(1)) == structured.LS_RETRIES

"""planning.acceptance: what a plan and emitted samples must hold before they are returned.

Independent checks: finite differences of the strokes d(s(t)) against the dense re-sampling's
chain-rule rates, ratios of a constant-velocity motion and of hand-built per-interval maxima
computed by hand, ruckig motions planned with larger limits than the test's (so they must be
refused), and an emitted motion moved off its plan by a known amount.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import ActuatorLimits, ConingPath, Planner, PlanningError
from thrustvec_opt.planning.acceptance import (
    LIMIT_TOLERANCE,
    PATH_TOLERANCE_DEG,
    PLAN_TOLERANCE,
    AcceptanceTest,
    dense_ratios,
    plan_ratios,
    tick_ratios,
)
from thrustvec_opt.planning.enforce import EnforcedSamples, ruckig_motion
from thrustvec_opt.planning.jerk import sample_time_profile
from thrustvec_opt.planning.workspace import WorkspaceModel

r = math.radians
LIM = ActuatorLimits.from_mm(50, 200, 2000)


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.table1())


@pytest.fixture(scope="module")
def planned(mech):
    pl = Planner(mech, LIM)
    path = ConingPath(r(25), alpha0=r(30), sweep=r(120))
    return pl, path, pl.parameterise(path)


def _acceptance(mech, lim=LIM, rate=1000.0):
    return AcceptanceTest(mech, lim, rate, 10, WorkspaceModel(mech))


# ----------------------------------------------------------------------------- the plan
def test_the_dense_rates_are_the_time_derivatives_of_the_strokes(planned):
    pl, path, plan = planned
    per = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10)
    assert set(per) == {"v_max", "a_max", "j_max"}
    n = plan.profile.t.size - 1
    assert all(q.shape == (n, 2) for q in per.values())
    # the strokes along the plan at 1 us steps, differentiated numerically: v and a
    h = 1e-6
    t = np.arange(0.0, plan.duration, h)
    d = plan.bound.sample(sample_time_profile(plan.profile, t)[0]).d
    v = np.abs(np.diff(d, axis=0)) / h
    a = np.abs(np.diff(d, 2, axis=0)) / h**2
    for name, q in (("v_max", v), ("a_max", a)):
        fd = float(np.max(q / np.asarray(LIM.field(name))))
        assert float(per[name].max()) == pytest.approx(fd, rel=2e-3), name
    # an interval's maximum bounds the rates inside it up to the sampling: between two samples
    # (and between a node and the first sample after it) |v| moves by at most a_max times the
    # sample spacing, i.e. a_max spacing / v_max in ratio
    spacing = plan.duration / (math.ceil(plan.duration / pl.dt) * 10)
    k = np.clip(np.searchsorted(plan.profile.t, t[1:], side="right") - 1, 0, n - 1)
    slack = max(LIM.a_max) * spacing / min(LIM.v_max)
    assert np.all(v / np.asarray(LIM.v_max) <= per["v_max"][k] + slack)


def test_the_quick_look_agrees_with_the_full_one_to_its_sampling(planned):
    # the quick look's samples are not a subset of the full re-sampling's: per interval it can
    # see a little more or less, by at most the rate of change times its own spacing
    pl, _, plan = planned
    full = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10)
    quick = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10, per_interval=4)
    n = plan.profile.t.size - 1
    spacing = plan.duration / (4 * n)
    for name, rate, lim in (("v_max", max(LIM.a_max), min(LIM.v_max)), ("a_max", max(LIM.j_max), min(LIM.a_max))):
        assert np.all(np.abs(quick[name] - full[name]) <= rate * spacing / lim), name
    # the active limits are seen by both (the quick look decides only whether to look again)
    for name in full:
        assert float(quick[name].max()) == pytest.approx(float(full[name].max()), rel=1e-4)


def test_the_verdict_on_a_plan_by_hand():
    plan_lim = ActuatorLimits(0.04, 0.1, 1.0)
    lim = ActuatorLimits(0.05, 0.2, 2.0)

    def per(v, a=0.5, j=0.5):
        return {"v_max": np.array([[v, 0.1]]), "a_max": np.array([[a, 0.1]]), "j_max": np.array([[j, 0.1]])}

    ok, worst, ratios = plan_ratios(per(0.9), plan_lim, lim)
    assert ok and worst == 0.9
    assert ratios["v_max[d2]"] == pytest.approx(0.9 * 0.04 / 0.05) and ratios["a_max[d3]"] == pytest.approx(0.05)
    # over the plan's own limit by more than PLAN_TOLERANCE: refused, however far below the actuators'
    assert not plan_ratios(per(1 + 2 * PLAN_TOLERANCE), plan_lim, lim)[0]
    assert plan_ratios(per(1 + PLAN_TOLERANCE / 2), plan_lim, lim)[0]
    # where the plan's limit is the actuators', their LIMIT_TOLERANCE decides
    assert not plan_ratios(per(1 + 10 * LIMIT_TOLERANCE), lim, lim)[0]
    assert plan_ratios(per(1 + LIMIT_TOLERANCE / 2), lim, lim)[0]


# ----------------------------------------------------------------------------- the emitted samples
def _cruise(v=(0.01, -0.02), n=101, dt=1e-3, d0=(0.02, 0.03)):
    t = np.arange(n) * dt
    pos = np.asarray(d0) + t[:, None] * np.asarray(v)
    vel = np.tile(v, (n, 1)).astype(float)
    zero = np.zeros((n, 2))
    return EnforcedSamples(t, pos, vel, zero, zero, t, pos, vel, zero)


def test_the_tick_ratios_of_a_cruise_by_hand(mech):
    g = mech.geometry
    m = _cruise()
    ratios = tick_ratios(m, LIM, 1e-3, g)
    assert ratios["v_max[d2]"] == pytest.approx(0.01 / 0.05, rel=1e-9)
    assert ratios["v_max[d3]"] == pytest.approx(0.02 / 0.05, rel=1e-9)
    assert ratios["a_max[d2]"] == 0.0 and ratios["j_max[d3]"] == 0.0
    d2_end, d3_start = 0.02 + 0.1 * 0.01, 0.03
    assert ratios["stroke[d2]"] == pytest.approx(max(d2_end / g.stroke_max, 0.02 / g.stroke_min))
    assert ratios["stroke[d3]"] == pytest.approx(max(d3_start / g.stroke_max, (0.03 - 0.002) / g.stroke_min))


def test_a_direct_motion_within_the_limits_is_accepted_and_one_beyond_them_refused(mech):
    u0, u1 = attitude.euler_to_chart(0.0, r(10)), attitude.euler_to_chart(r(60), r(20))
    d0, d1 = mech.inverse_chart(u0), mech.inverse_chart(u1)
    ok = ruckig_motion(d0, np.zeros(2), np.zeros(2), LIM, 1e-3, target=d1)
    chart = mech.forward(ok.position, guess=np.linspace(u0, u1, ok.time.size)).chart
    acc = _acceptance(mech)
    margin = acc.workspace.scan(chart, ok.time)
    traj = acc.accept_direct(ok, chart, margin, route="ruckig direct", notes=("a note",))
    ratios = tick_ratios(ok, LIM, 1e-3, mech.geometry)
    assert traj.verification.ratios == ratios and traj.verification.min_margin == margin[0]
    assert traj.planned_verification is None and traj.route == "ruckig direct" and traj.notes == ("a note",)
    assert traj.planned_duration == ok.time[-1] and traj.path_deviation_deg == 0.0
    # the same motion at 20 % higher limits exceeds the test's (ruckig saturates a limit)
    fast = ruckig_motion(d0, np.zeros(2), np.zeros(2), ActuatorLimits.from_mm(60, 240, 2400), 1e-3, target=d1)
    chart = mech.forward(fast.position, guess=np.linspace(u0, u1, fast.time.size)).chart
    with pytest.raises(PlanningError, match=r"the emitted trajectory exceeds (v|a|j)_max\[d[23]\] by 0\.\d") as exc:
        acc.accept_direct(fast, chart, acc.workspace.scan(chart, fast.time), route="ruckig direct", notes=())
    assert exc.value.constraint[:5] in ("v_max", "a_max", "j_max")
    # a negative workspace margin is refused first, naming the constraint and the time
    with pytest.raises(PlanningError, match="violates constraint keep_out at t=0.25 s") as exc:
        acc.accept_direct(ok, chart[:ok.time.size], (-1e-3, "keep_out", 0.25), route="ruckig direct", notes=())
    assert exc.value.constraint == "keep_out"


def test_an_emitted_motion_off_its_plan_is_refused(mech, planned):
    pl, path, plan = planned
    t, s, pos, vel, acc, u_plan = plan.ticks(pl.dt)
    emitted = EnforcedSamples(t, pos, vel, acc, np.zeros_like(acc), t, pos, vel, acc)
    test = _acceptance(mech)
    traj = test.accept_plan(emitted, u_plan, s, path, planned_duration=plan.duration, planned_ratios=plan.ratios,
                            solve_time=plan.solve_time, route="path (jerk-limited)", notes=())
    assert traj.path_deviation_deg <= PATH_TOLERANCE_DEG and traj.planned_verification.ratios == plan.ratios
    assert traj.planned_verification.samples == t.size * 10
    # 1 um on one stroke moves the attitude by ~ 1e-6 / 0.05 rad ~ 1e-3 deg: far over the tolerance
    moved = pos.copy()
    moved[t.size // 2, 0] += 1e-6
    off = EnforcedSamples(t, moved, vel, acc, np.zeros_like(acc), t, moved, vel, acc)
    with pytest.raises(PlanningError, match="deg off its plan") as exc:
        test.accept_plan(off, u_plan, s, path, planned_duration=plan.duration, planned_ratios=plan.ratios,
                         solve_time=plan.solve_time, route="path (jerk-limited)", notes=())
    assert exc.value.constraint == "path deviation"


def test_a_force_limit_needs_a_force_model(mech):
    with pytest.raises(PlanningError, match="ForceModel") as exc:
        AcceptanceTest(mech, ActuatorLimits(0.05, 0.2, 2.0, f_max=40.0), 1000.0, 10, WorkspaceModel(mech))
    assert exc.value.constraint == "f_max"

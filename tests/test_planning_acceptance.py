"""planning.acceptance: what a plan and emitted samples must hold before they are returned.

Independent checks: finite differences of the strokes d(s(t)) against the dense re-sampling's
chain-rule rates, ratios of a constant-velocity motion and of hand-built per-interval maxima
computed by hand, ruckig motions planned with larger limits than the test's (so they must be
refused), and an emitted motion moved off its plan by a known amount.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import Payload, PropellerLoad
from thrustvec_opt.model import attitude
from thrustvec_opt.native import native_available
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
from thrustvec_opt.planning.forces import ForceModel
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
    # and j by third differences at 0.1 ms (rounding ~1e-17 m / h^3 ~ 1e-5 m/s^3; a difference
    # across a node, where the path jerk switches, lies between the two intervals' values)
    h3 = 1e-4
    t3 = np.arange(0.0, plan.duration, h3)
    d3 = plan.bound.sample(sample_time_profile(plan.profile, t3)[0]).d
    j3 = np.abs(np.diff(d3, 3, axis=0)) / h3**3 / np.asarray(LIM.j_max)
    assert float(per["j_max"].max()) == pytest.approx(float(j3.max()), rel=5e-3)
    # interval by interval (where the terms of the chain rule weigh differently than at the
    # peak): the differences whose stencil lies inside interval k bound its maximum from below,
    # and it is at most theirs or the next interval's (its end sample is counted too)
    k3 = np.searchsorted(plan.profile.t, t3[:-3], side="right") - 1
    inside = k3 == np.searchsorted(plan.profile.t, t3[3:], side="right") - 1
    fd_k = np.zeros((n + 1, 2))
    np.maximum.at(fd_k, k3[inside], j3[inside])
    assert np.all(fd_k[:n] <= per["j_max"] + 2e-3)
    assert np.all(per["j_max"] <= np.maximum(fd_k[:n], fd_k[1:]) + 2e-3)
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
    # below zero the stroke_min side: -0.05 m of stroke_min = -0.1 m is half the range
    assert g.stroke_min == -0.1
    low = tick_ratios(_cruise(v=(0.0, -0.01), d0=(-0.05, -0.02)), LIM, 1e-3, g)
    assert low["stroke[d2]"] == pytest.approx(0.5) and low["stroke[d3]"] == pytest.approx(0.021 / 0.1)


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


# ----------------------------------------------------------------------------- deliberately bad samples
def _motion(mech, jerk=(0.0, 0.0), acc0=(0.0, 0.0), vel0=(0.0, 0.0), n=51, dt=1e-3):
    """Ticks of a constant-jerk stroke motion from the strokes of a tilted attitude (exact
    polynomials: their finite differences are the jerk, acceleration and velocity by hand)."""
    t = np.arange(n) * dt
    j, a0, v0 = (np.asarray(x, float) for x in (jerk, acc0, vel0))
    d0 = mech.inverse_chart(attitude.euler_to_chart(r(30), r(15)))
    T = t[:, None]
    pos = d0 + v0 * T + a0 * T**2 / 2 + j * T**3 / 6
    vel = v0 + a0 * T + j * T**2 / 2
    acc = a0 + j * T + 0.0 * T
    jer = np.zeros_like(acc)
    jer[1:] = np.diff(acc, axis=0) / dt
    chart = mech.forward(pos, guess=np.tile(attitude.euler_to_chart(r(30), r(15)), (n, 1))).chart
    return EnforcedSamples(t, pos, vel, acc, jer, t, pos, vel, acc), chart


# (kind, axis, factor): the ratio each motion has to LIM by construction
BAD = [("j_max", 0, 1.5), ("j_max", 1, 1.5), ("v_max", 0, 1.01), ("v_max", 1, 1.01), ("a_max", 0, 1.01),
       ("v_max", 0, 1 + 1e-5)]


def _bad_motion(mech, kind, axis, factor):
    e = np.eye(2)[axis]
    if kind == "j_max":     # jerk 1.5 j_max for 50 ms: a reaches 0.15 m/s^2 < a_max, v 3.75 mm/s
        return _motion(mech, jerk=factor * LIM.j_max[axis] * e)
    if kind == "a_max":     # a constant acceleration over a_max for 50 ms from rest
        return _motion(mech, acc0=factor * LIM.a_max[axis] * e)
    return _motion(mech, vel0=factor * LIM.v_max[axis] * e)


@pytest.mark.parametrize("kind,axis,factor", BAD, ids=[f"{k}[d{a + 2}]x{f:g}" for k, a, f in BAD])
def test_emitted_samples_over_a_limit_are_refused_naming_it(mech, kind, axis, factor):
    emitted, chart = _bad_motion(mech, kind, axis, factor)
    key = f"{kind}[d{axis + 2}]"
    # the finite differences of the ticks measure the factor (jerk from the accelerations, not
    # from the velocities, whose differences here are ~a / j_max = 0.075 of it)
    assert tick_ratios(emitted, LIM, 1e-3, mech.geometry)[key] == pytest.approx(factor, rel=1e-9)
    acc = _acceptance(mech)
    with pytest.raises(PlanningError, match=rf"exceeds {re.escape(key)} by {factor - 1:.3g}") as exc:
        acc.accept_direct(emitted, chart, (0.01, "keep_out", 0.0), route="ruckig direct", notes=())
    assert exc.value.constraint == key


def test_emitted_samples_within_the_emitted_tolerance_are_accepted(mech):
    # EMITTED_TOLERANCE = 1e-6 (docs/planning.md): a cruise at 1 + 1e-7 of v_max passes, and the
    # trajectory reports the ratio measured by finite differences
    emitted, chart = _motion(mech, vel0=((1 + 1e-7) * LIM.v_max[0], 0.0))
    traj = _acceptance(mech).accept_direct(emitted, chart, (0.01, "keep_out", 0.0), route="ruckig direct",
                                           notes=())
    assert traj.verification.ratios["v_max[d2]"] == pytest.approx(1 + 1e-7, rel=1e-12)
    assert traj.verification.ratios["j_max[d2]"] == 0.0


@pytest.mark.parametrize("margin", [-1e-4, -1e-9])
def test_any_negative_workspace_margin_is_refused(mech, margin):
    emitted, chart = _motion(mech, vel0=(0.01, 0.0))
    with pytest.raises(PlanningError, match="violates constraint keep_out at t=0.02 s") as exc:
        _acceptance(mech).accept_direct(emitted, chart, (margin, "keep_out", 0.02), route="ruckig direct",
                                        notes=())
    assert exc.value.constraint == "keep_out"
    # and zero is inside
    _acceptance(mech).accept_direct(emitted, chart, (0.0, "keep_out", 0.02), route="ruckig direct", notes=())


def _plan_ticks(pl, plan):
    t, s, pos, vel, acc, u_plan = plan.ticks(pl.dt)
    return t, s, EnforcedSamples(t, pos, vel, acc, np.zeros_like(acc), t, pos, vel, acc), u_plan


def test_strokes_a_few_nanometres_off_the_plan_are_refused(mech, planned):
    # 5 nm on one stroke, over a lever of ~5 cm, turns the attitude by ~1e-7 rad ~ 6e-6 deg:
    # over PATH_TOLERANCE_DEG = 1e-6 deg (the contract)
    pl, path, plan = planned
    t, s, emitted, u_plan = _plan_ticks(pl, plan)
    moved = emitted.position.copy()
    moved[t.size // 3, 1] += 5e-9
    off = EnforcedSamples(t, moved, emitted.velocity, emitted.acceleration, emitted.jerk, t, moved,
                          emitted.velocity, emitted.acceleration)
    with pytest.raises(PlanningError, match="deg off its plan") as exc:
        _acceptance(mech).accept_plan(off, u_plan, s, path, planned_duration=plan.duration,
                                      planned_ratios=plan.ratios, solve_time=0.0, route="path", notes=())
    assert exc.value.constraint == "path deviation"
    dev = float(re.search(r"is ([0-9.e+-]+) deg off", str(exc.value)).group(1))
    assert 1e-6 < dev < 1e-4


def test_ticks_on_their_plan_but_off_the_path_are_refused(mech, planned):
    # the plan's own ticks measured against a cone 1e-7 rad (5.7e-6 deg) wider: on the plan
    # (tracking deviation ~0) but off the path by that much
    pl, path, plan = planned
    t, s, emitted, u_plan = _plan_ticks(pl, plan)
    wider = ConingPath(r(25) + 1e-7, alpha0=r(30), sweep=r(120))
    with pytest.raises(PlanningError, match="deg off its plan") as exc:
        _acceptance(mech).accept_plan(emitted, u_plan, s, wider, planned_duration=plan.duration,
                                      planned_ratios=plan.ratios, solve_time=0.0, route="path", notes=())
    assert exc.value.constraint == "path deviation"
    dev = float(re.search(r"is ([0-9.e+-]+) deg off", str(exc.value)).group(1))
    assert dev == pytest.approx(math.degrees(1e-7), rel=0.05)


def test_the_plan_tolerances_are_the_contracts_numbers():
    # docs/planning.md: a plan holds its planning limits to 1 + 1e-6 and the actuators' to
    # 1 + 1e-9 (the literal numbers: the constants are what is under test)
    plan_lim = ActuatorLimits(0.04, 0.1, 1.0)
    lim = ActuatorLimits(0.05, 0.2, 2.0)

    def per(j):
        return {"v_max": np.array([[0.5, 0.1]]), "a_max": np.array([[0.5, 0.1]]), "j_max": np.array([[j, 0.1]])}

    assert plan_ratios(per(1 + 5e-7), plan_lim, lim)[0]
    assert not plan_ratios(per(1 + 2e-6), plan_lim, lim)[0]
    assert plan_ratios(per(1 + 5e-10), lim, lim)[0]
    assert not plan_ratios(per(1 + 2e-9), lim, lim)[0]


class _Recording:
    """A bound path that records the path parameters it is sampled at: by ``sample`` (the numpy
    re-sampling) or by ``jets`` (the compiled one, which takes only the path's jet)."""

    def __init__(self, bound):
        self.bound, self.s = bound, []

    def sample(self, s):
        self.s.append(np.array(s, float))
        return self.bound.sample(s)

    def jets(self, s):
        self.s.append(np.array(s, float))
        return self.bound.jets(s)

    def __getattr__(self, name):
        return getattr(self.bound, name)


@pytest.mark.parametrize("dense", [10, 20])
def test_the_re_sampling_is_dense_times_per_control_tick(planned, dense):
    # the contract: the plan is re-sampled ten (``dense``) times per control tick, evenly in time
    pl, _, plan = planned
    rec = _Recording(plan.bound)
    dense_ratios(rec, plan.profile, LIM, pl.dt, dense)
    s = np.concatenate(rec.s)
    assert s.size - 1 >= plan.duration / pl.dt * dense
    t = np.linspace(0.0, plan.duration, s.size)
    np.testing.assert_allclose(s, sample_time_profile(plan.profile, t)[0], rtol=0, atol=1e-12)
    # the refinement's quick look: exactly per_interval samples per interval (its point: fewer)
    rec.s = []
    dense_ratios(rec, plan.profile, LIM, pl.dt, dense, per_interval=4)
    assert np.concatenate(rec.s).size == 4 * (plan.profile.t.size - 1) + 1


def test_each_interval_counts_the_sample_on_its_end_node(planned):
    # where |v| of an axis grows through node k+1, interval k's largest ratio is at least the
    # one at that node (the first sample at or after it is counted in interval k too; without
    # it the interval sees only samples before the node, all smaller); the node values from
    # the profile's own node states and the chain rule
    pl, _, plan = planned
    prof = plan.profile
    per = dense_ratios(plan.bound, prof, LIM, pl.dt, 10)
    P = plan.bound.sample(prof.s)
    v = P.dd * prof.sd[:, None]
    a = P.dd * prof.sdd[:, None] + P.ddd * (prof.sd**2)[:, None]
    checked = 0
    for k in range(prof.t.size - 2):
        for ax in range(2):
            if v[k + 1, ax] * a[k + 1, ax] > 1e-9 * LIM.v_max[ax] * LIM.a_max[ax]:
                assert per["v_max"][k, ax] >= abs(v[k + 1, ax]) / LIM.v_max[ax] * (1 - 1e-12), (k, ax)
                checked += 1
    assert checked > 20


def test_the_ticks_are_measured_by_their_strokes_and_between_them(mech):
    # strokes moving at 1.01 v_max while their velocity column states half of that: the finite
    # differences see it (the check is independent of the columns ruckig reports)
    emitted, chart = _motion(mech, vel0=(1.01 * LIM.v_max[0], 0.0))
    stated = EnforcedSamples(emitted.time, emitted.position, emitted.velocity / 2, emitted.acceleration,
                             emitted.jerk, emitted.time, emitted.position, emitted.velocity / 2,
                             emitted.acceleration)
    assert tick_ratios(stated, LIM, 1e-3, mech.geometry)["v_max[d2]"] == pytest.approx(1.01, rel=1e-9)
    # ticks within the limits, one of ruckig's samples between them 2 % over v_max[d3]: seen
    emitted, chart = _motion(mech, vel0=(0.0, 0.5 * LIM.v_max[1]))
    dv = emitted.dense_velocity.copy()
    dv[20, 1] = -1.02 * LIM.v_max[1]
    between = EnforcedSamples(*(getattr(emitted, f) for f in ("time", "position", "velocity", "acceleration",
                                                              "jerk", "dense_time", "dense_position")),
                              dv, emitted.dense_acceleration)
    assert tick_ratios(between, LIM, 1e-3, mech.geometry)["v_max[d3]"] == pytest.approx(1.02, rel=1e-12)
    with pytest.raises(PlanningError, match=r"exceeds v_max\[d3\] by 0.02") as exc:
        _acceptance(mech).accept_direct(between, chart, (0.01, "keep_out", 0.0), route="ruckig direct", notes=())
    assert exc.value.constraint == "v_max[d3]"


def test_the_plans_own_ratios_are_part_of_the_verdict(mech, planned):
    # ticks within every limit, but the plan between them 1 % over j_max[d3]: refused, and a
    # plan ratio below the ticks' own does not lower the reported one
    pl, path, plan = planned
    t, s, emitted, u_plan = _plan_ticks(pl, plan)
    ratios = dict(plan.ratios, **{"j_max[d3]": 1.01})
    with pytest.raises(PlanningError, match=r"exceeds j_max\[d3\] by 0.01") as exc:
        _acceptance(mech).accept_plan(emitted, u_plan, s, path, planned_duration=plan.duration,
                                      planned_ratios=ratios, solve_time=0.0, route="path", notes=())
    assert exc.value.constraint == "j_max[d3]"
    emitted, chart = _motion(mech, vel0=(0.5 * LIM.v_max[0], 0.0))
    traj = _acceptance(mech).accept(emitted, chart, route="r", notes=(), planned_duration=0.05,
                                    planned_ratios={"v_max[d2]": 0.1}, path_dev=0.0, track_dev=0.0,
                                    solve_time=0.0, margin=(0.01, "keep_out", 0.0))
    assert traj.verification.ratios["v_max[d2]"] == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize("axis", [0, 1])
def test_each_force_is_held_to_its_own_axis_f_max(mech, axis):
    # the forces of a motion computed here by the dynamics, f_max set 1 % below one axis's peak
    # and twice the other's: refused naming that axis
    forces = ForceModel(mech, Payload(mass=0.6), PropellerLoad(thrust=3.0, torque=0.05))
    emitted, chart = _motion(mech, acc0=(0.15, -0.1))
    peak = np.abs(forces.actuator_forces(chart, emitted.velocity, emitted.acceleration)).max(axis=0)
    f_max = 2.0 * peak
    f_max[axis] = 0.99 * peak[axis]
    lim = ActuatorLimits(LIM.v_max, LIM.a_max, LIM.j_max, f_max=tuple(f_max))
    test = AcceptanceTest(mech, lim, 1000.0, 10, WorkspaceModel(mech), forces)
    with pytest.raises(PlanningError, match=rf"exceeds f_max\[d{axis + 2}\] by 0.0101") as exc:
        test.accept_direct(emitted, chart, (0.01, "keep_out", 0.0), route="ruckig direct", notes=())
    assert exc.value.constraint == f"f_max[d{axis + 2}]"


def test_ticks_held_at_rest_past_the_plans_end_are_measured_at_the_paths_end(mech, planned):
    # emitted samples may run longer than the plan (a tracker settling at rest): the ticks past
    # the plan are measured against the path's end, where they are, and accepted
    pl, path, plan = planned
    t, s, emitted, u_plan = _plan_ticks(pl, plan)
    extra = 3
    tt = np.arange(t.size + extra) * pl.dt

    def held(x, zero=False):
        tail = np.zeros((extra, 2)) if zero else np.repeat(x[-1:], extra, axis=0)
        return np.vstack([x, tail])

    longer = EnforcedSamples(tt, held(emitted.position), held(emitted.velocity, True),
                             held(emitted.acceleration, True), held(emitted.jerk, True), tt,
                             held(emitted.position), held(emitted.velocity, True), held(emitted.acceleration, True))
    traj = _acceptance(mech).accept_plan(longer, u_plan, s, path, planned_duration=plan.duration,
                                         planned_ratios=plan.ratios, solve_time=0.0, route="path", notes=())
    assert traj.time.size == t.size + extra and traj.path_deviation_deg <= PATH_TOLERANCE_DEG


def test_the_dense_check_holds_one_block_of_samples_at_a_time(planned, monkeypatch):
    # issue 24, item 7: the re-sampling of a 147 s plan at 1 kHz was 1.5e6 samples in one batch
    # (450 MB); in blocks of DENSE_BLOCK it is the same maximum per interval. The reference: every
    # sample of the re-sampling (np.linspace over the plan), interval by interval, by hand
    from thrustvec_opt.planning import acceptance

    pl, _, plan = planned
    prof = plan.profile
    monkeypatch.setattr(acceptance, "DENSE_BLOCK", 997)   # a block boundary inside most intervals
    rec = _Recording(plan.bound)
    per = dense_ratios(rec, prof, LIM, pl.dt, 10)
    assert max(len(s) for s in rec.s) <= 997 and len(rec.s) > 3
    m = sum(len(s) for s in rec.s)
    t = np.linspace(0.0, prof.duration, m)
    s, sd, sdd, _ = sample_time_profile(prof, t)
    P = plan.bound.sample(s)
    v = np.abs(P.dd * sd[:, None]) / np.asarray(LIM.v_max)
    a = np.abs(P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]) / np.asarray(LIM.a_max)
    n = prof.t.size - 1
    for k in range(n):
        inside = np.flatnonzero((t >= prof.t[k]) & ((t < prof.t[k + 1]) | (k == n - 1)))
        take = np.append(inside, min(inside[-1] + 1, m - 1))   # and the first sample of the next one
        np.testing.assert_array_equal(per["v_max"][k], v[take].max(axis=0))
        np.testing.assert_array_equal(per["a_max"][k], a[take].max(axis=0))


@pytest.mark.parametrize("broken", ["negative duration", "nan"])
def test_a_profile_without_a_time_axis_is_a_solver_failure_not_an_index_error(planned, broken):
    # issue 24, item 6: a jerk-stage "success" with a negative duration reached the dense check
    # as "IndexError: index 241 out-of-bounds in maximum.reduceat" (searchsorted of a reversed or
    # NaN time axis); such a profile is the solver's failure, named as one
    import dataclasses

    pl, _, plan = planned
    prof = plan.profile
    bad = (dataclasses.replace(prof, t=-prof.t) if broken == "negative duration"
           else dataclasses.replace(prof, sd=np.where(np.arange(prof.sd.size) == 3, np.nan, prof.sd)))
    with pytest.raises(PlanningError, match="solve failed") as exc:
        dense_ratios(plan.bound, bad, LIM, pl.dt, 10)
    assert exc.value.constraint == "solver"


def test_the_dense_check_stops_at_a_recorded_signal_between_its_blocks(planned):
    import signal

    from thrustvec_opt.util import interrupt

    pl, _, plan = planned
    interrupt.received.append(signal.SIGINT)
    try:
        with pytest.raises(KeyboardInterrupt):
            dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10)
    finally:
        interrupt.received.clear()


# ----------------------------------------------------------------------------- the compiled re-sampling
needs_native = pytest.mark.skipif(not native_available(), reason="no C compiler: only the numpy re-sampling exists")


@needs_native
@pytest.mark.parametrize("kind, threads", [("cone", 1), ("spline", 1), ("cone", 3)])
def test_the_compiled_re_sampling_is_the_numpy_one_bit_for_bit(mech, planned, kind, threads, monkeypatch):
    # the compiled path (native.dense) and the numpy code it replaces (kept for machines without
    # a compiler) on the same plan, with block boundaries inside intervals (and, on three threads,
    # thread boundaries inside blocks): the same samples, the same formulas, the same numbers; the
    # numpy code is the one the finite differences above check
    from thrustvec_opt.native import dense as native_dense
    from thrustvec_opt.planning import WaypointPath, acceptance

    if kind == "cone":
        pl, _, plan = planned
    else:
        pl = Planner(mech, LIM)
        plan = pl.parameterise(WaypointPath([(r(10), r(20)), (r(100), r(30)), (r(200), r(10))]))
    monkeypatch.setattr(acceptance, "DENSE_THREADS", threads)
    monkeypatch.setattr(acceptance, "DENSE_THREAD_SAMPLES", 97)
    monkeypatch.setattr(acceptance, "DENSE_BLOCK", 1009)
    compiled = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10)
    quick_c = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10, per_interval=16)
    monkeypatch.setattr(native_dense, "dense_available", lambda: False)
    reference = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10)
    quick_np = dense_ratios(plan.bound, plan.profile, LIM, pl.dt, 10, per_interval=16)
    for name in ("v_max", "a_max", "j_max"):
        np.testing.assert_array_equal(compiled[name], reference[name])
        np.testing.assert_array_equal(quick_c[name], quick_np[name])
    assert float(compiled["j_max"].max()) > 0.5

"""Planner: path following, point to point, detours and the errors that name their cause.

Expected values from independent sources: the analytic rest-to-rest jerk-limited time of one
axis, the v/a optimum as a lower bound, limits checked on the emitted samples.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.io.setpoints import export_setpoints, read_setpoints
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import (
    ActuatorLimits,
    ChartConstraints,
    ConingPath,
    GreatCirclePath,
    Planner,
    PlanningError,
    WaypointPath,
)

LIM = ActuatorLimits(0.05, 0.2, 2.0)


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


@pytest.fixture(scope="module")
def planner(mech):
    return Planner(mech, LIM)


class KeepOut(ChartConstraints):
    """A test-only constraint: the thrust direction stays ``radius`` away from axis (a, b)."""

    names = ("keep_out",)

    def __init__(self, a, b, radius):
        self.c = attitude.euler_to_axis(a, b)
        self.r = radius

    def evaluate_chart(self, u):
        n = attitude.chart_to_axis(np.asarray(u))
        return (attitude.angle_between(n, self.c) - self.r)[..., None]


# ----------------------------------------------------------------------------- path following
def _check_emitted_limits(traj, lim, geometry):
    dt = 1.0 / traj.rate
    tol = 1 + 1e-6
    # independent of ruckig's own reports: finite differences of the emitted samples
    v_fd = np.diff(traj.strokes, axis=0) / dt
    a_fd = np.diff(traj.velocity, axis=0) / dt
    j_fd = np.diff(traj.acceleration, axis=0) / dt
    for k in range(2):
        assert np.max(np.abs(v_fd[:, k])) <= lim.v_max[k] * tol
        assert np.max(np.abs(traj.velocity[:, k])) <= lim.v_max[k] * tol
        assert np.max(np.abs(a_fd[:, k])) <= lim.a_max[k] * tol
        assert np.max(np.abs(j_fd[:, k])) <= lim.j_max[k] * tol
    assert np.all(traj.strokes >= geometry.stroke_min) and np.all(traj.strokes <= geometry.stroke_max)
    assert traj.verification.ok()
    assert np.allclose(traj.velocity[-1], 0.0, atol=1e-9)
    # time on the control grid
    np.testing.assert_allclose(np.diff(traj.time), dt, rtol=1e-9)


def test_slew_through_home_is_smooth_and_within_limits(mech, planner):
    path = GreatCirclePath((math.radians(40), math.radians(25)), (math.radians(220), math.radians(25)))
    traj = planner.follow(path)
    _check_emitted_limits(traj, LIM, mech.geometry)
    assert np.degrees(traj.beta.min()) < 0.05  # it passes (very close to) the home pose
    assert traj.path_deviation_deg < 1e-6 and traj.tracking_deviation_deg < 1e-6
    # the emitted attitude starts and ends at the requested ones
    n0 = attitude.euler_to_axis(math.radians(40), math.radians(25))
    n1 = attitude.euler_to_axis(math.radians(220), math.radians(25))
    assert attitude.angle_between(traj.axis[0], n0) < 1e-9
    assert attitude.angle_between(traj.axis[-1], n1) < 1e-7
    # the planned profile itself was checked on a dense re-sampling: within the limits, and the
    # jerk limit is actually used (a time-optimal plan saturates it somewhere)
    pv = traj.planned_verification
    assert pv.max_ratio <= 1.0 + 1e-9 and max(pv.ratios["j_max[d2]"], pv.ratios["j_max[d3]"]) > 0.9


def test_jerk_limited_costs_only_what_the_jerk_limit_requires(mech):
    path = ConingPath(math.radians(20), sweep=math.radians(180))
    stage1 = Planner(mech, LIM).parameterise(path, jerk=False).duration
    soft = Planner(mech, ActuatorLimits(0.05, 0.2, 20.0)).parameterise(path).duration
    hard = Planner(mech, ActuatorLimits(0.05, 0.2, 0.5)).parameterise(path).duration
    assert stage1 <= soft <= hard
    # a ten times larger jerk limit comes within a few per cent of the v/a optimum; what is left
    # is ruckig's margin (a_max - j_max dt / 2, capped at 10 %) and the jerk phases themselves
    assert soft <= stage1 * 1.08


def test_va_only_follow_is_refused_and_the_va_optimum_is_a_lower_bound(mech, planner):
    path = GreatCirclePath((0.0, math.radians(20)), (math.radians(90), math.radians(20)))
    with pytest.raises(PlanningError, match="jerk=False") as exc:
        planner.follow(path, jerk=False)
    assert exc.value.constraint == "j_max"
    va = planner.parameterise(path, jerk=False)
    traj = planner.follow(path)
    # the grid optimum (limits at the nodes) is the lower bound; the emitted-quality v/a profile,
    # limits lowered at the nodes until they hold between them, is never shorter than it
    assert va.va.duration < traj.duration
    assert va.duration >= va.va.duration * (1 - 1e-12)
    assert max(va.ratios.values()) <= 1 + 1e-9


JERK_DOMINATED = ActuatorLimits(0.05, 0.2, 1e-3)   # the lowest jerk in range: a/j = 200 s, never reached


def test_a_jerk_dominated_request_within_the_sample_budget_is_planned(mech):
    # issue 24, item 6: this request (at 20 kHz and 1e6 ticks: 765143 ticks) was refused as "taking
    # about 408 s" (the v/a optimum plus two ramps a_max / j_max, no bound for a motion that never
    # reaches a_max), and with a colleague's geometry ended in an IndexError. Scaled to 1 kHz and a
    # budget of 40000 ticks: it plans, within the budget, and no faster than the v/a lower bound
    pl = Planner(mech, JERK_DOMINATED, max_samples=40_000)
    path = ConingPath(math.radians(30))
    traj = pl.follow(path)
    assert traj.time.size <= 40_000 and traj.verification.ok() and traj.path_deviation_deg <= 1e-6
    assert traj.duration >= pl.parameterise(path, jerk=False).va.duration


def test_a_jerk_limited_plan_over_the_sample_budget_is_refused_with_its_true_duration(mech):
    # twice the sweep: the v/a optimum (15 s) is within the budget of 40000 ticks, the jerk-limited
    # plan is not; the refusal states the plan's duration, which is true: no longer than the plan
    # the same planner makes with a larger budget
    path = ConingPath(math.radians(30), sweep=math.radians(720))
    with pytest.raises(PlanningError, match=r"the jerk-limited plan takes ([\d.]+) s, (\d+) ticks") as exc:
        Planner(mech, JERK_DOMINATED, max_samples=40_000).follow(path)
    assert exc.value.constraint == "samples"
    stated = float(re.search(r"plan takes ([\d.]+) s", str(exc.value)).group(1))
    ticks = int(re.search(r"s, (\d+) ticks", str(exc.value)).group(1))
    assert ticks > 40_000 and ticks == math.ceil(stated * 1000.0 - 1e-6) + 1
    planned = Planner(mech, JERK_DOMINATED).parameterise(path)
    assert stated <= planned.duration * (1 + 1e-6)


def test_a_tiny_coning_circle_is_planned_and_its_duration_scales_as_the_cube_root_of_its_size(mech):
    # issue 24, item 6: cones of 1e-4 and 1e-5 deg ended in "IndexError ... maximum.reduceat" (the
    # structured solver stalled at a negative duration, IPOPT then "converged" from there to one),
    # 1e-7 deg in minutes of an uninterruptible box average. Such a cone is a legitimate motion of
    # ~0.4 um / 40 nm of stroke: the strokes are beta J c(alpha) + O(beta^2), so only the jerk limit
    # binds and the time-optimal duration scales as beta^(1/3) (time t -> t beta^(1/3) maps the
    # optimum of one size to the other's), independently of how it is solved
    lim = ActuatorLimits(0.05, 0.2, 2.0)
    pl = Planner(mech, lim)
    plans = {}
    for deg in (1e-4, 1e-5):
        traj = pl.follow(ConingPath(math.radians(deg)))
        assert traj.verification.ok() and traj.path_deviation_deg <= 1e-6
        plans[deg] = traj.planned_duration
    assert plans[1e-4] / plans[1e-5] == pytest.approx(10.0 ** (1.0 / 3.0), rel=1e-3)


def test_a_path_along_which_the_strokes_do_not_move_is_refused_as_zero_length(mech, planner):
    # issue 24, item 6: ConingPath(1e-12) grew to 5.8 GB and ran 500 s past a SIGTERM; a smaller
    # one failed to allocate. Its strokes move less than a picometre (ZERO_MOVE, the rule that
    # refuses point_to_point(x, x)): nothing to plan, said up front
    from thrustvec_opt.planning.planner import ZERO_MOVE

    path = ConingPath(1e-15)
    with pytest.raises(PlanningError, match="zero-length path has nothing to plan") as exc:
        planner.follow(path)
    assert exc.value.constraint == "zero-length"
    stated = float(re.search(r"move at most ([\de.+-]+) m", str(exc.value)).group(1))
    # independently: the strokes by inverse kinematics along the whole circle
    s = np.linspace(0.0, path.length, 2001)
    d = mech.inverse_chart(path.jets(s)[0])
    extent = float(np.max(np.abs(d - d[0])))
    assert extent <= ZERO_MOVE and stated == pytest.approx(extent, rel=0.05)


# ----------------------------------------------------------------------------- point to point
def _rest_to_rest_time(D, v, a, j):
    """Analytic minimum time of one jerk-limited axis from rest to rest over distance D (v j >= a^2)."""
    assert v * j >= a * a
    if D >= v * v / a + v * a / j:
        return D / v + v / a + a / j
    if D >= 2 * a**3 / j**2:
        vp = (-a * a / j + math.sqrt(a**4 / j**2 + 4 * a * D)) / 2
        return 2 * (vp / a + a / j)
    return 4 * (D / (2 * j)) ** (1 / 3)


def test_point_to_point_duration_is_the_analytic_optimum(mech, planner):
    start, goal = (math.radians(300), math.radians(25)), (math.radians(120), math.radians(30))
    traj = planner.point_to_point(start, goal)
    assert traj.route == "ruckig direct"
    D = np.abs(mech.inverse(*goal) - mech.inverse(*start))
    expected = max(_rest_to_rest_time(D[k], LIM.v_max[k], LIM.a_max[k], LIM.j_max[k]) for k in range(2))
    assert traj.duration == pytest.approx(expected, abs=1.0 / traj.rate + 1e-9)
    _check_emitted_limits(traj, LIM, mech.geometry)
    np.testing.assert_allclose(traj.strokes[-1], mech.inverse(*goal), atol=1e-9)


def test_point_to_point_from_a_moving_state(mech, planner):
    start, goal = (0.5, math.radians(20)), (2.0, math.radians(15))
    traj = planner.point_to_point(start, goal, start_velocity=(0.02, -0.01), start_acceleration=(0.05, 0.0))
    np.testing.assert_allclose(traj.velocity[0], (0.02, -0.01))
    np.testing.assert_allclose(traj.strokes[-1], mech.inverse(*goal), atol=1e-9)
    _check_emitted_limits(traj, LIM, mech.geometry)


def test_point_to_point_plans_around_an_infeasible_region(mech):
    # the straight stroke-space motion from (0, 24) to (120, 24) deg passes beta ~ 14.8 deg near
    # alpha ~ 57 deg; the great circle between them passes at ~12.6 deg: keep out a 1 deg disc there
    keep = KeepOut(math.radians(57), math.radians(14.8), math.radians(1.0))
    pl = Planner(mech, LIM, constraints=keep)
    start, goal = (0.0, math.radians(24)), (math.radians(120), math.radians(24))
    traj = pl.point_to_point(start, goal)
    assert traj.route.startswith("detour")
    assert any("keep_out" in note for note in traj.notes)
    margins = keep.evaluate_chart(traj.chart)
    assert np.min(margins) > 0
    _check_emitted_limits(traj, LIM, mech.geometry)


# ----------------------------------------------------------------------------- errors
def test_unreachable_waypoint_is_named(planner):
    with pytest.raises(PlanningError) as exc:
        planner.follow(WaypointPath([(0.0, 0.2), (2.0, math.radians(70)), (3.0, 0.2)]))
    assert exc.value.waypoint == 1 and "waypoint 1" in str(exc.value)
    assert exc.value.constraint and exc.value.constraint in str(exc.value)


def test_path_through_infeasible_region_names_point_and_constraint(mech):
    keep = KeepOut(math.radians(90), math.radians(20), math.radians(3.0))
    pl = Planner(mech, LIM, constraints=keep)
    with pytest.raises(PlanningError) as exc:
        pl.follow(ConingPath(math.radians(20)))
    err = exc.value
    assert err.constraint == "keep_out" and err.s is not None
    # the named point is where the coning circle enters the keep-out disc (first crossing)
    assert math.degrees(err.attitude[0]) == pytest.approx(90 - 3 / math.sin(math.radians(20)), abs=0.2)
    assert "s=" in str(err) and "keep_out" in str(err)


def test_start_state_outside_limits_is_rejected(planner):
    with pytest.raises(PlanningError, match=r"v_max\[d2\]") as exc:
        planner.point_to_point((0.0, 0.2), (1.0, 0.2), start_velocity=(0.06, 0.0))
    assert exc.value.constraint == "v_max[d2]"
    with pytest.raises(PlanningError, match=r"a_max\[d3\]"):
        planner.point_to_point((0.0, 0.2), (1.0, 0.2), start_acceleration=(0.0, -0.3))


def test_unreachable_goal_names_the_constraint(planner):
    with pytest.raises(PlanningError, match="goal") as exc:
        planner.point_to_point((0.0, 0.0), (math.radians(120), math.radians(70)))
    assert exc.value.waypoint == 1 and exc.value.constraint


def test_export_written_atomically(tmp_path, planner):
    traj = planner.point_to_point((0.0, 0.0), (1.0, math.radians(10)))
    out = tmp_path / "p.csv"
    export_setpoints(traj, out)
    sp = read_setpoints(out)
    np.testing.assert_array_equal(sp.strokes, traj.strokes)
    assert [p.name for p in tmp_path.iterdir()] == ["p.csv"]


def test_the_report_slew_cruises_without_jerk_chatter(table1_mech):
    # docs/planning.md, "Not done / limits": the time optimum leaves the jerk of a velocity-limited
    # arc free; with midpoint limits the report's slew through home cruises with a small one
    from thrustvec_opt import report

    (a0, b0), (a1, b1) = report.MANOEUVRE_DEG
    lim = ActuatorLimits.from_mm(*report.MANOEUVRE_LIMITS_MM)
    traj = Planner(table1_mech, lim).follow(GreatCirclePath((math.radians(a0), math.radians(b0)),
                                                            (math.radians(a1), math.radians(b1))))
    at_v = np.abs(traj.velocity[:, 1]) >= 0.999 * lim.v_max[1]   # slider 3 at its speed limit
    inner = np.flatnonzero(at_v)[100:-100]                        # away from entering and leaving it
    assert inner.size > 1000
    assert np.abs(traj.jerk[inner]).max() <= 0.1 * max(lim.j_max)


def test_a_zero_length_move_is_one_clear_refusal(mech):
    # issue 24, item 17: point_to_point(x, x) returned a one-sample trajectory no export could take
    from thrustvec_opt.planning.planner import ZERO_MOVE

    pl = Planner(mech, ActuatorLimits.from_mm(50, 200, 2000))
    for start, goal in (((0.0, 0.0), (0.0, 0.0)), ((0.5, 0.3), (0.5, 0.3)), ((0.0, 0.0), (-0.0, 1e-320)),
                        ((2.0, 0.3), (2.0 + 2 * math.pi, 0.3))):
        with pytest.raises(PlanningError, match="zero-length move at rest") as exc:
            pl.point_to_point(start, goal)
        assert exc.value.constraint == "zero-length" and exc.value.waypoint == 1
    with pytest.raises(PlanningError, match="coincide"):   # a path between equal attitudes: the same rule
        GreatCirclePath((0.5, 0.3), (0.5, 0.3))
    # a goal a little more than ZERO_MOVE away, or the same attitude from a moving start, is a move
    d_home = mech.inverse_chart([0.0, 0.0])
    u = np.array([1e-9, 0.0])
    assert np.max(np.abs(mech.inverse_chart(u) - d_home)) > ZERO_MOVE
    near = pl.point_to_point((0.0, 0.0), tuple(float(x) for x in attitude.chart_to_euler(u)))
    assert near.time.size >= 2
    back = pl.point_to_point((0.5, 0.3), (0.5, 0.3), start_velocity=(0.001, -0.001))
    assert back.time.size > 2 and np.allclose(back.strokes[-1], back.strokes[0], atol=1e-9)

"""Issue 26, item 1: the fallback chain. A feasible request is planned; a refusal names a cause
that is true, and this file checks it independently.

Independent checks: finite differences of sampled strokes and path parameters (not the jets the
planner uses), the forces at rest from ``dynamics.actuator_forces_chart`` (not the planner's force
coefficients), ruckig's own trajectory sampled by ``at_time``, and the exact time-scaling of a
motion (physics: v / k, a / k^2, j / k^3).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from ruckig import InputParameter, Ruckig, Trajectory

from thrustvec_opt import Geometry, Mechanism, dynamics
from thrustvec_opt.planning import (
    PATH_TOLERANCE_DEG,
    ActuatorLimits,
    ConingPath,
    GreatCirclePath,
    Planner,
    PlanningError,
    WaypointPath,
)
from thrustvec_opt.planning.fallback import SLOW, path_limits, s_curve, slow_plan, slowed, static_force_need
from thrustvec_opt.planning.jerk import sample_time_profile
from thrustvec_opt.planning.margins import planning_limits
from thrustvec_opt.planning.start import StartState

r = math.radians
PERTURBED = Geometry.table1().replace(r=0.062, R=0.139)


def _fd(x, dt):
    return np.diff(x, axis=0) / dt


def _check_trajectory(traj, lim, mech=None, path=None):
    """The contract of a returned trajectory, from its samples (finite differences); with
    ``path``, its ends at the path's ends (inverse kinematics of the path's end points)."""
    dt = 1.0 / traj.rate
    assert traj.path_deviation_deg <= PATH_TOLERANCE_DEG
    for name, q in (("v_max", _fd(traj.strokes, dt)), ("a_max", _fd(traj.velocity, dt)),
                    ("j_max", _fd(traj.acceleration, dt))):
        assert np.all(np.abs(q) <= np.asarray(lim.field(name)) * (1 + 1e-6)), name
    np.testing.assert_allclose(traj.velocity[-1], 0.0, atol=1e-12)
    if path is not None:
        ends = path.jets([0.0, path.length])[0]
        np.testing.assert_allclose(traj.strokes[0], mech.inverse_chart(ends[0]), atol=1e-9)
        np.testing.assert_allclose(traj.strokes[-1], mech.inverse_chart(ends[1]), atol=1e-9)


# ----------------------------------------------------------------------------- the building blocks
def test_s_curve_is_ruckigs_motion_and_holds_its_limits():
    L, V, A, J = 1.3, 0.4, 0.9, 2.5
    prof = s_curve(L, V, A, J)
    assert prof.status == SLOW
    # ruckig's own trajectory, sampled by its at_time: the same motion
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [L]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [V], [A], [J]
    traj = Trajectory(1)
    Ruckig(1).calculate(inp, traj)
    assert prof.duration == pytest.approx(traj.duration, rel=1e-12)
    t = np.linspace(0.0, prof.duration, 2001)
    s, sd, sdd, _ = sample_time_profile(prof, t)
    ref = np.array([traj.at_time(float(x))[0][0] for x in t])
    np.testing.assert_allclose(s, ref, atol=1e-12)
    # the limits by finite differences of the positions (not the profile's own derivatives)
    dt = t[1] - t[0]
    assert np.max(np.abs(_fd(s, dt))) <= V * (1 + 1e-3)
    assert np.max(np.abs(_fd(_fd(s, dt), dt))) <= A * (1 + 1e-2)
    assert prof.s[-1] == L and prof.sd[-1] == 0.0 and prof.sdd[-1] == 0.0
    assert abs(s[-1] - L) <= 1e-12 and abs(sd[-1]) <= 1e-12 and abs(sdd[-1]) <= 1e-12


def test_a_slowed_profile_is_the_same_motion_in_scaled_time():
    prof = s_curve(1.0, 0.5, 2.0, 9.0)
    k = 2.7
    slow = slowed(prof, k)
    t = np.linspace(0.0, prof.duration, 501)
    a = sample_time_profile(prof, t)
    b = sample_time_profile(slow, k * t)
    for i, (x, y) in enumerate(zip(a, b)):
        np.testing.assert_allclose(y, x / k**i, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("path", [
    WaypointPath([(r(336.4963), r(25.6729)), (r(278.5831), r(34.8408)), (r(290.2031), r(28.1699)),
                  (r(342.3775), r(28.2999))]),
    ConingPath(r(30.0), alpha0=r(10.0), sweep=r(200.0)),
], ids=["spline", "cone"])
def test_path_limits_bound_the_strokes_of_any_motion_under_them(path):
    """Finite differences of the strokes of the S-curve under the path-space limits (positions
    only, from the bound path): every stroke limit holds."""
    mech = Mechanism(PERTURBED)
    lim = ActuatorLimits.from_mm(3.0, 76.0, 1700.0)
    bound = path.bind(mech)
    V, A, J = path_limits(bound.sample(np.linspace(0.0, path.length, 4001)), lim)
    prof = s_curve(path.length, V, A, J)
    dt = prof.duration / 40000
    t = np.arange(40001) * dt
    d = bound.sample(sample_time_profile(prof, t)[0]).d
    for name, q in (("v_max", _fd(d, dt)), ("a_max", _fd(_fd(d, dt), dt)), ("j_max", _fd(_fd(_fd(d, dt), dt), dt))):
        assert np.max(np.abs(q) / np.asarray(lim.field(name))) <= 1.0 + 1e-3, name


def test_the_slow_plan_from_rest_sits_at_its_limits():
    """From rest the slow plan is scaled in time until its worst limit ratio is 1 (within 1e-3),
    never above it; checked by finite differences of its strokes at 10 kHz."""
    mech = Mechanism(Geometry.table1())
    lim = ActuatorLimits.from_mm(10.0, 100.0, 2000.0)
    path = WaypointPath([(r(20), r(25)), (r(80), r(30)), (r(150), r(20))])
    bound = path.bind(mech)
    plim = planning_limits(lim, 1e-3)
    prof, ratios, _ = slow_plan(bound, StartState(), lim, plim, rate=1000.0, dense=10)
    assert max(ratios.values()) <= 1.0
    dt = 1e-4
    t = np.arange(int(prof.duration / dt) + 1) * dt
    d = bound.sample(sample_time_profile(prof, t)[0]).d
    worst = max(np.max(np.abs(q) / np.asarray(lim.field(n))) for n, q in
                (("v_max", _fd(d, dt)), ("a_max", _fd(_fd(d, dt), dt))))
    assert 0.95 <= worst <= 1.0 + 1e-6


# ----------------------------------------------------------------------------- the issue's reproductions
REPROS = {
    "slow spline 1.3 mm/s (perturbed)": (PERTURBED, ActuatorLimits.from_mm(1.291, 172.88, 1889.9), WaypointPath(
        [(r(316.1764), r(16.7398)), (r(0.3357), r(23.7488)), (r(333.9304), r(7.3328)), (r(58.237), r(33.8945)),
         (r(77.6601), r(0.8773))])),
    "slow spline 3 mm/s (perturbed)": (PERTURBED, ActuatorLimits.from_mm(3.002, 76.3, 1704.3), WaypointPath(
        [(r(336.4963), r(25.6729)), (r(278.5831), r(34.8408)), (r(290.2031), r(28.1699)), (r(342.3775), r(28.2999)),
         (r(265.8507), r(23.2351)), (r(274.8651), r(37.0449)), (r(238.9711), r(27.8733))])),
    "spline 10.8 mm/s": (Geometry.table1(), ActuatorLimits.from_mm(10.827, 236.15, 7345.8), WaypointPath(
        [(r(112.4494), r(37.9131)), (r(47.0227), r(33.0492)), (r(273.2593), r(2.9155)), (r(339.6704), r(28.8191)),
         (r(316.1703), r(3.1114)), (r(316.5855), r(28.3683)), (r(178.4003), r(7.4601))])),
}


@pytest.mark.parametrize("name", list(REPROS))
def test_the_issues_refused_splines_are_planned(name):
    """Refused on main with "no feasible jerk-limited profile" after up to 58 s; a feasible
    answer exists (a slowed plan). With a 1 s solve budget they end as a solved or a slow plan,
    verified either way."""
    geometry, lim, path = REPROS[name]
    mech = Mechanism(geometry)
    traj = Planner(mech, lim, solve_budget=1.0).follow(path)
    _check_trajectory(traj, lim, mech, path)


def test_the_force_limited_slew_refused_for_a_wrong_cause_is_planned():
    """Refused on main with "even at rest the path curvature needs more than a_max"; the same
    path slowed down keeps every force below f_max. Forces of the result checked with the
    dynamics' own per-sample API at every tick."""
    mech = Mechanism(Geometry.table1())
    f_max = (1.0568267481447806, 1.2366573350492096)
    lim = ActuatorLimits(0.1, 1.0, 20.0, f_max=f_max)
    payload, load = dynamics.Payload(), dynamics.PropellerLoad(thrust=0.0)
    traj = Planner(mech, lim, payload=payload, load=load).follow(
        GreatCirclePath((r(25.5678), r(28.0)), (r(205.5678), r(20.0))))
    _check_trajectory(traj, lim)
    u_dot = _fd(traj.chart, 1.0 / traj.rate)
    f = dynamics.actuator_forces_chart(mech, payload, load, traj.chart[1:-1], u_dot[1:],
                                       _fd(u_dot, 1.0 / traj.rate))
    assert np.all(np.abs(f) <= np.asarray(f_max) * (1 + 1e-3))


def test_a_force_limit_violated_at_rest_at_the_goal_is_refused_up_front_naming_it():
    """The goal's static force (dynamics.actuator_forces_chart at rest: an independent API)
    exceeds f_max: refused before any solve, naming the goal, the actuator and "at rest"."""
    mech = Mechanism(Geometry.table1())
    payload, load = dynamics.Payload(), dynamics.PropellerLoad(thrust=5.0)
    path = GreatCirclePath((r(70), r(28)), (r(250), r(22)))
    goal_u = path.jets([path.length])[0][0]
    at_rest = dynamics.actuator_forces_chart(mech, payload, load, goal_u[None, :])[0]
    axis = int(np.argmax(np.abs(at_rest)))
    f_max = [10.0, 10.0]
    f_max[axis] = 0.95 * abs(float(at_rest[axis]))
    lim = ActuatorLimits(0.1, 1.0, 20.0, f_max=tuple(f_max))
    with pytest.raises(PlanningError) as err:
        Planner(mech, lim, payload=payload, load=load).follow(path)
    e = err.value
    assert e.constraint == f"f_max[d{axis + 2}]"
    assert e.s == pytest.approx(path.length)
    assert "at rest" in str(e)
    # and the planner's own need agrees with the independent force at rest
    ratio, (s_at, ax, how) = static_force_need(path.bind(mech), Planner(mech, lim, payload=payload, load=load)
                                               .force_model, f_max)
    assert how == "at rest" and ax == axis and ratio == pytest.approx(1 / 0.95, rel=1e-9)


def test_a_force_limit_below_the_static_need_along_the_path_is_refused_naming_the_point():
    """A limit below the largest static force along the path: refused with the path point whose
    static force (at vanishing speed) exceeds it, checked with actuator_forces_chart there."""
    mech = Mechanism(Geometry.table1())
    payload, load = dynamics.Payload(), dynamics.PropellerLoad(thrust=5.0)
    # at 30 deg tilt the static load of d3 peaks near alpha = 60 deg (4.2 N), 1.5 N at both ends
    path = ConingPath(r(30.0), alpha0=0.0, sweep=r(120.0))
    s = np.linspace(0.0, path.length, 401)
    static = np.abs(dynamics.actuator_forces_chart(mech, payload, load, path.jets(s)[0]))
    ends = max(static[0].max(), static[-1].max())
    peak = static.max(axis=0)
    # between the ends' and the path's largest static need (friction adds to it while moving)
    f = float(max(ends * 1.02, 0.5 * (ends + peak.max())))
    assert f < peak.max()
    lim = ActuatorLimits(0.1, 1.0, 20.0, f_max=(f, f))
    with pytest.raises(PlanningError) as err:
        Planner(mech, lim, payload=payload, load=load).follow(path)
    e = err.value
    assert str(e.constraint).startswith("f_max")
    ax = int(e.constraint[-2]) - 2
    here = abs(dynamics.actuator_forces_chart(mech, payload, load, path.jets([e.s])[0])[0][ax])
    # moving slowly the actuator supplies the static load and the Coulomb friction
    assert 0.0 < e.s < path.length
    assert here + payload.coulomb >= f * (1 - 1e-6)


def test_the_slow_plan_is_emitted_when_the_solvers_fail(monkeypatch):
    """With the jerk stage made to fail every time, follow() still returns a verified plan (the
    slow one), and says so in its notes."""
    import thrustvec_opt.planning.plan as plan_module

    def failing(*args, **kwargs):
        raise PlanningError("no feasible jerk-limited profile (forced by the test)", constraint="path dynamics", s=0.0)

    monkeypatch.setattr(plan_module, "solve_jerk", failing)
    mech = Mechanism(Geometry.table1())
    lim = ActuatorLimits.from_mm(20.0, 200.0, 2000.0)
    path = ConingPath(r(25.0), alpha0=0.0, sweep=r(90.0))
    traj = Planner(mech, lim).follow(path)
    _check_trajectory(traj, lim, mech, path)
    assert any("slow plan is returned" in n for n in traj.notes)
    assert any("forced by the test" in n for n in traj.notes)


def test_a_force_limit_just_above_the_static_need_is_planned():
    """Issue 26, item 5: f_max down to the static need along the path is feasible. f_max = 1.05 x
    an upper bound of the static need (the force at rest by dynamics.actuator_forces_chart plus
    the Coulomb friction, at 2001 path points); the plan holds it at every emitted tick (forces
    by the same independent API from the ticks' finite differences)."""
    mech = Mechanism(Geometry.table1())
    payload, load = dynamics.Payload(), dynamics.PropellerLoad(thrust=5.0)
    path = ConingPath(r(30.0), alpha0=0.0, sweep=r(120.0))
    s = np.linspace(0.0, path.length, 2001)
    need = np.abs(dynamics.actuator_forces_chart(mech, payload, load, path.jets(s)[0])) + payload.coulomb
    f_max = tuple(1.05 * need.max(axis=0))
    lim = ActuatorLimits(0.1, 1.0, 20.0, f_max=f_max)
    traj = Planner(mech, lim, payload=payload, load=load).follow(path)
    _check_trajectory(traj, lim, mech, path)
    dt = 1.0 / traj.rate
    u_dot = _fd(traj.chart, dt)
    f = dynamics.actuator_forces_chart(mech, payload, load, traj.chart[1:-1], u_dot[1:], _fd(u_dot, dt))
    assert np.all(np.abs(f) <= np.asarray(f_max) * (1 + 1e-3))


def test_a_plan_ruckig_does_not_reproduce_goes_through_the_fallback_chain(monkeypatch):
    """The issue's fast cone ended in "ruckig does not reproduce the jerk-limited plan ... tick
    186 is 2.12e-09 m off the plan". With ruckig made to miss the first three plans (its
    certificate's deviation raised to 1 mm: the plan and its two finer re-plans), follow() goes
    to the fallback chain (the slow plan, the jerk stage from it); the result is verified and
    its notes say so."""
    import dataclasses

    import thrustvec_opt.planning.planner as planner_module

    real = planner_module.certify_ticks
    calls = []

    def missing(*args, **kwargs):
        cert = real(*args, **kwargs)
        calls.append(cert)
        return dataclasses.replace(cert, position=1e-3) if len(calls) <= 3 else cert

    monkeypatch.setattr(planner_module, "certify_ticks", missing)
    mech = Mechanism(Geometry.table1())
    lim = ActuatorLimits.from_mm(60.0, 300.0, 4000.0)
    path = ConingPath(r(36.2), alpha0=r(10.0), sweep=r(180.0))
    traj = Planner(mech, lim).follow(path)
    _check_trajectory(traj, lim, mech, path)
    assert len(calls) == 4
    assert any("ruckig does not reproduce" in n for n in traj.notes)
    assert any("slow plan" in n for n in traj.notes)


@pytest.mark.parametrize("frac", [0.38, 0.45, 0.6])
def test_a_moving_start_on_a_short_path_never_runs_past_its_end(frac):
    """A review found a "verified" plan from a moving start on a 2 deg cone that ran 0.08-1.4 x
    the path's length past its end and back (the structured solver has no s <= L, s_dot >= 0
    bounds; sampling clips s, so the dense check saw nothing), and a refusal blaming ruckig.
    Now: a plan whose path speed, sampled densely from its cubics, never goes negative and whose
    path parameter stays in [0, L]; or a refusal naming the solvers and the start state."""
    mech = Mechanism(Geometry.table1())
    lim = ActuatorLimits.from_mm(20.0, 200.0, 2000.0)
    path = ConingPath(r(25.0), alpha0=0.0, sweep=r(2.0))
    d1 = path.bind(mech).sample(np.array([0.0])).dd[0]
    speed = frac * float(np.min(np.asarray(lim.v_max) / np.abs(d1)))
    pl = Planner(mech, lim)
    try:
        plan = pl.parameterise(path, start_state=(speed, 0.0))
    except PlanningError as exc:
        assert exc.constraint != "ruckig tracking", str(exc)
        assert "cannot brake to rest within the path" in str(exc), str(exc)
        with pytest.raises(PlanningError):
            pl.follow(path, start_state=(speed, 0.0))
        return
    prof = plan.profile
    t = np.linspace(0.0, prof.duration, 20001)
    # s(t) by the profile's own cubics without the clipping of sample_time_profile
    k = np.clip(np.searchsorted(prof.t, t, side="right") - 1, 0, prof.t.size - 2)
    tau = t - prof.t[k]
    s = prof.s[k] + prof.sd[k] * tau + prof.sdd[k] * tau**2 / 2 + prof.sigma[k] * tau**3 / 6
    assert np.all(np.diff(s) >= -1e-12 * path.length) and s.max() <= path.length * (1 + 1e-9)
    traj = pl.follow(path, start_state=(speed, 0.0))
    _check_trajectory(traj, lim)

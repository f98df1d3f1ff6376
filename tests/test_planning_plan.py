"""planning.plan: the plan of a path and its refinement until it holds its limits between the nodes.

Independent checks: a re-sampling of the plan at random times with the exact path derivatives,
a fine s-grid for the v/a plan, finite differences and inverse kinematics of the plan's ticks,
the v/a optimum as a lower bound, and the limits.
"""
from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import Payload, PropellerLoad, actuator_forces
from thrustvec_opt.planning import (
    ActuatorLimits,
    ConingPath,
    GreatCirclePath,
    Planner,
    PlanningError,
    StartState,
    WaypointPath,
)
from thrustvec_opt.planning.forces import ForceModel
from thrustvec_opt.planning.jerk import sample_time_profile
from thrustvec_opt.planning.plan import force_limited_va
from thrustvec_opt.planning.topp import solve_topp

r = math.radians
LIM = ActuatorLimits.from_mm(50, 200, 2000)


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.table1())


@pytest.fixture(scope="module")
def planner(mech):
    return Planner(mech, LIM)


# ----------------------------------------------------------------------------- limits between the nodes
def test_plan_holds_its_limits_at_random_times_between_the_nodes(mech, planner):
    path = WaypointPath([(0.0, r(10)), (r(90), r(30)), (r(200), r(20)), (r(300), r(32))])
    plan = planner.parameterise(path)
    t = np.sort(np.random.default_rng(7).uniform(0.0, plan.duration, 20000))
    s, sd, sdd, sddd = sample_time_profile(plan.profile, t)
    P = path.bind(mech).sample(s)
    quantities = {"v_max": P.dd * sd[:, None], "a_max": P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None],
                  "j_max": P.dd * sddd[:, None] + 3 * P.ddd * (sd * sdd)[:, None] + P.dddd * (sd**3)[:, None]}
    for name, q in quantities.items():
        assert np.max(np.abs(q) / np.asarray(LIM.field(name))) <= 1 + 1e-9, name
    # the jerk stage never beats the v/a optimum (a relaxation of it)
    assert plan.duration >= plan.va.duration


def test_va_stage_holds_its_limits_between_the_nodes(mech, planner):
    # the first generation exceeded a_max by 1.1-6.9 % between the nodes on ordinary paths
    path = WaypointPath([(r(84), r(9)), (r(91), r(15)), (r(140), r(17))])
    va = planner.parameterise(path, jerk=False).profile
    s = np.linspace(0.0, path.length, 40001)
    P = path.bind(mech).sample(s)
    k = np.clip(np.searchsorted(va.s, s, side="right") - 1, 0, va.s.size - 2)
    b = np.maximum(va.b[k] + 2 * va.a[k] * (s - va.s[k]), 0.0)
    acc = np.abs(P.dd * va.a[k][:, None] + P.ddd * b[:, None]) / np.asarray(LIM.a_max)
    vel = np.abs(P.dd) * np.sqrt(b)[:, None] / np.asarray(LIM.v_max)
    assert acc.max() <= 1 + 1e-9 and vel.max() <= 1 + 1e-9


# ----------------------------------------------------------------------------- moving starts
def test_a_start_above_the_planning_limits_is_refused_up_front(mech):
    # between the planning limit (the actuator's less ruckig's margin) and the actuator's own;
    # at 10 mm/s v_max binds long before a_max on this cone
    lim = ActuatorLimits.from_mm(10, 200, 2000)
    slow_rate = Planner(mech, lim, rate=100.0)
    path = ConingPath(r(25), sweep=r(300))
    P0 = path.bind(mech).sample([0.0])
    over = 1.0 + 0.5 * (lim.v_max[0] / slow_rate.plan_limits.v_max[0] - 1.0)   # halfway into the margin
    sd = over * min(v / abs(d) for v, d in zip(slow_rate.plan_limits.v_max, P0.dd[0]) if d)
    with pytest.raises(PlanningError, match="planning limit v_max") as exc:
        slow_rate.follow(path, start_state=StartState(sd, 0.0))
    assert exc.value.constraint == "v_max"
    # below the planning limit it plans (at the limit itself, with no deceleration and d' growing
    # along the cone, no jerk-limited plan can hold v_max)
    ok = slow_rate.follow(path, start_state=StartState(0.95 * sd / over, 0.0))
    assert ok.planned_verification.max_ratio <= 1 + 1e-9


# ----------------------------------------------------------------------------- chatter
@pytest.mark.slow
def test_a_cruise_dominated_slew_is_not_slowed_by_chatter():
    # at 5 mm/s the slew is a long cruise at v_max; the jerk limit adds only its phases at the
    # two ends (a_max / j_max = 0.1 s each), so the plan must stay next to the v/a optimum (a
    # lower bound). With node-only limits the plan chattered and came out 6.7 % above it.
    mech = Mechanism(Geometry.table1())
    path = GreatCirclePath((r(40), r(30)), (r(220), r(30)))
    pl = Planner(mech, ActuatorLimits.from_mm(5, 200, 2000))
    va = pl.parameterise(path, jerk=False).duration
    plan = pl.parameterise(path)
    assert va > 20.0  # really cruise-dominated
    assert va <= plan.duration <= va + 4 * 0.1


# ----------------------------------------------------------------------------- the ticks
def test_the_ticks_of_a_plan_are_its_states_on_the_control_grid(mech, planner):
    path = ConingPath(r(25), alpha0=r(30), sweep=r(120))
    plan = planner.parameterise(path)
    dt = planner.dt
    t, s, d, v, a, u = plan.ticks(dt)
    np.testing.assert_allclose(np.diff(t), dt, rtol=1e-12)
    assert t[-1] >= plan.duration - 1e-12 and t[-2] < plan.duration
    assert s[0] == 0.0 and s[-1] == pytest.approx(path.length, rel=1e-12)
    # the strokes are the inverse kinematics of the planned attitudes
    np.testing.assert_allclose(mech.inverse_chart(u), d, atol=1e-12)
    # velocity and acceleration are the strokes' time derivatives: the central difference of v
    # is the mean of a over +-dt, which a jump |dj| <= 2 j_max of the piecewise-constant jerk
    # moves by at most |dj| dt / 4 from a(t); for d the same error is O(j_max dt^2)
    j = max(LIM.j_max)
    np.testing.assert_allclose((d[2:] - d[:-2]) / (2 * dt), v[1:-1], atol=j * dt**2)
    np.testing.assert_allclose((v[2:] - v[:-2]) / (2 * dt), a[1:-1], atol=j * dt / 2 * (1 + 1e-6))
    # at rest at the end
    np.testing.assert_allclose(v[-1], 0.0, atol=1e-9)


def test_the_force_limited_va_optimum_is_slower_and_holds_f_max_at_its_nodes():
    # fast limits on the paper's geometry (as tests/test_dynamics_planning.py): inertia matters
    mech = Mechanism(Geometry.paper())
    fast = ActuatorLimits(0.25, 4.0, 100.0)
    path = GreatCirclePath((0.3, r(30)), (0.3 + math.pi * 0.8, r(25)))
    payload = Payload(mass=0.6)
    load = PropellerLoad(thrust=3.0, torque=0.05, spin_rate=600.0, rotor_inertia=5e-5)
    model = ForceModel(mech, payload, load)
    samples = path.bind(mech).sample(np.linspace(0.0, path.length, 201))
    kin = solve_topp(samples, fast)
    # the forces of the kinematic optimum at its nodes, by the inverse dynamics directly
    b, a = kin.b, np.append(kin.a, 0.0)
    state = SimpleNamespace(chart=samples.u, velocity=samples.dd * np.sqrt(b)[:, None],
                            acceleration=samples.dd * a[:, None] + samples.ddd * b[:, None])
    peak = np.abs(actuator_forces(mech, payload, load, state)).max(axis=0)
    lim = dataclasses.replace(fast, f_max=tuple(0.85 * peak))
    forced = force_limited_va(samples, kin, StartState(), lim, model)
    assert forced.duration > kin.duration * 1.01
    # node times of its own b: t_k+1 - t_k = 2 h / (sqrt b_k + sqrt b_k+1)
    rb = np.sqrt(forced.b)
    np.testing.assert_allclose(np.diff(forced.t), 2 * np.diff(samples.s) / (rb[:-1] + rb[1:]), rtol=1e-12)
    assert forced.solve_time >= kin.solve_time and "force limits" in forced.status
    # f_max holds at the nodes, measured by the inverse dynamics (not the planner's coefficients)
    a = np.append(forced.a, 0.0)
    state = SimpleNamespace(chart=samples.u, velocity=samples.dd * rb[:, None],
                            acceleration=samples.dd * a[:, None] + samples.ddd * forced.b[:, None])
    f = actuator_forces(mech, payload, load, state)
    assert np.all(np.abs(f[:-1]) <= np.asarray(lim.f_max) * (1 + 1e-6))


def test_a_plan_whose_ticks_would_not_fit_in_memory_is_refused_before_its_jerk_stage(mech, monkeypatch):
    # issue 24, item 7: memory is estimated from the tick count before the work (the v/a optimum's
    # ticks, a lower bound) and a request that cannot fit is refused naming what would; the rate
    # it names (with room for the jerk stage's longer plan) then plans
    import re

    from thrustvec_opt.errors import ResourceLimitError
    from thrustvec_opt.planning import plan as plan_module
    from thrustvec_opt.util import resources

    path = ConingPath(r(25))
    fixed = plan_module.DENSE_BLOCK * plan_module.BYTES_PER_DENSE_SAMPLE
    budget = fixed + 10 * 1024**2   # room for ~5000 ticks: the 7.1 s plan at 1 kHz does not fit
    monkeypatch.setattr(resources, "available_memory", lambda: budget / resources.MEMORY_SHARE)
    calls = []
    monkeypatch.setattr(plan_module, "solve_jerk", lambda *a, **k: calls.append(1))
    with pytest.raises(ResourceLimitError, match="ticks at 1000 Hz.*would need.*of memory") as exc:
        Planner(mech, LIM).follow(path)
    assert not calls   # refused before the jerk stage
    rate = float(re.search(r"a control rate of at most ([\d.e+]+) Hz", str(exc.value)).group(1))
    assert 500.0 < rate < 1000.0
    monkeypatch.undo()
    monkeypatch.setattr(resources, "available_memory", lambda: budget / resources.MEMORY_SHARE)
    traj = Planner(mech, LIM, rate=rate / 1.2).follow(path)
    assert traj.verification.ok()

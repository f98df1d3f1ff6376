"""planning.start: the start state of a plan, its stroke rates, its check and its fit to a
running motion.

Expected values from independent sources: finite differences of the strokes along the path
(v = d(d)/dt, a = d(v)/dt for s(t) = s_dot t + s_ddot t^2 / 2), a stroke state built by hand
from the path's derivatives, and the limits.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, ConingPath, GreatCirclePath, Planner, PlanningError, StartState
from thrustvec_opt.planning.start import as_start_state, check_start, fit_start, start_rates

r = math.radians
LIM = ActuatorLimits(0.05, 0.2, 2.0)


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


@pytest.fixture(scope="module")
def planner(mech):
    return Planner(mech, LIM)


def test_a_moving_start_over_the_limits_is_refused_before_solving(mech, planner):
    path = ConingPath(r(25), sweep=r(90))
    with pytest.raises(PlanningError, match=r"a_max\[d") as exc:
        planner.follow(path, start_state=StartState(0.05, 100.0))
    assert exc.value.s == 0.0


def test_the_start_rates_are_the_strokes_time_derivatives(mech):
    # s(t) = sd t + sdd t^2 / 2 along a cone: the strokes d(s(t)) differentiated numerically
    bound = ConingPath(r(25), alpha0=r(30), sweep=r(90)).bind(mech)
    sd, sdd, h = 0.4, -0.7, 1e-4
    t = np.array([-h, 0.0, h])
    d = bound.sample(sd * t + sdd * t**2 / 2).d  # the cone's jets extend smoothly to s < 0
    vel, acc = start_rates(bound, StartState(sd, sdd))
    np.testing.assert_allclose(vel, np.abs((d[2] - d[0]) / (2 * h)), rtol=1e-7)
    np.testing.assert_allclose(acc, np.abs((d[2] - 2 * d[1] + d[0]) / h**2), rtol=1e-4)


def test_a_start_within_the_limits_passes_and_at_rest_is_never_checked(mech):
    bound = ConingPath(r(25), sweep=r(90)).bind(mech)
    check_start(bound, StartState(), ActuatorLimits(1e-5, 1e-4, 2.0))  # at rest, at the floors: nothing to exceed
    lim = ActuatorLimits(0.05, 100.0, 2000.0)  # a_max out of the way: v_max binds
    vel, _ = start_rates(bound, StartState(1.0, 0.0))
    sd = 0.999 * min(v / q for v, q in zip(lim.v_max, vel) if q)  # just below v_max on the binding axis
    check_start(bound, StartState(sd, 0.0), lim)
    with pytest.raises(PlanningError, match=r"v_max\[d") as exc:
        check_start(bound, StartState(sd / 0.999 * 1.001, 0.0), lim)
    assert exc.value.s == 0.0 and "coning" in str(exc.value)


def test_the_start_arguments_become_one_start_state():
    assert as_start_state() == StartState(0.0, 0.0)
    assert as_start_state(start_speed=0.5) == StartState(0.5, 0.0)
    assert as_start_state((0.5, -1.0)) == StartState(0.5, -1.0)
    st = StartState(0.2, 0.1)
    assert as_start_state(st) is st
    with pytest.raises(PlanningError, match="not both") as exc:
        as_start_state(st, 0.3)
    assert exc.value.constraint == "start state"
    with pytest.raises(PlanningError, match="a pair"):
        as_start_state("fast")
    with pytest.raises(PlanningError, match=">= 0"):
        as_start_state((-0.1, 0.0))


def test_the_fit_recovers_a_motion_along_the_path_and_refuses_one_across_it(mech):
    path = GreatCirclePath((r(40), r(20)), (r(100), r(25)))
    bound = path.bind(mech)
    P = bound.sample([0.0])
    u0 = P.u[0]
    sd, sdd = 0.3, -0.2
    # the stroke state of that path motion, by hand: v = d' sd, a = d' sdd + d'' sd^2
    v = P.dd[0] * sd
    a = P.dd[0] * sdd + P.ddd[0] * sd**2
    fit = fit_start(bound, u0, v, a, LIM)
    assert fit.speed == pytest.approx(sd, rel=1e-12) and fit.acceleration == pytest.approx(sdd, rel=1e-9)
    # a velocity across the path (perpendicular to d' in stroke space) is not along it
    across = np.array([-P.dd[0][1], P.dd[0][0]]) * (LIM.v_max[0] / np.linalg.norm(P.dd[0]))
    with pytest.raises(PlanningError, match="not along the new path") as exc:
        fit_start(bound, u0, across, np.zeros(2), LIM)
    assert exc.value.constraint == "path start"
    # backwards along it is not a start either (s_dot >= 0)
    with pytest.raises(PlanningError, match="not along the new path"):
        fit_start(bound, u0, -v, a, LIM)
    # and the path must start at the current attitude
    with pytest.raises(PlanningError, match="away from the current attitude"):
        fit_start(bound, u0 + 1e-6, v, a, LIM)

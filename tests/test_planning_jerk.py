"""planning.jerk: the jerk-limited time parameterisation.

Independent checks: the first generation's time-domain NLP (``solve_jerk_limited``) as the slow
reference (within 1 %, never below the v/a optimum), and the profile's own calculus -- the
sampled s_dot, s_ddot, s_dddot are the derivatives of the sampled s (central differences).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from oracles.topp_nlp import solve_jerk_limited

from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner, WaypointPath
from thrustvec_opt.planning.jerk import intervals_for, sample_time_profile

r = math.radians
LIM = ActuatorLimits.from_mm(50, 200, 2000)


@pytest.fixture(scope="module")
def mech(table1_mech):
    return table1_mech


@pytest.fixture(scope="module")
def planner(table1_mech):
    return Planner(table1_mech, LIM)


def test_sampled_profile_is_its_own_derivative(planner):
    plan = planner.parameterise(GreatCirclePath((r(40), r(20)), (r(100), r(25))))
    prof = plan.profile
    h = 1e-6
    # inside the intervals (away from the nodes, where s_ddot is only continuous)
    tau = np.diff(prof.t)
    t = prof.t[:-1] + tau * np.linspace(0.2, 0.8, 7)[:, None]
    t = t.ravel()
    s0, sd0, sdd0, sddd0 = sample_time_profile(prof, t)
    sp, sdp, sddp, _ = sample_time_profile(prof, t + h)
    sm, sdm, sddm, _ = sample_time_profile(prof, t - h)
    np.testing.assert_allclose((sp - sm) / (2 * h), sd0, atol=1e-7 * max(1.0, sd0.max()))
    np.testing.assert_allclose((sdp - sdm) / (2 * h), sdd0, atol=1e-6 * max(1.0, np.abs(sdd0).max()))
    np.testing.assert_allclose((sddp - sddm) / (2 * h), sddd0, atol=1e-4 * max(1.0, np.abs(sddd0).max()))
    # at rest at both ends, on the path from 0 to its length
    s_end, sd_end, sdd_end, _ = sample_time_profile(prof, np.array([0.0, prof.t[-1]]))
    assert s_end[0] == pytest.approx(0.0, abs=1e-12) and sd_end == pytest.approx([0.0, 0.0], abs=1e-9)
    assert sdd_end == pytest.approx([0.0, 0.0], abs=1e-6)


def test_intervals_resolve_the_shortest_jerk_phase(planner):
    lim = planner.plan_limits
    phase = min(a / j for a, j in zip(lim.a_max, lim.j_max))
    for duration in (0.5, 2.0, 8.0, 100.0):
        n = intervals_for(duration, lim)
        assert n % 20 == 0 and 60 <= n <= 400
        if 60 < n < 400:
            assert duration / n <= 0.25 * phase + 1e-12   # four intervals per jerk phase at least


@pytest.mark.slow
@pytest.mark.parametrize("path", [GreatCirclePath((r(40), r(30)), (r(220), r(30))),
                                  WaypointPath([(r(84), r(9)), (r(91), r(15)), (r(140), r(17))])],
                         ids=["slew", "spline"])
def test_jerk_stage_is_within_one_percent_of_the_reference_nlp(mech, planner, path):
    plan = planner.parameterise(path)
    bound = path.bind(mech)
    # the first generation's time-domain NLP with the same limits the planner plans with
    ref = solve_jerk_limited(bound, planner.plan_limits, plan.va, intervals=plan.intervals)
    assert plan.va.duration <= plan.duration
    assert abs(plan.duration / ref.duration - 1) <= 0.01
    # sanity of the reference: at the nodes it is within its limits too
    s, sd, sdd, _ = sample_time_profile(ref, ref.t)
    assert np.all(sd >= -1e-9)



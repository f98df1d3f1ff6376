"""planning.margins: the limits a plan keeps below the actuators' so that ruckig reproduces it.

Expected values by hand from the rule: j_max (1 - 1e-3), a_max - 0.05 j_max dt and
v_max - 0.05 j_max dt^2, neither below 98 % of the limit; f_max (1 - 2e-6).
"""
from __future__ import annotations

import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, Planner
from thrustvec_opt.planning.margins import FORCE_MARGIN, planning_limits, ruckig_margins


def test_the_margins_at_one_kilohertz_by_hand():
    m = ruckig_margins(ActuatorLimits((0.05, 0.04), (0.2, 0.3), (2.0, 20.0)), 1e-3)
    assert m.j_max == pytest.approx((1.998, 19.98), rel=1e-12)
    assert m.a_max == pytest.approx((0.1999, 0.299), rel=1e-12)
    assert m.v_max == pytest.approx((0.0499999, 0.039999), rel=1e-12)
    assert m.f_max is None


def test_at_a_slow_rate_the_margins_stop_at_two_per_cent():
    # at 10 Hz, 0.05 j_max dt = 0.1 m/s^2 would take half of a_max: capped at 0.98 a_max
    m = ruckig_margins(ActuatorLimits(0.05, 0.2, 20.0), 0.1)
    assert m.a_max == pytest.approx((0.196, 0.196), rel=1e-15)
    assert m.v_max == pytest.approx((0.049, 0.049), rel=1e-15)  # 0.05 - 0.01 < 0.049
    assert m.j_max == pytest.approx((19.98, 19.98), rel=1e-15)


def test_the_planning_limits_add_the_force_margin():
    lim = ActuatorLimits(0.05, 0.2, 2.0, f_max=(40.0, 30.0))
    pl = planning_limits(lim, 1e-3)
    assert FORCE_MARGIN == 2e-6
    assert pl.f_max == pytest.approx((40.0 * (1 - 2e-6), 30.0 * (1 - 2e-6)), rel=1e-15)
    kin = ruckig_margins(lim, 1e-3)
    assert (pl.v_max, pl.a_max, pl.j_max) == (kin.v_max, kin.a_max, kin.j_max)
    no_force = ActuatorLimits(0.05, 0.2, 2.0)
    assert planning_limits(no_force, 1e-3) == ruckig_margins(no_force, 1e-3)


def test_the_planner_plans_with_them():
    lim = ActuatorLimits(0.05, 0.2, 2.0, f_max=(40.0, 30.0))
    pl = Planner(Mechanism(Geometry.paper()), lim, rate=250.0)
    assert pl.plan_limits == planning_limits(lim, 1 / 250.0)

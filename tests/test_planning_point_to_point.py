"""planning.point_to_point: the workspace check of ruckig's direct motion, and the detours.

Independent check: every tick and every one of ruckig's dense samples between the ticks taken
through forward kinematics and the workspace margins (brute force), against the scan that
evaluates only where a margin comes near zero.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import ActuatorLimits, ChartConstraints, GreatCirclePath, WaypointPath
from thrustvec_opt.planning.enforce import ruckig_motion
from thrustvec_opt.planning.point_to_point import detour_candidates, leaves_workspace
from thrustvec_opt.planning.workspace import WorkspaceModel

r = math.radians
LIM = ActuatorLimits(0.05, 0.2, 2.0)
DT = 1e-3


class Wall(ChartConstraints):
    """A test-only constraint: the chart coordinate n_y stays below ``c``."""

    names = ("wall",)

    def __init__(self, c):
        self.c = c

    def evaluate_chart(self, u):
        return (self.c - np.asarray(u)[..., 1])[..., None]


@pytest.fixture(scope="module")
def motion():
    mech = Mechanism(Geometry.paper())
    u0, u1 = attitude.euler_to_chart(0.0, r(24)), attitude.euler_to_chart(r(120), r(24))
    m = ruckig_motion(mech.inverse_chart(u0), np.zeros(2), np.zeros(2), LIM, DT, target=mech.inverse_chart(u1))
    ticks = mech.forward(m.position, guess=np.linspace(u0, u1, m.time.size)).chart
    k = np.clip(np.floor(m.dense_time / DT + 1e-9).astype(int), 0, m.time.size - 1)
    dense = mech.forward(m.dense_position, guess=ticks[k]).chart
    return mech, m, u0, u1, ticks, dense


def test_a_motion_that_stays_inside_reports_the_true_smallest_margin(motion):
    mech, m, u0, u1, ticks, dense = motion
    top = max(ticks[:, 1].max(), dense[:, 1].max())
    ws = WorkspaceModel(mech, Wall(top + 1e-4))  # the wall just above the motion's highest n_y
    problem, chart, (val, name, when) = leaves_workspace(mech, ws, m, u0, u1, DT)
    assert problem is None
    np.testing.assert_allclose(chart, ticks, atol=1e-9)  # Newton's tolerance, other guesses
    brute = min(ws.evaluate(ticks).min(), ws.evaluate(dense).min())
    assert name == "wall" and val == pytest.approx(brute, abs=1e-9) and val == pytest.approx(1e-4, rel=1e-4)
    k = int(np.argmax(dense[:, 1]))
    assert when == pytest.approx(m.dense_time[k], abs=DT)


def test_a_motion_that_crosses_the_wall_is_named_where_it_does(motion):
    mech, m, u0, u1, ticks, dense = motion
    ws = WorkspaceModel(mech, Wall(ticks[:, 1].max() - 1e-3))
    problem, chart, margin = leaves_workspace(mech, ws, m, u0, u1, DT)
    assert chart is None and margin is None
    assert problem.startswith("constraint wall violated (margin -0.001") and "near t=" in problem
    t_peak = m.time[int(np.argmax(ticks[:, 1]))]
    assert f"t={t_peak:.4g} s" in problem


def test_a_dip_between_two_ticks_is_seen_through_the_dense_samples(motion):
    # the wall between the highest tick and the highest dense sample: only the samples between
    # the ticks cross it
    mech, m, u0, u1, ticks, dense = motion
    hi_tick, hi_dense = ticks[:, 1].max(), dense[:, 1].max()
    assert hi_dense > hi_tick + 1e-12  # the motion's highest point lies between two ticks
    ws = WorkspaceModel(mech, Wall(0.5 * (hi_tick + hi_dense)))
    assert ws.evaluate(ticks).min() > 0.0
    problem, _, _ = leaves_workspace(mech, ws, m, u0, u1, DT)
    assert problem is not None and "wall" in problem


def test_the_detours_are_a_great_circle_then_via_home():
    rest, goal = (r(10), r(24)), (r(120), r(24))
    cands = detour_candidates(rest, goal)
    assert [label for label, _ in cands] == ["great circle", "via home"]
    circle, via = (make() for _, make in cands)
    assert isinstance(circle, GreatCirclePath) and isinstance(via, WaypointPath)
    for path in (circle, via):
        ends = attitude.chart_to_axis(path.jets([0.0, path.length])[0])
        np.testing.assert_allclose(ends, attitude.euler_to_axis(*np.array([rest, goal]).T), atol=1e-12)
    np.testing.assert_allclose(np.asarray(via.waypoints)[1], (0.0, 0.0))
    # from the home pose there is nothing to go around: the great circle only
    assert [label for label, _ in detour_candidates((0.0, 0.0), goal)] == ["great circle"]

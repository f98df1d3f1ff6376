"""planning.workspace: the planner's constraint interface (ChartConstraints) and its adapter."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, InputTypeError, Mechanism
from thrustvec_opt.analysis.constraints import ConstraintSet, DeviceLimits
from thrustvec_opt.planning import ActuatorLimits, ChartConstraints, Planner, WorkspaceModel


def test_constraint_set_follows_the_protocol():
    cs = ConstraintSet(Geometry.paper(), DeviceLimits())
    assert isinstance(cs, ChartConstraints)
    g = cs.evaluate_chart(np.zeros((3, 2)))
    assert g.shape == (3, len(cs.names)) and np.all(g > 0)  # home is feasible


def test_an_object_without_the_interface_is_refused_by_name():
    class Wrong:
        names = ("x",)

    with pytest.raises(InputTypeError, match="ChartConstraints protocol.*Wrong"):
        WorkspaceModel(Mechanism(), Wrong())
    with pytest.raises(InputTypeError, match="ChartConstraints"):
        Planner(Mechanism(), ActuatorLimits.from_mm(50, 200, 2000), constraints=Wrong())


def test_home_bar_directions_match_the_posed_mechanism():
    # the constraint set reads the home bar directions from the closed form; a second source
    # is the posed mechanism's joint positions at home
    for geom in (Geometry.paper(), Geometry.table1()):
        cs = ConstraintSet(geom, DeviceLimits())
        pose = Mechanism(geom).pose_chart(np.zeros(2))
        bars = pose.bulkhead_joints - pose.spherical_joints
        bars /= np.linalg.norm(bars, axis=-1, keepdims=True)
        np.testing.assert_allclose(np.array(cs._home_dirs), bars, atol=1e-14)


class Wall(ChartConstraints):
    """A test-only constraint: the chart coordinate n_x stays below ``c``."""

    names = ("wall",)

    def __init__(self, c):
        self.c = c

    def evaluate_chart(self, u):
        return (self.c - np.asarray(u)[..., 0])[..., None]


def test_the_strided_scan_finds_the_smallest_margin_where_it_comes_near_zero():
    # a motion whose n_x rises to a peak and falls again; the wall 1e-3 above (or below) the peak
    t = np.linspace(0.0, 1.0, 1001)
    u = np.column_stack([0.3 * np.sin(np.pi * t) ** 2, 0.05 * t])
    peak = int(np.argmax(u[:, 0]))
    for c in (u[peak, 0] + 1e-3, u[peak, 0] - 1e-3):
        ws = WorkspaceModel(Mechanism(), Wall(c))
        every = ws.evaluate(u)  # independent: every point evaluated
        val, name, when = ws.scan(u, t)
        assert val == float(every.min()) and name == "wall" and when == t[peak]
        best, idx = ws.scan(u, t, with_stretches=True)
        assert best == (val, name, when) and peak in idx
        # the second pass looks only near the peak, not at the whole motion
        assert 0 < idx.size < u.shape[0] // 2
        assert ws.scan(u, t, stride=1) == (val, name, when)


def test_far_from_zero_the_scan_reports_a_strided_point_with_the_right_sign():
    t = np.linspace(0.0, 1.0, 1001)
    u = np.column_stack([0.3 * np.sin(np.pi * t) ** 2, 0.05 * t])
    ws = WorkspaceModel(Mechanism(), Wall(0.6))
    val, name, _ = ws.scan(u, t)
    every = ws.evaluate(u)
    assert val >= float(every.min()) > 0.0 and name in ws.names

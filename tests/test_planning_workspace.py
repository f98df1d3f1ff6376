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

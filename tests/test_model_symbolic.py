"""symbolic: the closed-form pose expressions, checked against the joints' own constraints.

Independent facts: the rotation is proper and turns e_z into the axis; every bar has its
length; joint S1 stays in the plane y = 0 and joints S2, S3 in their sliders' radial planes;
the platform's spin is minus its precession (gamma = -alpha, the paper's RS+2PRS property,
here only as an angle of the rotation, not used to build it); home gives zero strokes.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrustvec_opt import Geometry
from thrustvec_opt.model.symbolic import axis_expressions, build_functions, chart_axis, euler_axis

GEOMS = [Geometry.paper(), Geometry.table1()]
SLIDER_ANGLES = np.radians([0.0, 120.0, 240.0])


def _pose(geom, alpha, beta):
    n = [float(ca.evalf(c)) for c in euler_axis(alpha, beta)]
    ex = axis_expressions(ca.SX(n[0]), ca.SX(n[1]), ca.SX(n[2]), geom.parameters)
    return n, {k: np.asarray(ca.evalf(v)) for k, v in ex.items()}


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 2 * math.pi), st.floats(0.0, math.radians(30.0)), st.sampled_from(GEOMS))
def test_pose_satisfies_the_joint_constraints(alpha, beta, geom):
    n, p = _pose(geom, alpha, beta)
    T = p["rotation"]
    np.testing.assert_allclose(T @ T.T, np.eye(3), atol=1e-13)
    assert np.linalg.det(T) == pytest.approx(1.0, abs=1e-13)
    np.testing.assert_allclose(T[:, 2], n, atol=1e-13)  # the platform normal is the axis
    lengths = (geom.l1, geom.l2, geom.l3)
    for i in range(3):
        bar = p["Rj"][:, i] - p["S"][:, i]
        assert np.linalg.norm(bar) == pytest.approx(lengths[i], rel=1e-12)
        # S_i lies in the radial plane of slider i (through the z axis at angle 120 i deg)
        normal = np.array([-math.sin(SLIDER_ANGLES[i]), math.cos(SLIDER_ANGLES[i]), 0.0])
        assert abs(normal @ p["S"][:, i]) < 1e-12
    assert np.all(p["margins"] > 0)


def test_spin_is_minus_precession():
    geom = Geometry.paper()
    for alpha in np.radians([20.0, 135.0, 250.0]):
        _, p = _pose(geom, alpha, math.radians(25.0))
        T = p["rotation"]
        # ZYZ Euler angles of T: (alpha, beta, gamma) with gamma = atan2(T[2,1], -T[2,0])
        gamma = math.atan2(T[2, 1], -T[2, 0])
        assert math.remainder(gamma + alpha, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("geom", GEOMS, ids=lambda g: g.name)
def test_home_has_zero_strokes_and_the_chart_matches_euler(geom):
    fns = build_functions(geom.parameters)
    d, _ = fns.ik_euler(0.0, 0.0)
    np.testing.assert_allclose(np.asarray(d).ravel(), 0.0, atol=1e-15)
    a, b = 1.1, 0.4
    u = np.array([math.cos(a) * math.sin(b), math.sin(a) * math.sin(b)])
    d_e, _ = fns.ik_euler(a, b)
    d_c, _ = fns.ik_chart(u)
    np.testing.assert_allclose(np.asarray(d_c), np.asarray(d_e), atol=1e-15)
    n = [float(ca.evalf(c)) for c in chart_axis(ca.DM(u))]
    assert math.fsum(x * x for x in n) == pytest.approx(1.0, abs=1e-15)

"""Chart paths: stroke derivatives against finite differences, great-circle and coning geometry.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import (
    ConingPath,
    GreatCirclePath,
    WaypointPath,
)


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


# ----------------------------------------------------------------------------- paths
def test_path_stroke_derivatives_match_finite_differences(mech):
    path = WaypointPath([(0.0, 0.3), (1.0, 0.15), (2.5, 0.4), (4.0, 0.2)])
    b = path.bind(mech)
    s = np.linspace(0.05, path.length - 0.05, 9)
    h = 1e-5
    S, Sp, Sm = b.sample(s), b.sample(s + h), b.sample(s - h)
    np.testing.assert_allclose((Sp.d - Sm.d) / (2 * h), S.dd, atol=1e-9)
    np.testing.assert_allclose((Sp.dd - Sm.dd) / (2 * h), S.ddd, atol=1e-8)
    np.testing.assert_allclose((Sp.ddd - Sm.ddd) / (2 * h), S.dddd, atol=1e-7)
    # strokes agree with the mechanism's own inverse kinematics
    np.testing.assert_allclose(S.d, mech.inverse_chart(S.u), atol=1e-14)
    # the spline interpolates the waypoints
    a, be = path.attitude(path.knots)
    np.testing.assert_allclose(attitude.euler_to_chart(a, be), attitude.euler_to_chart(*path.waypoints.T), atol=1e-12)


def test_great_circle_and_coning_geometry():
    gc = GreatCirclePath((0.2, 0.3), (0.2 + math.pi, 0.3))
    assert gc.length == pytest.approx(0.6, rel=1e-12)  # through home: 2 x beta
    a, b = gc.attitude([gc.length / 2])
    assert b[0] == pytest.approx(0.0, abs=1e-12)
    cone = ConingPath(0.4)
    s = np.linspace(0, cone.length, 50)
    assert np.allclose(cone.attitude(s)[1], 0.4)
    assert cone.length == pytest.approx(2 * math.pi * math.sin(0.4))



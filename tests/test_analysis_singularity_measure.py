"""The singularity measure: equal to the SVD form of the Jacobian (a second method), per radian
of tilt, symmetric, differentiable in the geometry, refusing what it cannot measure."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrustvec_opt import Geometry, Mechanism, WorkspaceError
from thrustvec_opt.analysis import singularity_measure as sg
from thrustvec_opt.model import attitude

GEOMS = {"paper": Geometry.paper(), "table1": Geometry.table1()}


def ray(alpha, beta):
    return attitude.euler_to_chart(alpha, beta)


def svd_measure(mech, u):
    """mu from numpy's SVD of jacobian_chart times the tangent frame (a second method)."""
    u = np.asarray(u, dtype=float)
    J = mech.jacobian_chart(u)
    nz = np.sqrt(1 - np.sum(u * u, axis=-1))
    M = np.eye(2) - u[..., :, None] * u[..., None, :] / (1 + nz)[..., None, None]
    s = np.linalg.svd(J @ M, compute_uv=False)
    k = s[..., 1] / s[..., 0]
    return 2 * k / (1 + k * k), s


@pytest.mark.parametrize("name", GEOMS)
@settings(max_examples=40)
@given(a=st.floats(0, 2 * np.pi), b=st.floats(0, np.radians(40.0)))
def test_measure_equals_svd_form(name, a, b):
    mech = Mechanism(GEOMS[name])
    u = ray(a, b)
    mu = sg.singularity_measure(mech, u)
    expected, _ = svd_measure(mech, u)
    assert 0.0 < mu <= 1.0
    assert mu == pytest.approx(expected, abs=1e-12)


def test_tangent_jacobian_is_per_radian_of_tilt():
    # singular values of J_t equal those of d(strokes)/d(rotation angle) along two
    # orthogonal great circles through the attitude, by central differences of inverse()
    mech = Mechanism(GEOMS["paper"])
    a, b, h = 0.7, 0.4, 1e-6
    n0 = attitude.euler_to_axis(a, b)
    e1 = np.array([np.cos(a) * np.cos(b), np.sin(a) * np.cos(b), -np.sin(b)])
    e2 = np.cross(n0, e1)
    cols = []
    for e in (e1, e2):
        dp = mech.inverse_chart((n0 * np.cos(h) + e * np.sin(h))[:2])
        dm = mech.inverse_chart((n0 * np.cos(h) - e * np.sin(h))[:2])
        cols.append((dp - dm) / (2 * h))
    fd = np.stack(cols, axis=-1)
    np.testing.assert_allclose(np.linalg.svd(sg.tangent_jacobian(mech, n0[:2]), compute_uv=False),
                               np.linalg.svd(fd, compute_uv=False), rtol=1e-7)


def test_mirror_symmetry_and_home_value():
    # the mechanism is symmetric under y -> -y, so mu(alpha) = mu(-alpha)
    mech = Mechanism(GEOMS["paper"])
    a = np.linspace(0, np.pi, 13)
    b = np.full_like(a, 0.5)
    np.testing.assert_allclose(sg.singularity_measure(mech, ray(a, b)), sg.singularity_measure(mech, ray(-a, b)),
                               atol=1e-13)
    # at home J_t = J_chart, and its value follows from the SVD of jacobian_chart alone
    expected, _ = svd_measure(mech, np.zeros(2))
    assert sg.singularity_measure(mech, np.zeros(2)) == pytest.approx(expected, abs=1e-14)


def test_measure_expression_accepts_symbolic_geometry():
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", 5)
    fun = ca.Function("mu", [u, p], [sg.measure_expression(u, ca.vertsplit(p))])
    dfun = ca.Function("dmu", [u, p], [ca.jacobian(sg.measure_expression(u, ca.vertsplit(p)), p)])
    g = GEOMS["paper"]
    u0 = ray(1.0, 0.4)
    params = np.array(g.parameters)
    assert float(fun(u0, params)) == pytest.approx(float(sg.singularity_measure(g, u0)), abs=1e-14)
    h = 1e-7
    fd = [(float(fun(u0, params + h * e)) - float(fun(u0, params - h * e))) / (2 * h) for e in np.eye(5)]
    np.testing.assert_allclose(np.asarray(dfun(u0, params)).ravel(), fd, atol=1e-6)
    with pytest.raises(ValueError, match="2x1"):
        sg.measure_expression(ca.SX.sym("u", 3), g.parameters)


def test_unreachable_and_bad_input():
    g = GEOMS["paper"]
    far = ray(0.0, math.radians(70.0))  # beyond the bar-1 fold at 65 deg
    with pytest.raises(WorkspaceError, match="bar 1"):
        sg.singularity_measure(g, far)
    assert sg.singularity_measure(g, far, check=False) == 0.0
    with pytest.raises(WorkspaceError):
        sg.singularity_measure(g, [np.nan, 0.0])
    with pytest.raises(WorkspaceError):
        sg.singularity_measure(g, [0.8, 0.8])
    with pytest.raises(ValueError, match="last dimension"):
        sg.singularity_measure(g, [0.1, 0.1, 0.1])
    assert sg.singularity_measure(g, np.zeros((4, 3, 2))).shape == (4, 3)

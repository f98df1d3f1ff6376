"""Six-DOF loop-closure model: exact Jacobians vs finite differences, agreement with the
closed form, and the implicit-function identity for the input-output Jacobian."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from thrustvec_opt import ConvergenceError, Geometry, Mechanism, WorkspaceError
from thrustvec_opt.model import attitude
from thrustvec_opt.model import loop_closure as lc

GEOMS = {"paper": Geometry.paper(), "table1": Geometry.table1()}
BETA_SAFE = np.radians(36.6)  # inside the type-2-free region of both geometries (docs/singularity.md)


def chart_points(max_beta=BETA_SAFE):
    return st.tuples(st.floats(0.0, 2 * np.pi), st.floats(0.0, max_beta)).map(
        lambda ab: attitude.euler_to_chart(*ab))


def closed_form_pose(mech, u):
    p = mech.pose_chart(np.asarray(u, dtype=float))
    return lc.pose_vector(p.origin, p.rotation), p.strokes


def central_fd(fun, x0, h):
    cols = []
    for k in range(x0.size):
        e = np.zeros_like(x0)
        e[k] = h
        cols.append((fun(x0 + e) - fun(x0 - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("name", GEOMS)
@settings(max_examples=25)
@given(x=st.lists(st.floats(-0.6, 0.6), min_size=6, max_size=6),
       d=st.lists(st.floats(-0.08, 0.08), min_size=2, max_size=2))
def test_jacobians_match_central_differences(name, x, d):
    f = lc.loop_closure_functions(GEOMS[name])
    x = np.array(x) * np.array([0.1, 0.1, 0.1, 1, 1, 1]) + lc.home_pose(GEOMS[name])
    d = np.array(d)
    h = 1e-6
    fd_x = central_fd(lambda xx: np.asarray(f.phi(xx, d)).ravel(), x, h)
    fd_d = central_fd(lambda dd: np.asarray(f.phi(x, dd)).ravel(), d, h)
    np.testing.assert_allclose(np.asarray(f.jac_x(x, d)), fd_x, atol=1e-8)
    np.testing.assert_allclose(np.asarray(f.jac_d(x, d)), fd_d, atol=1e-8)


def test_jacobian_at_exact_home_rotation_matches_differences():
    # theta = 0 exactly is where the Taylor branch of the rotation is used
    g = GEOMS["paper"]
    f = lc.loop_closure_functions(g)
    x = lc.home_pose(g)
    fd = central_fd(lambda xx: np.asarray(f.phi(xx, np.zeros(2))).ravel(), x, 1e-6)
    np.testing.assert_allclose(np.asarray(f.jac_x(x, np.zeros(2))), fd, atol=1e-9)
    np.testing.assert_allclose(np.asarray(f.phi(x, np.zeros(2))).ravel(), 0.0, atol=1e-16)


@settings(max_examples=40)
@given(w=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3), scale=st.sampled_from([1.0, 1e-3, 1e-5, 1e-9, 0.0]))
def test_rotation_matches_scipy_and_round_trips(w, scale):
    import casadi as ca
    th = np.array(w) * scale
    sym = ca.SX.sym("t", 3)
    fun = ca.Function("rot", [sym], [lc.rotation_from_vector(sym)])
    T = np.asarray(fun(th))
    np.testing.assert_allclose(T, Rotation.from_rotvec(th).as_matrix(), atol=1e-15)
    if np.linalg.norm(th) < np.pi - 1e-3:
        np.testing.assert_allclose(lc.rotation_vector(T), th, atol=1e-12)


@pytest.mark.parametrize("name", GEOMS)
@settings(max_examples=30)
@given(u=chart_points())
def test_closed_form_pose_satisfies_loop_closure(name, u):
    mech = Mechanism(GEOMS[name])
    x, d = closed_form_pose(mech, u)
    f = lc.loop_closure_functions(GEOMS[name])
    assert np.max(np.abs(np.asarray(f.phi(x, d)))) < 1e-15


@pytest.mark.parametrize("name", GEOMS)
def test_newton_solve_agrees_with_closed_form(name):
    mech = Mechanism(GEOMS[name])
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2 * np.pi, 200)
    b = np.sqrt(rng.uniform(0, 1, 200)) * BETA_SAFE
    b[0] = 0.0
    u = attitude.euler_to_chart(a, b)
    d = mech.inverse_chart(u)
    res = lc.solve(mech, d)
    assert res.converged.all() and res.residual < 1e-14
    # strokes of the loop-closure solution, through the closed form, reproduce the input
    np.testing.assert_allclose(mech.inverse_chart(res.chart), d, atol=1e-9, rtol=0)
    np.testing.assert_allclose(attitude.angle_between(res.axis, attitude.chart_to_axis(u)), 0.0, atol=1e-10)
    # the paper's zero-twist result (gamma = -alpha) comes out of the loop closure by itself:
    # the rotation vector of a zero-twist tilt is horizontal
    np.testing.assert_allclose(res.x[:, 5], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", GEOMS)
@settings(max_examples=30)
@given(u=chart_points())
def test_implicit_function_identity(name, u):
    g = GEOMS[name]
    mech = Mechanism(g)
    f = lc.loop_closure_functions(g)
    x, d = closed_form_pose(mech, u)
    A, B, P = (np.asarray(fn) for fn in (f.jac_x(x, d), f.jac_d(x, d), f.axis_jac(x)))
    du_dd = -P @ np.linalg.solve(A, B)
    np.testing.assert_allclose(du_dd @ mech.jacobian_chart(u), np.eye(2), atol=1e-9)


def test_solve_is_vectorised_and_rejects_bad_input():
    mech = Mechanism(GEOMS["paper"])
    d = np.zeros((3, 4, 2))
    res = lc.solve(mech, d)
    assert res.x.shape == (3, 4, 6) and res.chart.shape == (3, 4, 2) and res.converged.shape == (3, 4)
    with pytest.raises(WorkspaceError, match="finite"):
        lc.solve(mech, [np.nan, 0.0])
    with pytest.raises(ValueError, match="last dimension"):
        lc.solve(mech, [0.0, 0.0, 0.0])
    # strokes far beyond any closure: bar 2 would have to stretch 0.5 m
    with pytest.raises(ConvergenceError) as info:
        lc.solve(mech, [0.5, -0.5])
    assert info.value.residual > 1e-3

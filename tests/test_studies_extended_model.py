"""The extended parametric model (issue 9): the closed form at nominal values, an independent
Euler-angle solve of the perturbed mechanism, forward/inverse round trips and exact Jacobians."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from calibration_helpers import perturbed
from scipy import optimize

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.errors import GeometryError, ShapeError, WorkspaceError
from thrustvec_opt.model import attitude
from thrustvec_opt.studies.extended_model import (
    EXTENDED_PARAMETER_NAMES,
    PARAMETER_INDEX,
    ExtendedModel,
    axis_tilt,
    extended_expressions,
    nominal_parameters,
    tilt_expression,
)


@pytest.fixture(scope="module")
def model():
    return ExtendedModel()


def _grid():
    a = np.radians([0.0, 47.0, 127.5, 200.0, 232.7, 300.0, 350.0])
    b = np.radians([0.0, 12.0, 25.0, 36.6, 8.0, 33.0, 20.0])
    return a, b



def _reference_strokes(p, alpha, beta):
    """Independent solve of the same physical mechanism: ZYZ Euler rotation (paper eq. 1) with a
    free spin gamma, origin free, by scipy on the raw constraint equations."""
    l1, l2, l3, r, R, o2, o3, th2, th3, ph2, ph3, tx, ty, az = p
    th = (0.0, 2 * np.pi / 3 + th2, 4 * np.pi / 3 + th3)
    ph = (0.0, 2 * np.pi / 3 + ph2, 4 * np.pi / 3 + ph3)

    def rz(x):
        return np.array([[np.cos(x), -np.sin(x), 0], [np.sin(x), np.cos(x), 0], [0, 0, 1]])

    def ry(x):
        return np.array([[np.cos(x), 0, np.sin(x)], [0, 1, 0], [-np.sin(x), 0, np.cos(x)]])

    def joints(x):
        T = rz(alpha) @ ry(beta) @ rz(x[0])
        return T, [T @ np.array([r * np.cos(f), r * np.sin(f), 0]) + x[1:4] for f in ph]

    def residual(x):
        _, S = joints(x)
        res = [S[i] @ np.array([-np.sin(th[i]), np.cos(th[i]), 0]) for i in range(3)]
        res.append(np.sum((S[0] - np.array([R, 0, 0])) ** 2) - l1**2)
        return res

    x0 = np.array([-alpha, 0.0, 0.0, -math.sqrt(l1**2 - (R - r) ** 2)])
    x, *_ = optimize.fsolve(residual, x0, xtol=1e-14, full_output=True)
    assert np.max(np.abs(residual(x))) < 1e-14
    T, S = joints(x)
    d = []
    zh1 = math.sqrt(l1**2 - (R - r) ** 2)
    for i, (li, oi) in zip((1, 2), ((l2, o2), (l3, o3))):
        h = (S[i] - R * np.array([np.cos(th[i]), np.sin(th[i]), 0])) @ np.array([np.cos(th[i]), np.sin(th[i]), 0])
        z = S[i][2] + math.sqrt(li**2 - h**2)
        d.append(math.sqrt(li**2 - (R - r) ** 2) - zh1 - z + oi)
    m = np.array([tx, ty, math.sqrt(1 - tx**2 - ty**2)])
    return np.array(d), rz(az) @ T @ m


def test_nominal_extended_model_matches_closed_form(model):
    for g in (Geometry.paper(), Geometry.table1()):
        a, b = _grid()
        u = attitude.euler_to_chart(a, b)
        d, h = model.inverse(u, nominal_parameters(g))
        np.testing.assert_allclose(d, Mechanism(g).inverse(a, b), atol=1e-13)
        np.testing.assert_allclose(h, attitude.euler_to_axis(a, b), atol=1e-13)


def test_extended_model_matches_independent_euler_solve(model):
    for seed in range(3):
        p = perturbed(seed=seed)
        a, b = _grid()
        d, h = model.inverse(attitude.euler_to_chart(a, b), p)
        for i in range(a.size):
            d_ref, h_ref = _reference_strokes(p, a[i], b[i])
            np.testing.assert_allclose(d[i], d_ref, atol=1e-11)
            np.testing.assert_allclose(h[i], h_ref, atol=1e-11)


def test_angular_offsets_produce_twist_only_when_asymmetric(model):
    # Symmetric joints: zero twist (the paper's gamma = -alpha); asymmetric: non-zero twist.
    u = attitude.euler_to_chart(np.radians(70.0), np.radians(30.0))
    assert abs(model.pose(u, nominal_parameters())["twist"]) < 1e-14
    assert abs(model.pose(u, nominal_parameters(theta2=0.01))["twist"]) > 1e-4


def test_forward_inverts_inverse_with_offsets(model):
    p = perturbed(seed=4)
    a, b = _grid()
    u = attitude.euler_to_chart(a, b)
    d, h = model.inverse(u, p)
    u_back, h_back = model.forward(d, p)
    np.testing.assert_allclose(u_back, u, atol=1e-12)
    np.testing.assert_allclose(h_back, h, atol=1e-12)


def test_forward_jacobians_match_finite_differences(model):
    p = perturbed(seed=5)
    d = Mechanism(Geometry.paper()).inverse(np.radians([127.5, 232.7]), np.radians([36.6, 20.0]))
    Ju, Jh, _ = model.forward_jacobians(d, p)
    for j in range(len(p)):
        eps = 1e-6 if j < 7 else 1e-6
        pp, pm = p.copy(), p.copy()
        pp[j] += eps
        pm[j] -= eps
        up, hp = model.forward(d, pp)
        um, hm = model.forward(d, pm)
        np.testing.assert_allclose(Ju[..., j], (up - um) / (2 * eps), atol=2e-7, err_msg=EXTENDED_PARAMETER_NAMES[j])
        np.testing.assert_allclose(Jh[..., j], (hp - hm) / (2 * eps), atol=2e-7, err_msg=EXTENDED_PARAMETER_NAMES[j])




def _expressions(u, w, p):
    """extended_expressions evaluated numerically (a CasADi Function of SX symbols)."""
    us, ws, ps = ca.SX.sym("u", 2), ca.SX.sym("w", 4), ca.SX.sym("p", 14)
    e = extended_expressions(us, ws, ps)
    names = ("closure", "strokes", "margins", "sensor")
    f = ca.Function("e", [us, ws, ps], [e[n] for n in names])
    return dict(zip(names, (np.asarray(v).ravel() for v in f(u, w, p))))


def test_closure_unknowns_solve_the_loop_closure(model):
    p = perturbed(seed=6)
    a, b = _grid()
    u = attitude.euler_to_chart(a, b)
    w = model.closure_unknowns(u, p)
    assert w.shape == (a.size, 4)
    d, h = model.inverse(u, p)
    for i in range(a.size):
        e = _expressions(u[i], w[i], p)
        # the four residuals vanish at the returned unknowns (metres and square metres)
        assert np.max(np.abs(e["closure"])) < 1e-13
        assert np.all(e["margins"] >= 0.0)
        np.testing.assert_allclose(e["strokes"], d[i], atol=1e-14)
        np.testing.assert_allclose(e["sensor"], h[i], atol=1e-14)
        assert w[i, 0] == pytest.approx(model.pose(u[i], p)["twist"], abs=1e-15)
    # a shape (..., 2) in, (..., 4) out, the same numbers
    np.testing.assert_array_equal(model.closure_unknowns(u.reshape(7, 1, 2), p).reshape(7, 4), w)


def test_start_state_is_the_nominal_forward_kinematics(model):
    g = Geometry.paper()
    a, b = _grid()
    mech = Mechanism(g)
    offsets = np.array([3e-4, -2e-4])
    p = nominal_parameters(g, o2=offsets[0], o3=offsets[1])
    x0 = model.start_state(mech.inverse(a, b) + offsets, p)
    assert x0.shape == (a.size, 6)
    # the encoder offsets are removed before the nominal FK: the start is the true attitude,
    # without twist, at the closed-form origin (an independent computation: Mechanism.pose)
    np.testing.assert_allclose(x0[:, :2], attitude.euler_to_chart(a, b), atol=1e-12)
    np.testing.assert_array_equal(x0[:, 2], 0.0)
    np.testing.assert_allclose(x0[:, 3:], mech.pose(a, b).origin, atol=1e-12)
    guess = attitude.euler_to_chart(0.3, 0.2)
    np.testing.assert_allclose(model.start_state(mech.inverse(a, b), p, guess=guess)[:, :2],
                               np.broadcast_to(guess, (a.size, 2)), atol=0)


def test_tilt_expression_is_the_tilt_of_the_axis_and_smooth_at_the_pole():
    n = ca.SX.sym("n", 3)
    q = ca.Function("q", [n], [tilt_expression(n), ca.jacobian(tilt_expression(n), n)])
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 2 * np.pi, 50), rng.uniform(0, np.radians(80), 50)
    axes = attitude.euler_to_axis(a, b)
    tilts = axis_tilt(axes)
    # beta (cos alpha, sin alpha), from the Euler angles directly
    np.testing.assert_allclose(tilts, b[:, None] * np.stack([np.cos(a), np.sin(a)], axis=-1), atol=1e-12)
    for k in range(50):
        np.testing.assert_allclose(np.asarray(q(axes[k])[0]).ravel(), tilts[k], atol=1e-12)
    # at the pole the series branch: value 0, derivative the identity in (n_x, n_y)
    value, jac = (np.asarray(v) for v in q([0.0, 0.0, 1.0]))
    np.testing.assert_array_equal(value.ravel(), [0.0, 0.0])
    np.testing.assert_allclose(jac[:, :2], np.eye(2), atol=1e-12)
    # and the two branches meet: just outside the series' range, the same as the atan2 form
    eps = 2e-6
    near = np.array([eps, 0.0, math.sqrt(1 - eps**2)])
    assert float(q(near)[0][0]) == pytest.approx(math.asin(eps), rel=1e-12)


def test_check_parameters_refuses_what_cannot_be_built(model):
    p = model.check_parameters(list(nominal_parameters()))
    assert p.dtype == np.float64 and p.shape == (14,)
    assert nominal_parameters(theta2=0.01)[PARAMETER_INDEX["theta2"]] == 0.01
    with pytest.raises(ShapeError, match=r"shape \(14,\)"):
        model.check_parameters(np.zeros(13))
    with pytest.raises(GeometryError, match="finite"):
        model.check_parameters(nominal_parameters(o2=float("nan")))
    with pytest.raises(GeometryError, match=r"^R=.* m must be > 0"):
        model.check_parameters(nominal_parameters(R=0.0))
    with pytest.raises(GeometryError, match="norm < 1"):
        model.check_parameters(nominal_parameters(tilt_x=0.8, tilt_y=0.6))
    with pytest.raises(WorkspaceError, match="chart point u must be finite"):
        model.closure_unknowns([np.nan, 0.0], nominal_parameters())
    with pytest.raises(WorkspaceError, match="strokes must be finite"):
        model.start_state([np.inf, 0.0], nominal_parameters())

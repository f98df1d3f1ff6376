"""Named workspace constraints: each checked against an independent computation."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis.constraints import (
    ConstraintSet,
    HomeInfeasibleError,
    _segment_distance,
    default_constraints,
)
from thrustvec_opt.analysis.device_limits import Capsule, DeviceLimits
from thrustvec_opt.analysis.singularity import singularity_measure
from thrustvec_opt.model.attitude import euler_to_axis, euler_to_chart

ALL = DeviceLimits(disabled=())


@pytest.fixture(scope="module")
def paper_all():
    return default_constraints(Geometry.paper(), ALL)


@pytest.fixture(scope="module")
def attitudes():
    """Random attitudes well inside the closure region (beta <= 45 deg)."""
    rng = np.random.default_rng(4)
    return rng.uniform(0, 2 * np.pi, 40), rng.uniform(0.0, math.radians(45), 40)


def col(cs, name):
    return cs.names.index(name)


# ---------------------------------------------------------------- parameters
def test_stroke_range_order_rejected_by_geometry():
    with pytest.raises(ValueError, match="stroke"):
        Geometry.paper().replace(stroke_min=0.05, stroke_max=-0.05)


def test_home_violation_names_the_constraint():
    # A motor wider than the joint circle (r = 75 mm) already touches every bar at home.
    big = DeviceLimits(bodies=(Capsule("bigmotor", (0, 0, 0.0), (0, 0, 0.05), 0.08),))
    with pytest.raises(HomeInfeasibleError, match="clearance_bar1_bigmotor") as err:
        default_constraints(Geometry.paper(), big)
    assert err.value.constraint == "clearance_bar1_bigmotor" and err.value.value < 0
    # Bar 1 barely closes at home (l1 - (R - r) = 1 mm) but the margin asks for 2 mm.
    tight = Geometry(l1=0.076, l2=0.14, l3=0.14, r=0.075, R=0.150)
    with pytest.raises(HomeInfeasibleError, match="assembly_bar1"):
        default_constraints(tight, DeviceLimits(assembly_margin=0.002))
    default_constraints(tight, DeviceLimits(assembly_margin=0.0005, cone_limit=math.radians(80)))


# ---------------------------------------------------------------- each constraint vs numpy
def test_assembly_and_stroke_against_mechanism(paper_all, attitudes):
    a, b = attitudes
    g = paper_all.evaluate(a, b)
    mech = Mechanism(Geometry.paper())
    m = mech.margins(a, b)
    d = mech.inverse(a, b)
    geo = Geometry.paper()
    for i in range(3):
        np.testing.assert_allclose(g[:, col(paper_all, f"assembly_bar{i + 1}")],
                                   m[:, i] / (2 * geo.parameters[i]) - ALL.assembly_margin, atol=1e-14)
    np.testing.assert_allclose(g[:, col(paper_all, "stroke_max_d2")], geo.stroke_max - d[:, 0], atol=1e-14)
    np.testing.assert_allclose(g[:, col(paper_all, "stroke_min_d3")], d[:, 1] - geo.stroke_min, atol=1e-14)


def test_assembly_approximates_length_minus_offset():
    # At the closure limit g + margin = (l^2 - h^2) / (2 l) agrees with l - h to first order.
    cs = default_constraints(Geometry.paper(), DeviceLimits(assembly_margin=0.0))
    pose = Mechanism(Geometry.paper()).pose(0.0, math.radians(63.0))  # near bar-1 closure at alpha = 0
    h = abs(pose.spherical_joints[0, 0] - Geometry.paper().R)
    g = cs.evaluate(0.0, math.radians(63.0))[col(cs, "assembly_bar1")]
    assert g == pytest.approx(0.140 - h, rel=0.02)


def test_cone_angle_against_numpy_pose(paper_all, attitudes):
    a, b = attitudes
    g = paper_all.evaluate(a, b)
    mech = Mechanism(Geometry.paper())
    home = mech.pose(0.0, 0.0)
    home_dirs = home.bulkhead_joints - home.spherical_joints
    home_dirs /= np.linalg.norm(home_dirs, axis=-1, keepdims=True)
    pose = mech.pose(a, b)
    bars = pose.bulkhead_joints - pose.spherical_joints
    bars /= np.linalg.norm(bars, axis=-1, keepdims=True)
    housing = np.einsum("nij,kj->nki", pose.rotation, home_dirs)
    theta = np.arccos(np.clip(np.sum(bars * housing, axis=-1), -1, 1))
    L = ALL.cone_limit
    for i in range(3):
        theta_g = np.arccos(math.cos(L) + g[:, col(paper_all, f"cone_S{i + 1}")] * math.sin(L))
        np.testing.assert_allclose(theta_g, theta[:, i], atol=1e-7)


def test_custom_joint_axes_platform_normal():
    # Housing along the platform normal: the cone angle is the angle between bar and spindle.
    lim = DeviceLimits(joint_axes=((0, 0, 1),) * 3, cone_limit=math.radians(60), disabled=())
    cs = default_constraints(Geometry.paper(), lim)
    pose = Mechanism(Geometry.paper()).pose(1.0, 0.5)
    bar = pose.bulkhead_joints[2] - pose.spherical_joints[2]
    theta = math.acos(np.dot(bar, pose.axis) / np.linalg.norm(bar))
    g = cs.evaluate(1.0, 0.5)[col(cs, "cone_S3")]
    assert math.acos(math.cos(lim.cone_limit) + g * math.sin(lim.cone_limit)) == pytest.approx(theta, abs=1e-9)


def brute_segment_distance(p1, q1, p2, q2, n=201):
    """Min over sampled point pairs: a coarse n x n grid, then an n x n grid around its best
    pair (two coarse cells each way), so the sampling step is 1/(n-1)^2 * 4 of a segment."""
    def grid(s, t):
        A = p1 + s[:, None] * (q1 - p1)
        B = p2 + t[:, None] * (q2 - p2)
        d2 = np.sum((A[:, None, :] - B[None, :, :]) ** 2, axis=-1)
        i, j = np.unravel_index(np.argmin(d2), d2.shape)
        return math.sqrt(d2[i, j]), s[i], t[j]
    lin = np.linspace(0, 1, n)
    _, s0, t0 = grid(lin, lin)
    h = 2.0 / (n - 1)
    d, _, _ = grid(np.linspace(max(0, s0 - h), min(1, s0 + h), n), np.linspace(max(0, t0 - h), min(1, t0 + h), n))
    return d


def test_segment_distance_against_sampling():
    sym = [ca.SX.sym(k, 3) for k in "abcd"]
    f = ca.Function("segdist", sym, [_segment_distance(*sym)])
    rng = np.random.default_rng(7)
    cases = [rng.normal(size=(4, 3)) for _ in range(25)]
    base = np.array([[0, 0, 0], [1, 0, 0]], float)
    cases.append(np.vstack([base, base + [0.2, 0.3, 0.0]]))            # parallel, overlapping
    cases.append(np.vstack([base, [[2, 1, 0], [3, 1, 0]]]))             # collinear-ish, disjoint
    cases.append(np.array([[0, 0, 0], [1, 0, 0], [0.5, -1, 0], [0.5, 1, 0]], float))  # crossing
    for p1, q1, p2, q2 in cases:
        exact = float(f(p1, q1, p2, q2))
        brute = brute_segment_distance(p1, q1, p2, q2)
        step = max(np.linalg.norm(q1 - p1), np.linalg.norm(q2 - p2)) * 4 / 200**2 + 1e-12
        assert exact <= brute + 1e-12
        assert brute - exact <= step


def test_clearance_against_sampled_bodies(paper_all, attitudes):
    a, b = attitudes
    a, b = a[:8], b[:8]
    g = paper_all.evaluate(a, b)
    pose = Mechanism(Geometry.paper()).pose(a, b)
    for n in range(a.size):
        T, o = pose.rotation[n], pose.origin[n]
        bars = [(pose.bulkhead_joints[n, i], pose.spherical_joints[n, i]) for i in range(3)]
        for i in range(3):
            for body in ALL.bodies:
                p, q = T @ np.array(body.start) + o, T @ np.array(body.end) + o
                expect = brute_segment_distance(*bars[i], p, q) - (ALL.bar_radius + body.radius + ALL.clearance)
                got = g[n, col(paper_all, f"clearance_bar{i + 1}_{body.name}")]
                assert got == pytest.approx(expect, abs=1e-6)
        for i, j in ((0, 1), (0, 2), (1, 2)):
            expect = brute_segment_distance(*bars[i], *bars[j]) - (2 * ALL.bar_radius + ALL.clearance)
            assert g[n, col(paper_all, f"clearance_bar{i + 1}_bar{j + 1}")] == pytest.approx(expect, abs=1e-6)


def test_singularity_against_singularity_module(paper_all, attitudes):
    a, b = attitudes
    u = euler_to_chart(a, b)
    mu = singularity_measure(Geometry.paper(), u)
    np.testing.assert_allclose(paper_all.evaluate_chart(u)[:, col(paper_all, "singularity")],
                               mu - ALL.singularity_margin, atol=1e-13)


def test_paper_criteria_against_numpy(paper_all, attitudes):
    a, b = attitudes
    g = paper_all.evaluate(a, b)
    pose = Mechanism(Geometry.paper()).pose(a, b)
    bar1 = pose.bulkhead_joints[:, 0] - pose.spherical_joints[:, 0]  # S1 -> R1
    n = euler_to_axis(a, b)
    c1 = bar1[:, 2] / 0.140
    cn = np.sum(bar1 * n, axis=-1) / 0.140
    np.testing.assert_allclose(g[:, col(paper_all, "paper_s5")], (np.cos(b) - c1) / np.sqrt(1 - c1**2), atol=1e-12)
    np.testing.assert_allclose(g[:, col(paper_all, "paper_s5_spindle")], (np.cos(b) - cn) / np.sqrt(1 - cn**2),
                               atol=1e-12)


# ---------------------------------------------------------------- derivatives, embedding, API
def test_jacobian_against_finite_differences(paper_all):
    rng = np.random.default_rng(11)
    a = rng.uniform(0, 2 * np.pi, 12)
    b = rng.uniform(0.02, math.radians(40), 12)
    u = euler_to_chart(a, b)
    J = np.asarray(paper_all.jacobian_chart(u.T)).reshape(len(paper_all.names), -1, 2)
    h = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        fd = (paper_all.evaluate_chart(u + e) - paper_all.evaluate_chart(u - e)) / (2 * h)
        # The exact derivative matches to FD truncation; scale by the constraint's magnitude.
        np.testing.assert_allclose(J[:, :, k].T, fd, rtol=1e-5, atol=1e-7)


def test_jacobian_smooth_at_home(paper_all):
    J = np.asarray(paper_all.jacobian_chart(np.zeros(2)))
    assert np.all(np.isfinite(J))


def test_expressions_embed_into_other_expressions(paper_all):
    w = ca.SX.sym("w", 2)
    u = 0.5 * ca.vertcat(ca.sin(w[0]), w[1] ** 2)  # u as a function of other decision variables
    f = ca.Function("embedded", [w], [paper_all.expressions(u)])
    wv = np.array([0.7, 0.6])
    uv = 0.5 * np.array([math.sin(0.7), 0.36])
    np.testing.assert_allclose(np.asarray(f(wv)).ravel(), paper_all.evaluate_chart(uv), atol=1e-15)
    with pytest.raises(ValueError, match="2x1"):
        paper_all.expressions(ca.SX.sym("x", 3))


def test_unreachable_points_are_violated_not_nan(paper_all):
    g = paper_all.evaluate(0.0, math.radians(75.0))  # bar 1 cannot close
    assert not np.any(np.isnan(g))
    assert g[col(paper_all, "assembly_bar1")] < 0
    assert paper_all.margin(0.0, math.radians(75.0)) < 0


def test_margin_and_active_at_home_and_shapes(paper_all):
    a = np.zeros((3, 4))
    b = np.full((3, 4), 0.3)
    assert paper_all.evaluate(a, b).shape == (3, 4, len(paper_all.names))
    assert paper_all.margin(a, b).shape == (3, 4)
    assert paper_all.active(a, b).shape == (3, 4)


def test_constraint_set_is_cached():
    assert default_constraints(Geometry.paper()) is default_constraints(Geometry.paper(), DeviceLimits())
    assert isinstance(default_constraints(Geometry.table1()), ConstraintSet)

"""Closed-form kinematics against an independent six-DOF loop-closure model and physics."""

import numpy as np
import pytest
from loop_model import LoopModel

from thrustvec_opt import Geometry, Mechanism, WorkspaceError
from thrustvec_opt.model import attitude

# The kinematics are checked over the whole closure-reachable set, so the actuator stroke range
# is widened to let it through (the range check itself is tested separately below).
GEOMETRIES = {
    "paper": Geometry.paper().replace(stroke_min=-0.3, stroke_max=0.3),
    # three different bar lengths (and r != R / 2) so that no symmetry hides an error
    "unequal": Geometry(l1=0.150, l2=0.132, l3=0.161, r=0.071, R=0.148, stroke_min=-0.3, stroke_max=0.3,
                        name="unequal"),
}


def random_reachable(mech, n, rng, beta_max=0.7853981633974483):  # 45 deg
    alpha = rng.uniform(0, 2 * np.pi, 4 * n)
    # sqrt makes the samples uniform over the cap of thrust directions, boundary included
    beta = beta_max * np.sqrt(rng.uniform(0, 1, 4 * n))
    ok = mech.is_reachable(alpha, beta)
    assert ok.sum() >= n
    return alpha[ok][:n], beta[ok][:n]


@pytest.mark.parametrize("name", GEOMETRIES)
def test_closed_form_matches_loop_closure_model(name):
    g = GEOMETRIES[name]
    mech = Mechanism(g)
    model = LoopModel(*g.parameters)
    rng = np.random.default_rng(1)
    alpha, beta = random_reachable(mech, 1000, rng)
    n = attitude.euler_to_axis(alpha, beta)
    expected = model.strokes_of_axis(n, rng=rng)
    got = mech.inverse(alpha, beta)
    assert np.max(np.abs(got - expected)) <= 1e-9


@pytest.mark.parametrize("name", GEOMETRIES)
def test_pose_satisfies_every_loop_closure_equation(name):
    g = GEOMETRIES[name]
    mech = Mechanism(g)
    rng = np.random.default_rng(2)
    alpha, beta = random_reachable(mech, 500, rng)
    p = mech.pose(alpha, beta)
    S, B = p.spherical_joints, p.bulkhead_joints
    lengths = np.linalg.norm(S - B, axis=-1)
    assert np.allclose(lengths, [g.l1, g.l2, g.l3], atol=1e-12, rtol=0)
    ang = np.radians([0, 120, 240])
    normals = np.stack([-np.sin(ang), np.cos(ang), np.zeros(3)], axis=1)
    assert np.max(np.abs(np.einsum("nki,ki->nk", S, normals))) < 1e-12
    # slider joints on the vertical lines through P2, P3; bar 1 ends at the fixed R1
    assert np.allclose(B[:, 1:, :2], g.R * np.stack([np.cos(ang[1:]), np.sin(ang[1:])], 1), atol=1e-15)
    assert np.allclose(B[:, 0], [g.R, 0, 0])
    # the rotation is proper and carries e_z to the axis; S_i = T p_i + o
    T = p.rotation
    assert np.allclose(T @ np.swapaxes(T, -1, -2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(T), 1.0)
    assert np.allclose(T[..., :, 2], attitude.euler_to_axis(alpha, beta), atol=1e-14)
    local = g.r * np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], axis=1)
    assert np.allclose(np.einsum("nij,kj->nki", T, local) + p.origin[:, None, :], S, atol=1e-14)
    assert np.allclose(p.strokes, mech.inverse(alpha, beta), atol=1e-15)


def test_spin_is_minus_precession(paper_mech):
    # Euler ZYZ angles of T must be (alpha, beta, -alpha): extract gamma from T independently.
    rng = np.random.default_rng(3)
    alpha, beta = random_reachable(paper_mech, 200, rng)
    T = paper_mech.pose(alpha, beta).rotation
    gamma = np.arctan2(T[:, 2, 1], -T[:, 2, 0])  # T31 = -sb cg, T32 = sb sg
    assert np.allclose(np.angle(np.exp(1j * (gamma + alpha))), 0, atol=1e-12)


@pytest.mark.parametrize("name", GEOMETRIES)
def test_jacobian_matches_central_differences(name):
    mech = Mechanism(GEOMETRIES[name])
    rng = np.random.default_rng(4)
    alpha, beta = random_reachable(mech, 300, rng, beta_max=np.radians(40))
    h = 1e-6
    J = mech.jacobian(alpha, beta)
    fd_a = (mech.inverse(alpha + h, beta) - mech.inverse(alpha - h, beta)) / (2 * h)
    fd_b = (mech.inverse(alpha, beta + h) - mech.inverse(alpha, beta - h)) / (2 * h)
    assert np.allclose(J[..., 0], fd_a, atol=1e-8, rtol=1e-6)
    assert np.allclose(J[..., 1], fd_b, atol=1e-8, rtol=1e-6)


def test_chart_jacobian_is_smooth_through_home(paper_mech):
    h = 1e-6
    for u0 in ([0.0, 0.0], [1e-9, -2e-9], [0.2, -0.1]):
        u0 = np.array(u0)
        J = paper_mech.jacobian_chart(u0)
        fd = np.stack([(paper_mech.inverse_chart(u0 + h * e) - paper_mech.inverse_chart(u0 - h * e)) / (2 * h)
                       for e in np.eye(2)], axis=-1)
        assert np.allclose(J, fd, atol=1e-8)
    # Euler Jacobian loses its alpha column at home (a coordinate singularity only)
    assert np.allclose(paper_mech.jacobian(0.3, 0.0)[:, 0], 0.0)
    assert abs(np.linalg.det(paper_mech.jacobian_chart([0.0, 0.0]))) > 1e-3


def test_euler_and_chart_agree(table1_mech):
    rng = np.random.default_rng(5)
    alpha, beta = random_reachable(table1_mech, 200, rng)
    u = attitude.euler_to_chart(alpha, beta)
    assert np.allclose(table1_mech.inverse(alpha, beta, check_range=False),
                       table1_mech.inverse_chart(u, check_range=False), atol=1e-15)


def test_home_strokes_are_zero_for_any_geometry():
    for g in GEOMETRIES.values():
        m = Mechanism(g)
        assert np.allclose(m.inverse(0.0, 0.0), 0.0, atol=1e-16)
        assert np.allclose(m.inverse(1.234, 0.0), 0.0, atol=1e-16)


def test_sign_convention_positive_away_from_bulkhead(paper_mech):
    # d2 is the travel of the slider joint R2 from home, positive towards -z (the paper's sign:
    # d = M2P2 - sqrt(l2^2 - M2S2^2) = -z of R2 when the bars are equal).
    p0 = paper_mech.pose(0.0, 0.0)
    p = paper_mech.pose(np.radians(120), np.radians(20))
    dz = p.bulkhead_joints[1, 2] - p0.bulkhead_joints[1, 2]
    assert np.isclose(p.strokes[0], -dz)
    assert p.origin[2] < 0  # the platform hangs on the -z side of the bulkhead


def test_vectorised_broadcasting_shapes(paper_mech):
    a = np.linspace(0, 2 * np.pi, 7)[:, None]
    b = np.radians([0, 10, 20])[None, :]
    d = paper_mech.inverse(a, b)
    assert d.shape == (7, 3, 2)
    assert paper_mech.jacobian(a, b).shape == (7, 3, 2, 2)
    p = paper_mech.pose(a, b)
    assert p.rotation.shape == (7, 3, 3, 3) and p.spherical_joints.shape == (7, 3, 3, 3)
    assert np.allclose(d[4, 2], paper_mech.inverse(a[4, 0], b[0, 2]))
    assert paper_mech.inverse(0.1, 0.2).shape == (2,)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_rejected(paper_mech, bad):
    with pytest.raises(WorkspaceError, match="finite"):
        paper_mech.inverse([0.1, bad], 0.2)
    with pytest.raises(WorkspaceError, match="finite"):
        paper_mech.jacobian(0.1, bad)


def test_unreachable_attitude_names_attitude_and_branch(paper_mech):
    with pytest.raises(WorkspaceError) as err:
        paper_mech.inverse([0.0, 0.0], np.radians([10.0, 75.0]))
    e = err.value
    assert isinstance(e, ValueError)
    assert e.index == 1 and e.branch.startswith("bar 1")
    assert "alpha=0 deg, beta=75 deg" in str(e) and "bar 1 (R1-S1) cannot close" in str(e)
    with pytest.raises(WorkspaceError, match="90 deg"):
        paper_mech.inverse(0.0, np.radians(95))


def test_unreachable_slider_branch_named():
    # A short bar 2 reaches its limit first when tilting away from slider 2.
    g = Geometry(l1=0.140, l2=0.080, l3=0.140, r=0.075, R=0.150)
    m = Mechanism(g)
    margins = m.margins(np.radians(300.0), np.radians(np.arange(0, 60, 0.5)))
    first_bad = np.argmax(np.any(margins < 0, axis=-1))
    assert margins[first_bad, 1] < 0
    with pytest.raises(WorkspaceError, match=r"bar 2 \(P2-R2-S2\)"):
        m.inverse(np.radians(300.0), np.radians(first_bad * 0.5))


def test_never_returns_nan_near_boundary(paper_mech):
    beta = np.radians(np.linspace(0, 89, 2000))
    ok = paper_mech.is_reachable(0.0, beta)
    d = paper_mech.inverse(0.0, beta[ok], check_range=False)
    assert np.all(np.isfinite(d))
    with pytest.raises(WorkspaceError):
        paper_mech.inverse(0.0, beta[~ok][0])


def test_strokes_outside_the_actuator_range_are_refused(paper_mech):
    # beta = 50 deg closes every bar but needs about -125 mm of stroke, beyond the +-100 mm range
    a, b = 0.0, np.radians(50.0)
    assert paper_mech.is_reachable(a, b)
    d = paper_mech.inverse(a, b, check_range=False)
    assert d.min() < paper_mech.geometry.stroke_min
    with pytest.raises(WorkspaceError, match=r"outside the actuator range .*stroke_min") as err:
        paper_mech.inverse([0.0, a], [0.0, b])
    assert err.value.index == 1 and err.value.branch.startswith("stroke_min")
    with pytest.raises(WorkspaceError, match="stroke_min"):
        paper_mech.inverse_chart(attitude.euler_to_chart(a, b))
    # a narrower range makes a paper-disc attitude unreachable too, for large batches as well
    narrow = Mechanism(Geometry.paper().replace(stroke_min=-0.05, stroke_max=0.05))
    alpha = np.linspace(0, 2 * np.pi, 20000)
    with pytest.raises(WorkspaceError, match="actuator range"):
        narrow.inverse(alpha, np.radians(36.6))

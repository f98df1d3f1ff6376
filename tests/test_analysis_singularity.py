"""Singularity measure and classification: zero exactly on the singular sets (found here by
root-finding on independent quantities), positive elsewhere, consistent with the SVD."""
from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from thrustvec_opt import Geometry, Mechanism, WorkspaceError, plotting
from thrustvec_opt.analysis import singularity as sg
from thrustvec_opt.cli import main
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


def margin_root(mech, alpha, bar, lo, hi):
    return brentq(lambda b: mech.margins(alpha, b)[bar], lo, hi, xtol=1e-15, rtol=1e-15)


@pytest.mark.parametrize("name", GEOMS)
@pytest.mark.parametrize("alpha_deg, bar, kind", [(120.0, 1, "inverse"), (240.0, 2, "inverse"), (0.0, 0, "bar1_fold")])
def test_zero_at_closure_boundaries(name, alpha_deg, bar, kind):
    mech = Mechanism(GEOMS[name])
    alpha = math.radians(alpha_deg)
    beta = margin_root(mech, alpha, bar, math.radians(50), math.radians(80))
    while mech.margins(alpha, beta)[bar] < 0:  # step onto the reachable side of the root
        beta = np.nextafter(beta, 0.0)
    u = ray(alpha, beta)
    c = sg.classify(mech, u)
    assert bool(getattr(c, kind)) and c.singular
    assert c.mu < 1e-6  # mu ~ sqrt(margin) and the margin is ~1e-17 m^2 here
    # nearby inside: regular and positive
    inside = sg.classify(mech, ray(alpha, beta - math.radians(2)))
    assert not inside.singular and inside.mu > 1e-3
    if kind == "inverse":
        # B = dPhi/dd loses its column of the perpendicular bar
        assert c.B_rank_margin < 1e-7
    else:
        # bar 1 horizontal: the six-DOF model is regular (the pose continues into the
        # S1-above-R1 mode); the axis map folds, which is what mu measures
        assert abs(c.det_A) > 1e-2 and c.B_rank_margin > 0.1


@pytest.mark.parametrize("name", GEOMS)
@pytest.mark.parametrize("alpha_deg", [60.0, 180.0, 300.0, 30.0])
def test_zero_at_direct_singularity(name, alpha_deg):
    mech = Mechanism(GEOMS[name])
    alpha = math.radians(alpha_deg)
    # root of det dPhi/dx of the six-DOF model: independent of the measure's closed form
    f = lambda b: float(sg.classify(mech, ray(alpha, b)).det_A)  # noqa: E731
    bs = np.radians(np.linspace(1.0, 60.0, 60))
    vals = [f(b) for b in bs]
    k = next(i for i, v in enumerate(vals) if v <= 0)
    beta = brentq(f, bs[k - 1], bs[k], xtol=1e-14)
    c = sg.classify(mech, ray(alpha, beta), tol=1e-8)
    assert c.direct and c.mu < 1e-8
    assert sg.singularity_measure(mech, ray(alpha, beta - 1e-3)) > 1e-5
    # the ray search of nearest_singularity finds the same curve by the sign of det J_t
    near = sg.nearest_singularity(mech, n_alpha=12)
    i = int(np.argmin(np.abs(near.alpha - alpha)))
    assert near.kind[i] == "direct" and near.beta[i] == pytest.approx(beta, abs=1e-9)


@pytest.mark.parametrize("name", GEOMS)
def test_minimum_in_paper_disc_matches_dense_scan(name):
    g = GEOMS[name]
    res = sg.minimum_in_disc(g)
    # independent dense polar scan of the disc
    a = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    b = np.linspace(0, sg.PAPER_BETA_MAX, 150)
    A, B = np.meshgrid(a, b)
    mu = sg.singularity_measure(g, ray(A, B))
    assert mu.min() > 0.1  # no singularity inside beta <= 36.6 deg
    assert res.mu <= mu.min() + 1e-12 and res.mu >= mu.min() - 1e-4
    assert res.beta <= sg.PAPER_BETA_MAX + 1e-12
    assert sg.singularity_measure(g, res.u) == pytest.approx(res.mu, abs=1e-15)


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


def test_map_masks_exactly_the_unreachable_nodes(tmp_path):
    mech = Mechanism(GEOMS["paper"])
    mmap = sg.measure_map(mech, n=61)
    qx, qy = np.meshgrid(mmap.q, mmap.q)
    al, be = attitude.tilt_to_euler(np.stack([qx, qy], -1))
    reach = mech.is_reachable(al, np.minimum(be, 1.5))
    np.testing.assert_array_equal(~np.ma.getmaskarray(mmap.mu), reach)
    assert mmap.mu.shape == (61, 61) and mmap.strokes.shape == (61, 61, 2)
    assert (mmap.det_sign[30, 30] == 1.0) and np.any(mmap.det_sign < 0)
    fig = plotting.plot_measure_map(mmap, tmp_path / "m.png", stroke_limit=0.08)
    assert (tmp_path / "m.png").stat().st_size > 10_000 and fig is not None
    assert [p.name for p in tmp_path.iterdir()] == ["m.png"]  # no temp file left behind


def test_cli_singularity(tmp_path, capsys):
    assert main(["singularity", "--out", str(tmp_path), "--json", "--grid", "41"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (tmp_path / "singularity_paper.png").exists()
    assert 0.0 < out["min_measure"] < out["home_measure"] <= 1.0
    assert out["min_beta_deg"] <= 36.6 + 1e-9
    assert out["nearest_singularity"]["beta_deg"] > 36.6
    assert main(["singularity", "--out", str(tmp_path), "--beta-max", "95"]) == 2

"""Forward kinematics (Mechanism.forward, kinematics/forward.py): round trips, warm starts,
rejection of unreachable strokes, vectorised shapes, and the assembly-mode study.

Findings (docs/singularity.md): a stroke pair has up to 8 loop-closure solutions; in the
working assembly mode (S1 below R1, slider joints on the bulkhead side of S_i) 2-4 of them,
of which exactly one lies on the home side of every type-2 curve. ``forward`` from its default
start returns that one inside the paper's disc, but not everywhere in the singularity-free
region (a strict xfail test below records the one limitation left, at the closure boundary).
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrustvec_opt import ConvergenceError, Geometry, Mechanism, WorkspaceError
from thrustvec_opt.analysis import singularity as sg
from thrustvec_opt.kinematics.forward import newton_chart
from thrustvec_opt.model import attitude
from thrustvec_opt.model import loop_closure as lc

BETA_PAPER = np.radians(36.6)
GEOMS = {"paper": Geometry.paper(), "table1": Geometry.table1()}
# wide stroke range so that the whole closure region, out to its boundary, is admissible
WIDE = {k: g.replace(stroke_min=-0.3, stroke_max=0.3) for k, g in GEOMS.items()}


def axis_error(chart_a, chart_b):
    return attitude.angle_between(attitude.chart_to_axis(chart_a), attitude.chart_to_axis(chart_b))


@pytest.fixture(scope="module")
def nearest():
    return {k: sg.nearest_singularity(g, n_alpha=360) for k, g in GEOMS.items()}


@pytest.mark.parametrize("name", GEOMS)
@settings(max_examples=60)
@given(a=st.floats(0, 2 * np.pi), b=st.floats(0, BETA_PAPER))
def test_forward_inverse_round_trip_paper_disc(name, a, b):
    mech = Mechanism(GEOMS[name])
    u = attitude.euler_to_chart(a, b)
    res = mech.forward(mech.inverse_chart(u))
    assert axis_error(res.chart, u) < 1e-10


@pytest.mark.parametrize("name", GEOMS)
def test_round_trip_at_home_exactly(name):
    mech = Mechanism(GEOMS[name])
    d = mech.inverse(0.0, 0.0)
    res = mech.forward(d, pose=True)
    assert np.all(np.abs(res.chart) < 1e-12) and res.beta < 1e-12
    np.testing.assert_allclose(res.pose.strokes, d, atol=1e-14)


@pytest.mark.parametrize("name", GEOMS)
@pytest.mark.parametrize("s", [0.99, 0.999, 0.9999])
def test_round_trip_near_closure_boundary(name, s, nearest):
    # rays whose first singularity is a closure boundary (bar-1 fold or bar 2/3 perpendicular)
    ns = nearest[name]
    sel = ns.kind != "direct"
    mech = Mechanism(WIDE[name])
    u = attitude.euler_to_chart(ns.alpha[sel], ns.beta[sel] * s)
    rel_margin = mech.margins(ns.alpha[sel], ns.beta[sel] * s).min(axis=-1) / 0.14**2
    assert rel_margin.max() < 0.2 and rel_margin.min() > 0  # genuinely near the boundary
    res = mech.forward(mech.inverse_chart(u))
    assert np.max(axis_error(res.chart, u)) < 1e-10


@pytest.mark.xfail(strict=True, raises=ConvergenceError,
                   reason="within ~1e-8 l^2 of the closure boundary d(u) ~ sqrt(margin) and Newton in the chart "
                   "converges too slowly for the budget: an honest ConvergenceError, never a wrong answer; "
                   "these strokes (> 0.2 m) are far outside any practical stroke range")
def test_round_trip_extremely_close_to_closure_boundary(nearest):
    ns = nearest["paper"]
    sel = ns.kind != "direct"
    mech = Mechanism(WIDE["paper"])
    u = attitude.euler_to_chart(ns.alpha[sel], ns.beta[sel] * (1 - 1e-8))
    res = mech.forward(mech.inverse_chart(u))
    assert np.max(axis_error(res.chart, u)) < 1e-10


@pytest.mark.parametrize("name", GEOMS)
def test_round_trip_up_to_60_percent_of_singularity_distance(name, nearest):
    ns = nearest[name]
    mech = Mechanism(WIDE[name])
    s = np.linspace(0.0, 0.6, 13)
    A, S = np.meshgrid(ns.alpha, s)
    B = S * np.broadcast_to(ns.beta, A.shape)
    u = attitude.euler_to_chart(A, B)
    res = mech.forward(mech.inverse_chart(u))
    assert np.max(axis_error(res.chart, u)) < 1e-10


def test_round_trip_whole_singularity_free_region(nearest):
    ns = nearest["paper"]
    mech = Mechanism(WIDE["paper"])
    u = attitude.euler_to_chart(ns.alpha, ns.beta * 0.8)
    res = mech.forward(mech.inverse_chart(u))
    assert np.max(axis_error(res.chart, u)) < 1e-10


def test_wrong_branch_answer_is_a_genuine_other_solution():
    # strokes of (alpha 15 deg, beta 44.1 deg): Newton from home lands on another attitude with
    # the same strokes, beyond a type-2 curve (det A < 0); forward must reject it and return
    # the home-side solution
    mech = Mechanism(WIDE["paper"])
    u = attitude.euler_to_chart(np.radians(15.0), np.radians(44.1))
    d = mech.inverse_chart(u)
    raw_u, _, _, conv, _ = newton_chart(mech.functions, np.zeros((1, 2)), d[None, :].copy(), 1e-13, 60)
    assert conv[0] and axis_error(raw_u[0], u) > 1e-3
    np.testing.assert_allclose(mech.inverse_chart(raw_u[0]), d, atol=1e-12)
    assert sg.classify(mech, raw_u[0]).det_A < 0 < sg.classify(mech, u).det_A
    res = mech.forward(d)
    assert axis_error(res.chart, u) < 1e-10


def stroke_disc_radius(mech, n=3600):
    """Radius [m] of the largest stroke disc inside the image of beta <= 36.6 deg: the map is
    regular on the disc (no singularity, test_singularity), so its image is bounded by the
    image of the rim and contains every stroke pair closer to 0 than the rim's nearest point."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return float(np.min(np.linalg.norm(mech.inverse_chart(attitude.euler_to_chart(a, BETA_PAPER)), axis=1)))


@pytest.mark.parametrize("name", GEOMS)
@settings(max_examples=40)
@given(rho=st.floats(0.0, 0.99), phi=st.floats(0.0, 2 * np.pi))
def test_inverse_forward_round_trip(name, rho, phi):
    mech = Mechanism(GEOMS[name])
    d = rho * stroke_disc_radius(mech) * np.array([np.cos(phi), np.sin(phi)])
    res = mech.forward(d)
    np.testing.assert_allclose(mech.inverse_chart(res.chart), d, atol=1e-12)
    assert res.beta <= BETA_PAPER


def test_warm_start_streaming():
    mech = Mechanism(GEOMS["paper"])
    t = np.linspace(0, 2.0, 401)  # a 200 Hz stream of a spiral out to beta = 30 deg
    a, b = 3.0 * t, np.radians(15.0) * t
    u = attitude.euler_to_chart(a, b)
    d = mech.inverse_chart(u)
    guess, iters = None, []
    for k in range(t.size):
        res = mech.forward(d[k], guess=guess)
        assert axis_error(res.chart, u[k]) < 1e-10
        guess = res.chart
        iters.append(res.iterations)
    cold = mech.forward(d)
    assert max(iters[1:]) <= 3 < cold.iterations  # the warm start saves Newton iterations


def test_unreachable_strokes_raise():
    mech = Mechanism(GEOMS["paper"])
    with pytest.raises(WorkspaceError, match="stroke range"):
        mech.forward(0.15, 0.0)
    with pytest.raises(WorkspaceError, match="finite"):
        mech.forward(np.nan, 0.0)
    # (0.1, -0.1): independently unreachable -- no reachable attitude of a dense scan has
    # strokes within 5 mm of it
    mmap = sg.measure_map(mech, n=201)
    gap = np.ma.min(np.max(np.abs(mmap.strokes - np.array([0.1, -0.1])), axis=-1))
    assert gap > 0.005
    with pytest.raises(WorkspaceError, match="not reachable"):
        mech.forward(0.1, -0.1)
    # one unreachable pair in a batch is named by its index
    with pytest.raises(WorkspaceError, match="index 2"):
        mech.forward(np.array([[0.0, 0.0], [0.01, 0.0], [0.1, -0.1]]))


def test_vectorised_shapes():
    mech = Mechanism(GEOMS["paper"])
    d = mech.inverse_chart(attitude.euler_to_chart(np.linspace(0, 6, 12).reshape(3, 4), 0.3))
    res = mech.forward(d, pose=True)
    assert res.alpha.shape == (3, 4) and res.chart.shape == (3, 4, 2)
    assert res.pose.rotation.shape == (3, 4, 3, 3)
    r2 = mech.forward(np.full((3, 1), 0.01), np.linspace(-0.02, 0.02, 4))
    assert r2.beta.shape == (3, 4)
    single = mech.forward(d[1, 2, 0], d[1, 2, 1])
    assert single.alpha.shape == () and abs(single.alpha - res.alpha[1, 2]) < 1e-12


@pytest.mark.parametrize("tilt_deg", [(0.0, 0.0), (-25.0, 10.0), (10.0, -30.0)])
def test_assembly_modes_multistart(tilt_deg):
    g = GEOMS["paper"]
    mech = Mechanism(g)
    q = np.radians(tilt_deg)
    u = attitude.euler_to_chart(*attitude.tilt_to_euler(q))
    d = mech.inverse_chart(u)
    rng = np.random.default_rng(7)
    n = 3000
    o = rng.uniform([-0.25, -0.25, -0.4], [0.25, 0.25, 0.4], (n, 3))
    th = rng.normal(size=(n, 3))
    th *= (rng.uniform(0, 0.98 * np.pi, n) / np.linalg.norm(th, axis=1))[:, None]
    sol = lc.solve(g, np.tile(d, (n, 1)), np.hstack([o, th]), strict=False, max_iter=100)
    x = sol.x[sol.converged]
    f = lc.loop_closure_functions(g)
    S = np.asarray(f.pose(x.T)[2]).reshape(3, -1, 3).transpose(1, 0, 2)  # [k, xyz, joint]
    _, keep = np.unique(np.round(S.reshape(len(x), -1), 6), axis=0, return_index=True)
    S, x = S[keep], x[keep]
    assert 4 <= len(S) <= 8
    zh = [np.sqrt(length**2 - (g.R - g.r) ** 2) - np.sqrt(g.l1**2 - (g.R - g.r) ** 2) for length in (g.l2, g.l3)]
    working = (S[:, 2, 0] < 0) & (zh[0] - d[0] > S[:, 2, 1]) & (zh[1] - d[1] > S[:, 2, 2])
    A = np.asarray(f.jac_x(x.T, np.tile(d, (len(x), 1)).T)).reshape(6, -1, 6).transpose(1, 0, 2)
    home_side = np.linalg.det(A) > 0
    assert working.sum() >= 2 and np.sum(working & home_side) == 1
    fw = mech.forward(d, pose=True)
    match = np.all(np.abs(S.transpose(0, 2, 1) - fw.pose.spherical_joints) < 1e-8, axis=(1, 2))
    assert match.sum() == 1 and np.all(match == (working & home_side))


def test_docs_home_stroke_solutions_match():
    # docs/singularity.md quotes the nutation of the other working-mode solutions of d = 0
    import pathlib

    text = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "singularity.md").read_text()
    for name in GEOMS:
        mech = Mechanism(WIDE[name])
        betas = []
        for alpha in np.radians([60.0, 180.0, 300.0]):
            u0 = attitude.euler_to_chart(alpha, np.radians(64.0))[None, :]
            u, _, resid, conv, _ = newton_chart(mech.functions, u0.copy(), np.zeros((1, 2)), 1e-14, 60)
            assert conv[0] and resid[0] < 1e-14
            al, be = attitude.chart_to_euler(u[0])
            assert abs(np.degrees(al) - np.degrees(alpha)) < 1e-6
            betas.append(np.degrees(be))
        assert np.ptp(betas) < 1e-8  # the three-fold symmetry of the mechanism
        assert f"{betas[0]:.2f} deg" in text, (name, betas[0])

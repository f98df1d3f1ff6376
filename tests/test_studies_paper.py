"""The paper's published numbers, asserted against the model (docs/paper.md explains each)."""
import math

import numpy as np
import pytest
from loop_model import LoopModel

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.studies import paper

BETA = math.radians(paper.BETA_MAX_DEG)


def test_table1_reproduced_by_table1_geometry_at_every_row():
    corrected = paper.table1_corrected()
    got = paper.reproduce_table1(Geometry.table1(), corrected)
    assert got.shape == (21, 2)
    assert np.max(np.abs(got - corrected[:, 3:5])) <= 1e-3
    # the table is printed to 1e-4 mm; the fit is at its rounding level
    assert np.max(np.abs(got - corrected[:, 3:5])) <= 6e-5


def test_printed_row_190_is_the_only_disagreement():
    got = paper.reproduce_table1(Geometry.table1())
    err = np.abs(got - paper.TABLE1_PRINTED[:, 3:5])
    bad_rows = np.flatnonzero(np.any(err > 1e-3, axis=1))
    assert paper.TABLE1_PRINTED[bad_rows, 1].tolist() == [190.0]
    assert err[bad_rows[0]] == pytest.approx([3.0, 0.3], abs=1e-3)


def test_symmetry_typos_are_found_without_the_model():
    typos = paper.table1_symmetry_typos()
    cells = {(t["alpha_deg"], t["column"]): t for t in typos}
    assert set(cells) == {(190.0, "P2R2"), (190.0, "P3R3")}
    assert cells[(190.0, "P2R2")]["implied_mm"] == pytest.approx(34.7984, abs=1e-9)
    assert cells[(190.0, "P3R3")]["implied_mm"] == pytest.approx(52.8458, abs=1e-9)
    # every witness agrees (three independent rows per cell)
    for t in typos:
        assert len(t["witness_values_mm"]) == 3
        assert np.ptp(t["witness_values_mm"]) < 1e-9
    # and the model, which never saw these relations, gives the implied values
    row = Mechanism(Geometry.table1()).inverse(math.radians(190), BETA) * 1e3
    assert row == pytest.approx([34.7984, 52.8458], abs=1e-4)


def test_symmetry_relations_hold_in_the_model():
    # the relations used to find typos are exact for equal bars (3-PRS with slider 1 locked)
    m = Mechanism(Geometry.paper())
    rng = np.random.default_rng(7)
    a = rng.uniform(0, 2 * np.pi, 300)
    b = rng.uniform(0, math.radians(38), 300)
    d = m.inverse(a, b)
    third = math.radians(120)
    assert np.allclose(d[:, 0], m.inverse(-a, b)[:, 1], atol=1e-15)
    assert np.allclose(d[:, 0], -m.inverse(a - third, b)[:, 1], atol=1e-15)
    assert np.allclose(d[:, 1], (m.inverse(a - third, b) @ [1, -1]), atol=1e-15)


def test_stated_geometry_does_not_reproduce_table1():
    corrected = paper.table1_corrected()
    err = np.abs(paper.reproduce_table1(Geometry.paper(), corrected) - corrected[:, 3:5])
    assert err.max() > 5.0  # millimetres: not a rounding issue


def test_least_squares_fit_recovers_table1_geometry():
    fit_r = paper.fit_table1_geometry(free=("r",))
    assert fit_r.geometry.r == pytest.approx(0.06841, abs=2e-8)  # 0.02 um: table rounding
    assert fit_r.max_residual_mm < 1e-4
    fit_all = paper.fit_table1_geometry()
    g = fit_all.geometry
    assert fit_all.max_residual_mm < 1e-4
    assert g.r == pytest.approx(0.06841, abs=1e-7)
    for v in (g.l1, g.l2, g.l3):
        assert v == pytest.approx(0.140, abs=5e-6)
    assert g.R == pytest.approx(0.150, abs=5e-6)
    # the table cannot separate the bar lengths from R: weakest direction mixes l_i and R only
    weak = fit_all.right_singular_vectors[-1]
    assert fit_all.singular_values[-1] < 0.05 * fit_all.singular_values[-2]
    assert abs(weak[3]) < 0.05 and min(abs(weak[[0, 1, 2, 4]])) > 0.2


def test_maximum_stroke_D_and_its_alpha():
    D, a = paper.max_stroke(Mechanism(Geometry.table1()), BETA, slider=2)
    assert D * 1e3 == pytest.approx(paper.D_MAX_MM, abs=1e-3)
    assert math.degrees(a) == pytest.approx(paper.D_MAX_ALPHA_DEG, abs=0.1)  # the paper's 0.1-deg sweep
    # slider 3 mirrors it (the prototype's second attitude, 232.7 deg, within 0.15 deg)
    D3, a3 = paper.max_stroke(Mechanism(Geometry.table1()), BETA, slider=3)
    assert D3 == pytest.approx(D, abs=1e-12)
    assert math.degrees(a3) == pytest.approx(360 - math.degrees(a), abs=1e-6)
    assert math.degrees(a3) == pytest.approx(232.7, abs=0.15)
    # the max is a max of a continuous sweep: check against a dense 0.001-deg scan
    alphas = np.radians(np.arange(125, 130, 0.001))
    assert Mechanism(Geometry.table1()).inverse(alphas, BETA)[:, 0].max() <= D + 1e-15


def test_minimum_stroke_value_reproduced_but_not_its_alpha():
    m = Mechanism(Geometry.table1())
    alphas = np.radians(np.arange(0, 360, 0.01))
    d2 = m.inverse(alphas, BETA)[:, 0]
    assert d2.min() * 1e3 == pytest.approx(-paper.D_MAX_MM, abs=1e-3)
    # the paper says alpha = 36.6 deg: the model's minimum is at 352.56 deg, far from it
    assert abs(math.degrees(alphas[np.argmin(d2)]) - 36.6) > 300


def test_stated_geometry_gives_a_larger_D():
    D, a = paper.max_stroke(Mechanism(Geometry.paper()), BETA)
    assert D * 1e3 > paper.D_MAX_MM + 5


@pytest.mark.parametrize("geom", [Geometry.paper(), Geometry.table1()], ids=["paper", "table1"])
def test_origin_drift_within_10_mm(geom):
    mech = Mechanism(geom)
    betas = np.radians([*range(0, 36, 5), paper.BETA_MAX_DEG])
    alpha, origin = paper.origin_drift(mech, betas, n_alpha=720)
    drift = np.max(np.abs(origin[..., :2]), axis=(1, 2))
    assert drift.max() * 1e3 <= paper.DRIFT_LIMIT_MM
    assert np.all(np.diff(drift) > 0)  # grows with beta
    # ... quadratically, not in proportion to beta as the paper says: doubling beta from 10 to
    # 20 deg multiplies the drift by about four
    assert drift[4] / drift[2] == pytest.approx(4.0, rel=0.05)
    # the origin agrees with the independent six-DOF loop-closure solve
    model = LoopModel(*geom.parameters)
    a_grid, b_grid = np.meshgrid(alpha[::20], betas)
    x = model.solve_axis(attitude.euler_to_axis(a_grid.ravel(), b_grid.ravel()))
    assert np.allclose(x[:, :3], origin[:, ::20].reshape(-1, 3), atol=1e-12)


def test_figure6_sweep_recovers_beta_by_forward_kinematics():
    mech = Mechanism(Geometry.table1())
    alpha, beta = paper.sweep_attitudes(step_deg=0.5)
    assert math.degrees(beta.max()) == pytest.approx(36.6)
    assert math.degrees(beta[np.searchsorted(alpha, math.radians(36.6))]) == pytest.approx(36.6, abs=0.5)
    rec = mech.forward(mech.inverse(alpha, beta))
    axis_err = attitude.angle_between(attitude.euler_to_axis(rec.alpha, rec.beta), attitude.euler_to_axis(alpha, beta))
    assert axis_err.max() < 1e-10


def test_claims_summary_is_consistent_with_the_tests():
    by_name = {c.name: c for c in paper.check_claims(Geometry.table1())}
    assert by_name["Table 1 strokes"].reproduced
    assert by_name["max stroke D of slider 2 at beta = 36.6 deg"].reproduced
    assert not by_name["alpha of the min stroke d of slider 2"].reproduced
    assert not {c.name: c for c in paper.check_claims(Geometry.paper())}["Table 1 strokes"].reproduced


def test_docs_paper_claims_block_is_generated_from_check_claims():
    # docs/paper.md quotes the claims table only inside a block rendered by report.docs_blocks
    import pathlib

    from thrustvec_opt.report import docs_blocks
    from thrustvec_opt.util.docblocks import read_block

    root = pathlib.Path(__file__).resolve().parents[1]
    for (rel, marker), body in docs_blocks().items():
        assert read_block(root / rel, marker) == body, f"{rel} is stale: run thrustvec report --update-docs"
    assert f"| {len(paper.table1_corrected())} rows at 1e-4 mm |" in docs_blocks()[("docs/paper.md", "claims")]

"""Workspace boundary: the CasADi root solver against dense grid scans and the paper."""
from __future__ import annotations

import csv
import json
import math
import os

import numpy as np
import pytest
from scipy.optimize import brentq

from thrustvec_opt import Geometry, Mechanism, plotting
from thrustvec_opt.analysis.constraints import Capsule, DeviceLimits, HomeInfeasibleError, default_constraints
from thrustvec_opt.analysis.workspace import beta_max, ray_functions, workspace_boundary
from thrustvec_opt.cli import main
from thrustvec_opt.model.attitude import euler_to_axis
from thrustvec_opt.studies.paper import BETA_MAX_DEG, D_MAX_MM

DEG = math.pi / 180


def grid_first_violation(cs, alpha, step_deg=0.002, top_deg=70.0):
    """Dense scan along the ray: first sampled beta [rad] with some g < 0, and its argmin name."""
    b = np.arange(0.0, top_deg, step_deg) * DEG
    g = cs.evaluate(np.full_like(b, alpha), b)
    bad = np.flatnonzero(np.min(g, axis=-1) < 0)
    i = int(bad[0])
    return b[i], cs.names[int(np.argmin(g[i]))]


@pytest.mark.parametrize("geom, limits, alphas_deg", [
    (Geometry.paper(), DeviceLimits(), (0.0, 37.0, 60.0, 127.5, 200.3, 300.0)),
    (Geometry.table1(), DeviceLimits(disabled=()), (15.0, 90.0, 181.7)),
    (Geometry.paper(), DeviceLimits().only("stroke"), (5.0, 100.0, 250.0)),
])
def test_solver_matches_dense_grid_scan(geom, limits, alphas_deg):
    cs = default_constraints(geom, limits)
    step = 0.002 * DEG
    alphas = np.array(alphas_deg) * DEG
    bmax, active = beta_max(cs, alphas)
    for a, b, name in zip(alphas, bmax, active):
        b_grid, name_grid = grid_first_violation(cs, a)
        assert b_grid - step <= b <= b_grid + 1e-12
        assert name == name_grid


def test_boundary_points_are_exact_roots():
    cs = default_constraints(Geometry.table1(), DeviceLimits(disabled=()))
    alphas = np.linspace(0, 2 * np.pi, 37)[:-1]
    bmax, active = beta_max(cs, alphas)
    g = cs.evaluate(alphas, bmax)
    for k, name in enumerate(active):
        j = cs.names.index(name)
        assert abs(g[k, j]) < 1e-10
        assert np.min(g[k]) > -1e-10


def test_beta_limit_when_nothing_binds():
    cs = default_constraints(Geometry.paper(), DeviceLimits().only("stroke"))
    b, name = beta_max(cs, [0.3], beta_limit=20 * DEG)
    assert name[0] == "beta_limit" and b[0] == pytest.approx(20 * DEG)


# ---------------------------------------------------------------- the paper's Section-5 criterion
def _s1x(geom, alpha, beta):
    """x of S1 from the paper's eq. (9) and the zero-twist rotation: r T_xx + x_o."""
    nx = math.cos(alpha) * math.sin(beta)
    txx = 1 - nx**2 / (1 + math.cos(beta))
    xo = (geom.r / 2) * math.cos(2 * alpha) * (math.cos(beta) - 1)
    return geom.r * txx + xo


def paper_bulkhead_z_at_90(geom):
    """beta with (S1R1 . e_z)/l1 = cos beta at alpha = 90 deg (minimum by symmetry), by brentq."""
    def f(b):
        a1 = geom.R - _s1x(geom, math.pi / 2, b)
        return math.sqrt(geom.l1**2 - a1**2) / geom.l1 - math.cos(b)
    return brentq(f, 1 * DEG, 60 * DEG, xtol=1e-14)


def paper_spindle_at_0(geom):
    """beta with (S1R1 . n)/l1 = cos beta at alpha = 0 (n the spindle axis), by brentq."""
    def f(b):
        a1 = geom.R - _s1x(geom, 0.0, b)
        bar = np.array([a1, 0.0, math.sqrt(geom.l1**2 - a1**2)])
        n = np.array([math.sin(b), 0.0, math.cos(b)])
        return bar @ n / geom.l1 - math.cos(b)
    return brentq(f, 1 * DEG, 60 * DEG, xtol=1e-14)


@pytest.mark.parametrize("geom, expect_ez_deg, expect_n_deg", [
    (Geometry.paper(), 29.99, 17.47), (Geometry.table1(), 32.93, 19.30)])
def test_paper_section5_criterion_does_not_give_36_6(geom, expect_ez_deg, expect_n_deg):
    ez = workspace_boundary(geom, DeviceLimits().only("paper_s5"), resolution=1 * DEG)
    sp = workspace_boundary(geom, DeviceLimits().only("paper_s5_spindle"), resolution=1 * DEG)
    # independent scalar solves of the criterion at the symmetric extremal alphas
    assert ez.inscribed_cone == pytest.approx(paper_bulkhead_z_at_90(geom), abs=1e-10)
    assert ez.inscribed_alpha % math.pi == pytest.approx(math.pi / 2, abs=1e-8)
    assert sp.inscribed_cone == pytest.approx(paper_spindle_at_0(geom), abs=1e-10)
    assert min(sp.inscribed_alpha, 2 * math.pi - sp.inscribed_alpha) == pytest.approx(0.0, abs=1e-8)
    assert math.degrees(ez.inscribed_cone) == pytest.approx(expect_ez_deg, abs=0.005)
    assert math.degrees(sp.inscribed_cone) == pytest.approx(expect_n_deg, abs=0.005)
    # The honest finding: neither reading reproduces the paper's 36.6 deg.
    for wb in (ez, sp):
        assert abs(math.degrees(wb.inscribed_cone) - BETA_MAX_DEG) > 3.0


@pytest.mark.parametrize("geom", [Geometry.paper(), Geometry.table1()])
def test_bar1_never_parallel_to_spindle(geom):
    """'Bar 1 parallel to the motor spindle' never happens before bar 1 stops closing."""
    asm = workspace_boundary(geom, DeviceLimits().only("assembly"), resolution=2 * DEG)
    frac = np.linspace(0, 1, 200)[:-1]
    a = np.repeat(asm.alpha, frac.size)
    b = (asm.beta_max[:, None] * frac[None, :]).ravel()
    pose = Mechanism(geom).pose(a, b)
    bar1 = pose.bulkhead_joints[:, 0] - pose.spherical_joints[:, 0]
    cosang = np.sum(bar1 * euler_to_axis(a, b), axis=-1) / geom.l1
    assert math.degrees(np.arccos(np.max(cosang))) > 5.0


def test_stroke_limit_at_papers_D_gives_36_6_on_table1_geometry():
    """Consistency of the paper's own numbers: D = 80.063 mm is the stroke at beta = 36.6 deg."""
    d = D_MAX_MM / 1000
    geom = Geometry.table1().replace(stroke_min=-d, stroke_max=d)
    wb = workspace_boundary(geom, DeviceLimits().only("stroke"), resolution=1 * DEG)
    assert math.degrees(wb.inscribed_cone) == pytest.approx(BETA_MAX_DEG, abs=0.01)
    # the stated geometry does not reach it
    wb_p = workspace_boundary(Geometry.paper().replace(stroke_min=-d, stroke_max=d), DeviceLimits().only("stroke"),
                              resolution=1 * DEG)
    assert math.degrees(wb_p.inscribed_cone) < BETA_MAX_DEG - 2.0
    # at the reported minimum one stroke sits exactly on its limit (independent: Mechanism.inverse)
    strokes = Mechanism(geom).inverse(wb.inscribed_alpha, wb.inscribed_cone)
    assert np.max(np.abs(strokes)) == pytest.approx(d, abs=1e-12)


# ---------------------------------------------------------------- boundary-level quantities
@pytest.fixture(scope="module")
def default_paper():
    return workspace_boundary(Geometry.paper())


def test_inscribed_cone_against_fine_alpha_scan(default_paper):
    wb = default_paper
    cs = default_constraints(Geometry.paper())
    a = wb.inscribed_alpha + np.linspace(-0.3, 0.3, 601) * DEG
    b, _ = beta_max(cs, a)
    assert np.min(b) >= wb.inscribed_cone - 1e-10
    assert np.min(b) - wb.inscribed_cone < 1e-7
    assert wb.inscribed_cone <= np.min(wb.beta_max) + 1e-15
    assert len(wb.alpha) == 3600 and wb.alpha[1] - wb.alpha[0] == pytest.approx(0.1 * DEG)


def test_solid_angle_against_grid_quadrature(default_paper):
    wb = default_paper
    cs = default_constraints(Geometry.paper())
    alphas = np.arange(0, 360, 4.0) * DEG
    # independent: first violation on a dense grid, area of each spherical sector
    b_grid = np.array([grid_first_violation(cs, a, step_deg=0.01, top_deg=60)[0] for a in alphas])
    omega_grid = np.mean(1 - np.cos(b_grid)) * 2 * np.pi
    omega_coarse = np.mean(1 - np.cos(wb.beta_max[::40])) * 2 * np.pi
    assert omega_coarse == pytest.approx(omega_grid, rel=2e-3)
    assert wb.solid_angle == pytest.approx(omega_coarse, rel=5e-3)
    cone_cap, outer_cap = (2 * np.pi * (1 - math.cos(b)) for b in (wb.inscribed_cone, np.max(wb.beta_max)))
    assert cone_cap <= wb.solid_angle <= outer_cap


def test_csv_and_png_written_atomically(default_paper, tmp_path):
    wb = default_paper
    path = tmp_path / "b.csv"
    wb.to_csv(path)
    with open(path) as fh:
        rows = [r for r in csv.reader(line for line in fh if not line.startswith("#"))]
    assert rows[0] == ["alpha_deg", "beta_max_deg", "alpha_rad", "beta_max_rad", "active"]
    data = rows[1:]
    assert len(data) == 3600
    np.testing.assert_allclose([float(r[3]) for r in data], wb.beta_max, rtol=1e-14)
    assert [r[4] for r in data] == list(wb.active)
    plotting.plot_workspace(wb, tmp_path / "b.png")
    assert (tmp_path / "b.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(tmp_path)) == ["b.csv", "b.png"]


def test_home_violation_reported_by_name():
    big = DeviceLimits(bodies=(Capsule("bigmotor", (0, 0, 0.0), (0, 0, 0.05), 0.08),))
    with pytest.raises(HomeInfeasibleError, match="clearance_bar1_bigmotor"):
        workspace_boundary(Geometry.paper(), big)


def test_bad_solver_arguments():
    cs = default_constraints(Geometry.paper())
    with pytest.raises(ValueError, match="resolution"):
        workspace_boundary(Geometry.paper(), resolution=0.0)
    with pytest.raises(ValueError, match="beta_limit"):
        beta_max(cs, [0.0], beta_limit=math.pi / 2)
    with pytest.raises(ValueError, match="finite"):
        beta_max(cs, [float("nan")])


def test_compiled_functions_cached():
    cs = default_constraints(Geometry.paper())
    assert ray_functions(cs) is ray_functions(default_constraints(Geometry.paper()))


# ---------------------------------------------------------------- CLI
def test_cli_json_and_files(tmp_path, capsys):
    rc = main(["workspace", "--geometry", "table1", "--out", str(tmp_path), "--json", "--disable", "singularity",
               "--resolution", "2"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert "singularity" not in out["constraints"]
    assert len(out["boundary"]["alpha_deg"]) == 180
    assert out["inscribed_cone_deg"] == pytest.approx(min(out["boundary"]["beta_max_deg"]), abs=0.05)
    assert os.path.exists(tmp_path / "workspace_table1.csv") and os.path.exists(tmp_path / "workspace_table1.png")


def test_cli_bad_name_is_one_line_error(tmp_path, capsys):
    assert main(["workspace", "--out", str(tmp_path), "--disable", "nope"]) == 2
    err = capsys.readouterr().err
    assert "nope" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("geom", [Geometry.paper(), Geometry.table1()], ids=["paper", "table1"])
def test_boundary_with_zero_assembly_margin_settles_on_a_constraint(geom):
    # issue 13 item 10: with assembly_margin=0 a root of assembly_bar3 lands at g ~ -2e-17,
    # where the stroke constraints (square roots of that bar's margin) are NaN
    limits = DeviceLimits(assembly_margin=0.0).only("stroke")
    wb = workspace_boundary(geom, limits, resolution=1.0 * DEG)
    assert "assembly_bar3" in wb.active  # the case that used to loop
    cs = default_constraints(geom, limits)
    step = 0.002 * DEG
    b = np.arange(0.0, 89.0, 0.002) * DEG
    for i in range(0, wb.alpha.size, 15):
        g = cs.evaluate(np.full_like(b, wb.alpha[i]), b)
        first = b[int(np.flatnonzero(~np.all(g >= 0, axis=-1))[0])]  # NaN counts as violated
        assert first - step <= wb.beta_max[i] <= first + 1e-12


@pytest.mark.parametrize("bad", ["0.1", 0.1j, np.array([0.1, 0.2]), None, True, [0.1]])
@pytest.mark.parametrize("name", ["resolution", "bracket_step", "beta_limit"])
def test_a_value_that_is_not_one_real_number_is_an_input_type_error(name, bad):
    # issue 24, item 10: numpy's own TypeError/ValueError leaked out for these
    from thrustvec_opt import Geometry
    from thrustvec_opt.errors import InputTypeError

    with pytest.raises(InputTypeError, match=rf"{name} must be"):
        workspace_boundary(Geometry.paper(), **{name: bad})

"""Design optimisation: checked against sweeps, the exact workspace solver and finite differences."""
from __future__ import annotations

import concurrent.futures as cf
import json
import math
import re

import casadi as ca
import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis.constraints import (
    PARAMETER_KEYS,
    Capsule,
    ConstraintSet,
    DeviceLimits,
    default_constraints,
    home_bar_directions_expression,
    parametric_expressions,
)
from thrustvec_opt.analysis.workspace import beta_max, workspace_boundary
from thrustvec_opt.cli import main as cli_main
from thrustvec_opt.studies.design import sweep
from thrustvec_opt.studies.optimise import DesignSpaceError, optimise_design
from thrustvec_opt.util import resources

MM = 1e-3
R_BOUNDS = (60 * MM, 90 * MM)
FAST = {"alpha_step": math.radians(10.0), "resolution": math.radians(0.5)}


# ---------------------------------------------------------------- symbolic geometry in the constraints
ODD = Geometry(l1=0.132, l2=0.145, l3=0.151, r=0.071, R=0.153, stroke_min=-0.06, stroke_max=0.07)


def _parametric_function(limits):
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", len(PARAMETER_KEYS))
    g = parametric_expressions(u, {k: p[i] for i, k in enumerate(PARAMETER_KEYS)}, limits)
    return ca.Function("g", [u, p], [g]), ca.Function("dg_dp", [u, p], [ca.jacobian(g, p)])


def _pvec(geometry):
    return np.array([getattr(geometry, k) for k in PARAMETER_KEYS])


def test_symbolic_geometry_reproduces_numeric_constraints():
    limits = DeviceLimits(disabled=())  # every constraint, the paper criteria included
    g_fun, _ = _parametric_function(limits)
    cs = ConstraintSet(ODD, limits)
    u = np.random.default_rng(7).uniform(-0.45, 0.45, (60, 2))
    numeric = cs.evaluate_chart(u)
    symbolic = np.asarray(g_fun(u.T, _pvec(ODD))).T
    assert np.all(np.isfinite(numeric))
    np.testing.assert_allclose(symbolic, numeric, rtol=0, atol=1e-13)


def test_symbolic_home_axes_equal_the_home_pose_bars():
    p = ca.SX.sym("p", 5)
    f = ca.Function("h", [p], [ca.horzcat(*home_bar_directions_expression([p[i] for i in range(5)]))])
    pose = Mechanism(ODD).pose_chart(np.zeros(2))  # independent: the numeric pose at home
    bars = pose.bulkhead_joints - pose.spherical_joints
    bars /= np.linalg.norm(bars, axis=-1, keepdims=True)
    np.testing.assert_allclose(np.asarray(f(_pvec(ODD)[:5])).T, bars, atol=1e-15)


def test_geometry_derivatives_match_finite_differences_of_rebuilt_constraint_sets():
    # The housing axes follow the geometry, so FD must rebuild the whole ConstraintSet.
    limits = DeviceLimits()
    _, dg_fun = _parametric_function(limits)
    u = np.array([[0.3, -0.2], [-0.25, 0.35]])
    ad = np.asarray(dg_fun(u[0], _pvec(ODD))), np.asarray(dg_fun(u[1], _pvec(ODD)))
    h = 1e-6
    for j, key in enumerate(PARAMETER_KEYS):
        plus = ConstraintSet(ODD.replace(**{key: getattr(ODD, key) + h}), limits).evaluate_chart(u)
        minus = ConstraintSet(ODD.replace(**{key: getattr(ODD, key) - h}), limits).evaluate_chart(u)
        fd = (plus - minus) / (2 * h)
        for i in range(2):
            np.testing.assert_allclose(ad[i][:, j], fd[i], rtol=1e-5, atol=1e-6, err_msg=key)


# ---------------------------------------------------------------- the cone, r free
@pytest.fixture(scope="module")
def cone_r():
    return optimise_design({"r": R_BOUNDS}, objective="cone")


@pytest.fixture(scope="module")
def pool():
    with cf.ProcessPoolExecutor(max_workers=2) as ex:
        yield ex


def test_cone_reported_equals_the_exact_workspace_solver(cone_r):
    res = cone_r
    assert res.success and res.status == "Solve_Succeeded"
    wb = workspace_boundary(res.geometry)  # independent call, default 0.1 deg rays
    assert abs(res.value - wb.inscribed_cone) <= 1e-6
    assert abs(res.nlp_value - wb.inscribed_cone) <= 1e-6  # the exchange loop closed
    assert R_BOUNDS[0] <= res.geometry.r <= R_BOUNDS[1]
    # Only r moved; the rest is the paper's geometry.
    paper = Geometry.paper()
    assert all(getattr(res.geometry, k) == getattr(paper, k) for k in PARAMETER_KEYS if k != "r")


def test_cone_optimum_beats_a_sweep_and_is_a_local_maximum(cone_r, pool):
    res = cone_r
    coarse = sweep({"r": np.linspace(*R_BOUNDS, 7)}, executor=pool, progress=False)
    assert not any(coarse["error"])
    best = float(np.max(coarse["inscribed_cone"]))
    assert res.value >= best - 1e-9
    assert res.value > res.start_value + math.radians(0.1)
    # A fine 1-D sweep around the optimum, same exact solver at 0.1 deg: nothing better nearby.
    offsets = np.array([-0.5, -0.1, -0.02, 0.02, 0.1, 0.5]) * MM
    fine = sweep({"r": res.geometry.r + offsets}, executor=pool, progress=False, resolution=math.radians(0.1))
    assert np.all(fine["inscribed_cone"] <= res.value + 1e-9)
    # ... and the coarse grid's best is as close as its 5 mm spacing allows: the grid point
    # nearest the optimum is within 2.5 mm, the cone's slope is at most L there.
    slopes = np.abs(np.diff(np.r_[fine["inscribed_cone"][:3], res.value, fine["inscribed_cone"][3:]])
                    / np.diff(np.r_[offsets[:3], 0.0, offsets[3:]]))
    L = max(float(np.max(slopes)), float(np.max(np.abs(np.diff(coarse["inscribed_cone"]) / (5 * MM)))))
    assert res.value - best <= L * 2.5 * MM


def test_cone_active_constraints_bind_where_reported(cone_r):
    res = cone_r
    cs = default_constraints(res.geometry)
    rim = [a for a in res.active if not a.name.startswith("bound:")]
    assert rim, "an interior optimum must be held by some constraint"
    for a in rim:
        g = cs.evaluate(a.alpha, a.beta)[cs.names.index(a.name)]
        assert abs(g) <= 1e-7, (a.name, g)
        assert a.multiplier > 0
    # The inscribed cone's own active constraint is among them.
    assert res.verification.inscribed_active.split("+")[0] in {a.name for a in rim}


def test_bound_is_reported_when_it_binds():
    # With r <= 70 mm the unconstrained optimum (r ~ 63.9 mm, see docs/design.md) is reachable,
    # with r in [80, 90] mm it is not: the cone decreases with r there, so r sticks at 80 mm.
    res = optimise_design({"r": (80 * MM, 90 * MM)}, **FAST)
    assert res.success
    assert res.geometry.r == pytest.approx(80 * MM, abs=1e-9)
    assert any(a.name == "bound:r=lower" for a in res.active)
    assert res.start.r == 80 * MM  # the paper's 75 mm is clipped into the bounds
    half_deg = math.radians(0.5)
    assert workspace_boundary(res.geometry, resolution=half_deg).inscribed_cone == pytest.approx(res.value, abs=1e-9)
    assert res.value >= workspace_boundary(Geometry.paper().replace(r=85 * MM), resolution=half_deg).inscribed_cone


# ---------------------------------------------------------------- the solid angle
def test_solid_angle_optimum_of_its_discretisation_beats_a_grid_of_the_same(pool):
    step = math.radians(10.0)
    res = optimise_design({"r": R_BOUNDS}, objective="solid_angle", alpha_step=step, resolution=math.radians(0.5))
    assert res.success and res.ray_gap <= 1e-6
    alphas = res.alphas
    # The same N-ray rectangle rule, from the exact ray solver, on a grid of r: never better.
    for r in np.linspace(*R_BOUNDS, 7):
        b, _ = beta_max(default_constraints(Geometry.paper().replace(r=float(r))), alphas)
        omega = 2 * math.pi / alphas.size * float(np.sum(1 - np.cos(b)))
        assert omega <= res.nlp_value + 1e-9
    # The verified (0.5 deg) solid angle against a sweep of it: better, up to the quadrature
    # difference between the NLP's 10-deg rule and the fine boundary (measured at the optimum).
    table = sweep({"r": np.linspace(*R_BOUNDS, 7)}, executor=pool, progress=False)
    assert res.value >= float(np.max(table["solid_angle"])) - 2 * abs(res.gap) - 1e-4
    assert res.value == pytest.approx(workspace_boundary(res.geometry, resolution=math.radians(0.5)).solid_angle,
                                      abs=1e-12)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("free, word", [
    ({"q": (0.01, 0.02)}, "'q'"),
    ({"r": (0.09, 0.06)}, "'r'"),
    ({"r": (0.06, 0.06)}, "'r'"),
    ({"r": (0.06, float("inf"))}, "'r'"),
    ({"r": (-0.01, 0.06)}, "'r'"),
    ({"stroke_min": (-0.05, 0.01)}, "stroke_min"),
    ({"r": 0.06}, "'r'"),
    ({}, "non-empty"),
])
def test_bad_design_space_rejected(free, word):
    with pytest.raises(DesignSpaceError, match=word) as err:
        optimise_design(free)
    assert isinstance(err.value, ValueError)


def test_infeasible_start_rejected_naming_the_reason():
    # l1 <= 70 mm cannot close bar 1 at home (|R - r| = 75 mm): the clipped start is invalid.
    with pytest.raises(DesignSpaceError, match="l1") as err:
        optimise_design({"l1": (0.05, 0.07)})
    assert isinstance(err.value, ValueError)
    # A motor wider than the joint circle touches the bars at home: named constraint.
    big = DeviceLimits(bodies=(Capsule("bigmotor", (0, 0, 0.0), (0, 0, 0.05), 0.08),))
    with pytest.raises(DesignSpaceError, match="clearance_bar1_bigmotor"):
        optimise_design({"r": R_BOUNDS}, limits=big)


def test_unknown_objective_rejected():
    with pytest.raises(DesignSpaceError, match="volume"):
        optimise_design({"r": R_BOUNDS}, objective="volume")


# ---------------------------------------------------------------- CLI
def test_cli_json_reports_a_verified_design(capsys, monkeypatch):
    monkeypatch.setattr(resources, "LOG_INTERVAL", 0.0)
    monkeypatch.setattr(resources, "SHOW_AFTER", 0.0)
    rc = cli_main(["optimise", "--free", "r=80:90", "--alpha-step", "10", "--resolution", "0.5", "--json"])
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert re.search(r"^optimise: \d+/20 round", captured.err, re.MULTILINE), captured.err  # the rounds' progress
    assert rc == 0 and out["success"]
    geom = Geometry(**{k: v * MM for k, v in out["geometry_mm"].items()})
    wb = workspace_boundary(geom, resolution=math.radians(0.5))
    assert out["value_deg"] == pytest.approx(math.degrees(wb.inscribed_cone), abs=1e-9)
    assert 80 <= out["geometry_mm"]["r"] <= 90


@pytest.mark.parametrize("argv, word", [
    (["--free", "q=1:2"], "q"),
    (["--free", "r=90:60"], "lower"),
    (["--free", "r=60"], "LOWER:UPPER"),
])
def test_cli_bad_input_one_line(argv, word, capsys):
    rc = cli_main(["optimise", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and word in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_two_free_parameters_beat_a_grid(pool):
    free = {"r": R_BOUNDS, "l1": (120 * MM, 160 * MM)}
    res = optimise_design(free, **FAST)
    assert res.success
    for key, (lo, hi) in free.items():
        assert lo - 1e-12 <= getattr(res.geometry, key) <= hi + 1e-12
    table = sweep({"r": np.linspace(*R_BOUNDS, 4), "l1": np.linspace(120 * MM, 160 * MM, 3)},
                  executor=pool, progress=False)
    assert not any(table["error"])
    assert res.value >= float(np.max(table["inscribed_cone"])) - 1e-9
    assert res.value == pytest.approx(workspace_boundary(res.geometry, resolution=math.radians(0.5)).inscribed_cone,
                                      abs=1e-9)

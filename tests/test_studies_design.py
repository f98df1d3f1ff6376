"""Design sweeps: executors, tables, failures, and metrics checked against independent numbers."""
import concurrent.futures as cf
import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis.constraints import DeviceLimits
from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.errors import DeviceLimitsError, GeometryError, InputError
from thrustvec_opt.studies.design import METRICS, check_sweep_values, evaluate_design, load_table, save_table, sweep


def test_metrics_of_the_paper_design_are_consistent():
    g = Geometry.paper()
    m = evaluate_design(g)
    wb = workspace_boundary(g, resolution=math.radians(1.0))
    assert m["inscribed_cone"] == pytest.approx(wb.inscribed_cone, abs=1e-12)
    # every sampled boundary point is at or beyond the inscribed cone
    assert np.all(wb.beta_max >= m["inscribed_cone"] - 1e-12)
    mech = Mechanism(g)
    # the required stroke really is needed: a dense scan of the rim reaches it, never exceeds it
    a = np.linspace(0, 2 * np.pi, 20000)
    rim = np.abs(mech.inverse(a, m["inscribed_cone"])).max()
    assert rim <= m["required_stroke"] + 1e-15
    assert rim == pytest.approx(m["required_stroke"], abs=1e-9)
    assert m["required_stroke"] <= g.stroke_max
    # drift: physics of the zero-twist platform, (r/2)(1 - cos beta) in x and y separately,
    # so the horizontal excursion is bounded by sqrt(2) times that
    per_axis = g.r / 2 * (1 - math.cos(m["inscribed_cone"]))
    assert per_axis <= m["max_drift"] <= math.sqrt(2) * per_axis + 1e-15
    assert 0 < m["worst_singularity"] <= 1
    assert 0 < m["solid_angle"] < 2 * math.pi


def test_sweep_on_any_executor_matches_direct_evaluation():
    grid = {"r": [0.065, 0.075], "stroke_max": [0.06, 0.1]}
    with cf.ThreadPoolExecutor(max_workers=2) as ex:
        table = sweep(grid, executor=ex, progress=False)
    assert table.shape == (4,)
    assert set(METRICS) <= set(table.dtype.names)
    for row in table:
        direct = evaluate_design(Geometry.paper().replace(r=row["r"], stroke_max=row["stroke_max"]))
        for m in METRICS:
            assert row[m] == pytest.approx(direct[m], rel=1e-12, abs=1e-15)
    # a tighter stroke range can only shrink the workspace
    for r in (0.065, 0.075):
        sub = table[table["r"] == r]
        assert sub[sub["stroke_max"] == 0.06]["solid_angle"][0] <= sub[sub["stroke_max"] == 0.1]["solid_angle"][0]


def test_sweep_default_process_pool_and_failed_points(tmp_path):
    # l1 = 60 mm cannot be assembled (|R - r| = 75 mm): that row fails with a reason, the others run
    table = sweep({"l1": [0.06, 0.14]}, progress=False)
    bad, good = table[table["l1"] == 0.06][0], table[table["l1"] == 0.14][0]
    assert "cannot assemble" in bad["error"] and np.isnan(bad["inscribed_cone"])
    assert good["error"] == "" and good["inscribed_cone"] > 0
    for suffix in (".npy", ".csv"):
        path = tmp_path / f"t{suffix}"
        save_table(table, path)
        back = load_table(path)
        assert back.dtype.names == table.dtype.names
        for n in table.dtype.names:
            if n == "error":
                assert list(back[n]) == list(table[n])
            else:
                assert np.array_equal(back[n], table[n], equal_nan=True)


def test_sweep_limits_parameters_and_bad_input():
    table = sweep({"cone_limit": [math.radians(30), math.radians(60)]}, progress=False,
                  limits=DeviceLimits())
    assert table["inscribed_cone"][0] <= table["inscribed_cone"][1]
    with pytest.raises(ValueError, match="cannot sweep 'bogus'"):
        sweep({"bogus": [1]}, progress=False)
    with pytest.raises(ValueError, match="finite"):
        sweep({"r": [float("nan")]}, progress=False)
    with pytest.raises(ValueError, match="at least one"):
        sweep({}, progress=False)
    with pytest.raises(ValueError, match=".csv or .npy"):
        save_table(table, "x.txt")


class _NoExecutor(cf.Executor):
    """An executor that must not be reached: the values are refused before any point runs."""

    def submit(self, fn, /, *args, **kwargs):
        raise AssertionError("a point was submitted")


@pytest.mark.parametrize("grid, error, message", [
    # Geometry's physical range of a length is 0.1 mm to 10 m (its docstring), of a stroke +-10 m
    ({"r": [0.07, 1e305]}, GeometryError,
     r"sweep value r = 1e\+305 m is outside the physical range \[0.0001 m, 10 m\]"),
    ({"r": [1e-5]}, GeometryError, r"sweep value r = 1e-05 m is outside the physical range"),
    ({"l2": [0.14, 11.0]}, GeometryError, r"sweep value l2 = 11 m is outside"),
    ({"stroke_min": [-20.0]}, GeometryError, r"sweep value stroke_min = -20 m is outside .* of a stroke"),
    # every point's stroke range must hold the home stroke 0
    ({"stroke_max": [0.05, -0.005]}, GeometryError,
     r"must contain the home stroke 0 strictly: got stroke_min \(base paper\) = -0.1 m, "
     r"sweep value stroke_max = -0.005"),
    ({"stroke_min": [-0.05, 0.01], "stroke_max": [0.05]}, GeometryError, r"sweep value stroke_min = 0.01 m"),
    # DeviceLimits: the cone limit in (0, pi) rad, clearances >= 0, the singularity margin in [0, 1)
    ({"cone_limit": [0.8, 1e308]}, DeviceLimitsError, r"sweep value cone_limit must be in \(0, pi\) rad, got 1e\+308"),
    ({"cone_limit": [0.0]}, DeviceLimitsError, r"cone_limit must be in \(0, pi\) rad, got 0.0 rad"),
    ({"clearance": [-0.001]}, DeviceLimitsError, r"sweep value clearance must be >= 0 m, got -0.001 m"),
    ({"singularity_margin": [0.5, 1.0]}, DeviceLimitsError, r"singularity_margin must be in \[0, 1\), got 1.0"),
    # a value twice would only repeat its rows
    ({"r": [0.06, 0.07, 0.06]}, InputError, r"sweep value r: the value 0.06 m is given more than once"),
])
def test_swept_values_follow_the_geometry_and_limits_rules_before_any_point_runs(grid, error, message):
    with pytest.raises(error, match=message):
        sweep(grid, executor=_NoExecutor(), progress=False)
    # the same values as a Geometry / DeviceLimits field are refused as well (one rule)
    name, values = next(iter(grid.items()))
    bad = values[-1]
    with pytest.raises(ValueError):
        if name in ("cone_limit", "clearance", "singularity_margin"):
            DeviceLimits(**{name: bad})
        elif error is not InputError:
            Geometry.paper().replace(**{name: bad})
        else:
            raise ValueError("a duplicate is no field value")


def test_swept_values_at_the_ends_of_their_ranges_are_accepted():
    # accepted up front; what the points then compute is their business (rows, maybe with errors)
    with cf.ThreadPoolExecutor(2) as ex:
        table = sweep({"singularity_margin": [0.0, 0.999]}, executor=ex, progress=False)
    assert table["singularity_margin"].tolist() == [0.0, 0.999]
    check_sweep_values({"r": [1e-4, 10.0], "stroke_max": [1e-9, 10.0], "cone_limit": [1e-9, math.pi - 1e-9],
                        "clearance": [0.0]})

"""Multistart design optimisation: clustering of runs, the starts, one optimum found from every
start, failed starts as data, and the command line."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.cli import main as cli_main
from thrustvec_opt.studies.multistart import (
    PARAM_TOL,
    VALUE_TOL,
    cluster_optima,
    optimise_multistart,
    start_points,
)
from thrustvec_opt.studies.optimise import optimise_design
from thrustvec_opt.util import resources

MM = 1e-3
R_BOUNDS = (60 * MM, 90 * MM)
FAST = {"alpha_step": math.radians(10.0), "resolution": math.radians(0.5)}


def test_clustering_groups_runs_by_objective_and_parameters():
    # constructed runs: 0 and 1 the same optimum (differences far inside the tolerances), 2 the
    # same value at another design (a distinct optimum), 3 a lower optimum near 0's parameters
    widths = np.array([0.03, 0.06])
    values = np.array([0.70, 0.70 - 0.1 * VALUE_TOL, 0.70, 0.69])
    params = np.array([[0.064, 0.150], [0.064 + 0.1 * PARAM_TOL * 0.03, 0.150], [0.080, 0.150], [0.064, 0.150]])
    assert cluster_optima(values, params, widths) == [[0, 1], [2], [3]]
    # a parameter difference just beyond the tolerance separates; a value difference too
    params[1, 1] += 1.5 * PARAM_TOL * 0.06
    assert cluster_optima(values, params, widths) == [[0], [2], [1], [3]]
    # with the whole bound width as tolerance only the objective separates
    assert cluster_optima(values, params, widths, param_tol=1.0) == [[0, 2, 1], [3]]
    with pytest.raises(ValueError, match="tolerances must be > 0"):
        cluster_optima(values, params, widths, value_tol=0.0)


def test_start_points_are_the_base_then_a_seeded_latin_hypercube():
    free = {"r": R_BOUNDS, "R": (120 * MM, 180 * MM)}
    pts = start_points(free, 5, seed=3)
    assert pts[0] == {"r": 0.075, "R": 0.15} and pts == start_points(free, 5, seed=3) != start_points(free, 5, seed=4)
    for k, (lo, hi) in free.items():
        strata = sorted(int((p[k] - lo) / (hi - lo) * 4) for p in pts[1:])
        assert strata == [0, 1, 2, 3]  # one start per quarter of each range


def test_multistart_finds_the_single_optimum_from_every_start():
    free = {"r": (80 * MM, 90 * MM)}
    single = optimise_design(free, **FAST)
    ms = optimise_multistart(free, starts=3, max_workers=2, **FAST)
    assert len(ms.optima) == 1 and ms.optima[0].starts == (0, 1, 2) and not ms.failures and not ms.unverified
    best = ms.best
    assert best.success and abs(best.value - single.value) <= VALUE_TOL
    assert best.geometry.r == pytest.approx(80 * MM, abs=1e-9)  # the binding bound, as from one start
    # the starts really were spread over the bounds (not all the base geometry)
    assert len({round(p["r"], 6) for p in ms.starts}) == 3
    assert workspace_boundary(best.geometry, resolution=math.radians(0.5)).inscribed_cone == pytest.approx(
        best.value, abs=1e-9)


def test_multistart_records_failed_starts_as_data():
    # l1 <= 75 mm cannot close bar 1 (|R - r| = 75 mm): every start fails, none is an optimum
    ms = optimise_multistart({"l1": (0.05, 0.075)}, starts=3, max_workers=1, **FAST)
    assert ms.optima == () and ms.best is None and [i for i, _ in ms.failures] == [0, 1, 2]
    assert all("cannot assemble" in e for _, e in ms.failures)
    with pytest.raises(ValueError, match="starts must be an integer"):
        optimise_multistart({"r": R_BOUNDS}, starts=0)


def test_cli_multistart_json(capsys, monkeypatch):
    # progress lines at every update away from a terminal, so that this short run shows them
    monkeypatch.setattr(resources, "LOG_INTERVAL", 0.0)
    monkeypatch.setattr(resources, "SHOW_AFTER", 0.0)
    rc = cli_main(["optimise", "--free", "r=80:90", "--alpha-step", "10", "--resolution", "0.5", "--starts", "2",
                   "--workers", "2", "--json"])
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    # the starts' progress (stderr), also beside the JSON of stdout
    assert "multistart: 2/2 start (100 %" in captured.err, captured.err
    assert rc == 0 and out["starts"] == 2 and out["distinct_optima"] == 1
    assert out["optima"][0]["starts"] == [0, 1] and out["optima"][0]["geometry_mm"]["r"] == pytest.approx(80, abs=1e-6)
    assert cli_main(["optimise", "--free", "r=80:90", "--workers", "2"]) == 2
    assert "distribute the starts of --starts N" in capsys.readouterr().err

"""Workspace boundary beta_max(alpha) at 0.1 deg against a dense grid scan along the same rays.

Both use the same compiled CasADi constraint function (``ConstraintSet.function_chart``), so the
ratio measures the algorithm, not the evaluation engine. The solver's roots are exact to ~1e-12
rad; a grid scan can only be as accurate as its step, so the baseline scans at a step of
``GRID_STEP_DEG`` (much coarser than the solver: the ratio is a lower bound of the speedup at
equal accuracy) and is timed on a subset of the rays, per ray.
"""
from __future__ import annotations

import math
import time

import numpy as np
from common import Row, best_time

from thrustvec_opt import Geometry
from thrustvec_opt.analysis.constraints import default_constraints
from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.model import attitude

NAME = "workspace"
DESCRIPTION = "workspace boundary at 0.1 deg vs a dense grid scan along each ray"

RES = {"tiny": 2.0, "small": 0.5, "full": 0.1}           # boundary resolution [deg]
GRID_STEP_DEG = {"tiny": 1e-2, "small": 1e-3, "full": 1e-4}
GRID_RAYS = {"tiny": 2, "small": 6, "full": 12}
CHUNK = 20_000


def grid_scan(cs, alpha: float, step: float, beta_limit: float = math.radians(89.0)) -> float:
    """Largest grid beta [rad] before the first sample where some constraint is violated."""
    start = 0.0
    while start < beta_limit:
        beta = start + step * np.arange(1, CHUNK + 1)
        u = attitude.euler_to_chart(np.full(beta.shape, alpha), np.minimum(beta, beta_limit))
        g = cs.evaluate_chart(u)
        bad = np.flatnonzero(np.any(~(g >= 0.0), axis=1))
        if bad.size:
            return float(beta[bad[0]] - step)
        start = float(beta[-1])
    return beta_limit


def run(size: str) -> list[Row]:
    g = Geometry.paper()
    cs = default_constraints(g)
    res = math.radians(RES[size])
    workspace_boundary(g, resolution=res)  # build and cache the compiled functions once
    t_solver = best_time(lambda: workspace_boundary(g, resolution=res), repeat=3)
    wb = workspace_boundary(g, resolution=res)
    n = wb.alpha.size
    step = math.radians(GRID_STEP_DEG[size])
    idx = np.linspace(0, n - 1, GRID_RAYS[size]).astype(int)
    t0 = time.perf_counter()
    grid = np.array([grid_scan(cs, float(wb.alpha[i]), step) for i in idx])
    t_grid = (time.perf_counter() - t0) / idx.size
    err = np.max(np.abs(grid - wb.beta_max[idx]))
    return [Row(NAME, f"boundary of {n} rays, paper geometry", n, "workspace_boundary (root finding)", t_solver / n,
                f"grid scan at {GRID_STEP_DEG[size]:g} deg ({idx.size} rays timed)", t_grid, goal=None,
                note=f"solver vs grid max |diff| = {math.degrees(err):.2g} deg (grid step "
                     f"{GRID_STEP_DEG[size]:g} deg); inscribed cone {math.degrees(wb.inscribed_cone):.4f} deg")]

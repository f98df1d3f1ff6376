"""Issue 26, item 1: the seeded random campaign (``tests/planning_campaign.py``: 108 requests,
paths of every kind, two geometries, three speed regimes). Every request is planned; none is
refused (all lie inside the workspace, and from rest a slowed-down motion always meets the
kinematic limits, so any refusal would be a false one).

Every returned trajectory is checked independently of the planner: its limits by finite
differences of the emitted samples, its ends at the path's ends by inverse kinematics, and at
sampled ticks the attitude of its strokes by the generic loop-closure model of
``tests/loop_model.py`` (forward kinematics by Newton on the six joint equations, none of the
package's code), compared with the path's own definition.
"""
from __future__ import annotations

import collections

import numpy as np
import pytest
from loop_model import LoopModel, rotation
from planning_campaign import GEOMETRIES, REGIMES, cases

from thrustvec_opt import Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import PATH_TOLERANCE_DEG, Planner, PlanningError

CASES = cases()
#: Ticks of each trajectory whose attitude the loop-closure model recomputes.
FK_TICKS = 24


@pytest.fixture(scope="module")
def models():
    return {name: (Mechanism(g), LoopModel(*g.parameters)) for name, g in GEOMETRIES.items()}


def test_the_campaign_has_every_kind_geometry_and_regime():
    cells = collections.Counter((c.geometry, c.regime, c.kind) for c in CASES)
    assert len(CASES) >= 100
    assert len(cells) == len(GEOMETRIES) * len(REGIMES) * 3 and min(cells.values()) >= 5


def _distance_to_path_deg(path, n, s_grid, axes):
    """Smallest angle [deg] between axis n and the path: the nearest grid point, then the
    distance to the chords of a fine local grid of the path's own definition (segments of
    ~1e-6 rad: chord sag ~1e-13 rad)."""
    k = int(np.argmax(axes @ n))
    lo, hi = s_grid[max(k - 1, 0)], s_grid[min(k + 1, s_grid.size - 1)]
    p = attitude.chart_to_axis(path.jets(np.linspace(lo, hi, 2001))[0])
    a, b = p[:-1], p[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", n - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    d = np.linalg.norm(a + t[:, None] * ab - n, axis=1)
    return float(np.degrees(d.min()))


def _check(case, traj, mech, loop):
    lim, path = case.limits, case.path
    dt = 1.0 / traj.rate
    for name, q in (("v_max", np.diff(traj.strokes, axis=0) / dt), ("a_max", np.diff(traj.velocity, axis=0) / dt),
                    ("j_max", np.diff(traj.acceleration, axis=0) / dt)):
        assert np.all(np.abs(q) <= np.asarray(lim.field(name)) * (1 + 1e-6)), (case.label, name)
    np.testing.assert_allclose(traj.velocity[-1], 0.0, atol=1e-12)
    ends = path.jets([0.0, path.length])[0]
    np.testing.assert_allclose(traj.strokes[[0, -1]], [mech.inverse_chart(ends[0]), mech.inverse_chart(ends[1])],
                               atol=1e-9)
    # the attitude of the emitted strokes by the loop-closure model, on the path
    ticks = np.unique(np.linspace(0, traj.strokes.shape[0] - 1, FK_TICKS).astype(int))
    guess = loop.solve_axis(attitude.chart_to_axis(traj.chart[ticks]))   # a start for Newton only
    pose = loop.solve_strokes(traj.strokes[ticks], guess)
    axes_fk = rotation(pose[:, 3:])[:, :, 2]
    s_grid = np.linspace(0.0, path.length, 4001)
    axes = attitude.chart_to_axis(path.jets(s_grid)[0])
    worst = max(_distance_to_path_deg(path, n, s_grid, axes) for n in axes_fk)
    assert worst <= 2 * PATH_TOLERANCE_DEG, (case.label, worst)


@pytest.mark.slow
@pytest.mark.parametrize("geometry", list(GEOMETRIES))
@pytest.mark.parametrize("regime", list(REGIMES))
def test_every_request_of_the_campaign_is_planned_and_verified(models, geometry, regime):
    mech, loop = models[geometry]
    refused = []
    for case in (c for c in CASES if c.geometry == geometry and c.regime == regime):
        try:
            traj = Planner(mech, case.limits, progress=False).follow(case.path)
        except PlanningError as exc:
            refused.append(f"{case.label} {case.path.name}: {exc}")
            continue
        _check(case, traj, mech, loop)
    assert not refused, refused

"""planning.workspace: the path scan on demand (scan_points, scan_path) against the scan of every
point and the CasADi VM, what is kept per path object, and the refusals it still makes."""
from __future__ import annotations

import gc
import math
import weakref
from unittest import mock

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import ActuatorLimits, ConingPath, GreatCirclePath, Planner, WaypointPath, WorkspaceModel

r = math.radians
LIMITS = ActuatorLimits((0.05, 0.04), (0.2, 0.25), 2.0)


def _points(seed=0, n=3000):
    """Chart points across the hemisphere and beyond: feasible, infeasible, unreachable, outside, NaN."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1.05, 1.05, (n, 2))
    u[: n // 3] *= 0.45  # most of the workspace lies within |u| < 0.5
    u[-3:] = [[np.nan, 0.1], [0.0, 0.0], [1.0, 0.0]]
    return u


def _vm(ws, u):
    return ws.evaluate(u, native=False)



@pytest.mark.parametrize("path", [ConingPath(r(25)), GreatCirclePath((r(40), r(30)), (r(220), r(30))),
                                  ConingPath(r(40.5)), WaypointPath([(0.0, r(10)), (r(90), r(38)), (r(200), r(20))])],
                         ids=["cone", "slew", "cone at the edge", "spline"])
def test_the_path_scan_on_demand_is_the_scan_of_every_point(path):
    mech = Mechanism(Geometry.paper())
    ws = WorkspaceModel(mech)
    s = np.linspace(0.0, path.length, 4001)
    u = path.jets(s)[0]
    ref = ws.scan(u, s)
    made = []

    def points(idx):
        made.append(idx.size)
        return path.jets(s[idx])[0]

    assert ws.scan_points(points, s) == ref
    assert made[0] == 401  # the first pass makes a tenth of the points
    assert ws.scan_path(path, 4001) == ref
    # the VM's scan of every point agrees on the sign and the place of the smallest margin
    G = _vm(ws, u)
    G = np.where(np.isnan(G), -np.inf, G)
    assert (ref[0] < 0) == (G.min() < 0)
    if G.min() < 0:
        assert ref[1] == ws.names[int(np.argmin(G.min(axis=0)))]
    else:  # far from zero the scan reports a strided point's margin, never below the true minimum
        assert ref[0] >= G.min() - 1e-15 * max(1.0, abs(G.min()))


def test_the_scan_of_a_path_is_kept_per_path_object_and_dropped_with_it():
    mech = Mechanism(Geometry.paper())
    ws = WorkspaceModel(mech)
    path = ConingPath(r(25))
    first = ws.scan_path(path, 4001)
    with mock.patch.object(ConingPath, "jets", autospec=True, side_effect=ConingPath.jets) as spy:
        assert ws.scan_path(path, 4001) == first and spy.call_count == 0  # kept
        ws.scan_path(path, 2001)
        assert spy.call_count > 0  # another grid is scanned
    other = ConingPath(r(41))  # another path object: its own scan
    assert ws.scan_path(other, 4001)[0] < 0.0 < first[0]
    assert len(ws._scans) == 2
    refs = weakref.ref(path), weakref.ref(other)
    del path, other, spy  # the spy holds its calls' arguments
    gc.collect()
    assert [x() for x in refs] == [None, None] and len(ws._scans) == 0

    class Mine(ConingPath):  # a user's class may hold state: never kept
        pass

    assert ws.scan_path(Mine(r(25)), 4001) == first and len(ws._scans) == 0


def test_an_infeasible_path_is_still_refused_at_its_first_crossing():
    mech = Mechanism(Geometry.paper())
    planner = Planner(mech, LIMITS)
    path = ConingPath(r(41))
    ws = WorkspaceModel(mech)
    s = np.linspace(0.0, path.length, planner.grid * planner.dense + 1)
    g = _vm(ws, path.jets(s)[0])
    first = int(np.flatnonzero(np.any(~(g >= 0), axis=1))[0])
    for _ in range(2):  # the second time from the kept scan
        with pytest.raises(Exception, match="infeasible region") as info:
            planner.parameterise(path, jerk=False)
        assert info.value.s == pytest.approx(s[first], abs=1e-15)


def test_a_waypoint_outside_the_workspace_is_named():
    planner = Planner(Mechanism(Geometry.paper()), LIMITS)
    path = WaypointPath([(0.0, r(10)), (r(90), r(60)), (r(200), r(20))])
    for _ in range(2):  # the second time from the kept answer
        with pytest.raises(Exception, match="waypoint 1 .* is not reachable") as info:
            planner.parameterise(path, jerk=False)
        assert info.value.waypoint == 1
    # the batch answer is the one of every waypoint by the VM
    w = np.asarray(path.waypoints)
    vm = WorkspaceModel(Mechanism(Geometry.paper()))
    vm._kernel = False
    g = vm.evaluate(attitude.euler_to_chart(w[:, 0], w[:, 1]))
    assert planner.workspace.attitudes_feasible(path, w) == bool(np.all(g >= 0)) is False
    assert planner.workspace.attitudes_feasible(path, w[[0, 2]]) is bool(np.all(g[[0, 2]] >= 0)) is True

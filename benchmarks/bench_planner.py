"""Planner: TOPP durations and solve times against TOPP-RA on the same paths and limits, the
jerk-limited stage against the v/a optimum, and point-to-point against ruckig alone.

TOPP-RA gets the very same geometric path (a ``toppra`` path object that calls the planner's
exact CasADi stroke derivatives) and the same grid, so any duration difference is the solver's.
For duration rows ``speedup`` is baseline duration / project duration: the issue's goal
"durations at most 1.01x TOPP-RA's" is a ratio >= 1/1.01.
"""
from __future__ import annotations

import math
import time

import numpy as np

from common import Row, best_time

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import (ActuatorLimits, ConingPath, GreatCirclePath, Planner, WaypointPath,
                                    solve_topp)

NAME = "planner"
DESCRIPTION = "time-optimal path parameterisation vs TOPP-RA; point-to-point vs ruckig alone"

GRID = {"tiny": 100, "small": 400, "full": 1000}
REPEAT = {"tiny": 1, "small": 3, "full": 3}
LIMITS = ActuatorLimits((0.05, 0.04), (0.2, 0.25), 2.0)


def _paths(size):
    r = math.radians
    paths = [GreatCirclePath((r(40), r(30)), (r(220), r(30)), name="great circle through home")]
    if size != "tiny":
        paths += [ConingPath(r(25), name="coning 25 deg"),
                  WaypointPath([(0.0, r(10)), (r(90), r(30)), (r(200), r(20)), (r(300), r(32))], name="spline 4 waypoints")]
    return paths


def _toppra_path(bound, length):
    import toppra  # noqa: PLC0415 - benchmark-only dependency

    class ExactPath(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, path_positions, order=0):
            S = bound.sample(np.atleast_1d(path_positions))
            return (S.d, S.dd, S.ddd)[order]

        @property
        def dof(self):
            return 2

        @property
        def path_interval(self):
            return np.array([0.0, length])

    return ExactPath()


def _toppra_duration(bound, length, grid):
    import toppra  # noqa: PLC0415
    from toppra import algorithm, constraint  # noqa: PLC0415

    toppra.setup_logging("WARNING") if hasattr(toppra, "setup_logging") else None
    vlim = np.array([[-v, v] for v in LIMITS.v_max])
    alim = np.array([[-a, a] for a in LIMITS.a_max])
    path = _toppra_path(bound, length)
    gp = np.linspace(0.0, length, grid + 1)

    def solve():
        inst = algorithm.TOPPRA([constraint.JointVelocityConstraint(vlim), constraint.JointAccelerationConstraint(alim)],
                                path, gridpoints=gp, parametrizer="ParametrizeConstAccel")
        return inst.compute_trajectory(0.0, 0.0).duration

    return solve


def run(size: str) -> list[Row]:
    try:
        import toppra  # noqa: F401, PLC0415
    except ImportError:
        return [Row(NAME, "skipped", 0, "-", float("nan"), "toppra not installed (pip install toppra)", float("nan"))]
    import logging
    logging.getLogger("toppra").setLevel(logging.WARNING)
    mech = Mechanism(Geometry.paper())
    grid = GRID[size]
    rep = REPEAT[size]
    rows = []
    for path in _paths(size):
        bound = path.bind(mech)
        S = bound.sample(np.linspace(0.0, path.length, grid + 1))
        ours = solve_topp(S, LIMITS)
        tr_solve = _toppra_duration(bound, path.length, grid)
        theirs = tr_solve()
        t_ours = best_time(lambda: solve_topp(S, LIMITS), repeat=rep)
        t_theirs = best_time(tr_solve, repeat=rep)
        rows.append(Row(NAME, f"{path.name}: TOPP v/a solve, {grid} segments", 1, "solve_topp (CasADi+IPOPT)", t_ours,
                        "toppra.TOPPRA", t_theirs, note="solve time incl. NLP build"))
        rows.append(Row(NAME, f"{path.name}: v/a duration", 1, f"{ours.duration:.6f} s", ours.duration,
                        f"{theirs:.6f} s", theirs, goal=1 / 1.01,
                        note=f"ratio ours/TOPP-RA = {ours.duration / theirs:.6f}"))
        planner = Planner(mech, LIMITS, grid=grid, intervals=100 if size == "tiny" else None)
        t0 = time.perf_counter()
        traj = planner.follow(path)
        t_plan = time.perf_counter() - t0
        rows.append(Row(NAME, f"{path.name}: jerk-limited + ruckig at 1 kHz, duration", 1,
                        f"{traj.duration:.4f} s", traj.duration, "v/a optimum (lower bound)", ours.duration,
                        note=(f"emitted/v-a duration = {traj.duration / ours.duration:.4f} "
                              f"(j_max {LIMITS.j_max[0]:g} m/s^3, 1 % planning margin); max limit ratio "
                              f"{traj.verification.max_ratio:.6f}; path deviation {traj.path_deviation_deg:.2g} deg; "
                              f"follow() wall time {t_plan:.3g} s")))
    # point to point vs ruckig alone (rest to rest, both strokes synchronised)
    r = math.radians
    planner = Planner(mech, LIMITS)
    for start, goal in [((r(300), r(25)), (r(120), r(30))), ((0.0, 0.0), (r(45), r(35)))][: 1 if size == "tiny" else 2]:
        d0, d1 = mech.inverse(*start), mech.inverse(*goal)
        t0 = time.perf_counter()
        traj = planner.point_to_point(start, goal)
        t_p = time.perf_counter() - t0
        import ruckig  # noqa: PLC0415
        otg = ruckig.Ruckig(2)
        inp = ruckig.InputParameter(2)
        inp.current_position, inp.target_position = list(d0), list(d1)
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(LIMITS.v_max), list(LIMITS.a_max), list(LIMITS.j_max)
        tr = ruckig.Trajectory(2)

        def alone():
            otg.calculate(inp, tr)

        t_r = best_time(alone, repeat=rep, number=20)
        label = f"p2p ({math.degrees(start[0]):.0f},{math.degrees(start[1]):.0f})->({math.degrees(goal[0]):.0f},{math.degrees(goal[1]):.0f}) deg"
        rows.append(Row(NAME, f"{label}: duration", 1, f"{traj.duration:.4f} s", traj.duration,
                        f"ruckig alone {tr.duration:.4f} s", tr.duration, goal=1 / 1.01,
                        note=f"route {traj.route}; ours is rounded up to the 1 ms tick"))
        rows.append(Row(NAME, f"{label}: time", 1, "Planner.point_to_point", t_p, "ruckig calculate", t_r,
                        note="project time includes 1 kHz sampling, FK and dense verification"))
    return rows

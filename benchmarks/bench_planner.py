"""Planner: the v/a stage against TOPP-RA (both discretisation schemes), the whole jerk-limited
``follow()`` against the first generation's reference NLP, re-targeting, slow limits, and the
per-tick kinematics calls of an online loop.

TOPP-RA gets the very same geometric path (a ``toppra`` path object that calls the planner's
exact stroke derivatives) and the same grid, with the matching discretisation scheme, so a
duration difference is the solver's and a time difference is the algorithm's. Our v/a time
includes binding the path to the mechanism and sampling its derivatives; a second row per path and
scheme times the whole call ``Planner.parameterise(path, jerk=False)`` (workspace check, binding,
solve and the refinement between the nodes) against the same TOPP-RA solve.
"""
from __future__ import annotations

import copy
import math
import statistics
import time

import numpy as np
from common import Row, best_time
from oracles.topp_nlp import solve_jerk_limited, solve_topp_nlp

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import (
    ActuatorLimits,
    ConingPath,
    GreatCirclePath,
    Planner,
    WaypointPath,
    solve_topp,
)

NAME = "planner"
DESCRIPTION = "v/a stage vs TOPP-RA, jerk-limited follow() end to end, retarget, per-tick kinematics"

GRID = {"tiny": 100, "small": 400, "full": 400}
REPEAT = {"tiny": 1, "small": 3, "full": 5}
#: follow() is timed as the best of this many calls after the warm-up call (a single call on the
#: shared machine was measured up to 2x its quiet time)
FOLLOW_REPEAT = {"tiny": 1, "small": 2, "full": 3}
LIMITS = ActuatorLimits((0.05, 0.04), (0.2, 0.25), 2.0)
r = math.radians


def _va_paths(size):
    paths = [GreatCirclePath((r(40), r(30)), (r(220), r(30)), name="great circle through home")]
    if size != "tiny":
        paths += [ConingPath(r(25), name="coning 25 deg"),
                  WaypointPath([(0.0, r(10)), (r(90), r(30)), (r(200), r(20)), (r(300), r(32))],
                               name="spline 4 waypoints")]
    return paths


def _follow_paths(size):
    """The issue's paths of 1-8 s (table1 geometry, 50 mm/s, 200 mm/s^2, 2000 mm/s^3)."""
    paths = [WaypointPath([(r(84), r(9)), (r(91), r(15)), (r(140), r(17))], name="short spline (issue repro)")]
    if size != "tiny":
        paths += [WaypointPath([(0, 0), (r(90), r(20)), (r(200), r(25))], name="spline from home"),
                  GreatCirclePath((r(40), r(30)), (r(220), r(30)), name="slew through home"),
                  ConingPath(r(30.27), alpha0=r(290.0), sweep=r(241.5), name="coning arc 30.27 deg"),
                  ConingPath(r(20), alpha0=r(10), sweep=2 * math.pi, name="coning circle 20 deg"),
                  ConingPath(r(36.6), name="coning circle 36.6 deg")]
    return paths


def _toppra(bound, length, grid, scheme):
    import toppra  # noqa: PLC0415 - benchmark-only dependency
    from toppra import algorithm, constraint  # noqa: PLC0415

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

    kind = {"collocation": constraint.DiscretizationType.Collocation,
            "interpolation": constraint.DiscretizationType.Interpolation}[scheme]
    vlim = np.array([[-v, v] for v in LIMITS.v_max])
    alim = np.array([[-a, a] for a in LIMITS.a_max])
    gp = np.linspace(0.0, length, grid + 1)

    def solve():
        path = ExactPath()
        vc = constraint.JointVelocityConstraint(vlim)
        ac = constraint.JointAccelerationConstraint(alim, discretization_scheme=kind)
        inst = algorithm.TOPPRA([vc, ac], path, gridpoints=gp, parametrizer="ParametrizeConstAccel")
        return inst.compute_trajectory(0.0, 0.0).duration

    return solve


def _va_rows(size) -> list[Row]:
    try:
        import toppra  # noqa: F401, PLC0415
    except ImportError:
        return [Row(NAME, "skipped", 0, "v/a stage vs TOPP-RA", float("nan"),
                    "toppra not installed (pip install toppra, or the bench extra)", float("nan"))]
    import logging
    logging.getLogger("toppra").setLevel(logging.WARNING)
    mech = Mechanism(Geometry.paper())
    grid, rep = GRID[size], REPEAT[size]
    rows = []
    for path in _va_paths(size):
        nodes = np.linspace(0.0, path.length, grid + 1)
        for scheme in ("collocation", "interpolation"):
            def ours(path=path, scheme=scheme, nodes=nodes):
                S = path.bind(mech).sample(nodes)
                return solve_topp(S, LIMITS, scheme=scheme)

            res = ours()
            theirs = _toppra(path.bind(mech), path.length, grid, scheme)
            d_theirs = theirs()
            t_ours = best_time(ours, repeat=rep, number=5)
            t_theirs = best_time(theirs, repeat=rep)
            note = (f"durations ours {res.duration:.6f} s, TOPP-RA {d_theirs:.6f} s "
                    f"(ratio {res.duration / d_theirs:.7f})")
            if scheme == "collocation":
                oracle = solve_topp_nlp(path.bind(mech).sample(nodes), LIMITS)
                note += (f"; convex NLP oracle {oracle.duration:.6f} s "
                         f"(rel. diff {res.duration / oracle.duration - 1:.1e})")
            rows.append(Row(NAME, f"{path.name}: v/a stage ({scheme}), {grid} segments, incl. path binding", 1,
                            "reachability (solve_topp)", t_ours, f"toppra.TOPPRA ({scheme})", t_theirs, goal=10.0,
                            note=note))
            rows.append(_parameterise_row(mech, path, grid, scheme, rep, theirs, d_theirs))
    return rows


def _parameterise_row(mech, path, grid, scheme, rep, theirs, d_theirs) -> Row:
    """The whole v/a call, ``Planner.parameterise(path, jerk=False)``, against TOPP-RA's solve on the same grid.

    End to end: the workspace check of the path (waypoints and ``grid * dense + 1`` points),
    binding and sampling it, the v/a solve, and the refinement that holds v_max and a_max
    between the nodes (re-solves included). TOPP-RA checks none of that: its time is its solve
    alone. The three are timed in turn, ``rep`` times, and each keeps its best (on the shared
    machine a load that comes and goes would otherwise decide the ratio).
    """
    planner = Planner(mech, LIMITS, grid=grid, scheme=scheme)
    plan = planner.parameterise(path, jerk=False)  # opens the compiled kernels (once per process)
    # a new path object per call: nothing of an earlier call's is kept for it (the workspace scan
    # and the check points' derivatives are kept per path object, for the same path planned again)
    fresh = iter([copy.copy(path) for _ in range(5 * max(rep, 1))])
    t_cold = t_call = t_theirs = float("inf")
    for _ in range(max(rep, 1)):
        t_cold = min(t_cold, best_time(lambda: planner.parameterise(next(fresh), jerk=False), repeat=1, number=5))
        t_call = min(t_call, best_time(lambda: planner.parameterise(path, jerk=False), repeat=1, number=5))
        t_theirs = min(t_theirs, best_time(theirs, repeat=1, number=2))
    note = (f"a new path object each call {t_cold * 1e3:.2f} ms ({t_theirs / t_cold:.1f}x); the same path "
            f"object again {t_call * 1e3:.2f} ms ({t_theirs / t_call:.1f}x); plan {plan.duration:.6f} s after "
            f"{plan.refinements} refinement(s) (ratios v {plan.ratios['v_max']:.9f}, a {plan.ratios['a_max']:.9f} "
            f"at 8 points per segment), v/a optimum {plan.va.duration:.6f} s, TOPP-RA {d_theirs:.6f} s "
            "(limits at the nodes only)")
    return Row(NAME, f"{path.name}: parameterise(jerk=False) ({scheme}), {grid} segments, end to end, new path", 1,
               "Planner.parameterise(jerk=False)", t_cold, f"toppra.TOPPRA ({scheme}, solve only)", t_theirs,
               goal=10.0, note=note)


def _follow_rows(size) -> list[Row]:
    mech = Mechanism(Geometry.table1())
    lim = ActuatorLimits.from_mm(50, 200, 2000)
    planner = Planner(mech, lim)
    rows, times = [], []
    for path in _follow_paths(size):
        traj = planner.follow(path)  # builds and caches the jerk NLPs of this size (once per process)
        t_follow = best_time(lambda path=path: planner.follow(path), repeat=FOLLOW_REPEAT[size])
        times.append(t_follow)
        plan = planner.parameterise(path)
        t0 = time.perf_counter()
        ref = solve_jerk_limited(path.bind(mech), planner.plan_limits, plan.va, intervals=plan.intervals)
        t_ref = time.perf_counter() - t0
        rows.append(Row(NAME, f"{path.name} ({traj.duration:.2f} s): jerk-limited follow(), end to end", 1,
                        "Planner.follow", t_follow, "first-generation jerk NLP (solve only)", t_ref,
                        note=(f"of which the solves (v/a + jerk stage) {traj.solve_time * 1e3:.0f} ms; "
                              f"plan {plan.duration:.4f} s vs reference NLP {ref.duration:.4f} s "
                              f"({plan.duration / ref.duration - 1:+.2%}); v/a lower bound {plan.va.duration:.4f} s, "
                              f"gap {plan.duration / plan.va.duration - 1:+.2%}; path deviation "
                              f"{traj.path_deviation_deg:.1e} deg; plan limit ratio "
                              f"{traj.planned_verification.max_ratio:.9f}; {plan.refinements} refinement(s); "
                              f"jerk stage by {_solver(plan)}")))
    med = statistics.median(times)
    rows.append(Row(NAME, f"median follow() over the {len(times)} paths above", 1, "Planner.follow (median)", med,
                    "issue target 150 ms", 0.150, goal=1.0,
                    note=f"times {', '.join(f'{t * 1e3:.0f} ms' for t in times)}"))
    # re-targeting a running slew
    slew = planner.follow(GreatCirclePath((r(40), r(25)), (r(220), r(25))))
    t_re = best_time(lambda: planner.retarget(slew, 0.4 * slew.duration, (r(100), r(20))), repeat=REPEAT[size])
    rows.append(Row(NAME, "retarget a running slew to a new attitude", 1, "Planner.retarget", t_re,
                    "issue target 20 ms", 0.020, goal=1.0, note="jerk-continuous splice, verified"))
    if size != "tiny":
        slow = Planner(mech, ActuatorLimits.from_mm(1, 200, 2000))
        crawl = _follow_paths(size)[0]
        traj = slow.follow(crawl)  # builds and caches the jerk NLPs of this size (once per process)
        t_crawl = best_time(lambda: slow.follow(crawl), repeat=2)
        what = f"{crawl.name} at 1 mm/s ({traj.duration:.1f} s, {traj.time.size} ticks): follow()"
        rows.append(Row(NAME, what, 1,
                        "Planner.follow", t_crawl, "issue target 2 s", 2.0, goal=1.0,
                        note=(f"of which the solves (v/a + jerk stage) {traj.solve_time:.2f} s; "
                              f"jerk stage by {_solver(slow.parameterise(crawl))}; plan limit ratio "
                              f"{traj.planned_verification.max_ratio:.9f}; path deviation "
                              f"{traj.path_deviation_deg:.1e} deg")))
        rows += _cruise_rows(mech)
        t0 = time.perf_counter()
        traj = slow.point_to_point((0.0, 0.0), (r(127.5), r(36.6)))
        t_slow = time.perf_counter() - t0
        rows.append(Row(NAME, f"point to point at 1 mm/s ({traj.duration:.1f} s, {traj.time.size} ticks)", 1,
                        "Planner.point_to_point", t_slow, "issue target 2 s", 2.0, goal=1.0,
                        note="vectorised sampling of ruckig's profile, one workspace evaluation"))
    return rows


def _solver(plan) -> str:
    """Which solver produced a jerk-limited plan's last solve (the structured one or IPOPT)."""
    status = plan.profile.status
    return "the structured solver" if status.startswith("structured") else f"IPOPT ({status})"


def _cruise_rows(mech) -> list[Row]:
    """Slow, cruise-dominated slews: the default interval cap (400) against 800 intervals, both
    against the v/a optimum (a lower bound up to the discretisation of both grids)."""
    rows = []
    path = GreatCirclePath((r(40), r(30)), (r(220), r(30)), name="slew through home")
    for v in (1.0, 2.5, 5.0, 8.0):
        lim = ActuatorLimits.from_mm(v, 200, 2000)
        default, fine = Planner(mech, lim), Planner(mech, lim, intervals=800)
        va = default.parameterise(path, jerk=False).duration
        default.parameterise(path)  # builds the NLPs of these sizes (once per process)
        fine.parameterise(path)
        t0 = time.perf_counter()
        plan = default.parameterise(path)
        t_default = time.perf_counter() - t0
        t0 = time.perf_counter()
        plan_fine = fine.parameterise(path)
        t_fine = time.perf_counter() - t0
        rows.append(Row(NAME, f"cruise: {path.name} at {v:g} mm/s, jerk-limited plan", 1,
                        f"Planner.parameterise ({plan.intervals} intervals)", t_default,
                        "the same with 800 intervals", t_fine,
                        note=(f"plan {plan.duration:.4f} s vs {plan_fine.duration:.4f} s with 800 intervals "
                              f"({(plan.duration / plan_fine.duration - 1) * 100:+.2f}%); v/a lower bound "
                              f"{va:.4f} s, gaps {(plan.duration / va - 1) * 100:+.2f}% and "
                              f"{(plan_fine.duration / va - 1) * 100:+.2f}%; last solves by {_solver(plan)} and "
                              f"{_solver(plan_fine)}")))
    return rows


def _tick_rows(size) -> list[Row]:
    from scipy.optimize import fsolve  # noqa: PLC0415

    mech = Mechanism(Geometry.table1())
    a, b = r(127.5), r(36.6)
    d = mech.inverse(a, b)
    u = attitude.euler_to_chart(a, b)
    guess = attitude.euler_to_chart(a + 1e-3, b)
    n = 2000 if size != "tiny" else 200
    arr_a, arr_b = np.array([a]), np.array([b])
    t_ik = best_time(lambda: mech.inverse(a, b), repeat=REPEAT[size], number=n)
    t_ik_batch = best_time(lambda: mech.inverse(arr_a, arr_b), repeat=REPEAT[size], number=max(n // 10, 20))
    rows = [Row(NAME, "per tick: Mechanism.inverse(alpha, beta), one point", 1, "native kernel", t_ik,
                "issue target 10 us", 10e-6, goal=1.0,
                note=f"the batch path on a 1-element array takes {t_ik_batch * 1e6:.0f} us")]
    ik, jac = mech.functions.ik_chart, mech.functions.jac_chart

    def scipy_fk():
        return fsolve(lambda x: np.asarray(ik(x)[0]).ravel() - d, guess, fprime=lambda x: np.asarray(jac(x)),
                      xtol=1e-13)

    t_fk = best_time(lambda: mech.forward(d, guess=guess), repeat=REPEAT[size], number=n)
    t_sc = best_time(scipy_fk, repeat=REPEAT[size], number=max(n // 20, 10))
    assert np.allclose(mech.forward(d, guess=guess).chart, u, atol=1e-12)
    rows.append(Row(NAME, "per tick: Mechanism.forward(strokes, guess), one warm-started point", 1, "native Newton",
                    t_fk, "scipy.optimize.fsolve (same closed form)", t_sc,
                    note=f"issue target 20 us: {'met' if t_fk <= 20e-6 else 'not met'}"))
    return rows


def run(size: str) -> list[Row]:
    return _va_rows(size) + _follow_rows(size) + _tick_rows(size)

"""The planning campaign of issue 26 (``tests/planning_campaign.py``): follow() on seeded random
paths of every kind, two geometries and three speed regimes; p50 / p90 / max of the call per
kind and regime, and the issue's reproductions that were refused on main.

The baselines are the issue's targets (every plan within 2 s; the slow regime's p90 within
0.5 s), not another implementation: no other planner plans these jerk-limited paths. A row's
note says how many plans of its cell came from the fallback chain (``docs/planning.md``).
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from common import Row

from thrustvec_opt import Geometry, Mechanism, dynamics
from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner, WaypointPath

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from planning_campaign import GEOMETRIES, KINDS, REGIMES, cases  # noqa: E402

NAME = "campaign"
DESCRIPTION = "follow() over the seeded random campaign (p50/p90/max per kind and regime) and the refused repros"

r = math.radians
PER_CELL = {"tiny": 1, "small": 2, "full": 6}
PERTURBED = Geometry.table1().replace(r=0.062, R=0.139)


def _fell_back(traj) -> bool:
    return any("solvers found no plan" in n for n in traj.notes)


def _slow_returned(traj) -> bool:
    return any("slow plan is returned" in n for n in traj.notes)


def _campaign_rows(size: str) -> list[Row]:
    chosen = cases(per_cell=PER_CELL[size])
    if size == "tiny":
        chosen = [c for c in chosen if c.regime == "fast" and c.geometry == "table1"]
    mechs = {k: Mechanism(g) for k, g in GEOMETRIES.items()}
    times: dict = {}
    fallbacks: dict = {}
    slow: dict = {}
    refused: dict = {}
    geoms: dict = {}
    for c in chosen:
        geoms.setdefault((c.regime, c.kind), set()).add(c.geometry)
        pl = Planner(mechs[c.geometry], c.limits, progress=False)
        t0 = time.perf_counter()
        try:
            traj = pl.follow(c.path)
        except Exception:  # a refusal is counted (the test suite asserts there are none)
            refused[(c.regime, c.kind)] = refused.get((c.regime, c.kind), 0) + 1
            continue
        finally:
            times.setdefault((c.regime, c.kind), []).append(time.perf_counter() - t0)
        key = (c.regime, c.kind)
        fallbacks[key] = fallbacks.get(key, 0) + _fell_back(traj)
        slow[key] = slow.get(key, 0) + _slow_returned(traj)
    rows = []
    for regime in REGIMES:
        for kind in KINDS:
            t = np.asarray(times.get((regime, kind), []))
            if t.size == 0:
                continue
            note = (f"{t.size} plans on {len(geoms[(regime, kind)])} geometries; p50 {np.percentile(t, 50):.3g} s, p90 "
                    f"{np.percentile(t, 90):.3g} s; {fallbacks.get((regime, kind), 0)} from the fallback chain "
                    f"({slow.get((regime, kind), 0)} slow plans returned); {refused.get((regime, kind), 0)} refused")
            rows.append(Row(NAME, f"{regime} {kind}s: slowest follow()", 1, "Planner.follow (max)", float(t.max()),
                            "issue target 2 s", 2.0, goal=1.0, note=note))
            if regime == "slow":
                rows.append(Row(NAME, f"{regime} {kind}s: p90 of follow()", 1, "Planner.follow (p90)",
                                float(np.percentile(t, 90)), "issue target 0.5 s", 0.5, goal=1.0))
    return rows


def _repro_rows() -> list[Row]:
    """The issue's reproductions refused on main ("no feasible jerk-limited profile" after up to
    58 s; a force-limited slew refused for a wrong cause)."""
    repros = [
        ("slow spline, 5 waypoints, 1.3 mm/s (perturbed)", PERTURBED, ActuatorLimits.from_mm(1.291, 172.88, 1889.9),
         WaypointPath([(r(316.1764), r(16.7398)), (r(0.3357), r(23.7488)), (r(333.9304), r(7.3328)),
                       (r(58.237), r(33.8945)), (r(77.6601), r(0.8773))]), {}),
        ("slow spline, 7 waypoints, 3 mm/s (perturbed)", PERTURBED, ActuatorLimits.from_mm(3.002, 76.3, 1704.3),
         WaypointPath([(r(336.4963), r(25.6729)), (r(278.5831), r(34.8408)), (r(290.2031), r(28.1699)),
                       (r(342.3775), r(28.2999)), (r(265.8507), r(23.2351)), (r(274.8651), r(37.0449)),
                       (r(238.9711), r(27.8733))]), {}),
        ("spline, 7 waypoints, 10.8 mm/s", Geometry.table1(), ActuatorLimits.from_mm(10.827, 236.15, 7345.8),
         WaypointPath([(r(112.4494), r(37.9131)), (r(47.0227), r(33.0492)), (r(273.2593), r(2.9155)),
                       (r(339.6704), r(28.8191)), (r(316.1703), r(3.1114)), (r(316.5855), r(28.3683)),
                       (r(178.4003), r(7.4601))]), {}),
        ("force-limited slew (f_max 72 % of the kinematic peak)", Geometry.table1(),
         ActuatorLimits(0.1, 1.0, 20.0, f_max=(1.0568267481447806, 1.2366573350492096)),
         GreatCirclePath((r(25.5678), r(28.0)), (r(205.5678), r(20.0))),
         {"payload": dynamics.Payload(), "load": dynamics.PropellerLoad(thrust=0.0)}),
    ]
    rows = []
    for what, geometry, lim, path, kw in repros:
        pl = Planner(Mechanism(geometry), lim, progress=False, **kw)
        t0 = time.perf_counter()
        traj = pl.follow(path)
        t = time.perf_counter() - t0
        va = pl.parameterise(path, jerk=False).duration if lim.f_max is None else float("nan")
        how = ("slow plan (fallback)" if _slow_returned(traj) else
               "jerk stage from the slow plan (fallback)" if _fell_back(traj) else "solved directly")
        rows.append(Row(NAME, f"refused on main: {what}", 1, "Planner.follow", t, "issue target 2 s", 2.0, goal=1.0,
                        note=(f"planned ({how}): {traj.duration:.4g} s"
                              + (f", {traj.duration / va:.3g} x the v/a lower bound {va:.4g} s" if va == va else ""))))
    return rows


def run(size: str) -> list[Row]:
    rows = _campaign_rows(size)
    if size != "tiny":
        rows += _repro_rows()
    return rows

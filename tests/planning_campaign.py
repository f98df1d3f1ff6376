"""The seeded random planning campaign of issue 26: paths of every kind, two geometries, three
speed regimes. One definition, used by ``tests/test_planning_campaign.py`` (every request
planned and verified independently; none refused) and by the benchmark
(``benchmarks/bench_planner.py``: p50 / p90 / max of follow() per kind and regime).

Each case is a plain tuple; :func:`cases` draws them reproducibly from a seed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from thrustvec_opt import Geometry
from thrustvec_opt.planning import ActuatorLimits, ConingPath, GreatCirclePath, WaypointPath

r = math.radians

#: The two geometries: the paper's Table 1 and a perturbed one (larger platform and base radii).
GEOMETRIES = {"table1": Geometry.table1(), "perturbed": Geometry.table1().replace(r=0.062, R=0.139)}
#: Speed regimes: ranges of v_max [mm/s], a_max [mm/s^2], j_max [mm/s^3] (drawn log-uniformly).
REGIMES = {"slow": ((1.0, 5.0), (50.0, 200.0), (1000.0, 3000.0)),
           "medium": ((8.0, 30.0), (100.0, 300.0), (2000.0, 8000.0)),
           "fast": ((40.0, 100.0), (200.0, 1000.0), (4000.0, 20000.0))}
KINDS = ("great circle", "cone", "spline")


@dataclass(frozen=True)
class Case:
    """One request of the campaign (the constructor's parameters are the attributes).

    Parameters
    ----------
    geometry, regime, kind : str
        Keys of :data:`GEOMETRIES`, :data:`REGIMES` and one of :data:`KINDS`.
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    path : ChartPath
        The path (its attitudes inside |beta| <= 38 deg).
    """

    geometry: str
    regime: str
    kind: str
    limits: ActuatorLimits
    path: object

    @property
    def label(self) -> str:
        """``"<geometry> <regime> <kind> <path name>"``."""
        return f"{self.geometry} {self.regime} {self.kind}"


def _log_uniform(rng, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _path(kind: str, rng):
    if kind == "spline":
        k = int(rng.integers(3, 6))
        a = np.cumsum(rng.uniform(r(20), r(70), k)) + rng.uniform(0, 2 * np.pi)
        b = rng.uniform(r(3), r(34), k)
        return WaypointPath(list(zip(a.tolist(), b.tolist())))
    if kind == "great circle":
        a0, a1 = rng.uniform(0, 2 * np.pi, 2)
        b0, b1 = rng.uniform(r(2), r(34), 2)
        return GreatCirclePath((float(a0), float(b0)), (float(a1), float(b1)))
    sweep = float(rng.uniform(r(30), r(300)) * rng.choice([-1.0, 1.0]))
    return ConingPath(float(rng.uniform(r(5), r(34))), alpha0=float(rng.uniform(0, 2 * np.pi)), sweep=sweep)


def cases(per_cell: int = 6, seed: int = 26) -> list[Case]:
    """``per_cell`` requests of every (geometry, regime, kind): 18 x ``per_cell`` in all.

    Parameters
    ----------
    per_cell : int
        Requests per cell (default 6: 108 requests).
    seed : int
        Seed of numpy's generator (default 26).

    Returns
    -------
    list of Case
        Reproducible for a given seed and ``per_cell``.
    """
    rng = np.random.default_rng(seed)
    out = []
    for geometry in GEOMETRIES:
        for regime, (v, a, j) in REGIMES.items():
            for kind in KINDS:
                for _ in range(per_cell):
                    lim = ActuatorLimits.from_mm(_log_uniform(rng, *v), _log_uniform(rng, *a), _log_uniform(rng, *j))
                    out.append(Case(geometry, regime, kind, lim, _path(kind, rng)))
    return out

"""Multistart design optimisation: :func:`~thrustvec_opt.studies.optimise.optimise_design` from many starts.

The starts are the base geometry and a seeded Latin hypercube over the bounds
(:func:`start_points`); the runs go to any executor (a local pool, a Dask cluster), and the
verified runs that reached the same local optimum are grouped (:func:`cluster_optima`), so the
result lists the distinct optima, best first (docs/design.md explains it with measured results).
"""
from __future__ import annotations

import concurrent.futures as cf
import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import DesignSpaceError, InputError
from ..model.geometry import Geometry
from ..util.resources import progress_bar
from .executors import abandon, local_pool
from .optimise import OBJECTIVES, OptimisationResult, check_design_space, optimise_design

__all__ = [
    "VALUE_TOL",
    "PARAM_TOL",
    "LocalOptimum",
    "MultistartResult",
    "cluster_optima",
    "optimise_multistart",
    "start_points",
]

#: Default tolerances of :func:`cluster_optima`: objective [rad or sr] and parameters (share of
#: each parameter's bound width). IPOPT converges to 1e-10 and the exchange loop to 1e-7 rad,
#: so two runs that reach the same optimum agree far inside these; distinct optima differ by
#: more in the objective or in some parameter.
VALUE_TOL = 1e-6
PARAM_TOL = 1e-3


@dataclass(frozen=True)
class LocalOptimum:
    """A distinct local optimum found by :func:`optimise_multistart`.

    The constructor's parameters are the attributes.

    Parameters
    ----------
    result : OptimisationResult
        The best verified run that reached it.
    starts : tuple of int
        Indices (into ``MultistartResult.starts``) of the starts that converged to it.
    """

    result: OptimisationResult
    starts: tuple


@dataclass(frozen=True)
class MultistartResult:
    """The outcome of :func:`optimise_multistart` (SI).

    The constructor's parameters are the attributes.

    Parameters
    ----------
    optima : tuple of LocalOptimum
        Distinct verified local optima, best objective first.
    starts : tuple of dict
        Free parameter values [m] of each start (index 0: the base geometry's, clipped).
    unverified : tuple of (int, OptimisationResult)
        Runs that did not verify (IPOPT failed or the exchange loop did not close): not optima.
    failures : tuple of (int, str)
        Starts whose run raised ("Type: message", e.g. a start that cannot be assembled).
    value_tol, param_tol : float
        The clustering tolerances used (see :func:`cluster_optima`).
    """

    optima: tuple
    starts: tuple
    unverified: tuple
    failures: tuple
    value_tol: float
    param_tol: float

    @property
    def best(self) -> OptimisationResult | None:
        """The best verified optimum (None if no run verified)."""
        return self.optima[0].result if self.optima else None

    def summary(self) -> dict:
        """The result in mm and degrees (sr for solid angles).

        Returns
        -------
        dict
            JSON-serialisable: the distinct optima (each an :meth:`OptimisationResult.summary`
            with its starts), the unverified runs, the failures and the tolerances.
        """
        angle = bool(self.optima) and self.optima[0].result.objective == "cone"
        return {
            "starts": len(self.starts),
            "distinct_optima": len(self.optima),
            "value_tol": math.degrees(self.value_tol) if angle else self.value_tol,
            "value_tol_unit": "deg" if angle else "objective unit",
            "param_tol_share_of_bounds": self.param_tol,
            "optima": [{**o.result.summary(), "starts": list(o.starts)} for o in self.optima],
            "unverified": [{"start": i, "ipopt_status": r.status, "value": r.value} for i, r in self.unverified],
            "failures": [{"start": i, "error": e} for i, e in self.failures],
        }


def _check_seed(seed) -> None:
    # numpy's own refusal ("expected non-negative integer") names neither the argument nor the value
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")


def start_points(free: dict, n: int, *, geometry: Geometry | None = None, seed: int = 0) -> list[dict]:
    """``n`` starts of a multistart: the base geometry's free values clipped into the bounds,
    then a seeded Latin hypercube over the bounds (each parameter's range cut into n - 1
    strata, one start per stratum, strata paired at random).

    Parameters
    ----------
    free : dict
        Free parameter name -> (lower, upper) [m], as for :func:`optimise_design`.
    n : int
        Number of starts, >= 1.
    geometry : Geometry, optional
        Base design (default ``Geometry.paper()``).
    seed : int
        Seed of the hypercube (same seed, same starts), >= 0.

    Returns
    -------
    list of dict
        Free parameter name -> value [m] of each start (not validated: a start that cannot
        be assembled fails when optimised, and is reported as such).

    Raises
    ------
    DesignSpaceError
        Bad free parameters or bounds.
    InputError
        ``seed`` is not an integer >= 0.
    """
    free = check_design_space(free)
    _check_seed(seed)
    geometry = geometry if geometry is not None else Geometry.paper()
    out = [{k: min(max(getattr(geometry, k), lo), hi) for k, (lo, hi) in free.items()}]
    rng = np.random.default_rng(seed)
    m = n - 1
    if m > 0:
        cols = {k: lo + (hi - lo) * (rng.permutation(m) + rng.uniform(size=m)) / m for k, (lo, hi) in free.items()}
        out += [{k: float(cols[k][i]) for k in free} for i in range(m)]
    return out


def _run_start(args):
    """Worker entry (module level, so it pickles): ("ok", result) or ("error", "Type: message")."""
    geometry, changes, index, free, kwargs = args
    try:
        start = geometry.replace(**changes, name=f"{geometry.name}+start{index}")
        return "ok", optimise_design(free, geometry=start, progress=False, **kwargs)
    except Exception as exc:  # noqa: BLE001 - a start that fails is a result of the multistart
        return "error", f"{type(exc).__name__}: {exc}"


def cluster_optima(values, params, widths, *, value_tol: float = VALUE_TOL,
                   param_tol: float = PARAM_TOL) -> list[list[int]]:
    """Group runs that reached the same local optimum.

    Runs are taken best value first; a run joins the first group whose best run is within
    ``value_tol`` in the objective **and** within ``param_tol * widths[k]`` in every parameter
    k, else it starts a new group.

    Parameters
    ----------
    values : array (n,)
        Objective of each run (rad or sr).
    params : array (n, m)
        Free parameters of each run [m].
    widths : array (m,)
        Bound widths of the parameters [m] (the scale of ``param_tol``).
    value_tol, param_tol : float
        Tolerances (objective unit; share of the bound width).

    Returns
    -------
    list of list of int
        Run indices per group, the best group first, each group's best run first.

    Raises
    ------
    InputError
        A tolerance that is not > 0.
    """
    values = np.asarray(values, dtype=float)
    params = np.atleast_2d(np.asarray(params, dtype=float))
    widths = np.asarray(widths, dtype=float)
    if not (value_tol > 0 and param_tol > 0):
        raise InputError(f"clustering tolerances must be > 0, got value_tol={value_tol!r}, param_tol={param_tol!r}")
    groups: list[list[int]] = []
    for i in np.argsort(-values, kind="stable"):
        for grp in groups:
            j = grp[0]
            if abs(values[i] - values[j]) <= value_tol and np.all(np.abs(params[i] - params[j]) <= param_tol * widths):
                grp.append(int(i))
                break
        else:
            groups.append([int(i)])
    return groups


def optimise_multistart(free: dict, *, starts: int = 8, seed: int = 0, geometry: Geometry | None = None,
                        executor: cf.Executor | None = None, max_workers: int | None = None,
                        progress: bool | None = None, value_tol: float = VALUE_TOL, param_tol: float = PARAM_TOL,
                        **kwargs) -> MultistartResult:
    """Multistart design optimisation: :func:`optimise_design` from ``starts`` starting
    points (:func:`start_points`), distributed over ``executor``, and the distinct
    local optima among the verified runs (:func:`cluster_optima`).

    Parameters
    ----------
    free : dict
        Free parameter name -> (lower, upper) [m].
    starts : int
        Number of starts (1 to 10000); start 0 is the base geometry.
    seed : int
        Seed of the Latin hypercube of the other starts.
    geometry : Geometry, optional
        Base design (default ``Geometry.paper()``).
    executor : concurrent.futures.Executor, optional
        Where the runs go, e.g. ``distributed.Client(ADDRESS).get_executor()``; default a
        local ``ProcessPoolExecutor`` of ``max_workers`` processes.
    max_workers : int, optional
        Processes of the default pool (default all cores, never more than starts; 1: in this
        process).
    progress : bool, optional
        progress over the starts (None: shown; :func:`~thrustvec_opt.util.resources.progress_bar`).
    value_tol, param_tol : float
        Clustering tolerances (objective unit [rad or sr]; share of each bound width).
    **kwargs
        Passed to :func:`optimise_design` (objective, limits, alpha_step, resolution, tol, ...).

    Returns
    -------
    MultistartResult
        The distinct verified optima (best first), the unverified runs and the failed starts.

    Raises
    ------
    DesignSpaceError, InputError (ValueErrors)
        Bad free parameters, number of starts, seed or tolerances (before any run).
    KeyboardInterrupt, SystemExit
        Interrupted: pending runs cancelled, a pool of our own terminated.
    """
    if isinstance(starts, bool) or not isinstance(starts, int) or not 1 <= starts <= 10_000:
        raise InputError(f"starts must be an integer in [1, 10000], got {starts!r}")
    if max_workers is not None and (isinstance(max_workers, bool) or not isinstance(max_workers, int)
                                    or max_workers < 1):
        raise InputError(f"max_workers must be an integer >= 1, got {max_workers!r}")
    if not (value_tol > 0 and param_tol > 0):
        raise InputError(f"clustering tolerances must be > 0, got value_tol={value_tol!r}, param_tol={param_tol!r}")
    free = check_design_space(free)
    _check_seed(seed)
    geometry = geometry if geometry is not None else Geometry.paper()
    if "progress" in kwargs:
        raise InputError("progress is the multistart's own option")
    if kwargs.get("objective", "cone") not in OBJECTIVES:
        raise DesignSpaceError(f"unknown objective {kwargs['objective']!r}; choose from {list(OBJECTIVES)}")
    begins = start_points(free, starts, geometry=geometry, seed=seed)
    own = executor is None
    if own:
        workers = min(max_workers or os.cpu_count() or 1, starts)
        executor = local_pool(workers)
    futures: dict = {}
    outcomes: dict = {}
    try:
        futures = {executor.submit(_run_start, (geometry, s, i, free, kwargs)): i for i, s in enumerate(begins)}
        for fut in progress_bar(cf.as_completed(futures), total=starts, desc="multistart", unit="start",
                                expected_seconds=10.0, progress=progress):
            outcomes[futures[fut]] = fut.result()
    except BaseException:
        abandon(executor, futures, own=own)
        raise
    if own:
        executor.shutdown()
    failures = tuple((i, text) for i, (kind, text) in sorted(outcomes.items()) if kind == "error")
    runs = [(i, r) for i, (kind, r) in sorted(outcomes.items()) if kind == "ok"]
    good = [(i, r) for i, r in runs if r.success]
    keys = list(free)
    groups = cluster_optima([r.value for _, r in good], [[getattr(r.geometry, k) for k in keys] for _, r in good],
                            [free[k][1] - free[k][0] for k in keys], value_tol=value_tol,
                            param_tol=param_tol) if good else []
    optima = tuple(LocalOptimum(good[g[0]][1], tuple(sorted(good[j][0] for j in g))) for g in groups)
    return MultistartResult(optima=optima, starts=tuple(begins),
                            unverified=tuple((i, r) for i, r in runs if not r.success), failures=failures,
                            value_tol=float(value_tol), param_tol=float(param_tol))

"""Design studies: per-design metrics, parameter sweeps on any executor, design optimisation.

A *design point* is a :class:`~thrustvec_opt.Geometry` (with its stroke range) and a
:class:`~thrustvec_opt.constraints.DeviceLimits`. Its metrics (SI):

* ``inscribed_cone`` [rad]: the largest nutation reachable at every precession (workspace
  solver), and ``solid_angle`` [sr] of all reachable thrust directions;
* ``required_stroke`` [m]: the largest |d2|, |d3| needed to sweep the inscribed cone's rim
  (the strokes' extremes over a precession cycle grow with beta, paper Fig. 8);
* ``max_drift`` [m]: the largest horizontal excursion of the platform origin on that rim
  (constant along it for the zero-twist platform);
* ``worst_singularity``: the smallest normalised singularity measure inside the cone.

Sweeps run on all local cores by default (``ProcessPoolExecutor``) with a tqdm progress bar
and accept any :class:`concurrent.futures.Executor`, e.g. ``dask.distributed.Client(...)
.get_executor()``; nothing here imports such an engine.
"""
from __future__ import annotations

import concurrent.futures as cf
import csv
import itertools
import math
import os
from dataclasses import dataclass

import numpy as np

from .constraints import DeviceLimits
from .errors import InputError, ThrustvecError
from .fileio import atomic_write, atomic_write_csv
from .geometry import Geometry
from .kinematics import Mechanism
from .resources import ResourceLimitError
from .singularity import minimum_in_disc
from .workspace import check_resolution, workspace_boundary

__all__ = ["METRICS", "SWEEPABLE", "MAX_SWEEP_POINTS", "check_sweep_size", "evaluate_design", "stroke_extreme_on_cone",
           "sweep", "save_table", "load_table"]

#: Metric fields of a sweep table, in order (SI units, see the module docstring).
METRICS = ("inscribed_cone", "inscribed_alpha", "solid_angle", "required_stroke", "max_drift",
           "worst_singularity")
#: Parameters a sweep may vary: Geometry fields and DeviceLimits fields with a scalar value.
SWEEPABLE = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max", "assembly_margin", "cone_limit",
             "bar_radius", "clearance", "singularity_margin")
_GEOMETRY_FIELDS = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max")
#: Largest sweep accepted, in design points. One point costs ~0.5 s of CPU (evaluate_design on
#: the paper geometry), so this is already ~14 CPU hours; the table needs ~1 kB per point.
MAX_SWEEP_POINTS = 100_000
_CPU_S_PER_POINT = 0.5


def check_sweep_size(counts: dict) -> int:
    """Number of design points of a grid with ``counts`` (name -> number of values); raises
    :class:`~thrustvec_opt.resources.ResourceLimitError` (a ValueError) naming the counts when it exceeds :data:`MAX_SWEEP_POINTS` (before anything
    is allocated)."""
    total = math.prod(int(c) for c in counts.values())
    if total > MAX_SWEEP_POINTS:
        sizes = " x ".join(f"{c:g} {n}" for n, c in counts.items())
        raise ResourceLimitError(f"the sweep has {sizes} = {float(total):.3g} design points, above the limit of "
                         f"{MAX_SWEEP_POINTS} (~{MAX_SWEEP_POINTS * _CPU_S_PER_POINT / 3600:.0f} CPU hours at "
                         f"~{_CPU_S_PER_POINT:g} s per point): use fewer values")
    return total


def _split(changes: dict, geometry: Geometry, limits: DeviceLimits) -> tuple[Geometry, DeviceLimits]:
    g = {k: v for k, v in changes.items() if k in _GEOMETRY_FIELDS}
    lim = {k: v for k, v in changes.items() if k not in _GEOMETRY_FIELDS}
    return (geometry.replace(**g) if g else geometry), (limits.replace(**lim) if lim else limits)


def stroke_extreme_on_cone(mech: Mechanism, beta: float, slider: int = 2, kind: str = "max",
                           tol: float = 1e-12) -> tuple[float, float]:
    """Extreme stroke of ``slider`` (2 or 3) over a precession cycle at nutation ``beta`` [rad].

    A 0.1-deg scan brackets the extreme, golden-section search refines it to ``tol`` [rad].
    Returns (stroke [m], alpha [rad] in [0, 2 pi)). ``kind`` is ``"max"`` or ``"min"``.
    """
    if slider not in (2, 3) or kind not in ("max", "min"):
        raise InputError(f"slider must be 2 or 3 and kind 'max' or 'min', got {slider!r}, {kind!r}")
    col, sign = slider - 2, (1.0 if kind == "max" else -1.0)
    step = math.radians(0.1)
    alpha = np.arange(3600) * step
    # the kinematics alone: at a rim limited by the stroke range the extreme is that limit
    k = int(np.argmax(sign * mech.inverse(alpha, beta, check_range=False)[:, col]))
    lo, hi = alpha[k] - step, alpha[k] + step
    golden = (math.sqrt(5) - 1) / 2

    def f(x):
        return sign * float(mech.inverse(x, beta, check_range=False)[col])

    c, e = hi - golden * (hi - lo), lo + golden * (hi - lo)
    fc, fe = f(c), f(e)
    while hi - lo > tol:
        if fc > fe:
            hi, e, fe = e, c, fc
            c = hi - golden * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, e, fe
            e = lo + golden * (hi - lo)
            fe = f(e)
    best = 0.5 * (lo + hi)
    return sign * f(best), float(np.mod(best, 2 * np.pi))


def evaluate_design(geometry: Geometry, limits: DeviceLimits | None = None, *,
                    resolution: float = math.radians(1.0)) -> dict:
    """Metrics of one design point (see the module docstring), as a dict of floats (SI).

    ``resolution`` is the precession step of the workspace boundary [rad]; the inscribed cone
    is refined between samples by the workspace solver, so 1 deg suffices for sweeps.
    Raises what the workspace solver raises (e.g. when the home pose violates a constraint).
    """
    limits = limits or DeviceLimits()
    wb = workspace_boundary(geometry, limits, resolution=resolution)
    cone = wb.inscribed_cone
    mech = Mechanism(geometry)
    pose = mech.pose(np.linspace(0.0, 2 * np.pi, 73), cone)
    required = max(abs(stroke_extreme_on_cone(mech, cone, s, kind, tol=1e-9)[0])
                   for s in (2, 3) for kind in ("max", "min"))
    worst = minimum_in_disc(mech, cone, n_alpha=181, n_beta=31).mu if cone > 0 else float("nan")
    return {
        "inscribed_cone": float(cone),
        "inscribed_alpha": float(wb.inscribed_alpha),
        "solid_angle": float(wb.solid_angle),
        "required_stroke": float(required),
        "max_drift": float(np.max(np.hypot(pose.origin[:, 0], pose.origin[:, 1]))),
        "worst_singularity": float(worst),
    }


def _evaluate_point(args):
    """Worker entry (module level, so it pickles): returns (index, metrics or error text)."""
    index, geometry, limits, changes, resolution = args
    try:
        g, lim = _split(changes, geometry, limits)
        return index, evaluate_design(g, lim, resolution=resolution), ""
    except (ThrustvecError, ValueError) as exc:
        # A design that cannot be built or has no workspace is a result of the sweep, not a crash.
        return index, None, f"{type(exc).__name__}: {exc}"


@dataclass(frozen=True)
class _Grid:
    names: tuple
    points: list


def _grid(grid: dict) -> _Grid:
    if not grid:
        raise InputError("a sweep needs at least one parameter with values")
    for name, values in grid.items():
        if name not in SWEEPABLE:
            raise InputError(f"cannot sweep {name!r}: choose from {SWEEPABLE}")
        vals = np.atleast_1d(np.asarray(values, dtype=float))
        if vals.size == 0 or not np.all(np.isfinite(vals)):
            raise InputError(f"sweep values of {name!r} must be a non-empty list of finite numbers, got {values!r}")
    names = tuple(grid)
    check_sweep_size({n: np.size(grid[n]) for n in names})
    points = [dict(zip(names, combo)) for combo in
              itertools.product(*(np.atleast_1d(np.asarray(grid[n], dtype=float)).tolist() for n in names))]
    return _Grid(names, points)


def sweep(grid: dict, *, geometry: Geometry | None = None, limits: DeviceLimits | None = None,
          executor: cf.Executor | None = None, progress: bool = True,
          resolution: float = math.radians(1.0), max_workers: int | None = None) -> np.ndarray:
    """Evaluate every combination of ``grid`` (name -> values, SI) around a base design.

    Parameters
    ----------
    grid : dict
        Parameters from :data:`SWEEPABLE` and their values (metres, radians).
    geometry, limits : base design (default: ``Geometry.paper()`` and ``DeviceLimits()``).
    executor : concurrent.futures.Executor, optional
        Where to run; default a ``ProcessPoolExecutor`` of ``max_workers`` processes (default
        all local cores; never more than there are points), closed after.
    progress : bool
        Show a tqdm progress bar.
    max_workers : int, optional
        Processes of the default executor (ignored with ``executor``).

    On an interruption (Ctrl-C, SIGTERM) the workers of the default executor are terminated,
    so the sweep stops at once; on a caller's executor the points not yet started are cancelled.

    Returns
    -------
    numpy structured array, one row per design point: the swept parameters, the
    :data:`METRICS` (NaN where the point failed) and ``error`` (the reason, empty if none).
    """
    from tqdm.auto import tqdm

    geometry = geometry or Geometry.paper()
    limits = limits or DeviceLimits()
    g = _grid(grid)
    check_resolution(resolution)  # every point would refuse it: once, before starting any
    jobs = [(i, geometry, limits, p, resolution) for i, p in enumerate(g.points)]
    own = executor is None
    if max_workers is not None and (isinstance(max_workers, bool) or not isinstance(max_workers, int)
                                    or max_workers < 1):
        raise InputError(f"max_workers must be an integer >= 1, got {max_workers!r}")
    if own:
        executor = cf.ProcessPoolExecutor(max_workers=min(max_workers or os.cpu_count() or 1, len(jobs)),
                                          initializer=_worker_init)
    dtype = [(n, "f8") for n in g.names] + [(m, "f8") for m in METRICS] + [("error", "U200")]
    table = np.zeros(len(jobs), dtype=dtype)
    for i, p in enumerate(g.points):
        for n, v in p.items():
            table[n][i] = v
    futures = []
    try:
        futures = [executor.submit(_evaluate_point, job) for job in jobs]
        for fut in tqdm(cf.as_completed(futures), total=len(futures), disable=not progress, desc="sweep"):
            i, metrics, err = fut.result()
            for m in METRICS:
                table[m][i] = metrics[m] if metrics else np.nan
            table["error"][i] = err[:200]
    except BaseException:
        _abandon(executor, futures, own=own)
        raise
    if own:
        executor.shutdown()
    return table


def _worker_init() -> None:
    """Sweep workers leave Ctrl-C to the parent (which terminates them): no traceback per worker."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _abandon(executor: cf.Executor, futures, *, own: bool) -> None:
    """Stop the workers of our own process pool now; on a caller's executor cancel what has
    not started (its running points finish there)."""
    if own and isinstance(executor, cf.ProcessPoolExecutor):
        # Terminated workers break the pool: its manager fails every pending point and exits,
        # so the shutdown below returns at once. (Cancelling those futures first races with
        # that manager on Python < 3.12, which then prints an InvalidStateError traceback.)
        terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
        if terminate is not None:
            terminate()
        else:
            for proc in list((getattr(executor, "_processes", None) or {}).values()):
                proc.terminate()
        executor.shutdown(wait=True)
        return
    for fut in futures:
        fut.cancel()
    if own:
        executor.shutdown(wait=False, cancel_futures=True)


def save_table(table: np.ndarray, path) -> None:
    """Write a sweep table atomically: ``.csv`` (header names the SI units) or ``.npy``."""
    path = os.fspath(path)
    if path.endswith(".npy"):
        with atomic_write(path, "wb") as fh:
            np.save(fh, table, allow_pickle=False)
        return
    if not path.endswith(".csv"):
        raise InputError(f"sweep tables are saved as .csv or .npy, got {path!r}")
    units = {"inscribed_cone": "rad", "inscribed_alpha": "rad", "solid_angle": "sr", "required_stroke": "m",
             "max_drift": "m", "worst_singularity": "1", "cone_limit": "rad", "error": ""}
    atomic_write_csv(path, [f"{n} [{units.get(n, 'm')}]" if units.get(n, "m") else n for n in table.dtype.names],
                     ([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row] for row in table))


def load_table(path) -> np.ndarray:
    """Read a table written by :func:`save_table` (``.npy`` round-trips exactly)."""
    path = os.fspath(path)
    if path.endswith(".npy"):
        return np.load(path, allow_pickle=False)
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    names = [h.split(" [")[0] for h in rows[0]]
    dtype = [(n, "U200") if n == "error" else (n, "f8") for n in names]
    out = np.zeros(len(rows) - 1, dtype=dtype)
    for i, r in enumerate(rows[1:]):
        out[i] = tuple(v if n == "error" else float(v) for n, v in zip(names, r))
    return out

"""Design studies: per-design metrics, parameter sweeps on any executor, design optimisation.

A *design point* is a :class:`~thrustvec_opt.Geometry` (with its stroke range) and a
:class:`~thrustvec_opt.analysis.device_limits.DeviceLimits`. Its metrics (SI):

* ``inscribed_cone`` [rad]: the largest nutation reachable at every precession (workspace
  solver), and ``solid_angle`` [sr] of all reachable thrust directions;
* ``required_stroke`` [m]: the largest |d2|, |d3| needed to sweep the inscribed cone's rim
  (the strokes' extremes over a precession cycle grow with beta, paper Fig. 8);
* ``max_drift`` [m]: the largest horizontal excursion of the platform origin on that rim
  (constant along it for the zero-twist platform);
* ``worst_singularity``: the smallest normalised singularity measure inside the cone.

Sweeps run on all local cores by default (``ProcessPoolExecutor``) with a tqdm progress bar
and accept any :class:`concurrent.futures.Executor`, e.g. ``distributed.Client(ADDRESS)
.get_executor()`` for a Dask cluster; nothing here imports such an engine. Points are
submitted a few at a time (bounded memory), a failing point is a row with its error, and
with ``store=`` the results stream into an append-only folder that a stopped sweep resumes
from (:mod:`thrustvec_opt.studies.sweeps` is the engine; docs/design.md, "Running on a cluster").

``sweep(grid, metrics=M)`` evaluates a caller's metrics object instead of these, and its grid may
also vary the extra parameters ``M`` declares (:mod:`thrustvec_opt.studies.metrics`; docs/design.md,
"Custom metrics").
"""
from __future__ import annotations

import concurrent.futures as cf  # noqa: F401 - tests patch cf.ProcessPoolExecutor through this name
import csv
import math
import os
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _distribution_version

import numpy as np

from ..analysis.constraints import DeviceLimits, geometry_values
from ..analysis.device_limits import SCALAR_RANGES, validate_limits
from ..analysis.singularity import minimum_in_disc
from ..analysis.strokes import stroke_extreme_on_cone
from ..analysis.workspace import check_resolution, workspace_boundary
from ..errors import InputError
from ..kinematics.mechanism import Mechanism
from ..model.geometry import Geometry, validate_geometry
from ..util.fileio import atomic_write
from ..util.interrupt import received as _interrupts_received
from ..util.resources import ResourceLimitError, check_memory
from . import sweeps
from .grid import Grid
from .metrics import MetricSpec, metric_spec
from .sweep_store import SweepStore, check_disk
from .sweeps import ERROR_CHARS

__all__ = ["METRICS", "SWEEPABLE", "MAX_SWEEP_POINTS", "check_sweep_size", "check_sweep_values", "evaluate_design",
           "sweep", "save_table", "load_table", "open_store", "table_dtype"]

#: Metric fields of a sweep table, in order (SI units, see the module docstring).
METRICS = ("inscribed_cone", "inscribed_alpha", "solid_angle", "required_stroke", "max_drift",
           "worst_singularity")
#: Parameters a sweep may vary: Geometry fields and DeviceLimits fields with a scalar value.
SWEEPABLE = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max", "assembly_margin", "cone_limit",
             "bar_radius", "clearance", "singularity_margin")
_GEOMETRY_FIELDS = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max")
#: Default largest sweep accepted, in design points. One point costs ~0.5 s of CPU
#: (evaluate_design on the paper geometry), so this is already ~14 CPU hours; a cluster run may
#: raise it (``max_points=``, ``--max-points``). The table needs ~0.9 kB per point.
MAX_SWEEP_POINTS = 100_000
#: Hard ceiling of ``max_points`` (the grid index arithmetic and the store's int32 rows).
_MAX_POINTS_CEILING = 2**31 - 1
_CPU_S_PER_POINT = 0.5


def check_sweep_size(counts: dict, limit: int = MAX_SWEEP_POINTS) -> int:
    """Number of design points of a grid, checked before anything is allocated.

    Parameters
    ----------
    counts : dict
        Parameter name -> number of values.
    limit : int
        Largest number of points accepted (default :data:`MAX_SWEEP_POINTS`).

    Returns
    -------
    int
        The number of points (the product of the counts).

    Raises
    ------
    ResourceLimitError (a ValueError)
        More points than ``limit``; the message names the counts and the CPU time they need.
    """
    limit = _check_limit(limit)
    total = math.prod(int(c) for c in counts.values())
    if total > limit:
        sizes = " x ".join(f"{c:g} {n}" for n, c in counts.items())
        raise ResourceLimitError(f"the sweep has {sizes} = {float(total):.3g} design points, above the limit of "
                                 f"{limit} (~{limit * _CPU_S_PER_POINT / 3600:.0f} CPU hours at "
                                 f"~{_CPU_S_PER_POINT:g} s per point): use fewer values")
    return total


def _check_limit(limit) -> int:
    if isinstance(limit, bool) or not isinstance(limit, (int, np.integer)) or not 1 <= limit <= _MAX_POINTS_CEILING:
        raise InputError(f"the sweep point limit must be an integer in [1, {_MAX_POINTS_CEILING}], got {limit!r}")
    return int(limit)


def _split(changes: dict, geometry: Geometry, limits: DeviceLimits) -> tuple[Geometry, DeviceLimits]:
    g = {k: v for k, v in changes.items() if k in _GEOMETRY_FIELDS}
    lim = {k: v for k, v in changes.items() if k not in _GEOMETRY_FIELDS}
    return (geometry.replace(**g) if g else geometry), (limits.replace(**lim) if lim else limits)


def evaluate_design(geometry: Geometry, limits: DeviceLimits | None = None, *,
                    resolution: float = math.radians(1.0)) -> dict:
    """Metrics of one design point (see the module docstring).

    Parameters
    ----------
    geometry : Geometry
        The design (SI).
    limits : DeviceLimits, optional
        Its constraints (default ``DeviceLimits()``).
    resolution : float
        Precession step of the workspace boundary [rad]; the inscribed cone is refined
        between samples by the workspace solver, so 1 deg suffices for sweeps.

    Returns
    -------
    dict
        :data:`METRICS` name -> float (SI). What the workspace solver raises (e.g. when the
        home pose violates a constraint) propagates.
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


def table_dtype(names, metrics=None) -> np.dtype:
    """Row dtype of a sweep table.

    Parameters
    ----------
    names : sequence of str
        The swept parameters.
    metrics : SweepMetrics, optional
        A custom metrics object (:mod:`~thrustvec_opt.studies.metrics`); default the design's
        :data:`METRICS`.

    Returns
    -------
    numpy.dtype
        The parameters and the metrics (float64, SI), then ``error`` (text, empty when the
        point succeeded).
    """
    spec = metrics if metrics is None or isinstance(metrics, MetricSpec) else metric_spec(metrics, SWEEPABLE)
    fields = METRICS if spec is None else spec.names
    return np.dtype([(n, "f8") for n in names] + [(m, "f8") for m in fields] + [("error", f"U{ERROR_CHARS}")])


def _row_dtype(names, spec: MetricSpec | None = None) -> np.dtype:
    """A stored row: the point's grid ``index`` and the table fields."""
    return np.dtype([("index", "<i8")] + table_dtype(names, spec).descr)


def _evaluate_block(context, index: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Worker entry (module level, so it pickles): rows of the points ``index`` with values
    ``points`` (n, k). A point whose evaluation raises is a row with NaN metrics and its error
    ("Type: message"): a design that cannot be built or has no workspace, or a solver
    failure, is a result of the sweep, not a crash of it. With a custom metrics object (the
    context's fifth entry, a :class:`~thrustvec_opt.studies.metrics.MetricSpec`) the point's
    extra parameters go to it and its metrics fill the row."""
    geometry, limits, names, resolution, *custom = context
    spec = custom[0] if custom else None
    fields = METRICS if spec is None else spec.names
    rows = np.zeros(index.size, dtype=_row_dtype(names, spec))
    rows["index"] = index
    for j, n in enumerate(names):
        rows[n] = points[:, j]
    for i in range(index.size):
        try:
            values = dict(zip(names, points[i].tolist()))
            if spec is None:
                g, lim = _split(values, geometry, limits)
                metrics = evaluate_design(g, lim, resolution=resolution)
            else:
                g, lim = _split({k: v for k, v in values.items() if k in SWEEPABLE}, geometry, limits)
                metrics = spec.evaluate(g, lim, {k: v for k, v in values.items() if k not in SWEEPABLE})
        except Exception as exc:  # noqa: BLE001 - every failure of a point is data (its type is kept)
            if _interrupts_received:  # in-process: an interruption a library turned into another error
                raise KeyboardInterrupt from exc
            for m in fields:
                rows[m][i] = np.nan
            rows["error"][i] = f"{type(exc).__name__}: {exc}"[:ERROR_CHARS]
            continue
        for m in fields:
            rows[m][i] = metrics[m]
    return rows


def check_sweep_values(grid: dict, geometry: Geometry | None = None, limits: DeviceLimits | None = None, *,
                       label=lambda name: f"sweep value {name}", base_label=None,
                       length_unit: tuple = ("m", 1.0), angle_unit: tuple = ("rad", 1.0)) -> Grid:
    """The grid of a sweep, its values checked by the rules of Geometry and DeviceLimits.

    Each value must be what :func:`~thrustvec_opt.model.geometry.validate_geometry` or
    :func:`~thrustvec_opt.analysis.device_limits.validate_limits` accept for its field (a
    physical range), and every point's stroke range must hold the home stroke 0 (checked at
    the largest stroke_min and the smallest stroke_max, so nothing is expanded). A point whose
    bars cannot close at home (``l_i <= |R - r|``: it depends on the combination, and where
    designs stop being buildable is what a sweep may look for) is a row with its error, as any
    point that fails. A value given twice would only repeat its rows, and is refused.

    Parameters
    ----------
    grid : dict
        Parameter name (from :data:`SWEEPABLE`) -> values (SI: m, rad, 1).
    geometry : Geometry, optional
        Base design, whose values the points do not vary (default ``Geometry.paper()``).
    limits : DeviceLimits, optional
        Base constraints (default ``DeviceLimits()``).
    label : callable, optional
        ``label(name) -> str``: how a message names a swept parameter (the CLI: ``--vary r``).
    base_label : callable, optional
        How a message names a field of the base design (default ``"<name> (base <geometry name>)"``).
    length_unit, angle_unit : tuple of (str, float)
        Unit of the messages' lengths and angles and its factor from SI (the CLI: ("mm", 1000),
        ("deg", 180 / pi)).

    Returns
    -------
    Grid
        The checked grid.

    Raises
    ------
    InputError
        An unknown parameter, empty or non-finite values, or a value given twice.
    GeometryError
        A value outside its physical range, or a stroke range without 0 (names the value and
        the range).
    DeviceLimitsError
        A value that DeviceLimits refuses (names it and the range).
    """
    geometry = geometry if geometry is not None else Geometry.paper()
    limits = limits if limits is not None else DeviceLimits()
    for name in grid:
        if name not in SWEEPABLE:
            raise InputError(f"cannot sweep {name!r}: choose from {', '.join(SWEEPABLE)}")
    g = Grid.from_dict(grid)
    units = {n: length_unit for n in SCALAR_RANGES if SCALAR_RANGES[n][3] == "m"}
    units["cone_limit"] = angle_unit
    values = dict(zip(g.names, g.values))
    for name, a in values.items():
        unit, scale = length_unit if name in _GEOMETRY_FIELDS else units.get(name, ("", 1.0))
        u, counts = np.unique(a, return_counts=True)
        if np.any(counts > 1):
            twice = float(u[counts > 1][0]) * scale
            raise InputError(f"{label(name)}: the value {twice:g}{' ' + unit if unit else ''} is given more than "
                             f"once (it would only repeat its rows)")
        # every rule of a single field bounds an interval: its extreme values decide
        for v in (float(a.min()), float(a.max())):
            if name in _GEOMETRY_FIELDS:
                validate_geometry({name: v}, label=label, unit=length_unit[0], scale=length_unit[1])
            else:
                validate_limits({name: v}, label=label, units=units)
    if base_label is None:
        def base_label(name):
            return f"{name} (base {geometry.name})"

    # the stroke range must hold 0 at every point: at the largest stroke_min and smallest stroke_max
    worst = {"stroke_min": float(np.max(values.get("stroke_min", geometry.stroke_min))),
             "stroke_max": float(np.min(values.get("stroke_max", geometry.stroke_max)))}
    validate_geometry(worst, label=lambda n: label(n) if n in values else base_label(n), unit=length_unit[0],
                      scale=length_unit[1])
    return g


def _grid(grid: dict, max_points: int, geometry: Geometry, limits: DeviceLimits,
          spec: MetricSpec | None = None) -> Grid:
    if spec is None:
        g = check_sweep_values(grid, geometry, limits)
    else:
        # the design's parameters by its rules, the metrics' own by theirs; the order is the grid's
        for name in grid:
            if name not in SWEEPABLE and name not in spec.parameters:
                raise InputError(f"cannot sweep {name!r}: choose from {', '.join(SWEEPABLE + spec.parameters)} "
                                 f"(the design's and those of the metrics {type(spec.metrics).__name__})")
        g = Grid.from_dict(grid)
        design_part = {n: grid[n] for n in g.names if n in SWEEPABLE}
        if design_part:
            check_sweep_values(design_part, geometry, limits)
        spec.check_values({n: a for n, a in zip(g.names, g.values) if n in spec.parameters})
    check_sweep_size(dict(zip(g.names, g.shape)), max_points)
    return g


def _spec(metrics) -> MetricSpec | None:
    return None if metrics is None else metric_spec(metrics, SWEEPABLE)


def _context_text(geometry: Geometry, limits: DeviceLimits, resolution: float,
                  spec: MetricSpec | None = None) -> str:
    """What fixes a point's result besides its swept values (part of the store's key): another
    package version may compute other bits, so its store is not resumed; another metric set
    (its class and identity) computes other fields."""
    try:
        version = _distribution_version("thrustvec_opt")
    except PackageNotFoundError:
        version = "unknown"
    base = ", ".join(f"{k}={v!r}" for k, v in geometry_values(geometry).items())
    what = f"metrics {METRICS}" if spec is None else f"custom metrics {spec.names} of {spec.identity}"
    return f"thrustvec_opt {version}; base {base}; {limits!r}; resolution {resolution!r}; {what}"


def open_store(path, grid: dict, *, geometry: Geometry | None = None, limits: DeviceLimits | None = None,
               resolution: float = math.radians(1.0), resume: bool | None = None,
               max_points: int = MAX_SWEEP_POINTS, metrics=None) -> SweepStore:
    """Open (create or resume) the sweep store of a sweep.

    Parameters
    ----------
    path : path-like
        The store folder.
    grid : dict
        Parameter name -> values (SI), as for :func:`sweep`.
    geometry : Geometry, optional
        Base design (default ``Geometry.paper()``).
    limits : DeviceLimits, optional
        Constraints (default ``DeviceLimits()``).
    resolution : float
        Precession step of each point's workspace boundary [rad].
    resume : bool, optional
        True: the store must exist; False: it must not; None: resume it if it exists.
    max_points : int
        Largest grid accepted.
    metrics : SweepMetrics, optional
        A custom metrics object, as for :func:`sweep` (its identity is part of the store's key).

    Returns
    -------
    SweepStore
        The store (its ``done()`` says which points are stored), holding the folder's lock until
        it is closed (``with open_store(...) as store:``, :meth:`SweepStore.close`).

    Raises
    ------
    InputError
        Unknown parameter or bad values, or a metrics object that is not one (as :func:`sweep`).
    ResourceLimitError
        A grid above ``max_points``.
    SweepStoreError
        The folder holds another sweep (other grid, base design, limits, resolution, metrics or
        version), another run (process) is writing it, or ``resume=True`` and there is nothing
        to resume.
    """
    geometry = geometry or Geometry.paper()
    limits = limits or DeviceLimits()
    spec = _spec(metrics)
    g = _grid(grid, max_points, geometry, limits, spec)
    return SweepStore.open(path, key=g.key(_context_text(geometry, limits, resolution, spec)), size=g.size,
                           dtype=_row_dtype(g.names, spec), description=g.describe(), resume=resume)


def sweep(grid: dict, *, geometry: Geometry | None = None, limits: DeviceLimits | None = None,
          executor: cf.Executor | None = None, progress: bool = True,
          resolution: float = math.radians(1.0), max_workers: int | None = None, store=None,
          resume: bool | None = None, max_points: int = MAX_SWEEP_POINTS, points_per_task: int | None = None,
          max_in_flight: int | None = None, return_table: bool = True, on_estimate=None,
          metrics=None) -> np.ndarray | None:
    """Evaluate every combination of ``grid`` (name -> values, SI) around a base design.

    Parameters
    ----------
    grid : dict
        Parameters from :data:`SWEEPABLE` (and, with ``metrics``, the extra parameters it
        declares) and their values (SI: metres, radians, ...), in ``itertools.product`` order
        (the first name varies slowest).
    geometry : Geometry, optional
        Base design (default ``Geometry.paper()``).
    limits : DeviceLimits, optional
        Its constraints (default ``DeviceLimits()``).
    executor : concurrent.futures.Executor, optional
        Where to run, e.g. ``distributed.Client(ADDRESS).get_executor()``; default a
        ``ProcessPoolExecutor`` of ``max_workers`` processes (default all local cores; never
        more than there are tasks), closed after. ``max_workers=1`` runs in this process.
    progress : bool
        Show a tqdm progress bar and, after the first stored chunk, the estimated total time.
    resolution : float
        Precession step of each point's workspace boundary [rad].
    max_workers : int, optional
        Processes of the default executor (ignored with ``executor``).
    store : path-like, optional
        Folder of an append-only store (:class:`~thrustvec_opt.studies.sweep_store.SweepStore`): results
        are written there as they arrive, and an existing store of the same sweep is resumed
        (only the missing points are computed). Without it the results are kept in memory.
    resume : bool, optional
        With ``store``: True requires an existing store, False refuses one, None (default)
        resumes one that exists.
    max_points : int
        Largest grid accepted (default :data:`MAX_SWEEP_POINTS`), checked before anything runs.
    points_per_task, max_in_flight : int, optional
        Points per submitted task and tasks in flight (see :func:`thrustvec_opt.studies.sweeps.run`).
    return_table : bool
        False: return None (a large sweep is then read from the store window by window).
    on_estimate : callable, optional
        Called with the estimated total time [s] after the first stored chunk.
    metrics : SweepMetrics, optional
        Evaluate this picklable object, ``metrics(geometry, limits, **values) -> dict``, at every
        point instead of :func:`evaluate_design` (:mod:`thrustvec_opt.studies.metrics`: it declares
        its ``names``, ``units``, extra ``parameters`` and their units; ``resolution`` then
        applies to nothing). Default None: the design's :data:`METRICS`, as always.

    Returns
    -------
    structured ndarray or None
        One row per design point in grid order (:func:`table_dtype`): the swept parameters,
        the :data:`METRICS` or the custom metrics' names (NaN where the point failed) and
        ``error`` ("Type: message" of the failure, empty if none); None with ``return_table=False``.

    Raises
    ------
    InputError, ResourceLimitError (ValueErrors)
        Unknown parameter, non-finite values, a grid above ``max_points`` or a table that
        would not fit in memory (before anything runs); a metrics object that is not one
        (:func:`~thrustvec_opt.studies.metrics.metric_spec`) or grid values it refuses.
    SweepStoreError (a ValueError)
        ``store`` holds another sweep, another run (process) is writing it, or ``resume=True``
        without one.
    SweepError
        The executor failed (a worker died, the cluster is gone); rerun to resume.

    Notes
    -----
    On an interruption (Ctrl-C, SIGTERM) the pending points are cancelled and the workers of
    the default executor terminated, so the sweep stops at once; on a caller's executor the
    points already started finish there, unawaited. Everything stored stays valid.
    """
    geometry = geometry or Geometry.paper()
    limits = limits or DeviceLimits()
    spec = _spec(metrics)
    g = _grid(grid, max_points, geometry, limits, spec)
    check_resolution(resolution)  # every point would refuse it: once, before starting any
    if max_workers is not None and (isinstance(max_workers, bool) or not isinstance(max_workers, int)
                                    or max_workers < 1):
        raise InputError(f"max_workers must be an integer >= 1, got {max_workers!r}")
    dtype = table_dtype(g.names, spec)
    context = (geometry, limits, g.names, resolution) + ((spec,) if spec is not None else ())
    if store is None:
        if not return_table:
            raise InputError("return_table=False needs a store (else the results would be lost)")
        check_memory(float(g.size) * dtype.itemsize, f"the sweep table ({g.size} points)",
                     lambda budget: f"a store (store=..., --out) and return_table=False, or at most "
                                    f"{int(budget // dtype.itemsize)} points")
        table = np.zeros(g.size, dtype=dtype)

        def sink(rows):
            for n in dtype.names:
                table[n][rows["index"]] = rows[n]

        sweeps.run(g, _evaluate_block, context, sink, todo=np.arange(g.size), executor=executor,
                   max_workers=max_workers, points_per_task=points_per_task, max_in_flight=max_in_flight,
                   progress=progress, on_estimate=on_estimate)
        return table
    if return_table:
        check_memory(float(g.size) * dtype.itemsize, f"the sweep table ({g.size} points)",
                     lambda budget: f"return_table=False (read the store window by window), or at most "
                                    f"{int(budget // dtype.itemsize)} points")
    with open_store(store, grid, geometry=geometry, limits=limits, resolution=resolution, resume=resume,
                    max_points=max_points, metrics=metrics) as st:
        done = st.done()
        if not st.manifest["chunks"]:
            check_disk(store, float(g.size) * _row_dtype(g.names, spec).itemsize)
        todo = np.flatnonzero(~done)
        sweeps.run(g, _evaluate_block, context, st.append, todo=todo, executor=executor, max_workers=max_workers,
                   points_per_task=points_per_task, max_in_flight=max_in_flight, progress=progress,
                   done_before=int(done.sum()), on_estimate=on_estimate)
        return st.table() if return_table else None


_UNITS = {"inscribed_cone": "rad", "inscribed_alpha": "rad", "solid_angle": "sr", "required_stroke": "m",
          "max_drift": "m", "worst_singularity": "1", "cone_limit": "rad", "singularity_margin": "1", "error": ""}


def save_table(table, path, *, units: dict | None = None) -> None:
    """Write a sweep table atomically: ``.csv`` (header names the SI units) or ``.npy``.

    Parameters
    ----------
    table : structured ndarray or SweepStore
        The table, or a complete store (written window by window: bounded memory).
    path : path-like
        Target ending in ``.csv`` or ``.npy``.
    units : dict, optional
        Units of further fields by name, for the CSV header (a custom metrics table:
        :func:`~thrustvec_opt.studies.metrics.metric_units`); the design's fields have theirs.

    Raises
    ------
    InputError
        Another suffix.
    """
    path = os.fspath(path)
    if not path.endswith((".csv", ".npy")):
        raise InputError(f"sweep tables are saved as .csv or .npy, got {path!r}")
    if isinstance(table, SweepStore):
        windows, size = table.windows, table.size
        names = [n for n in table.dtype.names if n != "index"]
        dtype = np.dtype([(n, table.dtype[n]) for n in names])
    else:
        windows, size, dtype = (lambda: iter([table])), table.size, table.dtype
    if path.endswith(".npy"):
        with atomic_write(path, "wb") as fh:
            np.lib.format.write_array_header_2_0(fh, {"descr": np.lib.format.dtype_to_descr(dtype),
                                                      "fortran_order": False, "shape": (size,)})
            for part in windows():
                fh.write(np.ascontiguousarray(part, dtype=dtype).tobytes())
        return
    with atomic_write(path) as fh:
        w = csv.writer(fh, lineterminator="\n")
        unit = {**_UNITS, **(units or {})}
        w.writerow([f"{n} [{unit.get(n, 'm')}]" if unit.get(n, "m") else n for n in dtype.names])
        for part in windows():
            w.writerows([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row] for row in part)


def load_table(path) -> np.ndarray:
    """Read a table written by :func:`save_table`.

    Parameters
    ----------
    path : path-like
        A ``.npy`` or ``.csv`` table.

    Returns
    -------
    structured ndarray
        The table (``.npy`` round-trips exactly, ``.csv`` too: floats are written with ``repr``).
    """
    path = os.fspath(path)
    if path.endswith(".npy"):
        return np.load(path, allow_pickle=False)
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    names = [h.split(" [")[0] for h in rows[0]]
    dtype = [(n, f"U{ERROR_CHARS}") if n == "error" else (n, "f8") for n in names]
    out = np.zeros(len(rows) - 1, dtype=dtype)
    for i, r in enumerate(rows[1:]):
        out[i] = tuple(v if n == "error" else float(v) for n, v in zip(names, r))
    return out

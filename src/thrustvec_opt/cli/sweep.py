"""``thrustvec sweep``: a geometry/limits parameter sweep (mm and degrees at the interface).

With ``--out FILE`` the results stream into the store folder ``FILE.sweep/`` as they arrive;
running the same command again (or with ``--resume``) after Ctrl-C, SIGTERM, kill -9 or a
lost worker computes only the missing points, and ``FILE`` is written (atomically) once all
are done. ``--scheduler ADDRESS`` runs the points on a Dask cluster (extra ``cluster``).
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np

from ..errors import InputError
from ..studies.design import (
    MAX_SWEEP_POINTS,
    SWEEPABLE,
    check_sweep_size,
    check_sweep_values,
    open_store,
    save_table,
    sweep,
)
from ..util.fileio import check_writable
from ..util.resources import ResourceLimitError
from . import _plain, add_geometry_options, geometry_from_args

NAME = "sweep"
HELP = "sweep design parameters: inscribed cone, solid angle, stroke, drift, singularity per point"

_ANGLES = {"cone_limit"}
_UNITLESS = {"singularity_margin"}


def _unit(name: str) -> str:
    return "deg" if name in _ANGLES else "" if name in _UNITLESS else "mm"


def _to_si(name: str, value: float) -> float:
    if name in _ANGLES:
        return math.radians(value)
    if name in _UNITLESS:
        return value
    return value / 1000.0


def parse_values(text: str, limit: int = MAX_SWEEP_POINTS) -> tuple[str, list[float]]:
    """Parse ``NAME=v1,v2,...`` or ``NAME=start:stop:step`` (stop included) in mm / deg.

    Parameters
    ----------
    text : str
        The ``--vary`` argument.
    limit : int
        Largest number of values accepted (the sweep's point limit), checked from the
        arithmetic before any value is built.

    Returns
    -------
    (name, values in SI: m, rad or 1)
    """
    if "=" not in text:
        raise InputError(f"--vary expects NAME=VALUES, got {text!r}")
    name, spec = text.split("=", 1)
    name = name.strip()
    if name not in SWEEPABLE:
        raise InputError(f"cannot sweep {name!r}: choose from {', '.join(SWEEPABLE)}")
    try:
        if ":" in spec:
            start, stop, step = (float(x) for x in spec.split(":"))
            if not (math.isfinite(start) and math.isfinite(stop) and step > 0 and stop >= start):
                raise ValueError
            count = math.ceil((stop + step / 2 - start) / step)  # what np.arange would allocate
            if count > limit:
                raise OverflowError(count, (stop - start) / max(limit - 1, 1))
            values = list(np.arange(start, stop + step / 2, step))
        else:
            values = [float(x) for x in spec.split(",")]
    except OverflowError as exc:
        count, min_step = exc.args
        raise ResourceLimitError(f"--vary {name}={spec} gives {float(count):.3g} values, above the sweep limit of "
                                 f"{limit} points: use a step >= {min_step:.6g}") from None
    except ValueError:
        raise InputError(f"bad values for {name}: {spec!r} (use v1,v2,... or start:stop:step with step > 0)") from None
    bad = [x for x in values if not math.isfinite(x)]
    if bad:
        raise InputError(f"--vary {name}: values must be finite, got {bad[0]!r} {_unit(name)}".rstrip())
    return name, [_to_si(name, v) for v in values]


def store_path(out: str) -> str:
    """The store folder of output ``out``: ``OUT.sweep`` beside it."""
    return out + ".sweep"


def configure(parser):
    parser.add_argument("--vary", action="append", required=True, metavar="NAME=VALUES",
                        help="parameter and values, e.g. r=60:80:5 or cone_limit=30,40,50 "
                             "(lengths in mm, cone_limit in deg); repeat for a grid")
    parser.add_argument("--out", help="write the table (.csv or .npy, SI units as in the header); results "
                                      "stream into the folder OUT.sweep, and the same command resumes there")
    parser.add_argument("--resume", action="store_true",
                        help="resume the stopped sweep of --out (an error if there is none; without this "
                             "flag an existing store of the same sweep is resumed too)")
    parser.add_argument("--workers", type=int, help="local processes (default: all cores; 1: in this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the Dask cluster of this scheduler (e.g. tcp://host:8786; needs "
                             "pip install 'thrustvec_opt[cluster]')")
    parser.add_argument("--max-points", type=float, default=MAX_SWEEP_POINTS, metavar="N",
                        help=f"largest grid accepted (default {MAX_SWEEP_POINTS}, ~0.5 CPU s per point)")
    add_geometry_options(parser)


def connect(address: str):
    """A ``distributed.Client`` of the scheduler at ``address`` (one-line errors if the optional
    dependency is missing or the scheduler does not answer)."""
    try:
        from distributed import Client  # noqa: PLC0415 - optional dependency (extra "cluster"): only here
    except ImportError:
        raise InputError("--scheduler needs the package distributed: pip install 'thrustvec_opt[cluster]'") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect ({type(exc).__name__}: {exc})") from None


def _record(row, names) -> dict:
    rec = {}
    for n in names:
        rec[n + ("_deg" if n in _ANGLES else "" if n in _UNITLESS else "_mm")] = (
            math.degrees(row[n]) if n in _ANGLES else row[n] if n in _UNITLESS else row[n] * 1000)
    rec.update({"inscribed_cone_deg": math.degrees(row["inscribed_cone"]),
                "solid_angle_sr": row["solid_angle"], "required_stroke_mm": row["required_stroke"] * 1000,
                "max_drift_mm": row["max_drift"] * 1000, "worst_singularity": row["worst_singularity"],
                "error": str(row["error"])})
    return rec


def _print_rows(windows, names, as_json: bool) -> None:
    """Print the table window by window (bounded memory for large sweeps)."""
    first = True
    for part in windows:
        for row in part:
            rec = _record(row, names)
            if as_json:
                item = json.dumps(_plain(rec), indent=2, allow_nan=False).replace("\n", "\n  ")
                sys.stdout.write(("[\n  " if first else ",\n  ") + item)
            else:
                keys = list(rec)
                if first:
                    print("  ".join(f"{k:>18}" for k in keys[:-1]))
                # a failed point has no values: print a dash, not "nan" (its error follows)
                print("  ".join(f"{rec[k]:18.4f}" if math.isfinite(rec[k]) else f"{'-':>18}" for k in keys[:-1])
                      + (f"  {rec['error']}" if rec["error"] else ""))
            first = False
    if as_json:
        sys.stdout.write("\n]\n" if not first else "[]\n")


def run(args) -> int:
    limit = args.max_points
    if not (math.isfinite(limit) and limit == int(limit) and 1 <= limit <= 2**31 - 1):
        raise InputError(f"--max-points must be an integer in [1, {2**31 - 1}], got {limit:g}")
    limit = int(limit)
    pairs = [parse_values(v, limit) for v in args.vary]
    names = [n for n, _ in pairs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"--vary {dup[0]} given more than once; list all its values in one --vary")
    grid = dict(pairs)
    if args.out and not args.out.endswith((".csv", ".npy")):
        raise InputError(f"--out must end in .csv or .npy, got {args.out!r}")
    if args.resume and not args.out:
        raise InputError("--resume needs --out (the sweep to resume is the one of that output)")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise InputError("--workers and --scheduler exclude each other (the cluster has its own workers)")
    check_sweep_size({n: len(v) for n, v in grid.items()}, limit)
    geometry = geometry_from_args(args)
    # the rules of Geometry and DeviceLimits, at every point, in the units and names of this command
    check_sweep_values(grid, geometry, label=lambda n: f"--vary {n}",
                       base_label=lambda n: (f"--{n.replace('_', '-')}" if getattr(args, n, None) is not None
                                             else f"{n} (preset {args.geometry})"),
                       length_unit=("mm", 1000.0), angle_unit=("deg", 180.0 / math.pi))
    if not args.out:
        table = _run_sweep(args, grid, geometry, limit, None)
        _print_rows([table], list(grid), args.json)
        return 0
    check_writable(args.out)
    check_writable(store_path(args.out), directory=True)
    # refuse a store of another sweep, or one another run is writing, before connecting to
    # anything; its lock is held until the table is written
    with open_store(store_path(args.out), grid, geometry=geometry, resume=True if args.resume else None,
                    max_points=limit) as store:
        done = int(store.done().sum())
        if done and not args.json:
            print(f"resuming {store_path(args.out)}: {done} of {store.size} points already stored", file=sys.stderr)
        _run_sweep(args, grid, geometry, limit, store.path)
        with open_store(store.path, grid, geometry=geometry, resume=True, max_points=limit) as written:
            save_table(written, args.out)
            _print_rows(written.windows(), list(grid), args.json)
    if not args.json:
        print(f"table written to {args.out}")
    return 0


def _run_sweep(args, grid, geometry, limit, store):
    client = connect(args.scheduler) if args.scheduler else None
    try:
        return sweep(grid, geometry=geometry, progress=not args.json, max_workers=args.workers,
                     executor=client.get_executor() if client is not None else None, store=store,
                     max_points=limit, return_table=store is None)
    finally:
        if client is not None:
            client.close()

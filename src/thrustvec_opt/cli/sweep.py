"""``thrustvec sweep``: a geometry/limits parameter sweep (mm and degrees at the interface)."""
from __future__ import annotations

import math

import numpy as np

from . import add_geometry_options, geometry_from_args, print_json
from ..design import MAX_SWEEP_POINTS, SWEEPABLE, check_sweep_size, save_table, sweep
from ..errors import InputError
from ..fileio import check_writable
from ..resources import ResourceLimitError

NAME = "sweep"
HELP = "sweep design parameters: inscribed cone, solid angle, stroke, drift, singularity per point"

_ANGLES = {"cone_limit"}
_UNITLESS = {"singularity_margin"}


def _to_si(name: str, value: float) -> float:
    if name in _ANGLES:
        return math.radians(value)
    if name in _UNITLESS:
        return value
    return value / 1000.0


def parse_values(text: str) -> tuple[str, list[float]]:
    """Parse ``NAME=v1,v2,...`` or ``NAME=start:stop:step`` (stop included) in mm / deg."""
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
            if count > MAX_SWEEP_POINTS:
                raise OverflowError(count, (stop - start) / (MAX_SWEEP_POINTS - 1))
            values = list(np.arange(start, stop + step / 2, step))
        else:
            values = [float(x) for x in spec.split(",")]
    except OverflowError as exc:
        count, min_step = exc.args
        raise ResourceLimitError(f"--vary {name}={spec} gives {float(count):.3g} values, above the sweep limit of "
                         f"{MAX_SWEEP_POINTS} points: use a step >= {min_step:.6g}") from None
    except ValueError:
        raise InputError(f"bad values for {name}: {spec!r} (use v1,v2,... or start:stop:step with step > 0)") from None
    return name, [_to_si(name, v) for v in values]


def configure(parser):
    parser.add_argument("--vary", action="append", required=True, metavar="NAME=VALUES",
                        help="parameter and values, e.g. r=60:80:5 or cone_limit=30,40,50 "
                             "(lengths in mm, cone_limit in deg); repeat for a grid")
    parser.add_argument("--out", help="write the table (.csv or .npy, SI units as in the header)")
    parser.add_argument("--workers", type=int, help="processes (default: all cores)")
    add_geometry_options(parser)


def run(args) -> int:
    pairs = [parse_values(v) for v in args.vary]
    names = [n for n, _ in pairs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"--vary {dup[0]} given more than once; list all its values in one --vary")
    grid = dict(pairs)
    if args.out and not args.out.endswith((".csv", ".npy")):
        raise InputError(f"--out must end in .csv or .npy, got {args.out!r}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    check_sweep_size({n: len(v) for n, v in grid.items()})
    geometry = geometry_from_args(args)
    if args.out:
        check_writable(args.out)
    table = sweep(grid, geometry=geometry, progress=not args.json, max_workers=args.workers)
    if args.out:
        save_table(table, args.out)
    rows = []
    for row in table:
        rec = {}
        for n in grid:
            rec[n + ("_deg" if n in _ANGLES else "" if n in _UNITLESS else "_mm")] = (
                math.degrees(row[n]) if n in _ANGLES else row[n] if n in _UNITLESS else row[n] * 1000)
        rec.update({"inscribed_cone_deg": math.degrees(row["inscribed_cone"]),
                    "solid_angle_sr": row["solid_angle"], "required_stroke_mm": row["required_stroke"] * 1000,
                    "max_drift_mm": row["max_drift"] * 1000, "worst_singularity": row["worst_singularity"],
                    "error": str(row["error"])})
        rows.append(rec)
    if args.json:
        print_json(rows)
    else:
        keys = list(rows[0])
        print("  ".join(f"{k:>18}" for k in keys[:-1]))
        for rec in rows:
            # a failed point has no values: print a dash, not "nan" (its error follows)
            print("  ".join(f"{rec[k]:18.4f}" if math.isfinite(rec[k]) else f"{'-':>18}" for k in keys[:-1])
                  + (f"  {rec['error']}" if rec["error"] else ""))
        if args.out:
            print(f"table written to {args.out}")
    return 0

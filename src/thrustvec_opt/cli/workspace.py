"""``thrustvec workspace``: boundary beta_max(alpha) [deg] under the named constraints.

Writes ``workspace_<geometry>.png`` (polar plot coloured by the active constraint) and
``workspace_<geometry>.csv`` into ``--out``; ``--json`` prints the inscribed cone and the
boundary (degrees, steradians).
"""
from __future__ import annotations

import math
import os

from ..analysis.workspace import check_resolution, workspace_boundary
from ..errors import InputError
from ..plotting import plot_workspace
from ..util.fileio import check_writable
from . import add_constraint_options, add_geometry_options, geometry_from_args, limits_from_args, print_json

NAME = "workspace"
HELP = "workspace boundary beta_max(alpha) [deg], inscribed cone and reachable solid angle"


def configure(parser):
    add_geometry_options(parser)
    parser.add_argument("--out", default=".", metavar="DIR", help="output folder for the PNG and CSV (default: .)")
    parser.add_argument("--name", metavar="STEM", help="file stem (default: workspace_<geometry>)")
    add_constraint_options(parser)
    parser.add_argument("--resolution", type=float, default=0.1, metavar="DEG",
                        help="alpha step [deg] (default 0.1)")


def run(args) -> int:
    geom = geometry_from_args(args)
    limits = limits_from_args(args)
    if not 0.0 < args.resolution <= 10.0:
        raise InputError(f"--resolution must be in (0, 10] deg, got {args.resolution!r}")
    check_resolution(math.radians(args.resolution))
    name = args.name or f"workspace_{geom.name.replace('+', '_')}"
    if os.path.basename(name) != name or name in ("", ".", ".."):
        raise InputError(f"--name must be a plain file stem without folders, got {name!r}")
    stem = os.path.join(args.out, name)
    check_writable(args.out, directory=True)
    for suffix in (".csv", ".png"):
        check_writable(stem + suffix)
    wb = workspace_boundary(geom, limits, resolution=math.radians(args.resolution))
    os.makedirs(args.out, exist_ok=True)
    wb.to_csv(stem + ".csv")
    plot_workspace(wb, stem + ".png")
    if args.json:
        out = wb.to_dict()
        out["files"] = {"csv": stem + ".csv", "png": stem + ".png"}
        print_json(out)
    else:
        s = wb.summary()
        print(f"geometry {geom.name}: inscribed cone {s['inscribed_cone_deg']:.4f} deg at alpha = "
              f"{s['inscribed_alpha_deg']:.4f} deg ({s['inscribed_active']}); reachable solid angle "
              f"{s['solid_angle_sr']:.5f} sr ({100 * s['solid_angle_fraction_of_hemisphere']:.2f} % of a hemisphere)")
        print(f"wrote {stem}.csv and {stem}.png")
    return 0

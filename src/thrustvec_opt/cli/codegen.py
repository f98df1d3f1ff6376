"""``thrustvec codegen``: write the dependency-free C99 kinematics for a geometry to a folder."""
from __future__ import annotations

from ..native.codegen import DEFAULT_PREFIX, generate_c
from ..util.fileio import check_writable
from . import add_geometry_options, geometry_from_args, print_json

NAME = "codegen"
HELP = ("generate C99 inverse/forward kinematics for the embedded controller (the C API is SI: "
        "m, rad; --stroke-min/--stroke-max in mm)")


def configure(parser):
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--prefix", default=DEFAULT_PREFIX,
                        help=f"C identifier prefixing every symbol and file name: a letter first, single underscores, "
                             f"none at the end (default: {DEFAULT_PREFIX})")
    add_geometry_options(parser)


def run(args) -> int:
    geom = geometry_from_args(args)
    check_writable(args.out, directory=True)
    paths = generate_c(geom, args.out, prefix=args.prefix)
    if args.json:
        # the CLI speaks mm: the geometry's lengths converted, under a key that says so
        geometry_mm = {k: v * 1000.0 if isinstance(v, float) else v for k, v in geom.to_dict().items()}
        print_json({"files": [str(p) for p in paths], "prefix": args.prefix, "geometry_mm": geometry_mm})
    else:
        for p in paths:
            print(p)
        print(f"compile with: cc -std=c99 -O2 -c {args.prefix}.c {args.prefix}_kin.c   (link with -lm); "
              f"include {args.prefix}.h")
    return 0

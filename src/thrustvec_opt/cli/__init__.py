"""The ``thrustvec`` command-line tool. The CLI speaks millimetres and degrees.

Each sub-command lives in its own module of this package and exposes ``NAME``, ``HELP``,
``configure(parser)`` and ``run(args) -> int``. Add a new one to :data:`COMMANDS`.
On bad input the tool exits non-zero with a one-line message and no traceback.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys

import numpy as np

from ..errors import ThrustvecError
from ..geometry import Geometry

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = ("report", "ik", "fk", "workspace", "singularity", "plan", "export", "codegen", "sweep", "optimise")


def add_geometry_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--geometry`` (preset) and per-parameter overrides in mm."""
    parser.add_argument("--geometry", default="paper", choices=["paper", "table1"],
                        help="geometry preset (default: paper)")
    for name in ("l1", "l2", "l3", "r", "R"):
        parser.add_argument(f"--{name}", type=float, metavar="MM", help=f"override {name} [mm]")


def geometry_from_args(args: argparse.Namespace) -> Geometry:
    """The preset named by ``--geometry`` with the mm overrides applied (returns SI)."""
    geom = Geometry.preset(args.geometry)
    changes = {k: getattr(args, k) / 1000.0 for k in ("l1", "l2", "l3", "r", "R") if getattr(args, k, None) is not None}
    return geom.replace(**changes, name=geom.name + ("+custom" if changes else "")) if changes else geom


def print_json(obj) -> None:
    """Print ``obj`` as JSON, converting numpy values."""
    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        raise TypeError(f"not JSON serialisable: {type(o).__name__}")
    print(json.dumps(obj, indent=2, default=default))


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog="thrustvec",
        description="RS+2PRS vector-propeller toolkit. Lengths in mm, angles in degrees.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for modname in COMMANDS:
        mod = importlib.import_module(f"{__name__}.{modname}")
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        p.add_argument("--json", action="store_true", help="machine-readable JSON output")
        mod.configure(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``thrustvec`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except (ThrustvecError, ValueError, OSError) as exc:
        print(f"thrustvec {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

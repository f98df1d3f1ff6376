"""``thrustvec fk``: attitude of a stroke pair (mm in, degrees out)."""
from __future__ import annotations

import numpy as np

from . import add_geometry_options, geometry_from_args, print_json
from ..kinematics import Mechanism
from ..errors import InputError

NAME = "fk"
HELP = "forward kinematics: attitude alpha, beta [deg] of strokes d2, d3 [mm]"


def configure(parser):
    parser.add_argument("d2", type=float, help="stroke of slider 2 [mm]")
    parser.add_argument("d3", type=float, help="stroke of slider 3 [mm]")
    add_geometry_options(parser)


def run(args) -> int:
    geom = geometry_from_args(args)
    for name in ("d2", "d3"):
        v = getattr(args, name)
        if not (geom.stroke_min * 1000 <= v <= geom.stroke_max * 1000):
            raise InputError(f"{name} = {v!r} mm is outside the stroke range [{geom.stroke_min * 1000:g}, "
                             f"{geom.stroke_max * 1000:g}] mm")
    mech = Mechanism(geom)
    res = mech.forward(args.d2 / 1000.0, args.d3 / 1000.0, pose=True)
    out = {"d2_mm": args.d2, "d3_mm": args.d3, "alpha_deg": float(np.degrees(res.alpha)),
           "beta_deg": float(np.degrees(res.beta)), "axis": res.pose.axis.tolist(),
           "origin_mm": (res.pose.origin * 1000.0).tolist(), "iterations": res.iterations,
           "residual_mm": res.residual * 1000.0}
    if args.json:
        print_json(out)
    else:
        print(f"d2 = {args.d2:.6g} mm, d3 = {args.d3:.6g} mm  ->  alpha = {out['alpha_deg']:.6f} deg, "
              f"beta = {out['beta_deg']:.6f} deg  ({res.iterations} Newton iterations)")
    return 0

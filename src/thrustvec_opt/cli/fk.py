"""``thrustvec fk``: attitude of a stroke pair (mm in, degrees out)."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ConvergenceError, InputError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from . import add_geometry_options, geometry_from_args, print_json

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
        if not math.isfinite(v):
            raise InputError(f"{name} must be finite, got {v:g} mm")
        if not (geom.stroke_min * 1000 <= v <= geom.stroke_max * 1000):
            raise InputError(f"{name} = {v:g} mm is outside the stroke range [{geom.stroke_min * 1000:g}, "
                             f"{geom.stroke_max * 1000:g}] mm")
    mech = Mechanism(geom)
    try:
        res = mech.forward(args.d2 / 1000.0, args.d3 / 1000.0, pose=True)
    except WorkspaceError as exc:
        if exc.branch != "reachable set":
            raise
        raise WorkspaceError(
            f"strokes d2 = {args.d2:g} mm, d3 = {args.d3:g} mm are not reachable: no attitude on the home "
            f"side of the direct-kinematic singularities gives them", strokes=exc.strokes,
            branch=exc.branch) from None
    except ConvergenceError as exc:
        raise ConvergenceError(
            f"forward kinematics of d2 = {args.d2:g} mm, d3 = {args.d3:g} mm did not converge (residual "
            f"{exc.residual * 1000:.3g} mm): the strokes are within a rounding error of a bar's closure "
            f"limit", residual=exc.residual) from None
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

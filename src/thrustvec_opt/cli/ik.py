"""``thrustvec ik``: strokes of one or more attitudes (degrees in, mm out)."""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError, WorkspaceError
from ..kinematics.arrays import ALPHA_LIMIT
from ..kinematics.mechanism import Mechanism
from . import add_geometry_options, geometry_from_args, print_json, unreachable

NAME = "ik"
HELP = "inverse kinematics: strokes d2, d3 [mm] of attitudes alpha, beta [deg]"


def configure(parser):
    parser.add_argument("alpha", type=float, help="precession [deg]")
    parser.add_argument("beta", type=float, help="nutation [deg]")
    parser.add_argument("--jacobian", action="store_true", help="also print d(d2,d3)/d(alpha,beta) [mm/deg]")
    add_geometry_options(parser)


def run(args) -> int:
    geom = geometry_from_args(args)
    limit = math.degrees(ALPHA_LIMIT)
    for name, v, bound in (("alpha", args.alpha, limit), ("beta", args.beta, 90.0)):
        if not math.isfinite(v):
            raise InputError(f"{name} must be finite, got {v:g} deg")
        if name == "alpha" and abs(v) > bound:
            raise InputError(f"alpha = {v:g} deg is too large: |alpha| must be <= {bound:.6g} deg")
    mech = Mechanism(geom)
    a, b = np.radians(args.alpha), np.radians(args.beta)
    try:
        d = mech.inverse(a, b) * 1000.0
    except WorkspaceError as exc:
        where = f"(alpha={args.alpha:.6g} deg, beta={args.beta:.6g} deg)"
        if exc.strokes is None:
            if exc.attitude is None or exc.branch in (None, "hemisphere"):
                raise
            raise unreachable(exc, "attitude") from None
        k = int(exc.branch[-1]) - 2  # branch "stroke_min d2" / "stroke_max d3"
        raise WorkspaceError(
            f"attitude {where} needs stroke d{k + 2} = "
            f"{exc.strokes[k] * 1000:.6g} mm, outside the stroke range [{geom.stroke_min * 1000:g}, "
            f"{geom.stroke_max * 1000:g}] mm (widen it with --stroke-min/--stroke-max)",
            attitude=exc.attitude, branch=exc.branch, strokes=exc.strokes) from None
    out = {"alpha_deg": args.alpha, "beta_deg": args.beta, "d2_mm": float(d[0]), "d3_mm": float(d[1])}
    if args.jacobian:
        out["jacobian_mm_per_deg"] = (mech.jacobian(a, b) * 1000.0 * np.pi / 180.0).tolist()
    if args.json:
        print_json(out)
    else:
        print(f"alpha = {args.alpha:.6g} deg, beta = {args.beta:.6g} deg  ->  d2 = {d[0]:.6f} mm, d3 = {d[1]:.6f} mm")
        if args.jacobian:
            print("d(d2,d3)/d(alpha,beta) [mm/deg] =", np.array2string(np.asarray(out["jacobian_mm_per_deg"]),
                                                                       precision=6))
    return 0

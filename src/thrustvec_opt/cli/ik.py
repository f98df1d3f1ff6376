"""``thrustvec ik``: strokes of one or more attitudes (degrees in, mm out)."""
from __future__ import annotations

import numpy as np

from . import add_geometry_options, geometry_from_args, print_json
from ..kinematics import Mechanism

NAME = "ik"
HELP = "inverse kinematics: strokes d2, d3 [mm] of attitudes alpha, beta [deg]"


def configure(parser):
    parser.add_argument("alpha", type=float, help="precession [deg]")
    parser.add_argument("beta", type=float, help="nutation [deg]")
    parser.add_argument("--jacobian", action="store_true", help="also print d(d2,d3)/d(alpha,beta) [mm/deg]")
    add_geometry_options(parser)


def run(args) -> int:
    mech = Mechanism(geometry_from_args(args))
    a, b = np.radians(args.alpha), np.radians(args.beta)
    d = mech.inverse(a, b) * 1000.0
    out = {"alpha_deg": args.alpha, "beta_deg": args.beta, "d2_mm": float(d[0]), "d3_mm": float(d[1])}
    if args.jacobian:
        out["jacobian_mm_per_deg"] = (mech.jacobian(a, b) * 1000.0 * np.pi / 180.0).tolist()
    if args.json:
        print_json(out)
    else:
        print(f"alpha = {args.alpha:.6g} deg, beta = {args.beta:.6g} deg  ->  d2 = {d[0]:.6f} mm, d3 = {d[1]:.6f} mm")
        if args.jacobian:
            print("d(d2,d3)/d(alpha,beta) [mm/deg] =", np.array2string(np.asarray(out["jacobian_mm_per_deg"]), precision=6))
    return 0

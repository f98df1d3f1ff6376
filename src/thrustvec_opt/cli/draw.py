"""``thrustvec draw``: the mechanism in 3-D at one attitude (degrees in, a picture out).

Bars, sliders and platform bodies in a violated constraint (default device limits) are drawn
red, a near-singular platform orange; the inscribed workspace cone is drawn unless
``--no-cone`` (it costs a boundary computation, ~1 s).
"""
from __future__ import annotations

import math

from ..analysis.workspace import workspace_boundary
from ..errors import InputError, WorkspaceError
from ..kinematics.arrays import ALPHA_LIMIT
from ..kinematics.mechanism import Mechanism
from ..plotting import mechanism_figure, save
from ..plotting.mechanism3d import NEAR_SINGULAR_MU, scene_state
from ..util.fileio import check_writable
from . import add_geometry_options, geometry_from_args, print_json, unreachable

NAME = "draw"
HELP = "3-D drawing of the mechanism at attitude ALPHA BETA [deg], written to --out (png, svg, pdf)"
_SUFFIXES = (".png", ".svg", ".pdf")


def configure(parser):
    parser.add_argument("alpha", type=float, help="precession [deg]")
    parser.add_argument("beta", type=float, help="nutation [deg], in [0, 90)")
    parser.add_argument("--out", default="mechanism.png", metavar="FILE",
                        help="picture to write (.png, .svg or .pdf; default mechanism.png)")
    parser.add_argument("--no-cone", action="store_true", help="do not draw the inscribed workspace cone")
    add_geometry_options(parser)


def run(args) -> int:
    for name, v, bound in (("alpha", args.alpha, math.degrees(ALPHA_LIMIT)), ("beta", args.beta, 90.0)):
        if not math.isfinite(v):
            raise InputError(f"{name} must be finite, got {v:g} deg")
        if abs(v) > bound:
            raise InputError(f"{name} = {v:g} deg is out of range: |{name}| must be <= {bound:.6g} deg")
    if not 0.0 <= args.beta < 90.0:
        raise InputError(f"beta must be in [0, 90) deg, got {args.beta:g} deg")
    if not args.out.lower().endswith(_SUFFIXES):
        raise InputError(f"--out {args.out!r}: the picture must end in one of {', '.join(_SUFFIXES)}")
    check_writable(args.out)
    mech = Mechanism(geometry_from_args(args))
    a, b = math.radians(args.alpha), math.radians(args.beta)
    try:
        state = scene_state(mech, a, b)  # refuses an attitude where a bar cannot close, by name
    except WorkspaceError as exc:
        raise unreachable(exc, "attitude") from None
    cone = (None if args.no_cone
            else workspace_boundary(mech.geometry, resolution=math.radians(0.5)).inscribed_cone)
    save(mechanism_figure(mech, a, b, cone=cone), args.out)
    out = {"alpha_deg": args.alpha, "beta_deg": args.beta, "d2_mm": float(state.pose.strokes[0] * 1000),
           "d3_mm": float(state.pose.strokes[1] * 1000), "singularity_measure": state.mu,
           "near_singular": state.mu < NEAR_SINGULAR_MU, "violated": list(state.violated),
           "inscribed_cone_deg": None if cone is None else math.degrees(cone), "file": args.out}
    if args.json:
        print_json(out)
    else:
        print(f"alpha = {args.alpha:g} deg, beta = {args.beta:g} deg: d2 = {out['d2_mm']:.3f} mm, "
              f"d3 = {out['d3_mm']:.3f} mm, singularity measure {state.mu:.3f}"
              + (f"; violated: {', '.join(state.violated)}" if state.violated else ""))
        print(f"  wrote {args.out}")
    return 0

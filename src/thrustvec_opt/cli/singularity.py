"""``thrustvec singularity``: singularity map PNG and the smallest measure inside beta <= 36.6 deg."""
from __future__ import annotations

import math
import os

import numpy as np

from ..analysis import singularity as sg
from ..errors import InputError, WorkspaceError
from ..plotting import plot_measure_map
from ..util.fileio import check_writable
from . import add_geometry_options, geometry_from_args, print_json

NAME = "singularity"
HELP = "singularity map over the thrust-direction disc and the smallest measure inside the paper's workspace"


def configure(parser):
    add_geometry_options(parser)
    parser.add_argument("--out", default=".", metavar="DIR",
                        help="folder for singularity_<geometry>.png (default: current folder)")
    parser.add_argument("--beta-max", type=float, default=math.degrees(sg.PAPER_BETA_MAX), metavar="DEG",
                        help="workspace disc radius [deg] (default: the paper's 36.6)")
    parser.add_argument("--stroke-limit", type=float, default=None, metavar="MM",
                        help="also draw the contour |d_i| = this stroke [mm]")
    parser.add_argument("--grid", type=int, default=241, metavar="N",
                        help="map resolution N x N, 3 <= N <= 2001 (default 241)")


def run(args) -> int:
    geom = geometry_from_args(args)
    if not 0.0 < args.beta_max < 90.0:
        raise InputError(f"--beta-max must lie in (0, 90) deg, got {args.beta_max!r}")
    if args.stroke_limit is not None and not args.stroke_limit > 0.0:
        raise InputError(f"--stroke-limit must be > 0 mm, got {args.stroke_limit!r}")
    beta_max = math.radians(args.beta_max)
    if not 3 <= args.grid <= 2001:
        raise InputError(f"--grid must be in [3, 2001], got {args.grid}")
    sg.check_map_grid(args.grid)
    path = os.path.join(args.out, f"singularity_{geom.name}.png")
    check_writable(path)
    mmap = sg.measure_map(geom, n=args.grid)
    try:
        mn = sg.minimum_in_disc(geom, beta_max)
    except WorkspaceError as exc:
        if exc.attitude is None:
            raise
        al, be = (math.degrees(x) for x in exc.attitude)
        raise WorkspaceError(f"--beta-max {args.beta_max:g} deg takes in attitudes the mechanism cannot reach "
                             f"({exc.branch} cannot close at alpha = {al:.3f} deg, beta = {be:.3f} deg): "
                             f"choose a smaller --beta-max", attitude=exc.attitude, branch=exc.branch) from None
    near = sg.nearest_singularity(geom)
    na, nb, nk = near.closest()
    plot_measure_map(mmap, path, beta_max=beta_max, minimum=mn,
                        stroke_limit=None if args.stroke_limit is None else args.stroke_limit / 1000.0)
    out = {"geometry": geom.name, "beta_max_deg": args.beta_max, "min_measure": mn.mu,
           "min_alpha_deg": math.degrees(mn.alpha), "min_beta_deg": math.degrees(mn.beta),
           "nearest_singularity": {"alpha_deg": math.degrees(na), "beta_deg": math.degrees(nb), "kind": nk},
           "home_measure": float(sg.singularity_measure(geom, np.zeros(2))), "figure": path}
    if args.json:
        print_json(out)
    else:
        print(f"geometry {geom.name}: smallest measure inside beta <= {args.beta_max:g} deg is "
              f"{mn.mu:.6f} at alpha = {out['min_alpha_deg']:.3f} deg, beta = {out['min_beta_deg']:.3f} deg")
        print(f"nearest singularity to home: {nk} at alpha = {out['nearest_singularity']['alpha_deg']:.3f} deg, "
              f"beta = {out['nearest_singularity']['beta_deg']:.3f} deg; measure at home {out['home_measure']:.6f}")
        print(f"map written to {path}")
    return 0

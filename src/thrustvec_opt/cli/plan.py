"""``thrustvec plan``: a time-optimal, jerk-limited manoeuvre (degrees and mm at the interface).

Modes (one of them):
  --to ALPHA BETA [--from ALPHA BETA]      point to point (ruckig; detour if needed)
  --slew A0 B0 A1 B1                       great-circle slew of the thrust direction
  --cone BETA [--alpha0 A] [--sweep DEG]   coning circle at constant nutation
  --waypoints A,B A,B ...                  C2 spline through attitude waypoints

Writes ``plan.png`` (strokes, rates, attitude over time) and ``plan.csv`` into ``--out`` (checked
for writing before any planning); ``--animate FILE`` also writes an animation of the manoeuvre
(.gif, or .mp4 when ffmpeg is installed; at most ``--frames`` frames, evenly spaced in time).
The manoeuvre options are :mod:`.manoeuvre`'s; options of another mode are refused, not ignored.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from ..analysis.workspace import workspace_boundary
from ..errors import InputError
from ..io.setpoints import Setpoints, check_setpoints, export_setpoints
from ..kinematics.mechanism import Mechanism
from ..plotting import animate_trajectory, save, trajectory_figure
from ..plotting.animation import MAX_FRAMES, check_animation_target
from ..util.fileio import atomic_paths, check_writable
from . import print_json
from .manoeuvre import add_manoeuvre_options, build_trajectory, check_manoeuvre_values

NAME = "plan"
HELP = ("time-optimal jerk-limited manoeuvre (angles in deg, limits in mm/s, mm/s^2, mm/s^3): writes plan.png "
        "and plan.csv, the actuator setpoints in the export format (SI columns, units in the header)")


def configure(parser):
    add_manoeuvre_options(parser)
    parser.add_argument("--out", default=".", metavar="DIR", help="output folder (default: .)")
    parser.add_argument("--animate", default=None, metavar="FILE",
                        help="also write an animation of the manoeuvre (.gif; .mp4 needs ffmpeg)")
    parser.add_argument("--frames", type=int, default=80, metavar="N",
                        help=f"most frames of --animate, in [2, {MAX_FRAMES}] (default 80)")


def _check_outputs(args) -> None:
    if args.animate is None and args.frames != 80:
        raise InputError("--frames applies to --animate only")
    if not 2 <= args.frames <= MAX_FRAMES:
        raise InputError(f"--frames must be in [2, {MAX_FRAMES}] (the animation's bound), got {args.frames}")


def run(args) -> int:
    _check_outputs(args)
    check_manoeuvre_values(args)
    check_writable(args.out, directory=True)
    for name in ("plan.png", "plan.csv"):
        check_writable(os.path.join(args.out, name))
    if args.animate is not None:
        check_animation_target(args.animate)
    traj = build_trajectory(args)
    # everything that can refuse the plan before any file: the export's own checks
    check_setpoints(Setpoints.from_trajectory(traj))
    png = os.path.join(args.out, "plan.png")
    csv_path = os.path.join(args.out, "plan.csv")
    summary = traj.summary()
    summary["files"] = {"png": png, "csv": csv_path}
    targets = [png, csv_path] + ([args.animate] if args.animate is not None else [])
    # the outputs are one set: all new, or (refused, interrupted) all as they were
    with atomic_paths(targets) as tmp:
        save(trajectory_figure(traj), tmp[Path(png)])
        # the one setpoint format (export's: SI columns with their units in the header)
        export_setpoints(traj, tmp[Path(csv_path)])
        if args.animate is not None:
            mech = Mechanism(traj.geometry)
            cone = workspace_boundary(mech.geometry, resolution=math.radians(0.5)).inscribed_cone
            animate_trajectory(traj, mech, tmp[Path(args.animate)], frames=args.frames, cone=cone)
            summary["files"]["animation"] = args.animate
    if args.json:
        print_json(summary)
    else:
        v = traj.verification
        print(f"{traj.route}: duration {traj.duration:.4f} s (plan {traj.planned_duration:.4f} s), "
              f"{traj.time.size} samples at {traj.rate:g} Hz")
        for note in traj.notes:
            print(f"  note: {note}")
        print(f"  max limit ratio {v.max_ratio:.6f}; min workspace margin {v.min_margin:.4g} "
              f"({v.min_margin_constraint}); path deviation {traj.path_deviation_deg:.3g} deg")
        print(f"  wrote {png} and {csv_path}" + (f" and {args.animate}" if args.animate else ""))
    return 0

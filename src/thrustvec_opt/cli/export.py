"""``thrustvec export``: plan a manoeuvre and write its actuator setpoints (mm, deg at the CLI;
the files themselves are SI, with units in their headers)."""
from __future__ import annotations

import os

from . import print_json
from . import plan as plan_cmd
from ..export import AxisDrive, DriveTrain, FORMATS, export_setpoints

NAME = "export"
HELP = ("plan a manoeuvre (same options as plan: deg, mm/s, ...) and export setpoints at the control "
        "rate as CSV/JSON/NPZ, with optional motor units")


def configure(parser):
    plan_cmd.configure(parser)
    parser.add_argument("--format", default="csv,json,npz",
                        help="comma-separated formats among csv, json, npz (default: all)")
    parser.add_argument("--name", default="setpoints", help="file stem (default: setpoints)")
    parser.add_argument("--drive", choices=["rack", "screw"], help="add motor-unit columns for this drive train")
    parser.add_argument("--pitch-radius", type=float, default=10.0, metavar="MM", help="pinion pitch radius [mm]")
    parser.add_argument("--lead", type=float, default=2.0, metavar="MM", help="screw lead [mm per turn]")
    parser.add_argument("--gear-ratio", type=float, default=1.0, help="motor turns per pinion/screw turn")
    parser.add_argument("--counts-per-rev", type=float, default=4096.0, help="encoder counts per motor turn")
    parser.add_argument("--invert", choices=["none", "d2", "d3", "both"], default="none",
                        help="axes whose motor counts run opposite to the stroke")


def run(args) -> int:
    formats = [f.strip().lower() for f in args.format.split(",") if f.strip()]
    bad = [f for f in formats if f".{f}" not in FORMATS]
    if bad or not formats:
        raise ValueError(f"unknown export format(s) {bad or formats}; choose from csv, json, npz")
    drive = None
    if args.drive:
        def axis(name):
            sign = -1 if args.invert in (name, "both") else 1
            return AxisDrive(kind=args.drive, pitch_radius=args.pitch_radius / 1000.0, lead=args.lead / 1000.0,
                             gear_ratio=args.gear_ratio, counts_per_rev=args.counts_per_rev, direction=sign)
        drive = DriveTrain(d2=axis("d2"), d3=axis("d3"))
    traj = plan_cmd.build_trajectory(args)
    os.makedirs(args.out, exist_ok=True)
    written = {}
    for f in formats:
        path = os.path.join(args.out, f"{args.name}.{f}")
        written[path] = export_setpoints(traj, path, drive=drive)
    out = {"files": written, "samples": int(traj.time.size), "rate_hz": traj.rate, "duration_s": traj.duration,
           "max_limit_ratio": traj.verification.max_ratio}
    if args.json:
        print_json(out)
    else:
        print(f"{traj.route}: {traj.time.size} samples at {traj.rate:g} Hz, {traj.duration:.4f} s, "
              f"max limit ratio {traj.verification.max_ratio:.6f}")
        for path, checksum in written.items():
            print(f"  wrote {path} ({checksum[:19]}...)")
    return 0

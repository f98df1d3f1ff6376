"""``thrustvec export``: plan a manoeuvre and write its actuator setpoints (mm, deg at the CLI;
the files themselves are SI, with units in their headers)."""
from __future__ import annotations

import math
import os

from ..errors import InputError
from ..io.setpoints import FORMATS, export_setpoints, file_sha256
from ..model.drive import DRIVE_RANGES, AxisDrive, DriveTrain
from ..util.fileio import atomic_files, check_writable
from . import print_json
from .manoeuvre import add_manoeuvre_options, build_trajectory

NAME = "export"
HELP = ("plan a manoeuvre (same options as plan: deg, mm/s, ...) and export setpoints at the control "
        "rate as CSV/JSON/NPZ; the files are in SI (m, m/s, ...; units in their headers), with optional "
        "motor units")


def configure(parser):
    add_manoeuvre_options(parser)
    parser.add_argument("--out", default=".", metavar="DIR", help="output folder (default: .)")
    parser.add_argument("--format", default="csv,json,npz",
                        help="comma-separated formats among csv, json, npz (default: all)")
    parser.add_argument("--name", default="setpoints", help="file stem (default: setpoints)")
    parser.add_argument("--drive", choices=["rack", "screw"], help="add motor-unit columns for this drive train")
    parser.add_argument("--pitch-radius", type=float, metavar="MM",
                        help="with --drive rack: pinion pitch radius [mm] (default 10)")
    parser.add_argument("--lead", type=float, metavar="MM",
                        help="with --drive screw: screw lead [mm per turn] (default 2)")
    parser.add_argument("--gear-ratio", type=float, help="with --drive: motor turns per pinion/screw turn (default 1)")
    parser.add_argument("--counts-per-rev", type=float,
                        help="with --drive: encoder counts per motor turn (default 4096)")
    parser.add_argument("--invert", choices=["none", "d2", "d3", "both"],
                        help="with --drive: axes whose motor counts run opposite to the stroke (default none)")


def _drive_option(args, name: str, default: float, unit: str, scale: float) -> float:
    """A drive option in the CLI's unit, checked against the drive's physical range."""
    value = getattr(args, name)
    lo, hi = (scale * x for x in DRIVE_RANGES[name])
    u = f" {unit}" if unit else ""
    if value is None:
        return default
    if not (math.isfinite(value) and lo <= value <= hi):
        raise InputError(f"--{name.replace('_', '-')} must be in [{lo:g}, {hi:g}]{u}, got {value:g}{u}")
    return value


def run(args) -> int:
    formats = [f.strip().lower() for f in args.format.split(",") if f.strip()]
    bad = [f for f in formats if f".{f}" not in FORMATS]
    if bad or not formats:
        raise InputError(f"--format {args.format!r}: choose one or more of csv, json, npz")
    twice = sorted({f for f in formats if formats.count(f) > 1})
    if twice:
        raise InputError(f"--format {args.format!r} names {', '.join(twice)} twice: list each format once")
    if not args.name or os.path.basename(args.name) != args.name or args.name in (".", ".."):
        raise InputError(f"--name must be a plain file stem without folders, got {args.name!r}")
    drive_opts = {"pitch_radius": args.pitch_radius, "lead": args.lead, "gear_ratio": args.gear_ratio,
                  "counts_per_rev": args.counts_per_rev, "invert": args.invert}
    given = [k for k, v in drive_opts.items() if v is not None]
    drive = None
    if not args.drive and given:
        raise InputError(f"--{given[0].replace('_', '-')} needs --drive rack or --drive screw")
    if args.drive:
        invert = args.invert or "none"
        # 0 is refused like any other value out of its range, never replaced by the default
        pitch_radius = _drive_option(args, "pitch_radius", 10.0, "mm", 1000.0)
        lead = _drive_option(args, "lead", 2.0, "mm", 1000.0)
        gear_ratio = _drive_option(args, "gear_ratio", 1.0, "", 1.0)
        counts = _drive_option(args, "counts_per_rev", 4096.0, "", 1.0)
        if counts != int(counts):
            raise InputError(f"--counts-per-rev must be a whole number of counts per motor turn, got {counts:g}")

        def axis(name):
            sign = -1 if invert in (name, "both") else 1
            return AxisDrive(kind=args.drive, pitch_radius=pitch_radius / 1000.0, lead=lead / 1000.0,
                             gear_ratio=gear_ratio, counts_per_rev=counts, direction=sign)
        drive = DriveTrain(d2=axis("d2"), d3=axis("d3"))
    names = [f"{args.name}.{f}" for f in formats]
    check_writable(args.out, directory=True)
    for name in names:
        check_writable(os.path.join(args.out, name))
    traj = build_trajectory(args)
    content = None
    with atomic_files(args.out, names) as tmp:  # the formats of one export are one set
        for name in names:
            content = export_setpoints(traj, tmp / name, drive=drive)
    written = {os.path.join(args.out, n): {"sha256": file_sha256(os.path.join(args.out, n))} for n in names}
    # the content checksum (metadata and data; stored in each file) is the same for every format
    out = {"files": written, "content_checksum": content, "samples": int(traj.time.size), "rate_hz": traj.rate,
           "duration_s": traj.duration, "max_limit_ratio": traj.verification.max_ratio}
    if args.json:
        print_json(out)
    else:
        print(f"{traj.route}: {traj.time.size} samples at {traj.rate:g} Hz, {traj.duration:.4f} s, "
              f"max limit ratio {traj.verification.max_ratio:.6f}")
        for path, info in written.items():
            print(f"  wrote {path} (sha256 of the file, as sha256sum prints it: {info['sha256']})")
        print(f"  content checksum stored in every file (metadata and data): {content}")
    return 0

"""``thrustvec forces``: actuator forces of a planned manoeuvre, or a force map over the workspace.

The CLI speaks mm, degrees, newtons (and N m for torques, kg for masses, kg mm^2 for
inertias); the library itself is SI. Two modes:

  plan options (--to / --slew / --cone / --waypoints, as ``thrustvec plan``)
      peak and RMS force, mechanical power and (with --drive) motor torque per actuator along
      the planned manoeuvre;
  --map [--angular-acceleration DEG_S2]
      worst-case force per slider over the workspace disc beta <= --beta-max at rest with the
      given angular acceleration of the thrust direction (any direction).
"""

from __future__ import annotations

import math

import numpy as np

from .. import dynamics
from ..dynamics.statics import ForceMap
from ..errors import InputError
from ..kinematics.mechanism import Mechanism
from ..model.drive import DRIVE_RANGES, AxisDrive, DriveTrain
from ..plotting import force_map_figure, save
from ..util.fileio import check_writable
from . import geometry_from_args, print_json
from .manoeuvre import add_manoeuvre_options, build_trajectory

NAME = "forces"
HELP = (
    "actuator forces [N] along a planned manoeuvre (plan options, deg/mm) or a force map over the "
    "workspace (--map); payload, propeller load, gravity and drive train options"
)


def configure(parser):
    add_manoeuvre_options(parser, mode_required=False)  # --map replaces the manoeuvre
    parser.add_argument(
        "--map", action="store_true", help="force map over the workspace instead of a manoeuvre"
    )
    parser.add_argument(
        "--angular-acceleration",
        type=float,
        default=0.0,
        metavar="DEG_S2",
        help="with --map: angular acceleration of the thrust direction [deg/s^2] (default 0)",
    )
    parser.add_argument(
        "--beta-max", type=float, default=36.6, metavar="DEG", help="with --map: disc radius [deg]"
    )
    parser.add_argument(
        "--grid",
        nargs=2,
        type=int,
        default=(73, 13),
        metavar=("N_ALPHA", "N_BETA"),
        help="with --map: grid size (default 73 13)",
    )
    parser.add_argument(
        "--figure", metavar="PNG", help="with --map: write the polar map of the forces at rest"
    )
    pd = dynamics.Payload()
    parser.add_argument(
        "--mass",
        type=float,
        default=pd.mass,
        metavar="KG",
        help=f"platform + motor + propeller [kg] (default {pd.mass:g}, assumed)",
    )
    parser.add_argument(
        "--com-offset",
        type=float,
        default=pd.com_offset * 1000,
        metavar="MM",
        help=f"centre of mass along the axis [mm] (default {pd.com_offset * 1000:g})",
    )
    parser.add_argument(
        "--inertia",
        nargs=2,
        type=float,
        default=(pd.inertia[0][0] * 1e6, pd.inertia[2][2] * 1e6),
        metavar=("I_T", "I_A"),
        help="transverse and axial inertia [kg mm^2] (default 600 800)",
    )
    parser.add_argument("--bar-mass", type=float, default=pd.bar_mass, metavar="KG", help="each bar [kg]")
    parser.add_argument(
        "--carriage-mass",
        type=float,
        default=pd.carriage_mass,
        metavar="KG",
        help="each slider carriage [kg]",
    )
    parser.add_argument(
        "--coulomb", type=float, default=pd.coulomb, metavar="N", help="Coulomb friction per guide [N]"
    )
    parser.add_argument(
        "--viscous",
        type=float,
        default=pd.viscous / 1000,
        metavar="N_PER_MM_S",
        help="viscous friction per guide [N per mm/s]",
    )
    parser.add_argument(
        "--volume",
        type=float,
        default=pd.volume * 1e9,
        metavar="MM3",
        help="displaced volume of the platform assembly [mm^3]",
    )
    parser.add_argument(
        "--thrust", type=float, default=None, metavar="N", help="propeller thrust [N] (default 50)"
    )
    parser.add_argument(
        "--torque", type=float, default=None, metavar="N_M", help="shaft torque [N m] (default 0)"
    )
    parser.add_argument(
        "--rpm",
        type=float,
        default=None,
        help="propeller speed [rev/min]: with --diameter, thrust and torque from the open-water model",
    )
    parser.add_argument("--diameter", type=float, default=None, metavar="MM", help="propeller diameter [mm]")
    parser.add_argument(
        "--advance-speed", type=float, default=0.0, metavar="MM_S", help="inflow speed [mm/s]"
    )
    parser.add_argument(
        "--rotor-inertia",
        type=float,
        default=0.0,
        metavar="KG_MM2",
        help="rotor polar inertia [kg mm^2] (gyroscopic term; spin from --rpm)",
    )
    parser.add_argument(
        "--vehicle",
        nargs=2,
        type=float,
        default=None,
        metavar=("PITCH", "ROLL"),
        help="vehicle pitch and roll [deg] for gravity and buoyancy (default: no gravity)",
    )
    parser.add_argument(
        "--efficiency", type=float, default=0.9, help="with --drive: drive-train efficiency (0, 1]"
    )
    parser.add_argument(
        "--drive", choices=["rack", "screw"], help="report motor torque through this drive train"
    )
    parser.add_argument(
        "--pitch-radius", type=float, default=10.0, metavar="MM", help="rack pinion radius [mm]"
    )
    parser.add_argument("--lead", type=float, default=2.0, metavar="MM", help="screw lead [mm per turn]")
    parser.add_argument("--gear-ratio", type=float, default=1.0, help="motor turns per pinion/screw turn")


#: Physical ranges of the options in the CLI's units: (low, high, unit, low end open). A value
#: outside is a typing error (kg for g, m for mm), refused by name before any SI model sees it.
_RANGES = {
    "mass": (0.0, 1000.0, "kg", False), "com_offset": (-1000.0, 1000.0, "mm", False),
    "inertia": (0.0, 1e9, "kg mm^2", False), "bar_mass": (0.0, 100.0, "kg", False),
    "carriage_mass": (0.0, 100.0, "kg", False), "coulomb": (0.0, 1e4, "N", False),
    "viscous": (0.0, 1e4, "N per mm/s", False), "volume": (0.0, 1e12, "mm^3", False),
    "thrust": (-1e5, 1e5, "N", False), "torque": (-1e4, 1e4, "N m", False), "rpm": (0.0, 1e5, "rev/min", False),
    "diameter": (0.0, 5000.0, "mm", True), "advance_speed": (-1e5, 1e5, "mm/s", False),
    "rotor_inertia": (0.0, 1e9, "kg mm^2", False), "vehicle": (-180.0, 180.0, "deg", False),
    "efficiency": (0.0, 1.0, "", True), "angular_acceleration": (-1e6, 1e6, "deg/s^2", False),
    "beta_max": (0.0, 90.0, "deg", True),
}


def _check_ranges(args) -> None:
    for name, (lo, hi, unit, open_low) in _RANGES.items():
        v = getattr(args, name)
        u = f" {unit}" if unit else ""
        for x in (v if isinstance(v, (list, tuple)) else [v]):
            if x is None:
                continue
            opt = f"--{name.replace('_', '-')}"
            if not math.isfinite(x):
                raise InputError(f"{opt} must be finite, got {x:g}{u}")
            if not ((lo < x if open_low else lo <= x) and x <= hi):
                raise InputError(f"{opt} must be in {'(' if open_low else '['}{lo:g}, {hi:g}]{u}, got {x:g}{u}")
    for name in ("pitch_radius", "lead", "gear_ratio"):
        lo, hi = DRIVE_RANGES[name]
        scale = 1000.0 if name != "gear_ratio" else 1.0
        unit = " mm" if name != "gear_ratio" else ""
        v = getattr(args, name)
        if not (math.isfinite(v) and lo * scale <= v <= hi * scale):
            raise InputError(f"--{name.replace('_', '-')} must be in [{lo * scale:g}, {hi * scale:g}]{unit}, "
                             f"got {v:g}{unit}")


def _model(args):
    _check_ranges(args)
    payload = dynamics.Payload(
        mass=args.mass,
        com_offset=args.com_offset / 1000,
        inertia=tuple(x * 1e-6 for x in args.inertia),
        bar_mass=args.bar_mass,
        carriage_mass=args.carriage_mass,
        coulomb=args.coulomb,
        viscous=args.viscous * 1000,
        volume=args.volume * 1e-9,
    )
    if args.rpm is not None:
        if args.thrust is not None or args.torque is not None:
            raise InputError("give either --rpm (open-water model) or --thrust/--torque, not both")
        if args.diameter is None:
            raise InputError("--rpm needs --diameter [mm]")
        load = dynamics.PropellerLoad.open_water(
            args.rpm / 60.0,
            diameter=args.diameter / 1000,
            advance_speed=args.advance_speed / 1000,
            rotor_inertia=args.rotor_inertia * 1e-6,
        )
    else:
        if args.diameter is not None:
            raise InputError("--diameter applies with --rpm only")
        load = dynamics.PropellerLoad(
            thrust=50.0 if args.thrust is None else args.thrust,
            torque=0.0 if args.torque is None else args.torque,
        )
    gravity = None if args.vehicle is None else dynamics.vehicle_gravity(*np.radians(args.vehicle))
    return payload, load, gravity


def _stats(x):
    return {
        "peak": [float(v) for v in np.abs(x).max(axis=0)],
        "rms": [float(v) for v in np.sqrt(np.mean(x * x, axis=0))],
    }


def run(args) -> int:
    payload, load, gravity = _model(args)
    mech = Mechanism(geometry_from_args(args))
    if args.figure and not args.map:
        raise InputError("--figure applies to --map only")
    if args.map:
        if args.figure:
            check_writable(args.figure)
        if any(getattr(args, k) is not None for k in ("to", "slew", "cone", "waypoints")):
            raise InputError("--map replaces the manoeuvre: drop --to/--slew/--cone/--waypoints")
        fm = dynamics.dynamic_force_map(
            mech,
            payload,
            load,
            angular_acceleration=math.radians(args.angular_acceleration),
            beta_max=math.radians(args.beta_max),
            n_alpha=args.grid[0],
            n_beta=args.grid[1],
            gravity=gravity,
        )
        a, b, s = fm.argmax
        out = {
            "mode": "map",
            "units": {"force": "N", "angle": "deg", "angular_acceleration": "deg/s^2"},
            "angular_acceleration_deg_s2": args.angular_acceleration,
            "beta_max_deg": args.beta_max,
            "max_abs_force_N": fm.max_abs,
            "at": {"alpha_deg": math.degrees(a), "beta_deg": math.degrees(b), "slider": s},
            "max_abs_static_force_N": float(np.abs(fm.static).max()),
            "payload": payload.as_dict(),
            "load": load.as_dict(),
        }
        if args.figure:
            k = int(np.argmax(np.abs(fm.static)))
            i, j, sl = np.unravel_index(k, fm.static.shape)
            at_rest = ForceMap(
                fm.alpha,
                fm.beta,
                fm.static,
                float(np.abs(fm.static).max()),
                (float(fm.alpha[i, j]), float(fm.beta[i, j]), int(sl) + 2),
            )
            save(
                force_map_figure(
                    at_rest,
                    title=f"{mech.geometry.name}: forces at rest, thrust "
                    f"{load.thrust:.4g} N (f > 0: away from the bulkhead)",
                ),
                args.figure,
            )
            out["figure"] = args.figure
        if args.json:
            print_json(out)
        else:
            print(
                f"worst |f| = {fm.max_abs:.3f} N (slider {s}, alpha={math.degrees(a):.1f} deg, "
                f"beta={math.degrees(b):.1f} deg) at {args.angular_acceleration:g} deg/s^2; "
                f"at rest {out['max_abs_static_force_N']:.3f} N"
            )
        return 0
    if not any(getattr(args, k) is not None for k in ("to", "slew", "cone", "waypoints")):
        raise InputError(
            "give a manoeuvre (--to, --slew, --cone or --waypoints, as in 'thrustvec plan') or --map"
        )
    traj = build_trajectory(args)
    f = dynamics.actuator_forces(mech, payload, load, traj, gravity=gravity)
    p = dynamics.mechanical_power(f, traj.velocity)
    out = {
        "mode": "manoeuvre",
        "route": traj.route,
        "duration_s": traj.duration,
        "samples": int(traj.time.size),
        "units": {"force": "N", "power": "W", "motor_torque": "N m"},
        "force_N": _stats(f),
        "power_W": _stats(p),
        "payload": payload.as_dict(),
        "load": load.as_dict(),
    }
    if args.drive:   # the drive options were checked in mm with the rest (_check_ranges)
        ax = AxisDrive(kind=args.drive, pitch_radius=args.pitch_radius / 1000, lead=args.lead / 1000,
                       gear_ratio=args.gear_ratio)
        out["motor_torque_N_m"] = _stats(dynamics.motor_torque(f, traj.velocity, DriveTrain(ax, ax), args.efficiency))
    if args.json:
        print_json(out)
    else:
        print(f"{traj.route}: {traj.duration:.4f} s, {traj.time.size} samples")
        for k, axn in enumerate(("d2", "d3")):
            line = (
                f"  {axn}: peak |f| {out['force_N']['peak'][k]:.3f} N, RMS {out['force_N']['rms'][k]:.3f} N; "
                f"peak |P| {out['power_W']['peak'][k]:.3f} W, RMS {out['power_W']['rms'][k]:.3f} W"
            )
            if args.drive:
                line += (
                    f"; motor torque peak {out['motor_torque_N_m']['peak'][k]:.4f} N m, "
                    f"RMS {out['motor_torque_N_m']['rms'][k]:.4f} N m"
                )
            print(line)
    return 0

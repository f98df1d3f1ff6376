"""The manoeuvre options shared by ``thrustvec plan``, ``export`` and ``forces`` (degrees and mm
at the interface), their checks in those units, and the trajectory they describe.

Modes (one of them):
  --to ALPHA BETA [--from ALPHA BETA]      point to point (ruckig; detour if needed)
  --slew A0 B0 A1 B1                       great-circle slew of the thrust direction
  --cone BETA [--alpha0 A] [--sweep DEG]   coning circle at constant nutation
  --waypoints A,B A,B ...                  C2 spline through attitude waypoints

Options of another mode (``--from`` without ``--to``, ``--sweep``/``--alpha0`` without ``--cone``)
are refused, not ignored.
"""
from __future__ import annotations

import math

from ..errors import InputError, PlanningError
from ..kinematics.arrays import ALPHA_LIMIT
from ..kinematics.mechanism import Mechanism
from ..planning import ActuatorLimits, ConingPath, GreatCirclePath, Planner, WaypointPath
from ..planning.limits import LIMIT_RANGES
from ..planning.planner import SOLVE_BUDGET
from . import add_geometry_options, geometry_from_args, unreachable

__all__ = ["add_manoeuvre_options", "check_manoeuvre_values", "build_trajectory"]


def _pair(text: str):
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"waypoint {text!r} must be ALPHA,BETA in degrees") from None
    return a, b


def add_manoeuvre_options(parser, *, mode_required: bool = True) -> None:
    """Add the manoeuvre's mode, its limits, the control rate and the geometry options.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    mode_required : bool
        Whether one of ``--to``, ``--slew``, ``--cone``, ``--waypoints`` must be given (False for
        ``thrustvec forces``, whose ``--map`` replaces the manoeuvre).
    """
    mode = parser.add_mutually_exclusive_group(required=mode_required)
    mode.add_argument("--to", nargs=2, type=float, metavar=("ALPHA", "BETA"), help="goal attitude [deg]")
    mode.add_argument("--slew", nargs=4, type=float, metavar=("A0", "B0", "A1", "B1"),
                      help="great-circle slew between two attitudes [deg]")
    mode.add_argument("--cone", type=float, metavar="BETA", help="coning circle at nutation BETA [deg]")
    mode.add_argument("--waypoints", nargs="+", type=_pair, metavar="A,B", help="attitude waypoints [deg]")
    parser.add_argument("--from", dest="start", nargs=2, type=float, default=None, metavar=("ALPHA", "BETA"),
                        help="start attitude for --to [deg] (default: home)")
    parser.add_argument("--alpha0", type=float, default=None, metavar="DEG",
                        help="coning start precession [deg] (--cone only; default 0)")
    parser.add_argument("--sweep", type=float, default=None, metavar="DEG",
                        help="coning sweep [deg] (--cone only; default 360)")
    parser.add_argument("--v-max", type=float, default=50.0, metavar="MM_S",
                        help="stroke speed limit [mm/s] (default 50)")
    parser.add_argument("--a-max", type=float, default=200.0, metavar="MM_S2",
                        help="acceleration limit [mm/s^2] (default 200)")
    parser.add_argument("--j-max", type=float, default=2000.0, metavar="MM_S3",
                        help="jerk limit [mm/s^3] (default 2000)")
    parser.add_argument("--rate", type=float, default=1000.0, metavar="HZ", help="control rate [Hz] (default 1000)")
    parser.add_argument("--solve-budget", type=float, default=SOLVE_BUDGET, metavar="S",
                        help=f"wall time [s] of the jerk stage's IPOPT solves per attempt before the fallback chain "
                             f"(default {SOLVE_BUDGET:g}; 0: no budget, the same plan on any machine)")
    add_geometry_options(parser)


#: |alpha| [deg] the kinematics accept (ALPHA_LIMIT rad, as ``thrustvec ik`` states it).
ALPHA_LIMIT_DEG = math.degrees(ALPHA_LIMIT)


def _check_alpha_deg(label: str, alpha: float) -> None:
    if not math.isfinite(alpha):
        raise InputError(f"{label} must be finite degrees, got {alpha:g} deg")
    if abs(alpha) > ALPHA_LIMIT_DEG:
        raise InputError(f"{label}: |alpha| must be <= {ALPHA_LIMIT_DEG:.0f} deg, got {alpha:g} deg "
                         f"(reduce it modulo 360)")


def _check_attitude_deg(label: str, alpha: float, beta: float) -> None:
    if not (math.isfinite(alpha) and math.isfinite(beta)):
        raise InputError(f"{label} must be finite degrees, got ({alpha!r}, {beta!r}) deg")
    _check_alpha_deg(label, alpha)
    if not 0.0 <= beta < 90.0:
        raise InputError(f"{label}: beta must be in [0, 90) deg, got {beta:g} deg")


def _coning(args) -> tuple[float, float]:
    """(alpha0, sweep) [deg] of a coning circle, with their defaults 0 and 360 deg."""
    return (0.0 if args.alpha0 is None else args.alpha0), (360.0 if args.sweep is None else args.sweep)


def check_manoeuvre_values(args) -> None:
    """Reject bad values and conflicting options in the CLI's own units (mm, deg, Hz) before the
    SI API sees them.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of :func:`add_manoeuvre_options` (not changed).

    Raises
    ------
    InputError
        Naming the option, the value and the range, in degrees, mm and Hz.
    """
    if args.start is not None and args.to is None:
        raise InputError("--from applies to --to only (a --slew or --waypoints path names its own start)")
    if (args.alpha0 is not None or args.sweep is not None) and args.cone is None:
        raise InputError("--alpha0 and --sweep apply to --cone only")
    alpha0, sweep = _coning(args)
    _check_alpha_deg("--alpha0", alpha0)
    if args.to is not None:
        _check_attitude_deg("--to", *args.to)
    if args.start is not None:
        _check_attitude_deg("--from", *args.start)
    if args.slew is not None:
        _check_attitude_deg("--slew start", *args.slew[:2])
        _check_attitude_deg("--slew goal", *args.slew[2:])
    for i, wp in enumerate(args.waypoints or ()):
        _check_attitude_deg(f"--waypoints #{i + 1}", *wp)
    for opt, unit in (("v_max", "mm/s"), ("a_max", "mm/s^2"), ("j_max", "mm/s^3")):
        v = getattr(args, opt)
        lo, hi = (1000.0 * x for x in LIMIT_RANGES[opt])
        if not (math.isfinite(v) and lo <= v <= hi):
            raise InputError(f"--{opt.replace('_', '-')} must be in [{lo:g}, {hi:g}] {unit}, got {v:g} {unit}")
    if not (math.isfinite(args.rate) and 1.0 <= args.rate <= 20000.0):
        raise InputError(f"--rate must be in [1, 20000] Hz, got {args.rate:g} Hz")
    if not (math.isfinite(args.solve_budget) and 0.0 <= args.solve_budget <= 3600.0):
        raise InputError(f"--solve-budget must be in [0, 3600] s (0: none), got {args.solve_budget:g} s")
    if args.cone is not None and not (0.0 < args.cone < 90.0):
        raise InputError(f"--cone must be a nutation in (0, 90) deg, got {args.cone:g} deg")
    if args.cone is not None and not (0.0 < sweep <= 3600.0):
        raise InputError(f"--sweep must be in (0, 3600] deg, got {sweep:g} deg")


def build_trajectory(args):
    """The trajectory the manoeuvre options describe (SI inside).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of :func:`add_manoeuvre_options`, checked here first
        (:func:`check_manoeuvre_values`).

    Returns
    -------
    thrustvec_opt.planning.Trajectory
        Point to point for ``--to``, else the followed path; verified by the planner.
    """
    check_manoeuvre_values(args)
    try:
        return _plan(args)
    except PlanningError as exc:
        if exc.waypoint is None:   # a path's crossing: the planner's message names where
            raise
        label = ({0: "the start attitude", 1: "the goal attitude"}.get(exc.waypoint) if args.to is not None
                 else f"waypoint {exc.waypoint}")
        raise unreachable(exc, label) from None


def _plan(args):
    mech = Mechanism(geometry_from_args(args))
    limits = ActuatorLimits.from_mm(args.v_max, args.a_max, args.j_max)
    planner = Planner(mech, limits, rate=args.rate, solve_budget=args.solve_budget or None)
    rad = math.radians
    if args.to is not None:
        start = args.start if args.start is not None else (0.0, 0.0)
        traj = planner.point_to_point((rad(start[0]), rad(start[1])), (rad(args.to[0]), rad(args.to[1])))
    else:
        if args.slew is not None:
            a0, b0, a1, b1 = (rad(x) for x in args.slew)
            path = GreatCirclePath((a0, b0), (a1, b1))
        elif args.cone is not None:
            alpha0, sweep = _coning(args)
            path = ConingPath(rad(args.cone), rad(alpha0), rad(sweep))
        else:
            path = WaypointPath([(rad(a), rad(b)) for a, b in args.waypoints])
        traj = planner.follow(path)
    return traj

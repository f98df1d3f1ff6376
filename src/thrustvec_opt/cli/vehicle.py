"""``thrustvec vehicle``: manoeuvres of the REMUS 100-class vehicle steered by the device (issue 27).

Actions (each with its own ``--help``; angles in deg, distances in m, speeds in m/s, strokes in mm):

  turn DEG [--speed M/S]       heading change: the minimum-time optimal control problem
                               (``vehicle.manoeuvre.plan_manoeuvre``), its verified stroke
                               setpoints simulated (positive: to starboard)
  depth M [--speed M/S]        depth change (positive: deeper), planned and simulated the same way
  circle TILT_DEG [--speed]    a constant device tilt towards starboard (negative: port), reached by
                               the planner's jerk-limited point-to-point motion from a straight run
                               at --speed and held: the steady turning circle's diameter and yaw rate

Writes ``track.csv`` (:meth:`VehicleRun.to_csv`, SI columns with their units), ``vehicle.png``
(track, attitude, depth, speed, thrust direction in the workspace, strokes [mm], actuator forces
[N]) and ``summary.json`` into ``--out`` as one set (all new or all as before); ``--animate
FILE.gif`` adds the animation to that set. Every value is checked before any work, with one line
naming the option and its limit in the CLI's units.
"""
from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import casadi as ca
import numpy as np

from ..analysis.constraints import default_constraints
from ..analysis.workspace import beta_max, workspace_boundary
from ..errors import InputError
from ..kinematics.mechanism import Mechanism
from ..planning import Planner
from ..plotting import save
from ..plotting.animation import MAX_FRAMES
from ..plotting.vehicle import animate_vehicle, vehicle_figure
from ..util.fileio import OutputPathError, atomic_paths, atomic_write, check_writable
from ..vehicle import Thruster, Vehicle, auv_system
from ..vehicle.goals import SPEED_RANGE, DepthChange, HeadingChange, ManoeuvreLimits, default_actuator_limits
from ..vehicle.manoeuvre import plan_manoeuvre, trim
from ..vehicle.simulate import simulate
from . import add_geometry_options, geometry_from_args, print_json

NAME = "vehicle"
HELP = ("manoeuvres of the REMUS 100-class vehicle steered by the device (deg, m, m/s; strokes in mm): turn, "
        "depth, circle; writes track.csv, vehicle.png and summary.json")

#: Ranges of the options (CLI units), checked before any work.
TURN_RANGE_DEG = (0.01, 720.0)
DEPTH_RANGE_M = (0.001, 1000.0)
TILT_MIN_DEG = 0.1
DURATION_RANGE_S = (1.0, 3600.0)
DT_RANGE_S = (1e-4, 0.1)
INTERVALS_RANGE = (5, 200)
OUTPUTS = ("track.csv", "vehicle.png", "summary.json")
#: Resolution of the workspace boundary drawn around the thrust direction [deg].
BOUNDARY_RESOLUTION_DEG = 1.0


def _common(p: argparse.ArgumentParser, *, default_speed: float = 1.5) -> None:
    p.add_argument("--json", action="store_true", default=argparse.SUPPRESS, help="print the summary as JSON")
    p.add_argument("--speed", type=float, default=default_speed, metavar="M/S",
                   help=f"surge speed of the straight run it starts from [m/s] (default {default_speed:g}; at most "
                        "the straight-line speed at n_max)")
    p.add_argument("--dt", type=float, default=0.01, metavar="S",
                   help=f"simulation step [s] (default 0.01, in [{DT_RANGE_S[0]:g}, {DT_RANGE_S[1]:g}])")
    p.add_argument("--out", default=".", metavar="DIR", help="output folder (default: .)")
    p.add_argument("--animate", default=None, metavar="FILE.gif", help="also write an animation of the vehicle")
    p.add_argument("--frames", type=int, default=60, metavar="N",
                   help=f"most frames of --animate, in [2, {MAX_FRAMES}] (default 60)")
    add_geometry_options(p)


def _ocp_options(p):
    # the options of the actions planned by the optimal control problem (turn, depth)
    p.add_argument("--intervals", type=int, default=30, metavar="N",
                   help=f"intervals of the optimal control problem, in [{INTERVALS_RANGE[0]}, {INTERVALS_RANGE[1]}] "
                        "(default 30)")
    _common(p)


def configure(parser):
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    p = sub.add_parser("turn", help="heading change (optimal control, then its setpoints simulated)",
                       description="Plan a minimum-time heading change (plan_manoeuvre: the OCP, its stroke "
                                   "setpoints verified by the planner) and simulate the setpoints. Angles in deg "
                                   "(positive: starboard), speeds in m/s, strokes in mm.")
    p.add_argument("degrees", type=float, metavar="DEG",
                   help=f"heading change [deg], {TURN_RANGE_DEG[0]:g} <= |DEG| <= {TURN_RANGE_DEG[1]:g}")
    _ocp_options(p)
    p = sub.add_parser("depth", help="depth change (optimal control, then its setpoints simulated)",
                       description="Plan a minimum-time depth change ending level (plan_manoeuvre) and simulate "
                                   "its stroke setpoints. Depth in m (positive: deeper), speeds in m/s, strokes "
                                   "in mm.")
    p.add_argument("metres", type=float, metavar="M",
                   help=f"depth change [m], {DEPTH_RANGE_M[0]:g} <= |M| <= {DEPTH_RANGE_M[1]:g}")
    _ocp_options(p)
    p = sub.add_parser("circle", help="steady turning circle at a constant device tilt",
                       description="From a straight run at --speed, tilt the thrust by TILT_DEG towards starboard "
                                   "(negative: port) with the planner's jerk-limited point-to-point motion, hold "
                                   "it for --duration and report the steady circle's diameter and yaw rate. "
                                   "Angles in deg, speeds in m/s, strokes in mm.")
    p.add_argument("tilt", type=float, metavar="TILT_DEG",
                   help="device tilt [deg] (beta at alpha = 90 deg, or 270 deg when negative), at least "
                        f"{TILT_MIN_DEG:g} deg and within the workspace")
    p.add_argument("--duration", type=float, default=60.0, metavar="S",
                   help=f"simulated time [s] (default 60, in [{DURATION_RANGE_S[0]:g}, {DURATION_RANGE_S[1]:g}])")
    _common(p)


# ----------------------------------------------------------------------------- checks
def _range(name: str, value: float, lo: float, hi: float, unit: str, why: str = "") -> float:
    u = f" {unit}" if unit else ""
    if not (math.isfinite(value) and lo <= value <= hi):
        raise InputError(f"{name} must be in [{lo:g}, {hi:g}]{u}{why}, got {value:g}{u}")
    return value


def top_speed(vehicle: Vehicle, thruster: Thruster) -> float:
    """The straight-line surge speed at n_max [m/s]: thrust equals drag (bisection on the model).

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        Its propulsion.

    Returns
    -------
    float
        The speed [m/s] where the surge acceleration at n_max, level and straight, is zero.
    """
    f = auv_system(vehicle, thruster)

    def accel(speed: float) -> float:
        x = np.zeros(13)
        x[6], x[12] = speed, thruster.n_max
        return float(np.asarray(f(x, ca.DM.zeros(2), ca.DM.zeros(2), 0, ca.DM.zeros(2), ca.DM.zeros(3)))[6, 0])

    lo, hi = 0.0, SPEED_RANGE[1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if accel(mid) > 0 else (lo, mid)
    return lo


def _check(args, vehicle: Vehicle, thruster: Thruster, mech: Mechanism) -> dict:
    """Every value in CLI units before any work; returns the derived SI values."""
    if args.animate is None and args.frames != 60:
        raise InputError("--frames applies to --animate only")
    if not 2 <= args.frames <= MAX_FRAMES:
        raise InputError(f"--frames must be in [2, {MAX_FRAMES}] (the animation's bound), got {args.frames}")
    _range("--dt", args.dt, *DT_RANGE_S, "s")
    vmax = top_speed(vehicle, thruster)
    # the trimmed run needs a little less than n_max at vmax: 0.5 % of headroom for the trim
    vtop = math.floor(0.995 * vmax * 100) / 100
    _range("--speed", args.speed, SPEED_RANGE[0], vtop, "m/s",
           f" (the straight-line speed at n_max = {60 * thruster.n_max:g} rpm is {vmax:.3f} m/s)")
    out = {}
    if args.action in ("turn", "depth"):
        _range("--intervals", args.intervals, *INTERVALS_RANGE, "")
    if args.action == "turn":
        lo, hi = TURN_RANGE_DEG
        if not (math.isfinite(args.degrees) and lo <= abs(args.degrees) <= hi):
            raise InputError(f"DEG must satisfy {lo:g} <= |DEG| <= {hi:g} deg, got {args.degrees:g} deg")
    elif args.action == "depth":
        lo, hi = DEPTH_RANGE_M
        if not (math.isfinite(args.metres) and lo <= abs(args.metres) <= hi):
            raise InputError(f"M must satisfy {lo:g} <= |M| <= {hi:g} m, got {args.metres:g} m")
    else:
        _range("--duration", args.duration, *DURATION_RANGE_S, "s")
        alpha = 0.5 * math.pi if args.tilt >= 0 else 1.5 * math.pi
        bmax = float(beta_max(default_constraints(mech.geometry), np.array([alpha]))[0][0])
        side = "starboard, alpha = 90 deg" if args.tilt >= 0 else "port, alpha = 270 deg"
        limit = math.degrees(bmax)
        if not (math.isfinite(args.tilt) and TILT_MIN_DEG <= abs(args.tilt) < limit):
            raise InputError(f"TILT_DEG must satisfy {TILT_MIN_DEG:g} <= |TILT_DEG| < {limit:.4g} deg (the "
                             f"workspace boundary towards {side}), got {args.tilt:g} deg")
        out["alpha"], out["beta"] = alpha, math.radians(abs(args.tilt))
    return out


def _check_outputs(args) -> list[str]:
    check_writable(args.out, directory=True)
    targets = [os.path.join(args.out, name) for name in OUTPUTS]
    for path in targets:
        check_writable(path)
    if args.animate is not None:
        if Path(args.animate).suffix.lower() != ".gif":
            raise OutputPathError(f"--animate {args.animate!r}: the vehicle animation is a .gif")
        check_writable(args.animate)
        targets.append(args.animate)
    return targets


# ----------------------------------------------------------------------------- actions
def _circle(args, vehicle, thruster, mech, si) -> tuple:
    start = trim(vehicle, thruster, args.speed)
    rpm = min(60.0 * float(start[12]), 60.0 * thruster.n_max)
    planner = Planner(mech, default_actuator_limits())
    traj = planner.point_to_point((0.0, 0.0), (si["alpha"], si["beta"]))
    run = simulate(vehicle, mech, traj, args.duration, thruster=thruster, dt=args.dt, x0=start, rpm=rpm)
    U, r = float(np.linalg.norm(run.nu[-1, :3])), float(run.nu[-1, 5])
    window = run.t >= run.t[-1] - min(5.0, 0.25 * run.duration)
    rw = run.nu[window, 5]
    change = float(np.ptp(rw) / max(abs(r), 1e-12))
    diameter = 2.0 * U / abs(r) if abs(r) > 1e-12 else math.inf
    steady = change < 0.01
    summary = {
        "action": "circle", "tilt_deg": args.tilt, "alpha_deg": math.degrees(si["alpha"]),
        "speed_start_m_s": args.speed, "rpm": rpm, "duration_s": run.duration, "dt_s": run.dt,
        "diameter_m": diameter, "diameter_body_lengths": diameter / vehicle.length,
        "yaw_rate_deg_s": math.degrees(r), "speed_m_s": U,
        "turn_time_s": 2 * math.pi / abs(r) if abs(r) > 1e-12 else math.inf,
        "depth_change_m": float(run.eta[-1, 2] - run.eta[0, 2]), "heading_change_deg": math.degrees(run.eta[-1, 5]),
        "steady": steady, "yaw_rate_change_last_window": change,
        "device_motion": {"route": traj.route, "duration_s": traj.duration},
        "step_error": run.step_error,
    }
    notes = []
    if not steady:
        notes.append(f"not yet steady: the yaw rate still changes by {100 * change:.2g} % over the last "
                     f"{float(run.t[-1] - run.t[window][0]):.3g} s; take a longer --duration")
    summary["notes"] = notes
    title = (f"turning circle at {args.tilt:g} deg tilt from {args.speed:g} m/s: diameter {diameter:.2f} m "
             f"({diameter / vehicle.length:.1f} L), yaw rate {math.degrees(r):.2f} deg/s")
    return run, None, summary, title


def _planned(args, vehicle, thruster, mech) -> tuple:
    if args.action == "turn":
        goal = HeadingChange(math.radians(args.degrees), args.speed)
    else:
        goal = DepthChange(args.metres, args.speed)
    plan = plan_manoeuvre(vehicle, mech, goal, thruster=thruster, limits=ManoeuvreLimits(), N=args.intervals,
                          sim_dt=args.dt)
    run = plan.run
    s = run.summary()
    summary = {"action": args.action, "goal": goal.describe(), "speed_start_m_s": args.speed,
               "duration_s": plan.duration, "energy_J": plan.energy, "distance_m": s["distance"],
               "heading_change_deg": math.degrees(s["heading_change"]), "depth_change_m": s["depth_change"],
               "speed_end_m_s": s["speed"], "dt_s": run.dt, "step_error": run.step_error,
               "max_stroke_mm": float(np.abs(run.strokes).max() * 1000),
               "max_tilt_deg": float(np.degrees(np.arcsin(np.clip(np.linalg.norm(run.chart, axis=1), 0, 1))).max()),
               "consistency": {k: float(v) for k, v in plan.errors.items()},
               "solver": {"name": plan.stats.solver, "status": plan.stats.status, "iterations": plan.stats.iterations,
                          "solve_time_s": plan.stats.solve_time},
               "trajectory": {"route": plan.trajectory.route, "samples": int(plan.trajectory.time.size),
                              "rate_hz": float(plan.trajectory.rate)},
               "notes": list(plan.notes)}
    title = f"{goal.describe()}: {plan.duration:.2f} s (optimal control, setpoints simulated)"
    return run, plan, summary, title


def run(args) -> int:
    vehicle = Vehicle.remus100()
    thruster = Thruster.for_vehicle(vehicle)
    mech = Mechanism(geometry_from_args(args))
    si = _check(args, vehicle, thruster, mech)
    targets = _check_outputs(args)
    if args.action == "circle":
        run_, plan, summary, title = _circle(args, vehicle, thruster, mech, si)
    else:
        run_, plan, summary, title = _planned(args, vehicle, thruster, mech)
    boundary = workspace_boundary(mech.geometry, resolution=math.radians(BOUNDARY_RESOLUTION_DEG))
    csv_path, png, js = (os.path.join(args.out, n) for n in OUTPUTS)
    summary["vehicle"] = "REMUS 100 (Vehicle.remus100())"
    summary["geometry"] = mech.geometry.name
    summary["files"] = {"csv": csv_path, "png": png, "json": js}
    if args.animate is not None:
        summary["files"]["animation"] = args.animate
    # the outputs are one set: all new, or (refused, interrupted) all as they were
    with atomic_paths(targets) as tmp:
        run_.to_csv(tmp[Path(csv_path)])
        save(vehicle_figure(run_, mech, boundary, plan=plan, title=title), tmp[Path(png)])
        if args.animate is not None:
            animate_vehicle(run_, tmp[Path(args.animate)], length=vehicle.length, diameter=vehicle.diameter,
                            frames=args.frames)
        with atomic_write(tmp[Path(js)]) as fh:
            json.dump(_finite(summary), fh, indent=2, allow_nan=False)
    if getattr(args, "json", False):
        print_json(summary)
    else:
        print(title)
        for note in summary.get("notes", []):
            print(f"  note: {note}")
        print("  wrote " + ", ".join(summary["files"].values()))
    return 0


def _finite(o):
    """JSON-safe: non-finite floats to None (strict JSON), recursively."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o

"""The reference of the minimum-time heading change (a test oracle, not the package's
algorithm): tilt, hold, counter-tilt, home, with hold times found by least squares on
:func:`thrustvec_opt.vehicle.simulate.simulate`. Uses scipy (a test dependency) and the
manoeuvre module's own helpers (the same start trim and steering direction as the plan)."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from thrustvec_opt.analysis.constraints import default_constraints
from thrustvec_opt.errors import PlanningError
from thrustvec_opt.kinematics.mechanism import mechanism_of
from thrustvec_opt.model import attitude
from thrustvec_opt.planning.planner import Planner
from thrustvec_opt.vehicle.goals import HeadingChange
from thrustvec_opt.vehicle.manoeuvre import ManoeuvreLimits, _reach, _steering, _system, _thruster_rpm_max, trim
from thrustvec_opt.vehicle.simulate import VehicleRun, simulate
from thrustvec_opt.vehicle.thruster import Thruster


def reference_turn(vehicle, device, goal: HeadingChange, *, thruster=None, limits: ManoeuvreLimits | None = None,
                   dt: float = 0.01) -> tuple[float, VehicleRun]:
    """A simple feasible heading change of the same task as the plan: tilt, hold, counter-tilt, home.

    The reference of the minimum-time plan, built without the OCP: the device slews (the
    planner's ruckig point-to-point motions, at the sliders' v/a/j limits) to its workspace
    boundary along the chart direction of the largest yaw acceleration, holds for h1, slews to
    the opposite side (a fraction c of its boundary), holds for h2 and slews home; the propeller
    runs up to rpm_max at its rate limit. (h1, h2, c) are found (least squares on
    :func:`simulate`) so that the run ends at the goal heading with zero yaw rate, the plan's
    terminal conditions.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    device : Geometry or Mechanism
        The mechanism.
    goal : HeadingChange
        The heading change and speed.
    thruster : Thruster, optional
        The propulsion (default ``Thruster.for_vehicle(vehicle)``).
    limits : ManoeuvreLimits, optional
        The limits (default :class:`ManoeuvreLimits`).
    dt : float
        Integration step [s].

    Returns
    -------
    duration : float
        The reference's duration [s].
    run : VehicleRun
        Its simulation.

    Raises
    ------
    PlanningError
        If no hold times reach the heading with zero yaw rate within 0.5 deg and 0.5 deg/s.
    """
    limits = limits if limits is not None else ManoeuvreLimits()
    thruster = thruster if thruster is not None else Thruster.for_vehicle(vehicle)
    mechanism = mechanism_of(device)
    constraints = default_constraints(mechanism.geometry, limits.device)
    sysf, rhs = _system(vehicle, thruster)
    start = trim(vehicle, thruster, goal.speed, system=sysf)
    yaw_dir, _ = _steering(rhs, start)
    d = np.sign(goal.delta_psi) * yaw_dir
    planner = Planner(mechanism, limits.actuators, constraints=constraints)
    A = attitude.chart_to_euler(_reach(constraints, d, limits.workspace_margin) * d)
    A = (float(A[0]), float(A[1]))
    reach_b = _reach(constraints, -d, limits.workspace_margin)
    rpm = limits.rpm_max or _thruster_rpm_max(thruster)

    def commands(h1, h2, c):
        # the counter-tilt's depth c in (0, 1] of the opposite boundary: a full one may brake too hard
        B = attitude.chart_to_euler(-c * reach_b * d)
        B = (float(B[0]), float(B[1]))
        legs = [planner.point_to_point((0.0, 0.0), A), planner.point_to_point(A, B),
                planner.point_to_point(B, (0.0, 0.0))]
        starts = np.cumsum([0.0, legs[0].duration + h1, legs[1].duration + h2])
        total = starts[-1] + legs[2].duration

        def strokes(t):
            out = np.empty((len(t), 2))
            k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, 2)
            for i, leg in enumerate(legs):
                sel = k == i
                tau = np.clip(t[sel] - starts[i], 0.0, leg.duration)
                out[sel] = np.stack([np.interp(tau, leg.time, leg.strokes[:, j]) for j in range(2)], axis=1)
            return out
        return strokes, total

    def end(h):
        strokes, total = commands(*h)
        run = simulate(vehicle, mechanism, strokes, total, thruster=thruster, dt=dt, x0=start, rpm=rpm,
                       check_step=False)
        return np.array([run.eta[-1, 5] - goal.delta_psi, run.nu[-1, 5]]), run

    # two conditions, two unknowns: the first hold h1 and the counter-tilt's depth c (no second
    # hold: the yaw rate answers a tilt within ~0.3 s, so the counter-tilt's slews already brake)
    guess = np.array([max(abs(goal.delta_psi) / 0.6 - 1.0, 0.1), 0.3])
    sol = least_squares(lambda h: end((h[0], 0.0, h[1]))[0] * np.array([1.0, 1.0]), guess,
                        bounds=([0.0, 0.02], [60.0, 1.0]), diff_step=1e-2, x_scale=[1.0, 0.1])
    res, run = end((sol.x[0], 0.0, sol.x[1]))
    if abs(res[0]) > math.radians(0.5) or abs(res[1]) > math.radians(0.5):
        raise PlanningError(f"{goal.describe()}: no hold times of the tilt-hold-counter-tilt reference end at the "
                            f"heading with zero yaw rate (misses {math.degrees(res[0]):.3g} deg, "
                            f"{math.degrees(res[1]):.3g} deg/s)", constraint="reference")
    return float(run.t[-1]), run

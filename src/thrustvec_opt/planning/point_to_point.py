"""Point to point: whether ruckig's direct stroke-space motion stays in the workspace, and the
detours tried when it does not.

ruckig's time-synchronised profile is the exact time optimum in stroke space, but a straight
motion of the strokes is not a straight motion of the thrust direction: it can leave the
workspace between two feasible attitudes. :func:`leaves_workspace` says where;
:func:`detour_candidates` are the chart paths
:meth:`~thrustvec_opt.planning.planner.Planner.point_to_point` then follows instead.
"""
from __future__ import annotations

import numpy as np

from ..errors import ThrustvecError, WorkspaceError, fmt_attitude
from ..model import attitude
from .path import GreatCirclePath, WaypointPath

__all__ = ["leaves_workspace", "detour_candidates"]


def _guess_along(positions, u0, u1):
    """Warm starts for forward kinematics along a stroke motion: the chart point interpolated
    linearly in the stroke-progress fraction (good enough for Newton, which then converges)."""
    d = np.asarray(positions)
    span = d[-1] - d[0]
    denom = float(np.dot(span, span))
    frac = np.clip((d - d[0]) @ span / denom, 0.0, 1.0) if denom > 0 else np.zeros(d.shape[0])
    return u0[None, :] + frac[:, None] * (u1 - u0)[None, :]


def leaves_workspace(mechanism, workspace, samples, u0, u1, dt: float):
    """Where a stroke motion from chart point ``u0`` to ``u1`` leaves the workspace, if it does.

    The ticks' attitudes by forward kinematics are scanned as in
    :meth:`~thrustvec_opt.planning.workspace.WorkspaceModel.scan`; ruckig's dense samples
    between two ticks are checked inside the stretches the scan refined (elsewhere no smooth
    margin can reach zero in between), which keeps a long motion's check linear and cheap.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism (forward kinematics).
    workspace : WorkspaceModel
        The workspace margins.
    samples : EnforcedSamples
        The motion: ticks and ruckig's dense samples (strokes [m], times [s]).
    u0, u1 : ndarray (2,)
        Chart points at its start and end (dimensionless; the forward kinematics' guesses).
    dt : float
        Control tick [s].

    Returns
    -------
    problem : str or None
        None when the motion stays inside, else what fails (the constraint, its margin, the time
        and the attitude, or the forward kinematics' error).
    chart : ndarray [N, 2] or None
        Chart points of the ticks (None on a failure).
    margin : (float, str, float) or None
        (smallest margin, its constraint, its time [s]) over the checked samples (None on a
        failure).
    """
    guess = _guess_along(samples.position, u0, u1)
    try:
        u = mechanism.forward(samples.position, guess=guess).chart
    except (WorkspaceError, ThrustvecError) as exc:
        return f"forward kinematics fails ({exc})", None, None
    n = u.shape[0]
    best, refined = workspace.scan(u, samples.time, with_stretches=True)
    if refined.size:
        tick_of = np.clip(np.floor(samples.dense_time / dt + 1e-9).astype(int), 0, n - 1)
        inside = np.zeros(n, dtype=bool)
        inside[refined] = True
        pick = np.flatnonzero(inside[tick_of])
        try:
            ud = mechanism.forward(samples.dense_position[pick], guess=u[tick_of[pick]]).chart
        except (WorkspaceError, ThrustvecError) as exc:
            return f"forward kinematics fails between ticks ({exc})", None, None
        dense = workspace.scan(ud, samples.dense_time[pick], stride=1) if pick.size else best
        best = min(best, dense, key=lambda b: b[0])
    val, name, when = best
    if val >= 0.0:
        return None, u, best
    k = min(int(round(when / dt)), n - 1)
    a, b = attitude.chart_to_euler(u[k])
    return (f"constraint {name} violated (margin {val:.3g}) near t={when:.4g} s, "
            f"{fmt_attitude(float(a), float(b))}"), None, None


def detour_candidates(rest, goal) -> list:
    """The chart paths tried, in order, from a rest attitude to the goal when the direct motion fails.

    A great circle; and where neither end is at the home pose (beta > 1e-6 rad), a spline via
    home. Each path is built only when tried (a degenerate one then fails as that candidate).

    Parameters
    ----------
    rest : (float, float)
        Attitude (alpha, beta) [rad] the detour starts from, at rest.
    goal : (float, float)
        Goal attitude (alpha, beta) [rad].

    Returns
    -------
    list of (str, callable)
        (label, a function of no arguments returning the :class:`~thrustvec_opt.planning.path.ChartPath`).
    """
    ra, rb = rest
    ga, gb = goal
    candidates = [("great circle", lambda: GreatCirclePath((ra, rb), (ga, gb), name="detour great circle"))]
    if rb > 1e-6 and gb > 1e-6:
        candidates.append(("via home", lambda: WaypointPath([(ra, rb), (0.0, 0.0), (ga, gb)],
                                                            name="detour via home")))
    return candidates

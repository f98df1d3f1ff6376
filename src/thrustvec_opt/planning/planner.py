"""The planner: path following and point-to-point manoeuvres, ruckig-enforced and verified.

Data in, result out: a :class:`Planner` holds a mechanism, validated :class:`ActuatorLimits`
and the workspace; :meth:`Planner.follow` and :meth:`Planner.point_to_point` return a
:class:`~thrustvec_opt.planning.trajectory.Trajectory` or raise
:class:`~thrustvec_opt.planning.limits.PlanningError` naming the waypoint / path point and the
constraint.
"""
from __future__ import annotations

import math

import numpy as np

from .. import attitude
from ..errors import fmt_attitude
from .enforce import EnforcedSamples, concatenate, enforce_limits, ruckig_to_rest
from .limits import ActuatorLimits, PlanningError
from .path import ChartPath, GreatCirclePath, WaypointPath
from .timing import sample_profile
from .topp import ToppResult, solve_jerk_limited, solve_topp
from .trajectory import Trajectory, Verification, axes_and_euler, forward_attitudes, verify_samples
from .workspace import WorkspaceModel

__all__ = ["Planner", "plan_path", "plan_point_to_point"]


def _nearest_angle(points: np.ndarray, polyline: np.ndarray, chunk: int = 400) -> np.ndarray:
    """Angle [rad] from unit vectors ``points`` [N, 3] to the polyline of unit vectors [M, 3]
    (nearest vertex, refined by projection on its two adjacent chords)."""
    out = np.empty(points.shape[0])
    m = polyline.shape[0]
    for lo in range(0, points.shape[0], chunk):
        p = points[lo:lo + chunk]
        dots = p @ polyline.T
        first = np.argmax(dots, axis=1)
        # a closed path repeats its first vertex at the end: refine around both copies
        last = m - 1 - np.argmax(dots[:, ::-1], axis=1)
        best = attitude.angle_between(p, polyline[first])
        for idx, nb in ((first, first - 1), (first, first + 1), (last, last - 1), (last, last + 1)):
            ok = (nb >= 0) & (nb < m)
            nbc = np.clip(nb, 0, m - 1)
            a, b = polyline[idx], polyline[nbc]
            seg = b - a
            L2 = np.maximum(np.sum(seg * seg, axis=1), 1e-300)
            lam = np.clip(np.sum((p - a) * seg, axis=1) / L2, 0.0, 1.0)
            q = a + lam[:, None] * seg
            q /= np.linalg.norm(q, axis=1)[:, None]
            ang = attitude.angle_between(p, q)
            best = np.where(ok, np.minimum(best, ang), best)
        out[lo:lo + chunk] = best
    return out


class Planner:
    """Time-optimal, jerk-limited manoeuvres of one mechanism under actuator limits.

    Parameters
    ----------
    mechanism : Mechanism
        Kinematics (and, through its geometry, the stroke range).
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    constraints : object, optional
        Workspace constraints (a ``ConstraintSet``); see :class:`WorkspaceModel`.
    rate : float
        Control rate of the emitted samples [Hz] (default 1 kHz).
    grid : int
        Number of path segments of the v/a TOPP discretisation (stage 1).
    intervals : int, optional
        Number of time intervals of the jerk-limited stage 2. Default: one per fifth of the
        shortest jerk phase a_max / j_max of the v/a optimum's duration, clipped to [100, 600]
        (the limits hold at the nodes; intervals much longer than a jerk phase let the profile
        overshoot between them, and ruckig then lags: see ``docs/planning.md``).
    dense : int
        Re-sampling factor of the verification (sub-steps per control tick).
    margin : float
        The jerk-limited stage plans with limits scaled by (1 - margin) so that ruckig can
        track it exactly (a plan at 100 % of the limits, bounded only at its nodes, makes
        ruckig lag, and a lag at v_max is never recovered); ruckig enforces the full limits.
    """

    def __init__(self, mechanism, limits: ActuatorLimits, *, constraints=None, rate: float = 1000.0,
                 grid: int = 400, intervals: int | None = None, dense: int = 10, margin: float = 0.01):
        if not isinstance(limits, ActuatorLimits):
            raise TypeError(f"limits must be an ActuatorLimits, got {type(limits).__name__}")
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise PlanningError(f"control rate must be finite and > 0 Hz, got {rate!r}", constraint="rate")
        if int(grid) < 10:
            raise ValueError(f"grid must be >= 10 segments, got {grid!r}")
        self.mechanism = mechanism
        self.limits = limits
        self.workspace = WorkspaceModel(mechanism, constraints)
        self.rate = float(rate)
        self.dt = 1.0 / self.rate
        self.grid = int(grid)
        self.intervals = None if intervals is None else int(intervals)
        if not (0.0 <= margin < 0.5):
            raise PlanningError(f"planning margin must be in [0, 0.5), got {margin!r}", constraint="margin")
        self.margin = float(margin)
        f = 1.0 - self.margin
        self._plan_limits = ActuatorLimits(*(tuple(x * f for x in limits.field(k)) for k in ("v_max", "a_max", "j_max")))
        self.dense = max(int(dense), 1)

    # ------------------------------------------------------------------ checks
    def check_attitude(self, alpha: float, beta: float, label: str, index: int | None = None) -> np.ndarray:
        """Chart point of (alpha, beta) [rad]; PlanningError naming ``label`` and the constraint if infeasible."""
        if not (np.isfinite(alpha) and np.isfinite(beta)):
            raise PlanningError(f"{label} ({alpha!r}, {beta!r}) is not finite", waypoint=index, constraint="finite")
        if not abs(beta) < np.pi / 2:
            raise PlanningError(f"{label} {fmt_attitude(alpha, beta)} is outside the hemisphere |beta| < 90 deg",
                                waypoint=index, constraint="hemisphere", attitude=(alpha, beta))
        u = attitude.euler_to_chart(alpha, beta)
        bad = self.workspace.first_violation(u[None, :])
        if bad is not None:
            _, name, val = bad
            raise PlanningError(f"{label} {fmt_attitude(alpha, beta)} is not reachable: constraint {name} is "
                                f"violated (margin {val:.6g} < 0)", waypoint=index, constraint=name,
                                attitude=(alpha, beta))
        return u

    def check_path(self, path: ChartPath) -> None:
        """Raise PlanningError at the first waypoint, then path point, that violates a constraint."""
        wps = getattr(path, "waypoints", None)
        if wps is not None:
            for i, (a, b) in enumerate(np.asarray(wps)):
                self.check_attitude(float(a), float(b), f"waypoint {i} of path {path.name!r}", i)
        s = np.linspace(0.0, path.length, self.grid * self.dense + 1)
        u = path.chart(s)[0]
        bad = self.workspace.first_violation(u)
        if bad is not None:
            i, name, val = bad
            a, b = attitude.chart_to_euler(u[i])
            raise PlanningError(f"{path.describe(float(s[i]))} passes through an infeasible region: constraint "
                                f"{name} is violated (margin {val:.6g} < 0)", constraint=name, s=float(s[i]),
                                attitude=(float(a), float(b)))

    # ------------------------------------------------------------------ path following
    def parameterise(self, path: ChartPath, *, jerk: bool = True, start_speed: float = 0.0):
        """(bound path, stage-1 TOPP result, final TOPP result) for ``path``; see :mod:`.topp`.

        ``start_speed`` is s_dot at the start [rad/s] (0: from rest); the path ends at rest.
        """
        self.check_path(path)
        bound = path.bind(self.mechanism)
        samples = bound.sample(np.linspace(0.0, path.length, self.grid + 1))
        b0 = float(start_speed) ** 2
        r1 = solve_topp(samples, self.limits, b_start=b0, describe=path.describe)
        if not jerk:
            return bound, r1, r1
        intervals = self.intervals
        if intervals is None:
            phase = min(a / j for a, j in zip(self.limits.a_max, self.limits.j_max))
            intervals = int(np.clip(math.ceil(r1.duration / (0.2 * phase)), 100, 600))
        rj = solve_jerk_limited(bound, self._plan_limits, r1, intervals=intervals, sd_start=float(start_speed),
                                describe=path.describe)
        return bound, r1, rj

    def _planned_verification(self, bound, profile) -> Verification:
        """Limits of the plan itself, re-sampled in time ``dense`` times per control tick."""
        t = np.linspace(0.0, profile.duration, int(math.ceil(profile.duration / self.dt)) * self.dense + 1)
        s, sd, sdd, sddd = sample_profile(profile, t)
        P = bound.sample(s)
        vel = P.dd * sd[:, None]
        acc = P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]
        jerk = None
        if profile.jerk_limited:
            jerk = (P.dd * sddd[:, None] + 3 * P.ddd * (sd * sdd)[:, None] + P.dddd * (sd**3)[:, None])
        return verify_samples(t, vel, acc, jerk, P.d, P.u, self.limits, self.mechanism.geometry, self.workspace)

    def _planned_ticks(self, bound, topp: ToppResult):
        n = int(math.ceil(topp.duration / self.dt - 1e-9)) + 1
        t = np.arange(n) * self.dt
        s, sd, sdd, sddd = sample_profile(topp, t)
        P = bound.sample(s)
        vel = P.dd * sd[:, None]
        acc = P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]
        return t, P.d, vel, acc, P.u

    def _follow_raw(self, path: ChartPath, jerk: bool, start_speed: float):
        bound, r1, rf = self.parameterise(path, jerk=jerk, start_speed=start_speed)
        t, pos, vel, acc, u_plan = self._planned_ticks(bound, rf)
        initial = (pos[0], vel[0], np.zeros(2)) if start_speed == 0.0 else None
        enforced = enforce_limits(pos, vel, acc, self.limits, self.dt, dense=self.dense, initial=initial)
        return enforced, u_plan, rf, self._planned_verification(bound, rf)

    def follow(self, path: ChartPath, *, jerk: bool = True, start_speed: float = 0.0) -> Trajectory:
        """Traverse ``path`` in minimum time under the limits (jerk-limited unless ``jerk=False``),
        from ``start_speed`` [rad/s of s] to rest, then enforce the limits with ruckig at the
        control rate. See :mod:`thrustvec_opt.planning.topp` for the formulation."""
        enforced, u_plan, rf, pver = self._follow_raw(path, jerk, start_speed)
        route = "path (TOPP jerk-limited)" if jerk else "path (TOPP v/a)"
        return self._build(enforced, u_plan, path, planned_duration=rf.duration, planned_verification=pver,
                           route=route, notes=(), solve_time=rf.solve_time, track=True)

    # ------------------------------------------------------------------ point to point
    def point_to_point(self, start, goal, *, start_velocity=(0.0, 0.0), start_acceleration=(0.0, 0.0)) -> Trajectory:
        """Minimum-time jerk-limited manoeuvre from attitude ``start`` to ``goal`` ((alpha, beta) [rad]).

        The start may be moving: ``start_velocity`` [m/s] and ``start_acceleration`` [m/s^2]
        of the strokes (d2, d3). The manoeuvre ends at rest. The direct motion is ruckig's
        time-synchronised profile (exact time optimum in stroke space); when it would leave the
        workspace, the planner brakes to rest (if moving) and follows a path through the chart
        (a great circle, else via the home pose), and says so in ``route`` and ``notes``.
        """
        for k, (label, pair) in enumerate((("start attitude", start), ("goal attitude", goal),
                                           ("start_velocity", start_velocity),
                                           ("start_acceleration", start_acceleration))):
            if np.shape(pair) != (2,):
                raise PlanningError(f"{label} must be a pair, got {pair!r}", waypoint=min(k, 1), constraint="shape")
        u0 = self.check_attitude(float(start[0]), float(start[1]), "start attitude (waypoint 0)", 0)
        u1 = self.check_attitude(float(goal[0]), float(goal[1]), "goal attitude (waypoint 1)", 1)
        v0 = np.asarray(start_velocity, float).reshape(2)
        a0 = np.asarray(start_acceleration, float).reshape(2)
        for name, q, lim in (("velocity", v0, self.limits.v_max), ("acceleration", a0, self.limits.a_max)):
            for k, ax in enumerate(("d2", "d3")):
                key, unit = ("v_max", "m/s") if name == "velocity" else ("a_max", "m/s^2")
                if not np.isfinite(q[k]):
                    raise PlanningError(f"start {name} of {ax} must be finite, got {float(q[k])!r} {unit}",
                                        waypoint=0, constraint=f"{key}[{ax}]")
                if abs(q[k]) > lim[k]:
                    raise PlanningError(f"start {name} of {ax} = {float(q[k]):.6g} {unit} exceeds "
                                        f"{key}[{ax}] = {lim[k]:.6g} {unit}", waypoint=0, constraint=f"{key}[{ax}]")
        d0 = self.mechanism.inverse_chart(u0)
        d1 = self.mechanism.inverse_chart(u1)
        direct = ruckig_to_rest(d0, v0, a0, self.limits, self.dt, target=d1, dense=self.dense)
        problem = self._leaves_workspace(direct, u0, u1)
        if problem is None:
            guess = _guess_along(direct.position, u0, u1)
            return self._build(direct, guess, None, planned_duration=direct.time[-1], planned_verification=None,
                               route="ruckig direct", notes=(), solve_time=0.0, track=False,
                               guide_axes=_line_axes(u0, u1, self.mechanism, direct))
        note = f"the direct stroke-space motion leaves the workspace: {problem}"
        pre = None
        rest_u = u0
        if np.any(v0 != 0.0) or np.any(a0 != 0.0):
            pre = ruckig_to_rest(d0, v0, a0, self.limits, self.dt, dense=self.dense)
            try:
                rest_u = forward_attitudes(self.mechanism, pre.position[-1:], u0[None, :])[0]
            except PlanningError as exc:
                raise PlanningError(f"{note}; braking to rest also leaves it: {exc}", constraint=exc.constraint) from None
            if self._leaves_workspace(pre, u0, rest_u) is not None:
                raise PlanningError(f"{note}; braking to rest also leaves it", constraint="workspace")
        ra, rb = (float(x) for x in attitude.chart_to_euler(rest_u))
        ga, gb = float(goal[0]), float(goal[1])
        candidates = [("great circle", lambda: GreatCirclePath((ra, rb), (ga, gb), name="detour great circle"))]
        if rb > 1e-6 and gb > 1e-6:
            candidates.append(("via home", lambda: WaypointPath([(ra, rb), (0.0, 0.0), (ga, gb)], name="detour via home")))
        failures = []
        for label, make in candidates:
            try:
                path = make()
                enforced, u_plan, rf, pver = self._follow_raw(path, True, 0.0)
            except PlanningError as exc:
                failures.append(f"{label}: {exc}")
                continue
            notes = [note, f"planned around it along a {label} path in the chart"]
            planned = rf.duration
            if pre is not None:
                notes.insert(1, f"braked to rest first ({pre.time[-1]:.4g} s)")
                u_plan = np.vstack([_guess_along(pre.position, u0, rest_u), u_plan[1:]])
                enforced = concatenate(pre, enforced)
                planned += pre.time[-1]
            return self._build(enforced, u_plan, path, planned_duration=planned, planned_verification=pver,
                               route=f"detour ({label})", notes=tuple(notes), solve_time=rf.solve_time,
                               track=pre is None)
        raise PlanningError(f"{note}; no detour found ({'; '.join(failures)})", constraint="workspace")

    def _leaves_workspace(self, samples: EnforcedSamples, u0, u1):
        """None if the sampled stroke motion stays feasible, else a description of the first failure."""
        guess = _guess_along(samples.dense_position, u0, u1)
        try:
            u = self.mechanism.forward(samples.dense_position, guess=guess).chart
        except Exception as exc:  # WorkspaceError / ConvergenceError: not reachable there
            return f"forward kinematics fails ({exc})"
        bad = self.workspace.first_violation(u)
        if bad is None:
            return None
        i, name, val = bad
        a, b = attitude.chart_to_euler(u[i])
        return (f"constraint {name} violated (margin {val:.3g}) at t={samples.dense_time[i]:.4g} s, "
                f"{fmt_attitude(float(a), float(b))}")

    # ------------------------------------------------------------------ result
    def _build(self, enforced: EnforcedSamples, u_plan, path, *, planned_duration, planned_verification,
               route, notes, solve_time, track, guide_axes=None) -> Trajectory:
        n = enforced.time.size
        # after the plan ends ruckig may still be settling: keep warm-starting from the plan's end
        guess = np.vstack([u_plan, np.repeat(u_plan[-1:], max(n - u_plan.shape[0], 0), axis=0)])[:n]
        u = forward_attitudes(self.mechanism, enforced.position, guess, enforced.time)
        # dense samples: warm start from the tick before each sub-step
        tick = np.clip(np.floor(enforced.dense_time / self.dt + 1e-9).astype(int), 0, n - 1)
        u_dense = forward_attitudes(self.mechanism, enforced.dense_position, u[tick], enforced.dense_time)
        dt_dense = np.diff(enforced.dense_time)
        dt_dense = np.where(dt_dense > 0, dt_dense, np.inf)
        jerk_fd = np.diff(enforced.dense_acceleration, axis=0) / dt_dense[:, None]
        jerk_all = np.vstack([jerk_fd, enforced.jerk])
        verification = verify_samples(enforced.dense_time, enforced.dense_velocity, enforced.dense_acceleration,
                                      None, enforced.dense_position, u_dense, self.limits,
                                      self.mechanism.geometry, self.workspace)
        jr = np.max(np.abs(jerk_all), axis=0) / np.asarray(self.limits.j_max)
        ratios = dict(verification.ratios)
        ratios["j_max[d2]"], ratios["j_max[d3]"] = float(jr[0]), float(jr[1])
        verification = Verification(ratios, verification.min_margin, verification.min_margin_constraint,
                                    verification.min_margin_time, verification.samples)
        axis, al, be = axes_and_euler(u)
        if path is not None:
            s_dense = np.linspace(0.0, path.length, max(self.grid * self.dense, 2000) + 1)
            guide = attitude.chart_to_axis(path.chart(s_dense)[0])
        else:
            guide = guide_axes
        path_dev = float(np.degrees(_nearest_angle(axis, guide).max())) if guide is not None else 0.0
        if track:
            track = attitude.angle_between(axis, attitude.chart_to_axis(guess))
            track_dev = float(np.degrees(track.max()))
        else:
            track_dev = 0.0
        if verification.min_margin < 0.0:
            raise PlanningError(f"the emitted trajectory violates constraint {verification.min_margin_constraint} "
                                f"at t={verification.min_margin_time:.6g} s (margin {verification.min_margin:.3g})",
                                constraint=verification.min_margin_constraint)
        return Trajectory(time=enforced.time, strokes=enforced.position, velocity=enforced.velocity,
                          acceleration=enforced.acceleration, jerk=enforced.jerk, alpha=al, beta=be, axis=axis,
                          chart=u, limits=self.limits, rate=self.rate, planned_duration=float(planned_duration),
                          verification=verification, planned_verification=planned_verification,
                          path_deviation_deg=path_dev, tracking_deviation_deg=track_dev, route=route,
                          notes=tuple(notes), solve_time=float(solve_time), geometry=self.mechanism.geometry)


def _guess_along(positions, u0, u1):
    """Warm starts for forward kinematics along a stroke motion: the chart point interpolated
    linearly in the stroke-progress fraction (good enough for Newton, which then converges)."""
    d = np.asarray(positions)
    span = d[-1] - d[0]
    denom = float(np.dot(span, span))
    frac = np.clip((d - d[0]) @ span / denom, 0.0, 1.0) if denom > 0 else np.zeros(d.shape[0])
    return u0[None, :] + frac[:, None] * (u1 - u0)[None, :]


def _line_axes(u0, u1, mechanism, samples):
    """Reference 'geometric path' of a direct motion: the thrust directions of its own dense samples."""
    guess = _guess_along(samples.dense_position, u0, u1)
    u = mechanism.forward(samples.dense_position, guess=guess).chart
    return attitude.chart_to_axis(u)


def plan_path(mechanism, path: ChartPath, limits: ActuatorLimits, **options) -> Trajectory:
    """Shortcut: ``Planner(mechanism, limits, **options).follow(path)``; ``jerk`` and
    ``start_speed`` are passed to :meth:`Planner.follow`."""
    follow_kw = {k: options.pop(k) for k in ("jerk", "start_speed") if k in options}
    return Planner(mechanism, limits, **options).follow(path, **follow_kw)


def plan_point_to_point(mechanism, start, goal, limits: ActuatorLimits, **options) -> Trajectory:
    """Shortcut: ``Planner(mechanism, limits, **options).point_to_point(start, goal)``;
    ``start_velocity`` and ``start_acceleration`` are passed through."""
    kw = {k: options.pop(k) for k in ("start_velocity", "start_acceleration") if k in options}
    return Planner(mechanism, limits, **options).point_to_point(start, goal, **kw)

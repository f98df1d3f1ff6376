"""The planner: path following, point to point and re-targeting, ruckig-enforced and verified.

Data in, result out: a :class:`Planner` holds a mechanism, validated :class:`ActuatorLimits`
and the workspace. :meth:`Planner.follow`, :meth:`Planner.point_to_point` and
:meth:`Planner.retarget` return a :class:`~thrustvec_opt.planning.trajectory.Trajectory` that is
verified (on its path to ``PATH_TOLERANCE_DEG``, within every limit on a dense re-sampling) or
raise :class:`~thrustvec_opt.planning.limits.PlanningError` naming the waypoint / path point and
the constraint. Nothing in between: a trajectory that cannot be verified is re-planned, then
refused; a solver that finds no plan is followed by the fallback chain (6 below).

Pipeline of :meth:`Planner.follow` (``docs/planning.md``):

1. the path and its waypoints are checked against the workspace on a dense grid, the start
   state against the limits (:mod:`.start`);
2. v/a stage: reachability TOPP on ``grid`` segments (:mod:`.reachability`), O(N);
3. jerk stage: the structured time-domain NLP (:mod:`.jerk`), warm-started from 2
   (:mod:`.warm_start`), with the limits less ruckig's margins (:mod:`.margins`);
4. dense check of the plan at ``dense`` samples per control tick with the exact path
   derivatives; where a limit is exceeded between two nodes, it is lowered at those nodes by
   twice the measured excess and 3 re-solves (warm), until the plan holds every limit to
   1 + 1e-9 (:func:`.plan.jerk_plan`);
5. ruckig certifies every tick transition of the plan at the control rate
   (:func:`.enforce.certify_ticks`); the plan's own tick states are emitted, and must lie within
   ``PATH_TOLERANCE_DEG`` of the path (forward kinematics) and pass the acceptance test
   (:mod:`.acceptance`); else re-plan with finer intervals;
6. the fallback chain, when 3-5 end without a plan (which proves nothing: from rest every
   kinematic request is feasible at a low enough speed): the slow plan, feasible by
   construction (:mod:`.fallback`), the jerk stage started from it, and the slow plan itself;
   a refusal after that names a cause the planner has checked (a force the path needs even at
   vanishing speed, refused up front; a moving start; the tick budget).

Point to point is ruckig's direct motion, or a detour where it leaves the workspace
(:mod:`.point_to_point`); a re-target splices a new plan onto a running trajectory.
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import fmt_attitude
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..util.interrupt import interruptible
from ..util.resources import SHOW_AFTER, progress_bar
from .acceptance import CERTIFY_TOLERANCE, AcceptanceTest, dense_ratios, plan_ratios
from .enforce import MAX_SAMPLES, RETRY_TIGHTENING, EnforcedSamples, certify_ticks, ruckig_motion
from .fallback import SLOW, refuse_static_force, slow_plan, slowed
from .forces import ForceModel
from .jerk import INFEASIBLE, intervals_for
from .limits import ActuatorLimits, PlanningError
from .margins import planning_limits
from .path import ChartPath
from .plan import Plan, check_ticks, force_limited_va, jerk_plan, va_plan
from .point_to_point import detour_candidates, leaves_workspace
from .start import StartState, as_start_state, check_start, fit_start
from .topp import solve_topp
from .trajectory import Trajectory
from .workspace import WorkspaceModel

#: Default ``Planner(solve_budget=...)`` [s]: the wall time of one attempt's IPOPT solves. Hard
#: slow paths were measured to spend 13-75 s in IPOPT before this budget existed
#: (``docs/planning.md``, "The fallback chain").
SOLVE_BUDGET = 5.0

#: Strokes [m] closer than this (a picometre) are one attitude: a move between them at rest is
#: zero-length and refused (``constraint="zero-length"``).
ZERO_MOVE = 1e-12

__all__ = ["Planner", "plan_path", "plan_point_to_point", "ZERO_MOVE", "SOLVE_BUDGET"]


class _Progress:
    """The progress of one :meth:`Planner.follow`: one bar (``progress_bar``: it appears once the
    plan has taken ``SHOW_AFTER`` s; away from a terminal a line every 10 s) that names the long
    part in progress (the jerk stage's solves, the dense check of the plan, the ruckig pass, the
    acceptance test) and counts it in its own units."""

    def __init__(self, name: str, progress: bool | None):
        self.name, self.progress = name, progress
        self.started = time.monotonic()
        self.bar = progress_bar(total=1, desc=f"planning {name}", unit="stage", expected_seconds=3.0,
                                progress=progress)

    def stage(self, what: str, total: int, unit: str) -> None:
        bar = self.bar
        bar.set_description_str(f"planning {self.name}: {what}", refresh=False)
        bar.unit = unit
        if self.progress or time.monotonic() - self.started >= SHOW_AFTER:
            bar.reset(total=total)   # drawn at once: the new part, its count and rate from zero
        else:
            # not shown yet: nothing to redraw (a reset would draw the bar of a quick plan)
            bar.total, bar.n, bar.last_print_n = total, 0, 0

    def update(self, count: int) -> None:
        self.bar.update(count)

    def close(self) -> None:
        self.bar.close()


def _is_mechanism(obj) -> bool:
    return isinstance(obj, Mechanism)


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
        Control rate of the emitted samples [Hz] (default 1 kHz; 1 Hz to 20 kHz).
    grid : int
        Number of path segments of the v/a stage (default 400, 10-100000).
    intervals : int, optional
        Time intervals of the jerk stage; default :func:`.jerk.intervals_for` the v/a duration.
    dense : int
        Samples per control tick of the dense verification of the plan (default 10).
    scheme : str
        Discretisation of the v/a stage, ``"collocation"`` (default) or ``"interpolation"``.
    max_samples : int
        Largest number of control ticks of a trajectory; longer ones are refused up front.
    progress : bool, optional
        Progress of :meth:`follow`: a bar naming the part in progress (the jerk stage's solves,
        the dense check, the ruckig pass over the ticks, the acceptance test) with its count
        (None: once the plan has taken ~2 s; True from the start; False never;
        :func:`~thrustvec_opt.util.resources.progress_bar`).
    payload, load : thrustvec_opt.dynamics.Payload, PropellerLoad, optional
        The dynamics model of the force limit ``limits.f_max`` (defaults ``Payload()`` and
        ``PropellerLoad()`` when f_max is set; without f_max they are not used). Path plans
        (:meth:`follow`) are planned under the force limit; every emitted trajectory is verified
        against it (point-to-point motions are verified only, and refused when they exceed it).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] for the force model (default none).
    solve_budget : float or None
        Wall time [s] the jerk stage's IPOPT solves of one attempt may take (default
        :data:`SOLVE_BUDGET`; the first attempt and the fallback's solve have one each): a solve
        that spends it goes to the fallback chain (``docs/planning.md``), whose plan is
        verified like any other. The outcome then depends on the machine's speed; ``None``
        (no budget) makes it reproducible everywhere, at the price of solves measured to take
        up to ~75 s on hard slow paths.

    Raises
    ------
    PlanningError
        A non-mechanism, limits that are not an :class:`ActuatorLimits`, values out of range
        (naming the option and its range), or ``payload`` / ``load`` of the wrong type.
    """

    def __init__(self, mechanism, limits: ActuatorLimits, *, constraints=None, rate: float = 1000.0,
                 grid: int = 400, intervals: int | None = None, dense: int = 10, scheme: str = "collocation",
                 max_samples: int = MAX_SAMPLES, progress: bool | None = None, payload=None, load=None,
                 gravity=None, solve_budget: float | None = SOLVE_BUDGET):
        if not _is_mechanism(mechanism):
            raise PlanningError(f"mechanism must be a thrustvec_opt.Mechanism, got {type(mechanism).__name__}",
                                constraint="mechanism")
        if not isinstance(limits, ActuatorLimits):
            raise PlanningError(f"limits must be an ActuatorLimits, got {type(limits).__name__}", constraint="limits")
        if isinstance(rate, bool) or not (isinstance(rate, (int,
                                                            float)) and math.isfinite(rate) and 1.0 <= rate <= 20000.0):
            raise PlanningError(f"control rate must be in [1, 20000] Hz, got {rate!r}", constraint="rate")
        for name, val, lo, hi in (("grid", grid, 10, 100_000), ("dense", dense, 1, 100),
                                  ("max_samples", max_samples, 10, 10**8)):
            if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or not lo <= val <= hi:
                raise PlanningError(f"{name} must be an integer in [{lo}, {hi}], got {val!r}", constraint=name)
        if intervals is not None and (isinstance(intervals, bool) or not isinstance(intervals, (int, np.integer))
                                      or not 10 <= intervals <= 4000):
            raise PlanningError(f"intervals must be an integer in [10, 4000], got {intervals!r}",
                                constraint="intervals")
        if solve_budget is not None and (isinstance(solve_budget, bool) or not isinstance(solve_budget, (int, float))
                                         or not 0.0 < solve_budget <= 3600.0):
            raise PlanningError(f"solve_budget must be None or a time in (0, 3600] s, got {solve_budget!r}",
                                constraint="solve_budget")
        if scheme not in ("collocation", "interpolation"):
            raise PlanningError(f"scheme must be 'collocation' or 'interpolation', got {scheme!r}", constraint="scheme")
        self.mechanism = mechanism
        self.limits = limits
        self.constraints = constraints
        self.workspace = WorkspaceModel(mechanism, constraints)
        self.rate = float(rate)
        self.dt = 1.0 / self.rate
        self.grid = int(grid)
        self.intervals = None if intervals is None else int(intervals)
        self.dense = int(dense)
        self.scheme = scheme
        self.max_samples = int(max_samples)
        self.progress = progress
        self.solve_budget = None if solve_budget is None else float(solve_budget)
        self.force_model = self.payload = self.load = self.gravity = None
        if limits.f_max is not None:
            fm = self.force_model = ForceModel(mechanism, payload, load, gravity)
            self.payload, self.load, self.gravity = fm.payload, fm.load, fm.gravity
        self.plan_limits = planning_limits(limits, self.dt)
        self.acceptance = AcceptanceTest(mechanism, limits, self.rate, self.dense, self.workspace, self.force_model)

    def __repr__(self) -> str:
        return f"Planner({self.mechanism!r}, {self.limits!r}, rate={self.rate:g})"

    # ------------------------------------------------------------------ checks
    def check_attitude(self, alpha: float, beta: float, label: str, index: int | None = None) -> np.ndarray:
        """Chart point of (alpha, beta) [rad]; PlanningError naming ``label`` and the constraint if infeasible.

        Parameters
        ----------
        alpha, beta : float
            Attitude [rad] (Euler angles of the thrust direction; |beta| < pi/2).
        label : str
            What the attitude is, for the error message (e.g. ``"waypoint 2 of path 'x'"``).
        index : int, optional
            Waypoint index recorded in the error (``PlanningError.waypoint``).

        Returns
        -------
        ndarray (2,)
            The chart point u of the attitude (:func:`thrustvec_opt.model.attitude.euler_to_chart`).

        Raises
        ------
        PlanningError
            A non-numeric or non-finite angle, |beta| >= 90 deg, or a workspace constraint
            violated there (names the constraint and its margin).
        """
        for name, v in (("alpha", alpha), ("beta", beta)):
            if isinstance(v, (bool, str)) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise PlanningError(f"{label}: {name} must be a number [rad], got {v!r}", waypoint=index,
                                    constraint="finite")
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
        """Waypoints and a dense grid of ``path`` against the workspace; PlanningError at the first failure.

        Parameters
        ----------
        path : ChartPath
            The path; its waypoints (if it has them) and ``grid * dense + 1`` points equally
            spaced in s [rad] are checked.

        Raises
        ------
        PlanningError
            ``path`` is not a :class:`ChartPath`, a waypoint is infeasible (as
            :meth:`check_attitude`), or the path crosses an infeasible region (names the path
            point, the constraint and its margin).
        """
        if not isinstance(path, ChartPath):
            raise PlanningError(f"path must be a ChartPath (WaypointPath, GreatCirclePath, ConingPath, ...), "
                                f"got {type(path).__name__}", constraint="path")
        wps = getattr(path, "waypoints", None)
        if wps is not None:
            # one batch for every waypoint; one by one (check_attitude's checks and messages)
            # only when the batch finds one that is not a finite, reachable attitude
            try:
                w = np.asarray(wps, dtype=float)
                fine = (w.ndim == 2 and w.shape[1] == 2 and bool(np.all(np.isfinite(w)))
                        and bool(np.all(np.abs(w[:, 1]) < np.pi / 2)) and self.workspace.attitudes_feasible(path, w))
            except (TypeError, ValueError):
                fine = False
            if not fine:
                for i, (a, b) in enumerate(np.asarray(wps)):
                    self.check_attitude(float(a), float(b), f"waypoint {i} of path {path.name!r}", i)
        n = self.grid * self.dense + 1
        # the strided scan of the emitted ticks (every 10th point, then every point where a margin
        # comes near zero): a tenth of the workspace evaluations of checking every point, and of
        # the path's chart points; kept per path object (on a failure, every point: the error
        # names the first crossing)
        bad = None
        if self.workspace.scan_path(path, n)[0] < 0.0:
            s = np.linspace(0.0, path.length, n)
            u = path.jets(s)[0]
            bad = self.workspace.first_violation(u)
        if bad is not None:
            i, name, val = bad
            a, b = attitude.chart_to_euler(u[i])
            raise PlanningError(f"{path.describe(float(s[i]))} passes through an infeasible region: constraint "
                                f"{name} is violated (margin {val:.6g} < 0)", constraint=name, s=float(s[i]),
                                attitude=(float(a), float(b)))

    # ------------------------------------------------------------------ planning
    @interruptible
    def parameterise(self, path: ChartPath, *, jerk: bool = True, start_state=None, start_speed=None) -> Plan:
        """The verified time parameterisation of ``path`` before the ruckig pass.

        ``jerk=False`` stops after the v/a stage: the v/a optimum (a lower bound of any
        jerk-limited duration), its limits held between the nodes on a dense s-grid. The plan
        ends at rest; ``start_state`` (a :class:`StartState` or (s_dot, s_ddot)) starts it moving.

        Parameters
        ----------
        path : ChartPath
            The path to parameterise (s [rad] along it).
        jerk : bool
            Run the jerk stage (default True); False: the v/a stage only (not with ``f_max``).
        start_state : StartState or (float, float), optional
            (s_dot [rad/s], s_ddot [rad/s^2]) at the start (default: at rest).
        start_speed : float, optional
            s_dot at the start [rad/s] with s_ddot = 0; not together with ``start_state``.

        Returns
        -------
        Plan
            The plan, holding every limit on the dense re-sampling (see :class:`Plan`).

        Raises
        ------
        PlanningError
            Infeasible path or limits (names the point and the constraint), a path along which
            the strokes move no more than :data:`ZERO_MOVE` (``constraint="zero-length"``), a
            start state over v_max / a_max or given twice, ``jerk=False`` with ``f_max``, or a
            plan that would need more than ``max_samples`` control ticks (checked on the v/a
            optimum, then on the jerk-limited plan's first solve).
        ResourceLimitError
            When the plan's ticks would not fit in memory (:func:`~thrustvec_opt.planning.plan.check_ticks`;
            names the control rate that would).
        KeyboardInterrupt
            On SIGINT during the work (within about a second; never reported as infeasibility). SIGTERM goes to
            the handler in place: the CLI's ends the command with status 143, Python's default
            ends the process.
        """
        return self._parameterise(path, as_start_state(start_state, start_speed), jerk, None)

    def _parameterise(self, path: ChartPath, st: StartState, jerk: bool, progress: _Progress | None) -> Plan:
        self.check_path(path)
        bound = path.bind(self.mechanism)
        samples = bound.sample(np.linspace(0.0, path.length, self.grid + 1))
        self._check_extent(path, samples)
        va = solve_topp(samples, self.limits, b_start=st.speed**2, scheme=self.scheme, describe=path.describe)
        # the v/a optimum is a lower bound of the plan's duration: a refusal on it is true
        check_ticks(va.duration, self.rate, self.max_samples,
                    f"{path.describe(0.0)}: even the v/a optimum (a lower bound of the plan's duration)", memory=jerk)
        check_start(bound, st, self.limits)
        if self.limits.f_max is not None:
            if not jerk:
                raise PlanningError("parameterise(jerk=False) does not plan force limits (f_max): the "
                                    "between-node refinement of the v/a profile has no force rows", constraint="f_max")
            # a limit below the path's static need, refused before any solve for that true cause
            # (on the v/a grid, whose force coefficients the v/a stage uses too)
            coefficients = self.force_model.coefficients(samples)
            refuse_static_force(bound, self.force_model, self.plan_limits.f_max,
                                moving=bool(st.speed or st.acceleration), path_samples=samples,
                                coefficients=coefficients)
        if not jerk:
            safe, ratios, refinements = va_plan(bound, samples, va, st, self.limits, scheme=self.scheme)
            return Plan(bound, va, safe, ratios, refinements, 0, safe.solve_time)
        try:
            return self._solved_plan(bound, samples, va, st, progress,
                                     coefficients if self.limits.f_max is not None else None)
        except PlanningError as first:
            if first.constraint == "samples":
                raise   # a true bound on the plan's length, checked on a lower bound of its duration
            return self._fallback(bound, va, st, first, progress)

    def _solved_plan(self, bound, samples, va, st: StartState, progress, coefficients=None) -> Plan:
        """The plan by the solvers: the force-limited v/a optimum (with ``f_max``), then the jerk
        stage, on a second and a third time grid from a moving start."""
        path = bound.path
        if self.limits.f_max is not None:
            va = force_limited_va(samples, va, st, self.limits, self.force_model, describe=path.describe,
                                  coefficients=coefficients)
        # the jerk-limited plan's own ticks are checked after its first solve (jerk_plan): the v/a
        # optimum plus two acceleration ramps, checked here before, is no lower bound (a motion too
        # short to reach a_max ramps for less), and refused a 30 deg cone at j_max = 1 mm/s^3 and
        # 20 kHz "taking about 408 s" that takes 38 s
        deadline = self._deadline()
        try:
            return self._jerk_plan(bound, va, st, progress=progress, deadline=deadline)
        except PlanningError as first:
            if not (st.speed or st.acceleration) or self.intervals or not str(first).startswith(INFEASIBLE):
                raise
            # from a moving start that saturates a limit (a re-target in a cruise), both jerk-stage
            # solvers were measured to end at a locally infeasible point for some time grids and
            # not for others (IPOPT on one such state: 60 and 120 intervals infeasible, 80 and 100
            # fine); a second and a third grid before the error
            n0 = intervals_for(va.duration, self.limits)
            for n in [m for m in (n0 + 20, n0 + 40, n0 - 20, n0 - 40) if 60 <= m <= 400][:2]:
                try:
                    plan = self._jerk_plan(bound, va, st, intervals=n, progress=progress, deadline=deadline)
                except PlanningError:
                    continue
                return dataclasses.replace(plan, notes=(*plan.notes, f"re-planned on {n} intervals: on {n0}, {first}"))
            raise

    def _fallback(self, bound, va, st: StartState, first: PlanningError, progress, improve: bool = True) -> Plan:
        """The fallback chain after the solvers found no plan (``first``, no proof of
        infeasibility): the slow plan (feasible by construction, :mod:`.fallback`), one more
        jerk-stage solve started from it (with ``improve``), and the slow plan itself when that
        fails too (or at once without ``improve``: after ruckig did not reproduce jerk-stage
        plans, another one would meet the same)."""
        path = bound.path
        if progress is not None:
            progress.stage("slow plan (fallback)", 1, "plans")
        def slow(verify, start=None):
            try:
                return slow_plan(bound, st, self.limits, self.plan_limits, rate=self.rate, dense=self.dense,
                                 forces=self.force_model, verify=verify, start=start)
            except PlanningError as exc:
                if str(exc.constraint).startswith("f_max"):
                    raise   # a true cause, checked: the static need exceeds f_max
                raise PlanningError(f"{first}; the slow fallback plan fails too: {exc}", constraint=first.constraint,
                                    s=first.s) from exc

        # its quick look first: a start for the jerk stage; the full dense re-sampling only for a
        # slow plan that is to be returned
        prof, _, t_slow = slow(False)
        check_ticks(prof.duration, self.rate, self.max_samples, f"{path.describe(0.0)}: the slow fallback plan")
        note = (f"the solvers found no plan ({first}); a slow plan feasible by construction ({prof.duration:.6g} s, "
                f"{prof.duration / va.duration:.3g} x the v/a lower bound {va.duration:.6g} s) was built")
        if progress is not None:
            progress.update(1)
        why = "the jerk stage was not started from it (ruckig did not reproduce the jerk stage's plans)"
        if improve:
            try:
                plan = self._jerk_plan(bound, va, st, progress=progress, warm=prof)
            except PlanningError as second:
                why = f"the jerk stage started from it found no plan either ({second})"
            else:
                if plan.duration <= prof.duration:
                    return dataclasses.replace(plan, notes=(*plan.notes, note, "the jerk stage started from it "
                                                            f"planned {plan.duration:.6g} s"))
                why = f"the jerk stage started from it ended slower ({plan.duration:.6g} s)"
        # the quick look's profile, now decided on the full dense re-sampling
        prof, ratios, t_verify = slow(True, start=prof)
        check_ticks(prof.duration, self.rate, self.max_samples, f"{path.describe(0.0)}: the slow fallback plan")
        return Plan(bound, va, prof, ratios, 0, 0, va.solve_time + t_slow + t_verify, notes=(
            note, f"{why}: the slow plan is returned, feasible and verified but not time-optimal"))

    def _jerk_plan(self, bound, va, st: StartState, intervals: int | None = None, progress=None,
                   warm=None, deadline: float | None = None) -> Plan:
        return jerk_plan(bound, va, st, self.limits, self.plan_limits, rate=self.rate, dense=self.dense,
                         intervals=intervals or self.intervals, forces=self.force_model,
                         max_samples=self.max_samples, progress=progress, warm=warm,
                         deadline=self._deadline() if deadline is None else deadline)

    def _deadline(self) -> float:
        """``time.monotonic()`` [s] at which the solves of an attempt begun now stop (``solve_budget``)."""
        return math.inf if self.solve_budget is None else time.monotonic() + self.solve_budget

    @staticmethod
    def _check_extent(path: ChartPath, samples) -> None:
        """Refuse a path whose strokes stay within :data:`ZERO_MOVE` of its start: a zero-length move
        (the rule of point to point), which at the planner's resolution is no motion at all."""
        extent = float(np.max(np.abs(samples.d - samples.d[:1])))
        if extent <= ZERO_MOVE:
            a, b = (float(x) for x in attitude.chart_to_euler(samples.u[0]))
            raise PlanningError(
                f"{path.describe(0.0)}: along the whole path the strokes move at most {extent:.3g} m from their "
                f"start, within {ZERO_MOVE:g} m (a picometre, where two stroke pairs are one attitude): a "
                "zero-length path has nothing to plan; a motion needs a path on which the strokes move more than "
                f"{ZERO_MOVE:g} m", constraint="zero-length", s=0.0, attitude=(a, b))

    # ------------------------------------------------------------------ path following
    @interruptible
    def follow(self, path: ChartPath, *, start_state=None, start_speed=None, jerk: bool = True) -> Trajectory:
        """Traverse ``path`` in minimum time under the v/a/j limits, from ``start_state``
        (:class:`StartState` or (s_dot [rad/s], s_ddot [rad/s^2]); default: at rest) to rest.

        The returned trajectory reproduces its plan: every emitted attitude lies within
        ``PATH_TOLERANCE_DEG`` of the path and of the plan at the same time, its duration is
        within one control tick of the plan, and the plan holds every limit to 1 + 1e-9 on a
        re-sampling ``dense`` times per tick. ``notes`` record re-plans.

        Parameters
        ----------
        path : ChartPath
            The path to traverse (s [rad] along it).
        start_state : StartState or (float, float), optional
            (s_dot [rad/s], s_ddot [rad/s^2]) at the start (default: at rest).
        start_speed : float, optional
            s_dot at the start [rad/s] with s_ddot = 0; not together with ``start_state``.
        jerk : bool
            Must be True (default): a v/a-only profile is not emitted (see
            :meth:`parameterise` for the v/a optimum).

        Returns
        -------
        Trajectory
            The verified trajectory at the control rate (strokes [m], attitudes [rad]),
            ``route`` ``"path (jerk-limited)"``.

        Raises
        ------
        PlanningError
            Infeasible request (as :meth:`parameterise`), ``jerk=False``, an emitted trajectory
            off its path or over a limit, or a plan ruckig cannot reproduce even after re-planning.
        ResourceLimitError
            As :meth:`parameterise`.
        KeyboardInterrupt
            On SIGINT during the work (within about a second; never reported as infeasibility). SIGTERM goes to
            the handler in place: the CLI's ends the command with status 143, Python's default
            ends the process.
        """
        if not jerk:
            raise PlanningError("follow(jerk=False) is not emitted: a v/a-only profile has unbounded jerk and no "
                                "trajectory through ruckig's jerk limit can reproduce it; use "
                                "Planner.parameterise(path, jerk=False) for the v/a optimum (a lower bound), or a "
                                "large j_max", constraint="j_max")
        if not isinstance(path, ChartPath):
            self.check_path(path)  # raises, naming the type
        st = as_start_state(start_state, start_speed)
        # a long plan names what it is doing and counts it (solves, dense samples, ticks)
        progress = _Progress(path.name, self.progress)
        try:
            plan = self._parameterise(path, st, True, progress)
            return self._emit(path, plan, st, progress)
        finally:
            progress.close()

    def _emit(self, path, plan: Plan, st: StartState, progress: _Progress | None = None) -> Trajectory:
        """Certify ``plan`` tick by tick with ruckig and build the verified trajectory (re-plans
        with finer intervals where ruckig does not reproduce a tick)."""
        notes = []
        notes.extend(plan.notes)
        if plan.refinements:
            notes.append(f"limits lowered between plan nodes in {plan.refinements} re-solve(s) so that the plan "
                         "holds them on the dense re-sampling")
        for attempt in range(4):
            t, s, pos, vel, acc, u_plan = plan.ticks(self.dt)
            if progress is not None:
                progress.stage("ruckig pass", t.size - 1, "ticks")
            cert = certify_ticks(pos, vel, acc, self.limits, self.dt,
                                 progress=None if progress is None else progress.update)
            if cert.ok(CERTIFY_TOLERANCE, self.limits, self.dt):
                vel[-1] = 0.0
                acc[-1] = 0.0
                jerk = np.zeros_like(acc)
                jerk[1:] = np.diff(acc, axis=0) / self.dt
                emitted = EnforcedSamples(t, pos, vel, acc, jerk, t, pos, vel, acc)
                notes.append(f"ruckig certified every tick transition (largest deviation from the plan "
                             f"{cert.position:.2g} m)")
                if cert.retried:
                    notes.append(f"on {len(cert.retried)} tick(s) (the first {cert.retried[0]}, t="
                                 f"{t[cert.retried[0]]:.6g} s) {cert.retry_reason}; ruckig reproduced each with "
                                 "its limits tightened by at most "
                                 f"{RETRY_TIGHTENING[-1]:g} (a profile within those is within the actuators' limits)")
                if progress is not None:
                    progress.stage("acceptance test", 1, "checks")
                traj = self.acceptance.accept_plan(emitted, u_plan, s, path, planned_duration=plan.duration,
                                                   planned_ratios=plan.ratios, solve_time=plan.solve_time,
                                                   route="path (jerk-limited)", notes=notes)
                if progress is not None:
                    progress.update(1)
                return traj
            k = cert.refused_tick if cert.refused_tick is not None else cert.worst_tick
            failure = (f"ruckig refused tick {k} (t={t[k]:.6g} s): {cert.refused_reason}"
                       if cert.refused_tick is not None
                       else f"ruckig's tick {k} (t={t[k]:.6g} s) is {cert.position:.3g} m off the plan")
            where = path.describe(float(s[min(k, s.size - 1)]))
            if attempt == 3:
                break
            if plan.profile.status == SLOW:
                if st.speed or st.acceleration:
                    break
                # ruckig's tick rounding near an active limit: the same plan 0.1 % slower (exact
                # scaling from rest) moves every tick off that limit
                notes.append(f"the slow plan slowed by 0.1 %: {failure}")
                prof = slowed(plan.profile, 1.001)
                # kinematic ratios only fall under slowing, forces need not: the dense
                # re-sampling again, which alone accepts a plan
                ok, _, ratios = plan_ratios(dense_ratios(plan.bound, prof, self.plan_limits, self.dt, self.dense,
                                                         forces=self.force_model), self.plan_limits, self.limits)
                if not ok:
                    break
                plan = dataclasses.replace(plan, profile=prof, ratios=ratios)
            elif attempt < 2:
                n2 = min(plan.intervals * 2, 4000)
                notes.append(f"re-planned with {n2} intervals: {failure}")
                plan = self._jerk_plan(plan.bound, plan.va, st, intervals=n2, progress=progress)
            else:
                # the fallback chain: twice re-planned on finer grids, ruckig still does not
                # reproduce the plan; the slow plan (feasible by construction) is the last try
                first = PlanningError(f"ruckig does not reproduce the jerk-limited plan near {where}: {failure}",
                                      constraint="ruckig tracking", s=float(s[min(k, s.size - 1)]))
                plan = self._fallback(plan.bound, plan.va, st, first, progress, improve=False)
                notes.extend(plan.notes)
        raise PlanningError(f"ruckig does not reproduce the jerk-limited plan near {where}: {failure}",
                            constraint="ruckig tracking", s=float(s[min(k, s.size - 1)]))

    # ------------------------------------------------------------------ point to point
    @interruptible
    def point_to_point(self, start, goal, *, start_velocity=(0.0, 0.0), start_acceleration=(0.0, 0.0)) -> Trajectory:
        """Minimum-time jerk-limited manoeuvre from attitude ``start`` to ``goal`` ((alpha, beta) [rad]).

        The start may be moving: ``start_velocity`` [m/s] and ``start_acceleration`` [m/s^2]
        of the strokes (d2, d3). The manoeuvre ends at rest. The direct motion is ruckig's
        time-synchronised profile (exact time optimum in stroke space); when it would leave the
        workspace, the planner brakes to rest (if moving) and follows a path through the chart
        (a great circle, else via the home pose), and says so in ``route`` and ``notes``.

        Parameters
        ----------
        start, goal : (float, float)
            Attitudes (alpha, beta) [rad].
        start_velocity : (float, float)
            Stroke velocities (d2, d3) at the start [m/s] (default at rest).
        start_acceleration : (float, float)
            Stroke accelerations (d2, d3) at the start [m/s^2] (default 0).

        Returns
        -------
        Trajectory
            The verified trajectory at the control rate; ``route`` is ``"ruckig direct"`` or
            ``"detour (<kind>)"``.

        Raises
        ------
        PlanningError
            An argument that is not a pair, unreachable start or goal (waypoint 0 / 1), a goal
            whose strokes are the start's (within :data:`ZERO_MOVE`) with the start at rest
            (``constraint="zero-length"``), a start state over the limits, a motion longer than
            ``max_samples`` ticks, braking that leaves the workspace, no detour, or an emitted
            motion over a limit (f_max included).
        KeyboardInterrupt
            On SIGINT during the work (within about a second). SIGTERM goes to
            the handler in place: the CLI's ends the command with status 143, Python's default
            ends the process.
        """
        for k, (label, pair) in enumerate((("start attitude", start), ("goal attitude", goal),
                                           ("start_velocity", start_velocity),
                                           ("start_acceleration", start_acceleration))):
            if isinstance(pair, str) or np.shape(pair) != (2,):
                raise PlanningError(f"{label} must be a pair, got {pair!r}", waypoint=min(k, 1), constraint="shape")
        u0 = self.check_attitude(start[0], start[1], "start attitude (waypoint 0)", 0)
        u1 = self.check_attitude(goal[0], goal[1], "goal attitude (waypoint 1)", 1)
        try:
            v0 = np.asarray(start_velocity, float).reshape(2)
            a0 = np.asarray(start_acceleration, float).reshape(2)
        except (TypeError, ValueError):
            raise PlanningError(f"start_velocity / start_acceleration must be numeric pairs, got "
                                f"{start_velocity!r}, {start_acceleration!r}", waypoint=0, constraint="shape") from None
        d0 = self.mechanism.inverse_chart(u0)
        d1 = self.mechanism.inverse_chart(u1)
        if np.max(np.abs(d1 - d0)) <= ZERO_MOVE and not (np.any(v0 != 0.0) or np.any(a0 != 0.0)):
            # one rule for a move that goes nowhere (a path between two equal attitudes is refused
            # the same way): not a trajectory of one sample that no export can take
            raise PlanningError(f"the goal attitude {fmt_attitude(*goal)} is the start attitude "
                                f"{fmt_attitude(*start)}: a zero-length move at rest has nothing to plan",
                                waypoint=1, constraint="zero-length")
        direct = ruckig_motion(d0, v0, a0, self.limits, self.dt, target=d1, dense=self.dense,
                               max_samples=self.max_samples)
        problem, u_direct, margin = leaves_workspace(self.mechanism, self.workspace, direct, u0, u1, self.dt)
        if problem is None:
            return self.acceptance.accept_direct(direct, u_direct, margin, route="ruckig direct", notes=())
        note = f"the direct stroke-space motion leaves the workspace: {problem}"
        pre = None
        rest_u = u0
        if np.any(v0 != 0.0) or np.any(a0 != 0.0):
            pre = ruckig_motion(d0, v0, a0, self.limits, self.dt, dense=self.dense, max_samples=self.max_samples)
            p_pre, u_pre, m_pre = leaves_workspace(self.mechanism, self.workspace, pre, u0, u0, self.dt)
            if p_pre is not None:
                raise PlanningError(f"{note}; braking to rest also leaves it: {p_pre}", constraint="workspace")
            rest_u = u_pre[-1]
        ra, rb = (float(x) for x in attitude.chart_to_euler(rest_u))
        ga, gb = float(goal[0]), float(goal[1])
        failures = []
        for label, make in detour_candidates((ra, rb), (ga, gb)):
            try:
                detour = self.follow(make())
            except PlanningError as exc:
                failures.append(f"{label}: {exc}")
                continue
            notes = [note, f"planned around it along a {label} path in the chart", *detour.notes]
            if pre is None:
                return detour.with_route(f"detour ({label})", tuple(notes))
            notes.insert(1, f"braked to rest first ({pre.time[-1]:.4g} s)")
            braking = self.acceptance.accept_direct(pre, u_pre, m_pre, route="braking", notes=())
            return braking.then(detour, route=f"detour ({label})", notes=tuple(notes))
        raise PlanningError(f"{note}; no detour found ({'; '.join(failures)})", constraint="workspace")

    # ------------------------------------------------------------------ re-targeting
    @interruptible
    def retarget(self, trajectory: Trajectory, t: float, goal) -> Trajectory:
        """Leave ``trajectory`` at the control tick nearest time ``t`` [s] for a new ``goal``,
        jerk-continuously: the result is ``trajectory`` up to that tick followed by a new plan
        that starts from its exact stroke state (position, velocity, acceleration).

        ``goal`` is an attitude (alpha, beta) [rad] (point to point from the moving state) or a
        :class:`ChartPath` that starts at the attitude of that tick, tangent to its motion (the
        path speed and acceleration are fitted to the stroke velocity and acceleration; a
        mismatch above 1e-6 of the limits is refused).

        Parameters
        ----------
        trajectory : Trajectory
            The running trajectory, planned at this planner's rate.
        t : float
            Time of the switch [s], in [0, ``trajectory.duration``]; rounded to the nearest tick.
        goal : (float, float) or ChartPath
            New goal attitude (alpha, beta) [rad], or a path to follow from the current state.

        Returns
        -------
        Trajectory
            ``trajectory`` up to the tick, then the new plan (``route`` ``"retarget at t=..."``).

        Raises
        ------
        PlanningError
            Not a :class:`Trajectory`, a different control rate, a time outside the trajectory,
            a path that does not start at the current state, or an infeasible new plan.
        KeyboardInterrupt
            On SIGINT during the work (within about a second). SIGTERM goes to
            the handler in place: the CLI's ends the command with status 143, Python's default
            ends the process.
        """
        if not isinstance(trajectory, Trajectory):
            raise PlanningError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}",
                                constraint="trajectory")
        if abs(trajectory.rate - self.rate) > 1e-9 * self.rate:
            raise PlanningError(f"trajectory rate {trajectory.rate:g} Hz differs from the planner's {self.rate:g} Hz",
                                constraint="rate")
        if isinstance(t, bool) or not isinstance(t, (int, float, np.floating)) or not (0.0 <= t <= trajectory.duration):
            raise PlanningError(f"retarget time must be in [0, {trajectory.duration:.6g}] s, got {t!r}",
                                constraint="time")
        i = int(round(t / self.dt))
        p, v, a = trajectory.strokes[i], trajectory.velocity[i], trajectory.acceleration[i]
        u = trajectory.chart[i]
        if isinstance(goal, ChartPath):
            new = self.follow(goal, start_state=fit_start(goal.bind(self.mechanism), u, v, a, self.limits))
            if np.max(np.abs(new.strokes[0] - p)) > 1e-9:
                raise PlanningError("the new path does not start at the trajectory's strokes at the splice "
                                    f"(off by {np.max(np.abs(new.strokes[0] - p)):.3g} m)", constraint="path start")
        else:
            al, be = attitude.chart_to_euler(u)
            new = self.point_to_point((float(al), float(be)), goal, start_velocity=v, start_acceleration=a)
        return trajectory.cut(i).then(new, route=f"retarget at t={i * self.dt:.6g} s: {new.route}",
                                      notes=(*trajectory.notes, f"re-targeted at t={i * self.dt:.6g} s", *new.notes))


def plan_path(mechanism, path: ChartPath, limits: ActuatorLimits, **options) -> Trajectory:
    """Shortcut: ``Planner(mechanism, limits, **options).follow(path)``; ``jerk``, ``start_state``
    and ``start_speed`` are passed to :meth:`Planner.follow`.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism.
    path : ChartPath
        The path to traverse.
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3] (and f_max [N]).
    **options
        :class:`Planner` options (``rate`` [Hz], ``grid``, ...) and the :meth:`Planner.follow`
        arguments above.

    Returns
    -------
    Trajectory
        As :meth:`Planner.follow`.

    Raises
    ------
    PlanningError
        As :class:`Planner` and :meth:`Planner.follow`.
    """
    follow_kw = {k: options.pop(k) for k in ("jerk", "start_speed", "start_state") if k in options}
    return Planner(mechanism, limits, **options).follow(path, **follow_kw)


def plan_point_to_point(mechanism, start, goal, limits: ActuatorLimits, **options) -> Trajectory:
    """Shortcut: ``Planner(mechanism, limits, **options).point_to_point(start, goal)``;
    ``start_velocity`` and ``start_acceleration`` are passed through.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism.
    start, goal : (float, float)
        Attitudes (alpha, beta) [rad].
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3] (and f_max [N]).
    **options
        :class:`Planner` options and ``start_velocity`` [m/s] / ``start_acceleration``
        [m/s^2] (pairs, d2 and d3).

    Returns
    -------
    Trajectory
        As :meth:`Planner.point_to_point`.

    Raises
    ------
    PlanningError
        As :class:`Planner` and :meth:`Planner.point_to_point`.
    """
    kw = {k: options.pop(k) for k in ("start_velocity", "start_acceleration") if k in options}
    return Planner(mechanism, limits, **options).point_to_point(start, goal, **kw)

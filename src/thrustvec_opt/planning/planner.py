"""The planner: path following, point to point and re-targeting, ruckig-enforced and verified.

Data in, result out: a :class:`Planner` holds a mechanism, validated :class:`ActuatorLimits`
and the workspace. :meth:`Planner.follow`, :meth:`Planner.point_to_point` and
:meth:`Planner.retarget` return a :class:`~thrustvec_opt.planning.trajectory.Trajectory` that is
verified (on its path to ``PATH_TOLERANCE_DEG``, within every limit on a dense re-sampling) or
raise :class:`~thrustvec_opt.planning.limits.PlanningError` naming the waypoint / path point and
the constraint. Nothing in between: a trajectory that cannot be verified is re-planned, then
refused.

Pipeline of :meth:`Planner.follow` (``docs/planning.md``):

1. the path and its waypoints are checked against the workspace on a dense grid;
2. v/a stage: reachability TOPP on ``grid`` segments (:mod:`.reachability`), O(N);
3. jerk stage: the structured time-domain NLP (:mod:`.jerk`), warm-started from 2;
4. dense check of the plan at ``dense`` samples per control tick with the exact path
   derivatives; where a limit is exceeded between two nodes, it is lowered at those nodes by
   twice the measured excess and 3 re-solves (warm), until the plan holds every limit to
   1 + 1e-9;
5. ruckig certifies every tick transition of the plan at the control rate
   (:func:`.enforce.certify_ticks`); the plan's own tick states are emitted, and must lie within
   ``PATH_TOLERANCE_DEG`` of the path (forward kinematics); else re-plan with finer intervals,
   then ``PlanningError``.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from tqdm import tqdm

from ..dynamics import inverse as dynamics
from ..errors import ThrustvecError, WorkspaceError, fmt_attitude
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..util.interrupt import interruptible
from ..util.resources import progress_enabled
from .enforce import MAX_SAMPLES, EnforcedSamples, certify_ticks, ruckig_motion
from .jerk import INFEASIBLE, TimeProfile, intervals_for, sample_time_profile, solve_jerk
from .limits import AXES, ActuatorLimits, PlanningError
from .path import ChartPath, GreatCirclePath, WaypointPath
from .reachability import solve_force_limited
from .topp import ToppResult, sample_parameterisation, solve_topp
from .trajectory import Trajectory, Verification, axes_and_euler, forward_attitudes
from .workspace import WorkspaceModel

__all__ = ["Planner", "Plan", "StartState", "plan_path", "plan_point_to_point", "path_deviation", "ruckig_margins",
           "PATH_TOLERANCE_DEG", "LIMIT_TOLERANCE"]

#: A returned trajectory is within this angle of its path and of its plan [deg].
PATH_TOLERANCE_DEG = 1e-6
#: ... and within (1 + this) of every limit on the dense re-sampling of its plan.
LIMIT_TOLERANCE = 1e-9
#: The plan may exceed the limits it is planned with (the actuators' less ruckig's margins,
#: :func:`ruckig_margins`) by this much between its nodes; ruckig then certifies every tick.
PLAN_TOLERANCE = 1e-6
#: Samples per jerk-stage interval of the refinement rounds' quick look at the plan (the full
#: re-sampling, ``dense`` per tick, decides; see ``Planner._jerk_plan``).
QUICK_SAMPLES = 16


@dataclass(frozen=True)
class StartState:
    """A moving start along a path: path speed ``speed`` = s_dot [rad/s] and path acceleration
    ``acceleration`` = s_ddot [rad/s^2] (s is the thrust direction's travel, see :mod:`.path`).

    The constructor's parameters are the attributes (stored as float).

    Parameters
    ----------
    speed : float
        Path speed s_dot at the start [rad/s], >= 0 (default 0: at rest).
    acceleration : float
        Path acceleration s_ddot at the start [rad/s^2], either sign (default 0).

    Raises
    ------
    PlanningError
        A value that is not a finite real number (Python or numpy int or float; a bool is
        refused), or a negative ``speed`` (``constraint="start state"``).
    """

    speed: float = 0.0
    acceleration: float = 0.0

    def __post_init__(self):
        for name in ("speed", "acceleration"):
            v = getattr(self, name)
            real = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_))
            if not real or not math.isfinite(v):
                raise PlanningError(f"start state {name} must be a finite number, got {v!r}", constraint="start state")
        if self.speed < 0.0:
            raise PlanningError(f"start speed must be >= 0 rad/s along the path, got {self.speed!r}",
                                constraint="start state")
        object.__setattr__(self, "speed", float(self.speed))
        object.__setattr__(self, "acceleration", float(self.acceleration))


@dataclass(frozen=True)
class Plan:
    """The planned time parameterisation of a path before the ruckig pass.

    ``bound`` is the path bound to the mechanism (:class:`~.path.BoundPath`); ``va`` the v/a
    optimum on the grid, limits at the nodes only (below every jerk-limited duration measured,
    the benchmark's lower bound); ``profile`` the plan: the jerk-limited one, or with
    ``jerk=False`` the v/a profile whose limits were lowered at the nodes until they hold between
    them too (so a little longer than ``va``); ``ratios`` its largest |quantity| / limit on the
    dense re-sampling, per limit; ``refinements`` how many times limits were lowered between
    nodes; ``intervals`` the jerk stage's N (0 without it); ``solve_time`` [s].

    The constructor's parameters are the attributes.

    Parameters
    ----------
    bound : BoundPath
        The path bound to the planner's mechanism (exact stroke derivatives along s [rad]).
    va : ToppResult
        The v/a optimum on the grid (limits at the nodes only; with ``f_max``, the force-limited
        one), s [rad] over ``grid`` segments.
    profile : TimeProfile or ToppResult
        The plan: the jerk-limited :class:`~.jerk.TimeProfile`, or with ``jerk=False`` the v/a
        :class:`~.topp.ToppResult` refined to hold its limits between the nodes.
    ratios : dict
        Largest |quantity| / limit on the dense re-sampling: keys ``"v_max[d2]"``, ...,
        ``"j_max[d3]"`` (and ``"f_max[..]"``), against the actuators' limits, for a jerk-limited
        plan; ``"v_max"`` and ``"a_max"`` (worst axis) for a v/a plan.
    refinements : int
        Re-solves with limits lowered at the nodes.
    intervals : int
        The jerk stage's number of time intervals N (0 without it).
    solve_time : float
        Wall time of the solves [s]: the v/a stage plus every jerk-stage solve for a
        jerk-limited plan; the last v/a solve only for a v/a plan.
    notes : tuple of str
        What the planning had to do besides the plain solve (a re-plan on another grid);
        carried into the trajectory's ``notes`` (default empty).
    """

    bound: object
    va: ToppResult
    profile: TimeProfile | ToppResult
    ratios: dict
    refinements: int
    intervals: int
    solve_time: float
    notes: tuple = ()

    @property
    def duration(self) -> float:
        """Planned duration [s]."""
        return self.profile.duration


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
        A tqdm bar over the stages of :meth:`follow` (None: when stderr is a terminal and the
        plan is expected to take more than ~2 s).
    payload, load : thrustvec_opt.dynamics.inverse.Payload, PropellerLoad, optional
        The dynamics model of the force limit ``limits.f_max`` (defaults ``Payload()`` and
        ``PropellerLoad()`` when f_max is set; without f_max they are not used). Path plans
        (:meth:`follow`) are planned under the force limit; every emitted trajectory is verified
        against it (point-to-point motions are verified only, and refused when they exceed it).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] for the force model (default none).

    Raises
    ------
    PlanningError
        A non-mechanism, limits that are not an :class:`ActuatorLimits`, values out of range
        (naming the option and its range), or ``payload`` / ``load`` of the wrong type.
    """

    def __init__(self, mechanism, limits: ActuatorLimits, *, constraints=None, rate: float = 1000.0,
                 grid: int = 400, intervals: int | None = None, dense: int = 10, scheme: str = "collocation",
                 max_samples: int = MAX_SAMPLES, progress: bool | None = None, payload=None, load=None,
                 gravity=None):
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
        self.plan_limits = ruckig_margins(limits, self.dt)
        self.progress = progress
        self.payload = self.load = self.gravity = None
        if limits.f_max is not None:
            self.payload = payload if payload is not None else dynamics.Payload()
            self.load = load if load is not None else dynamics.PropellerLoad()
            if not (isinstance(self.payload, dynamics.Payload)
                    and isinstance(self.load, dynamics.PropellerLoad)):
                raise PlanningError("payload and load must be a dynamics.Payload and a "
                                    "dynamics.PropellerLoad", constraint="payload")
            self.gravity = None if gravity is None else np.asarray(gravity, dtype=float)
            # the plan keeps a margin of 2e-6 below f_max; the emitted ticks are the plan's states
            pl = self.plan_limits
            self.plan_limits = ActuatorLimits(pl.v_max, pl.a_max, pl.j_max,
                                              tuple(f * (1.0 - 2e-6) for f in limits.f_max))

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
            for i, (a, b) in enumerate(np.asarray(wps)):
                self.check_attitude(float(a), float(b), f"waypoint {i} of path {path.name!r}", i)
        s = np.linspace(0.0, path.length, self.grid * self.dense + 1)
        u = path.jets(s)[0]
        # the strided scan of the emitted ticks (every 10th point, then every point where a margin
        # comes near zero): a tenth of the workspace evaluations of checking every point
        # (on a failure, every point: the error names the first crossing)
        bad = self.workspace.first_violation(u) if self._scan(u, s)[0] < 0.0 else None
        if bad is not None:
            i, name, val = bad
            a, b = attitude.chart_to_euler(u[i])
            raise PlanningError(f"{path.describe(float(s[i]))} passes through an infeasible region: constraint "
                                f"{name} is violated (margin {val:.6g} < 0)", constraint=name, s=float(s[i]),
                                attitude=(float(a), float(b)))

    def _start_state(self, start_state, start_speed) -> StartState:
        if start_state is None:
            return StartState(0.0 if start_speed is None else start_speed, 0.0)
        if start_speed is not None:
            raise PlanningError("give either start_state or start_speed, not both", constraint="start state")
        if isinstance(start_state, StartState):
            return start_state
        try:
            sd, sdd = start_state
        except (TypeError, ValueError):
            raise PlanningError(f"start_state must be a StartState or a pair (s_dot [rad/s], s_ddot [rad/s^2]), "
                                f"got {start_state!r}", constraint="start state") from None
        return StartState(sd, sdd)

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
            Infeasible path or limits (names the point and the constraint), a start state over
            v_max / a_max or given twice, ``jerk=False`` with ``f_max``, or a plan that would
            need more than ``max_samples`` control ticks.
        KeyboardInterrupt
            On SIGINT / SIGTERM during a solve (never reported as infeasibility).
        """
        self.check_path(path)
        st = self._start_state(start_state, start_speed)
        bound = path.bind(self.mechanism)
        samples = bound.sample(np.linspace(0.0, path.length, self.grid + 1))
        va = solve_topp(samples, self.limits, b_start=st.speed**2, scheme=self.scheme, describe=path.describe)
        ticks = va.duration / self.dt
        if ticks > self.max_samples:
            raise PlanningError(f"{path.describe(0.0)}: even the v/a optimum takes {va.duration:.6g} s, "
                                f"{ticks:.0f} ticks at {self.rate:g} Hz (more than {self.max_samples}): raise the "
                                "limits or lower the control rate", constraint="samples")
        self._check_start(bound, st, path)
        if self.limits.f_max is not None:
            if not jerk:
                raise PlanningError("parameterise(jerk=False) does not plan force limits (f_max): the "
                                    "between-node refinement of the v/a profile has no force rows", constraint="f_max")
            va = self._force_limited_va(samples, va, st, path)
        if not jerk:
            safe, ratios, refinements = self._va_between_nodes(bound, samples, va, st, path)
            return Plan(bound, va, safe, ratios, refinements, 0, safe.solve_time)
        est = va.duration + 2.0 * max(a / j for a, j in zip(self.limits.a_max, self.limits.j_max))
        if est / self.dt > self.max_samples:
            raise PlanningError(f"{path.describe(0.0)}: with the jerk limit the manoeuvre takes about {est:.6g} s "
                                f"(the v/a optimum {va.duration:.6g} s plus two acceleration ramps a_max / j_max), "
                                f"{est / self.dt:.0f} ticks at {self.rate:g} Hz (more than {self.max_samples}): raise "
                                "j_max or lower the control rate", constraint="samples")
        try:
            return self._jerk_plan(path, bound, va, st)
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
                    plan = self._jerk_plan(path, bound, va, st, intervals=n)
                except PlanningError:
                    continue
                return dataclasses.replace(plan, notes=(*plan.notes, f"re-planned on {n} intervals: on {n0}, {first}"))
            raise

    def _check_start(self, bound, st: StartState, path) -> None:
        """A moving start must itself respect v_max and a_max (else no solver can help)."""
        if st.speed == 0.0 and st.acceleration == 0.0:
            return
        vel, acc = _start_rates(bound, st)
        for q, lim, name, unit in ((vel, self.limits.v_max, "v_max", "m/s"), (acc, self.limits.a_max, "a_max",
                                                                              "m/s^2")):
            for k, ax in enumerate(AXES):
                if q[k] > lim[k] * (1 + 1e-9):
                    raise PlanningError(f"the start state (s_dot={st.speed:.6g} rad/s, s_ddot={st.acceleration:.6g} "
                                        f"rad/s^2) gives |{name[0]}[{ax}]| = {q[k]:.6g} {unit} > {name}[{ax}] = "
                                        f"{lim[k]:.6g} {unit} at {path.describe(0.0)}",
                                        constraint=f"{name}[{ax}]", s=0.0)

    def _force_coefficients(self, P):
        """(A, B, C, D) [M, 2] of the actuator forces at path samples ``P`` (see
        :func:`thrustvec_opt.dynamics.inverse.path_force_coefficients`)."""
        return dynamics.path_force_coefficients(self.mechanism, self.payload, self.load, P.u, P.du, P.ddu, P.dd,
                                       gravity=self.gravity)

    def _force_limited_va(self, samples, va: ToppResult, st: StartState, path) -> ToppResult:
        """The v/a optimum with the force rows (:func:`.reachability.solve_force_limited`)."""
        t0 = time.perf_counter()
        coeffs = self._force_coefficients(samples)
        x, passes = solve_force_limited(samples.s, samples.dd, samples.ddd, self.limits, coeffs, va.b,
                                        b_start=st.speed**2, describe=path.describe)
        h = np.diff(samples.s)
        rb = np.sqrt(np.maximum(x, 0.0))
        t = np.concatenate([[0.0], np.cumsum(2.0 * h / (rb[:-1] + rb[1:]))])
        return ToppResult(samples.s, x, (x[1:] - x[:-1]) / (2 * h), t, False,
                          va.solve_time + time.perf_counter() - t0,
                          f"{va.status} + force limits ({passes} passes)")

    def _va_between_nodes(self, bound, samples, va, st, path, sub: int = 8, rounds: int = 12):
        """Lower v/a limits at nodes until the profile holds them at ``sub`` points per segment."""
        n = samples.s.size - 1
        kv = np.ones(n + 1)
        ka = np.ones(n + 1)
        lim_v = np.asarray(self.limits.v_max)
        lim_a = np.asarray(self.limits.a_max)
        frac = np.arange(sub + 1) / sub
        for it in range(rounds + 1):
            seg = np.repeat(np.arange(n), sub + 1)
            s = samples.s[seg] + np.tile(frac, n) * np.diff(samples.s)[seg]
            P = bound.sample(s)
            b = np.maximum(va.b[seg] + 2.0 * va.a[seg] * (s - samples.s[seg]), 0.0)
            vel = np.abs(P.dd) * np.sqrt(b)[:, None] / lim_v
            acc = np.abs(P.dd * va.a[seg][:, None] + P.ddd * b[:, None]) / lim_a
            rv = np.max(vel.reshape(n, sub + 1, 2), axis=(1, 2))
            ra = np.max(acc.reshape(n, sub + 1, 2), axis=(1, 2))
            worst = max(float(rv.max()), float(ra.max()))
            ratios = {"v_max": float(rv.max()), "a_max": float(ra.max())}
            if worst <= 1.0 + LIMIT_TOLERANCE or it == rounds:
                break
            for r, scale in ((rv, kv), (ra, ka)):
                over = np.flatnonzero(r > 1.0 + LIMIT_TOLERANCE)
                f = 1.0 / (r[over] * (1.0 + 1e-6))
                np.minimum.at(scale, over, scale[over] * f)
                np.minimum.at(scale, over + 1, scale[over + 1] * f)
            va = solve_topp(samples, self.limits, b_start=st.speed**2, scheme=self.scheme, describe=path.describe,
                            v_scale=kv, a_scale=ka)
        if worst > 1.0 + LIMIT_TOLERANCE:
            raise PlanningError(f"{path.describe(0.0)}: the v/a profile exceeds its limits between the nodes by "
                                f"{worst - 1:.3g} after {rounds} refinements (raise grid)", constraint="between nodes")
        return va, ratios, it

    def _dense_check(self, bound, profile, limits, per_interval: int | None = None):
        """Largest |v|, |a|, |j| / ``limits`` per interval of ``profile`` at ``dense`` samples per
        tick (the contract's re-sampling), or at ``per_interval`` samples per interval when that
        is fewer (the refinement rounds' quick look)."""
        n = profile.t.size - 1
        m = max(int(math.ceil(profile.duration / self.dt)) * self.dense, n * 4) + 1
        if per_interval is not None:
            m = min(m, n * max(per_interval, 4) + 1)
        t = np.linspace(0.0, profile.duration, m)
        s, sd, sdd, sddd = sample_time_profile(profile, t)
        P = bound.sample(s)
        vel = P.dd * sd[:, None]
        acc = P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]
        jer = P.dd * sddd[:, None] + 3 * P.ddd * (sd * sdd)[:, None] + P.dddd * (sd**3)[:, None]
        # samples are sorted in time and every interval holds at least four: per-interval maxima
        # by one reduceat; the first sample of the next interval is counted in this one too
        # (a sample on a node belongs to both; one just past it only errs towards tightening)
        start = np.searchsorted(t, profile.t[:-1], side="left")
        nxt = np.minimum(np.append(start[1:], m - 1), m - 1)
        out = {}
        quantities = [("v_max", vel), ("a_max", acc), ("j_max", jer)]
        if limits.f_max is not None and self.payload is not None:
            A, B, C, D = self._force_coefficients(P)
            quantities.append(("f_max", A * sdd[:, None] + B * (sd**2)[:, None] + C * sd[:, None] + D))
        for name, q in quantities:
            r = np.abs(q) / np.asarray(limits.field(name))[None, :]
            out[name] = np.maximum(np.maximum.reduceat(r, start, axis=0), r[nxt])
        return out, t, P

    def _jerk_plan(self, path, bound, va, st, intervals=None, max_rounds: int = 16) -> Plan:
        n = intervals or self.intervals or intervals_for(va.duration, self.limits)
        T0 = va.duration * 1.05

        def warm(t):
            s, sd, sdd, _ = sample_parameterisation(va, t * va.duration / T0)
            c = va.duration / T0
            return s, sd * c, sdd * c * c
        warm.duration = T0
        phase = min(a / j for a, j in zip(self.plan_limits.a_max, self.plan_limits.j_max))
        warm = _smoothed(warm, path.length, phase)
        if st.speed or st.acceleration:
            warm = _started(warm, st, phase)

        def jets(s):
            P = bound.sample(np.clip(s, 0.0, path.length))
            return P.dd, P.ddd, P.dddd

        force_model = None
        if self.limits.f_max is not None:
            def force_model(s):
                return self._force_coefficients(bound.sample(np.clip(s, 0.0, path.length)))
        plim = self.plan_limits
        # the start state is fixed, and a running plan hands it over at its own limits to its
        # solver's tolerance (measured: a cruise at v_max, 1e-9 over): node 0's v/a limits admit
        # it, or the NLP is infeasible, and the refinement may lower them only down to it (the
        # actuators' limits were checked up front and the emitted motion is verified against them)
        vel, acc = _start_rates(bound, st)
        need_v = vel / np.asarray(plim.v_max) * (1.0 + 1e-9)
        need_a = acc / np.asarray(plim.a_max) * (1.0 + 1e-9)
        for name, need in (("v_max", need_v), ("a_max", need_a)):
            k = int(np.argmax(need))
            if need[k] > 1.0 + PLAN_TOLERANCE:
                # within the actuators' limits (checked before) but above what ruckig can reproduce:
                # no plan from here can pass the acceptance test; say so instead of 16 rounds
                raise PlanningError(
                    f"the start state (s_dot={st.speed:.6g} rad/s, s_ddot={st.acceleration:.6g} rad/s^2) is at "
                    f"{need[k] / (1.0 + 1e-9):.9g} of the planning limit {name}[{AXES[k]}] (the actuators' limit less "
                    f"ruckig's margin at {self.rate:g} Hz, ruckig_margins): start at most 1 + {PLAN_TOLERANCE:g} of it",
                    constraint=name)

        def scales_for(m):
            out = [np.ones((m + 1, 2)) for _ in range(4 if force_model else 3)]
            out[0][0], out[1][0] = np.maximum(1.0, need_v), np.maximum(1.0, need_a)
            return out
        scales = scales_for(n)
        solve_time = va.solve_time
        # midpoints=True in every solve below: the limits at every interval's middle too, on every
        # path. With node-only limits the solution can chatter on a velocity-limited arc (s_ddot
        # alternating sign from node to node) and exceed v_max between the nodes, which the
        # refinement then turns into a slower plan. The first rule (midpoints only for intervals
        # over 0.3 jerk phases) was measured on 2026-12-15 to give a slew at 8 mm/s (600
        # intervals, 0.24 phases) 2.2 % and one at 5 mm/s (800 intervals, 0.29 phases) 6.7 %
        # above the v/a optimum, against 0.4 % and 0.01 % with midpoints; a chatter test
        # (re-solve with midpoints where the node-only plan exceeds v_max by 1 % between its
        # nodes) still left slews at 12 and 16 mm/s 1.5 % and 0.9 % slower than with midpoints.
        # They cost ~1.5x the solve time.
        if n >= 120:
            # coarse to fine: a solve on a quarter of the intervals is cheap and a much better
            # start for the fine one than the v/a profile (measured: about half the total time)
            nc = max(40, int(math.ceil(n / 80)) * 20)
            coarse = solve_jerk(jets, plim, warm, length=path.length, intervals=nc, sd_start=st.speed,
                                sdd_start=st.acceleration, describe=path.describe, midpoints=True,
                                force_model=force_model, recentre=1, scales=scales_for(nc))
            solve_time += coarse.solve_time

            def warm(t, coarse=coarse):
                return sample_time_profile(coarse, t)[:3]
            warm.duration = coarse.duration
        prof = solve_jerk(jets, plim, warm, length=path.length, intervals=n, sd_start=st.speed,
                          sdd_start=st.acceleration, describe=path.describe, midpoints=True,
                          force_model=force_model, near=n >= 120, scales=scales)
        solve_time += prof.solve_time
        def holds(per):
            worst = max(float(per[name].max()) for name in per)
            # against the actuators' limits (the plan keeps ruckig's margins below them)
            ratios = {f"{name}[{ax}]": float(per[name][:, j].max()) * plim.field(name)[j] / self.limits.field(name)[j]
                      for name in per for j, ax in enumerate(AXES)}
            # the contract is the actuators' limits to 1 + 1e-9; ruckig's margins need only hold to
            # 1e-6 of themselves (IPOPT meets its node limits to its own tolerance, ~1e-8)
            ok = max(ratios.values()) <= 1.0 + LIMIT_TOLERANCE and worst <= 1.0 + PLAN_TOLERANCE
            return ok, worst, ratios

        for rnd in range(max_rounds + 1):
            # a quick look at QUICK_SAMPLES per interval first: while it finds an excess, it is what
            # the limits are lowered by; only a plan it passes pays for the full re-sampling,
            # which alone decides (so the quick look changes the cost, never the verdict)
            per, _, _ = self._dense_check(bound, prof, plim, per_interval=QUICK_SAMPLES)
            ok, worst, ratios = holds(per)
            if ok:
                per, _, _ = self._dense_check(bound, prof, plim)
                ok, worst, ratios = holds(per)
            if ok:
                return Plan(bound, va, prof, ratios, rnd, n, solve_time)
            if rnd == max_rounds:
                break
            for q, name in enumerate(("v_max", "a_max", "j_max", "f_max")[:len(scales)]):
                r = per[name]
                # what holds() accepts: the plan's limits to PLAN_TOLERANCE and the actuators' to
                # LIMIT_TOLERANCE (ruckig's margin can be below PLAN_TOLERANCE: a plan between the
                # two was never lowered and the rounds repeated the same solve)
                accept = np.minimum(1.0 + PLAN_TOLERANCE, (1.0 + LIMIT_TOLERANCE) * np.asarray(
                    self.limits.field(name)) / np.asarray(plim.field(name)))
                over = r > accept[None, :]
                if not np.any(over):
                    continue
                # lower the limit at both nodes of an offending interval by twice the measured excess:
                # the re-solve saturates the new node limit again, and the excess between the
                # nodes shrinks with the profile's curvature there, not to zero in one step
                # (at least 1e-7: IPOPT meets its node limits only to its own tolerance)
                f = np.where(over, 1.0 / (1.0 + np.maximum(2.0 * (r - 1.0), 1e-7)), 1.0)
                scales[q][:-1] = np.minimum(scales[q][:-1], scales[q][:-1] * f)
                scales[q][1:] = np.minimum(scales[q][1:], scales[q][1:] * f)
            # the start state is given: lowering node 0's limits below it makes the NLP infeasible
            scales[0][0] = np.maximum(scales[0][0], need_v)
            scales[1][0] = np.maximum(scales[1][0], need_a)
            prof = solve_jerk(jets, plim, warm, length=path.length, intervals=n, sd_start=st.speed,
                              sdd_start=st.acceleration, scales=scales, previous=prof, describe=path.describe,
                              midpoints=True, force_model=force_model)
            solve_time += prof.solve_time
        name = max(per, key=lambda q: per[q].max())
        k = int(np.unravel_index(np.argmax(per[name]), per[name].shape)[0])
        raise PlanningError(f"the jerk-limited plan still exceeds {name} between its nodes by {worst - 1:.3g} after "
                            f"{max_rounds} refinements near {path.describe(float(prof.s[k]))}", constraint=name,
                            s=float(prof.s[k]))

    # ------------------------------------------------------------------ path following
    def _ticks_of(self, plan: Plan):
        prof = plan.profile
        n = int(math.ceil(prof.duration / self.dt - 1e-9)) + 1
        t = np.arange(n) * self.dt
        s, sd, sdd, _ = sample_time_profile(prof, t)
        P = plan.bound.sample(s)
        vel = P.dd * sd[:, None]
        acc = P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]
        return t, s, P.d, vel, acc, P.u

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
            Infeasible request, ``jerk=False``, an emitted trajectory off its path or over a
            limit, or a plan ruckig cannot reproduce even after re-planning.
        KeyboardInterrupt
            On SIGINT / SIGTERM during a solve (never reported as infeasibility).
        """
        if not jerk:
            raise PlanningError("follow(jerk=False) is not emitted: a v/a-only profile has unbounded jerk and no "
                                "trajectory through ruckig's jerk limit can reproduce it; use "
                                "Planner.parameterise(path, jerk=False) for the v/a optimum (a lower bound), or a "
                                "large j_max", constraint="j_max")
        if not isinstance(path, ChartPath):
            self.check_path(path)  # raises, naming the type
        st = self._start_state(start_state, start_speed)
        # a path plan takes 0.2-6 s on the benchmark machine (docs/planning.md): on a terminal the
        # bar is shown unless asked otherwise
        with tqdm(total=3, desc=f"planning {path.name}", unit="stage", leave=False,
                  disable=not progress_enabled(self.progress, 3.0)) as bar:
            plan = self.parameterise(path, start_state=st)
            bar.update(2)
            traj = self._emit(path, plan, st)
            bar.update(1)
        return traj

    def _emit(self, path, plan: Plan, st: StartState) -> Trajectory:
        """Certify ``plan`` tick by tick with ruckig and build the verified trajectory (re-plans
        with finer intervals where ruckig does not reproduce a tick)."""
        notes = []
        notes.extend(plan.notes)
        if plan.refinements:
            notes.append(f"limits lowered between plan nodes in {plan.refinements} re-solve(s) so that the plan "
                         "holds them on the dense re-sampling")
        for attempt in range(3):
            t, s, pos, vel, acc, u_plan = self._ticks_of(plan)
            cert = certify_ticks(pos, vel, acc, self.limits, self.dt)
            if cert.ok(5e-9, self.limits, self.dt):
                vel[-1] = 0.0
                acc[-1] = 0.0
                jerk = np.zeros_like(acc)
                jerk[1:] = np.diff(acc, axis=0) / self.dt
                emitted = EnforcedSamples(t, pos, vel, acc, jerk, t, pos, vel, acc)
                notes.append(f"ruckig certified every tick transition (largest deviation from the plan "
                             f"{cert.position:.2g} m)")
                return self._build(emitted, u_plan, path, plan, notes=notes, s_plan=s, route="path (jerk-limited)")
            k = cert.refused_tick if cert.refused_tick is not None else cert.worst_tick
            failure = (f"ruckig refused tick {k} (t={t[k]:.6g} s): {cert.refused_reason}"
                       if cert.refused_tick is not None
                       else f"ruckig's tick {k} (t={t[k]:.6g} s) is {cert.position:.3g} m off the plan")
            where = path.describe(float(s[min(k, s.size - 1)]))
            if attempt == 2:
                break
            n2 = min(plan.intervals * 2, 4000)
            notes.append(f"re-planned with {n2} intervals: {failure}")
            plan = self._jerk_plan(path, plan.bound, plan.va, st, intervals=n2)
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
            An argument that is not a pair, unreachable start or goal (waypoint 0 / 1), a start
            state over the limits, a motion longer than ``max_samples`` ticks, braking that
            leaves the workspace, no detour, or an emitted motion over a limit (f_max included).
        KeyboardInterrupt
            On SIGINT / SIGTERM during a solve.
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
        direct = ruckig_motion(d0, v0, a0, self.limits, self.dt, target=d1, dense=self.dense,
                               max_samples=self.max_samples)
        problem, u_direct, margin = self._leaves_workspace(direct, u0, u1)
        if problem is None:
            return self._build_direct(direct, u_direct, margin, route="ruckig direct", notes=())
        note = f"the direct stroke-space motion leaves the workspace: {problem}"
        pre = None
        rest_u = u0
        if np.any(v0 != 0.0) or np.any(a0 != 0.0):
            pre = ruckig_motion(d0, v0, a0, self.limits, self.dt, dense=self.dense, max_samples=self.max_samples)
            p_pre, u_pre, m_pre = self._leaves_workspace(pre, u0, u0)
            if p_pre is not None:
                raise PlanningError(f"{note}; braking to rest also leaves it: {p_pre}", constraint="workspace")
            rest_u = u_pre[-1]
        ra, rb = (float(x) for x in attitude.chart_to_euler(rest_u))
        ga, gb = float(goal[0]), float(goal[1])
        candidates = [("great circle", lambda: GreatCirclePath((ra, rb), (ga, gb), name="detour great circle"))]
        if rb > 1e-6 and gb > 1e-6:
            candidates.append(("via home", lambda: WaypointPath([(ra, rb), (0.0, 0.0), (ga, gb)],
                                                                name="detour via home")))
        failures = []
        for label, make in candidates:
            try:
                detour = self.follow(make())
            except PlanningError as exc:
                failures.append(f"{label}: {exc}")
                continue
            notes = [note, f"planned around it along a {label} path in the chart", *detour.notes]
            if pre is None:
                return detour.with_route(f"detour ({label})", tuple(notes))
            notes.insert(1, f"braked to rest first ({pre.time[-1]:.4g} s)")
            braking = self._build_direct(pre, u_pre, m_pre, route="braking", notes=())
            return braking.then(detour, route=f"detour ({label})", notes=tuple(notes))
        raise PlanningError(f"{note}; no detour found ({'; '.join(failures)})", constraint="workspace")

    def _leaves_workspace(self, samples: EnforcedSamples, u0, u1):
        """(None or the first failure, chart points of the ticks, (min margin, its name, its time)).

        The ticks are scanned as in :meth:`_scan`; the dense samples between two ticks are
        checked inside the stretches the scan refined (elsewhere no smooth margin can reach zero
        in between), which keeps a long motion's check linear and cheap."""
        guess = _guess_along(samples.position, u0, u1)
        try:
            u = self.mechanism.forward(samples.position, guess=guess).chart
        except (WorkspaceError, ThrustvecError) as exc:
            return f"forward kinematics fails ({exc})", None, None
        n = u.shape[0]
        best, refined = self._scan(u, samples.time, with_stretches=True)
        if refined.size:
            tick_of = np.clip(np.floor(samples.dense_time / self.dt + 1e-9).astype(int), 0, n - 1)
            inside = np.zeros(n, dtype=bool)
            inside[refined] = True
            pick = np.flatnonzero(inside[tick_of])
            try:
                ud = self.mechanism.forward(samples.dense_position[pick], guess=u[tick_of[pick]]).chart
            except (WorkspaceError, ThrustvecError) as exc:
                return f"forward kinematics fails between ticks ({exc})", None, None
            dense = self._scan(ud, samples.dense_time[pick], stride=1) if pick.size else best
            best = min(best, dense, key=lambda b: b[0])
        val, name, when = best
        if val >= 0.0:
            return None, u, best
        k = min(int(round(when / self.dt)), n - 1)
        a, b = attitude.chart_to_euler(u[k])
        return (f"constraint {name} violated (margin {val:.3g}) near t={when:.4g} s, "
                f"{fmt_attitude(float(a), float(b))}"), None, None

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
            On SIGINT / SIGTERM during a solve.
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
            new = self.follow(goal, start_state=self._fit_start(goal, u, v, a))
            if np.max(np.abs(new.strokes[0] - p)) > 1e-9:
                raise PlanningError("the new path does not start at the trajectory's strokes at the splice "
                                    f"(off by {np.max(np.abs(new.strokes[0] - p)):.3g} m)", constraint="path start")
        else:
            al, be = attitude.chart_to_euler(u)
            new = self.point_to_point((float(al), float(be)), goal, start_velocity=v, start_acceleration=a)
        return trajectory.cut(i).then(new, route=f"retarget at t={i * self.dt:.6g} s: {new.route}",
                                      notes=(*trajectory.notes, f"re-targeted at t={i * self.dt:.6g} s", *new.notes))

    def _fit_start(self, path: ChartPath, u, v, a) -> StartState:
        """Path speed and acceleration that reproduce stroke velocity v and acceleration a at the
        start of ``path`` (least squares; refused when the motion is not along the path)."""
        u0 = path.jets([0.0])[0][0]
        if np.linalg.norm(u0 - u) > 1e-9:
            raise PlanningError(f"the new path starts {np.degrees(np.linalg.norm(u0 - u)):.3g} deg (chart) away "
                                "from the current attitude", constraint="path start")
        P = path.bind(self.mechanism).sample([0.0])
        d1, d2 = P.dd[0], P.ddd[0]
        sd = float(np.dot(d1, v) / np.dot(d1, d1))
        sdd = float(np.dot(d1, a - d2 * sd * sd) / np.dot(d1, d1))
        rv = np.abs(d1 * sd - v) / np.asarray(self.limits.v_max)
        ra = np.abs(d1 * sdd + d2 * sd * sd - a) / np.asarray(self.limits.a_max)
        if rv.max() > 1e-6 or ra.max() > 1e-6 or sd < 0.0:
            raise PlanningError("the current stroke motion is not along the new path (velocity mismatch "
                                f"{rv.max():.3g}, acceleration mismatch {ra.max():.3g} of the limits)",
                                constraint="path start")
        return StartState(max(sd, 0.0), sdd)

    # ------------------------------------------------------------------ result
    def _verify_ticks(self, enforced: EnforcedSamples, u, margin=None):
        dt = self.dt
        ratios = {}
        fd = {"v_max": np.diff(enforced.position, axis=0) / dt, "a_max": np.diff(enforced.velocity, axis=0) / dt,
              "j_max": np.diff(enforced.acceleration, axis=0) / dt}
        direct = {"v_max": enforced.dense_velocity, "a_max": enforced.dense_acceleration, "j_max": None}
        for name in ("v_max", "a_max", "j_max"):
            lim = np.asarray(self.limits.field(name))
            q = np.abs(fd[name]).max(axis=0, initial=0.0) / lim
            if direct[name] is not None:
                q = np.maximum(q, np.abs(direct[name]).max(axis=0, initial=0.0) / lim)
            for k, ax in enumerate(AXES):
                ratios[f"{name}[{ax}]"] = float(q[k])
        g = self.mechanism.geometry
        for k, ax in enumerate(AXES):
            ratios[f"stroke[{ax}]"] = float(max(np.max(enforced.position[:, k]) / g.stroke_max,
                                                np.max(enforced.position[:, k] / g.stroke_min)))
        if margin is not None:
            return (ratios, *margin)
        return (ratios, *self._scan(u, enforced.time))

    def _scan(self, u, times, stride: int = 10, with_stretches: bool = False):
        """(smallest workspace margin, its constraint, its time) over chart points ``u`` [N, 2] at
        ``times`` [N]: every ``stride``-th point first, then every point of the stretches where a
        margin comes within twice its largest change between evaluated points of zero (no
        smooth margin reaches zero elsewhere). ``with_stretches`` also returns those points'
        indices."""
        n = u.shape[0]
        st = np.unique(np.concatenate([np.arange(0, n, stride), [n - 1]]))
        G = self.workspace.evaluate(u[st])
        G = np.where(np.isnan(G), -np.inf, G)
        best = (float(G.min()), self.workspace.names[int(np.argmin(G.min(axis=0)))],
                float(times[st[int(np.argmin(G.min(axis=1)))]]))
        if st.size > 1 and np.all(np.isfinite(G)):
            change = np.abs(np.diff(G, axis=0)).max(axis=0)
            close = np.flatnonzero(np.any(np.minimum(G[:-1], G[1:]) < 2.0 * change[None, :], axis=1))
        else:
            close = np.arange(max(st.size - 1, 0))
        idx = np.zeros(0, dtype=int)
        if close.size:
            idx = np.unique(np.concatenate([np.arange(st[c], st[min(c + 1, st.size - 1)] + 1) for c in close]))
            Gd = self.workspace.evaluate(u[idx])
            Gd = np.where(np.isnan(Gd), -np.inf, Gd)
            if Gd.min() < best[0]:
                best = (float(Gd.min()), self.workspace.names[int(np.argmin(Gd.min(axis=0)))],
                        float(times[idx[int(np.argmin(Gd.min(axis=1)))]]))
        return (best, idx) if with_stretches else best

    def _finish(self, enforced, u, *, route, notes, planned_duration, planned_ratios, path_dev, track_dev,
                solve_time, margin=None):
        ratios, val, name, when = self._verify_ticks(enforced, u, margin)
        forces = None
        if self.limits.f_max is not None:
            forces = self._emitted_forces(enforced, u)
            for k, ax in enumerate(AXES):
                ratios[f"f_max[{ax}]"] = float(np.abs(forces[:, k]).max(initial=0.0) / self.limits.f_max[k])
        if planned_ratios:
            for key, r in planned_ratios.items():
                ratios[key] = max(ratios.get(key, 0.0), r)
        ver = Verification(ratios, val, name, when, int(enforced.time.size))
        over = {k: r for k, r in ratios.items() if r > 1.0 + 1e-6 and not k.startswith("stroke")}
        if val < 0.0:
            raise PlanningError(f"the emitted trajectory violates constraint {name} at t={when:.6g} s "
                                f"(margin {val:.3g})", constraint=name)
        if over:
            k = max(over, key=over.get)
            raise PlanningError(f"the emitted trajectory exceeds {k} by {over[k] - 1:.3g}", constraint=k)
        axis, al, be = axes_and_euler(u)
        return Trajectory(time=enforced.time, strokes=enforced.position, velocity=enforced.velocity,
                          acceleration=enforced.acceleration, jerk=enforced.jerk, alpha=al, beta=be, axis=axis,
                          chart=u, limits=self.limits, rate=self.rate, planned_duration=float(planned_duration),
                          verification=ver, planned_verification=None if planned_ratios is None else
                          Verification(dict(planned_ratios), val, name, when, int(enforced.time.size) * self.dense),
                          path_deviation_deg=float(path_dev), tracking_deviation_deg=float(track_dev), route=route,
                          notes=tuple(notes), solve_time=float(solve_time), geometry=self.mechanism.geometry,
                          forces=forces)

    def _emitted_forces(self, enforced, u):
        """Actuator forces [N, 2] [N] at the emitted samples (their stroke velocity and acceleration)."""
        samples = SimpleNamespace(chart=u, velocity=enforced.velocity, acceleration=enforced.acceleration)
        return dynamics.actuator_forces(self.mechanism, self.payload, self.load, samples, gravity=self.gravity)

    def _build(self, enforced, u_plan, path, plan: Plan, *, notes, s_plan, route) -> Trajectory:
        n = enforced.time.size
        guess = np.vstack([u_plan, np.repeat(u_plan[-1:], max(n - u_plan.shape[0], 0), axis=0)])[:n]
        u = forward_attitudes(self.mechanism, enforced.position, guess, enforced.time)
        axis = attitude.chart_to_axis(u)
        track = float(np.degrees(attitude.angle_between(axis, attitude.chart_to_axis(guess)).max()))
        s_all = np.concatenate([s_plan, np.full(max(n - s_plan.size, 0), path.length)])[:n]
        path_dev = float(np.degrees(path_deviation(path, axis, s_all).max()))
        if max(track, path_dev) > PATH_TOLERANCE_DEG:
            raise PlanningError(f"{path.describe(0.0)}: the emitted attitude is {max(track, path_dev):.3g} deg off its "
                                f"plan (tolerance {PATH_TOLERANCE_DEG:g} deg)", constraint="path deviation")
        return self._finish(enforced, u, route=route, notes=notes, planned_duration=plan.duration,
                            planned_ratios=plan.ratios, path_dev=path_dev, track_dev=track,
                            solve_time=plan.solve_time)

    def _build_direct(self, enforced, u, margin, *, route, notes) -> Trajectory:
        # a direct ruckig motion is its own geometric path: no deviation to measure
        return self._finish(enforced, u, route=route, notes=notes, planned_duration=float(enforced.time[-1]),
                            planned_ratios=None, path_dev=0.0, track_dev=0.0, solve_time=0.0, margin=margin)


def ruckig_margins(limits: ActuatorLimits, dt: float) -> ActuatorLimits:
    """The limits the jerk stage plans with, so that ruckig at tick ``dt`` [s] reproduces the plan.

    ruckig reaches each planned tick state with a profile of its own family (jerk phases at
    +-j_max), which near an active limit overshoots the smooth plan between the ticks, and a
    tick whose connection needs the full jerk limit can fall into one of ruckig's blocked
    duration intervals. Planning with j_max (1 - 1e-3), a_max - 0.05 j_max dt (at most 2 % of
    a_max) and v_max - 0.05 j_max dt^2 keeps ruckig on the plan: measured on the benchmark paths
    (ruckig started from the plan each tick), without the acceleration margin ruckig's ticks are off the
    plan by up to 3.3e-9 m at j_max = 20 m/s^3, with it by at most 7e-10 m; the cost in
    duration is 0.01-0.2 % (``tests/test_planning_enforce.py``).

    Parameters
    ----------
    limits : ActuatorLimits
        The actuators' v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    dt : float
        Control tick [s].

    Returns
    -------
    ActuatorLimits
        The reduced v_max, a_max, j_max; without ``f_max`` (the :class:`Planner` adds its own
        force margin).
    """
    v = tuple(max(vm - 0.05 * jm * dt * dt, 0.98 * vm) for vm, jm in zip(limits.v_max, limits.j_max))
    a = tuple(max(am - 0.05 * jm * dt, 0.98 * am) for am, jm in zip(limits.a_max, limits.j_max))
    j = tuple(jm * (1.0 - 1e-3) for jm in limits.j_max)
    return ActuatorLimits(v, a, j)


def path_deviation(path: ChartPath, axes: np.ndarray, s_guess: np.ndarray, window: float | None = None) -> np.ndarray:
    """Angle [rad] from each unit axis [N, 3] to ``path``, near path parameters ``s_guess`` [N].

    Local projection (Newton on the squared chord distance, from the guess, clamped to the path
    and to +-``window`` rad around the guess), so the cost is linear in N and a closed path's
    coinciding ends are not confused; exact to rounding where the guess is near the foot point.

    Parameters
    ----------
    path : ChartPath
        The path (s [rad] along it).
    axes : ndarray [N, 3]
        Unit thrust axes to measure.
    s_guess : ndarray [N]
        Path parameters [rad] near each axis's foot point (clipped to [0, ``path.length``]).
    window : float, optional
        Largest move from the guess [rad] (default 5 % of the path length + 1e-3 rad).

    Returns
    -------
    ndarray [N]
        Angle [rad] from each axis to its nearest path point in the window (four Newton steps).
    """
    s = np.clip(np.asarray(s_guess, float), 0.0, path.length)
    lo = np.clip(s - (window if window is not None else 0.05 * path.length + 1e-3), 0.0, path.length)
    hi = np.clip(s + (window if window is not None else 0.05 * path.length + 1e-3), 0.0, path.length)
    for _ in range(4):
        u, du, ddu, _ = path.jets(s)
        n = attitude.chart_to_axis(u)
        # d/ds of the axis through the chart (n_z = sqrt(1 - |u|^2))
        nz = n[:, 2]
        dnz = -np.sum(u * du, axis=1) / nz
        dn = np.column_stack([du, dnz])
        ddnz = -(np.sum(du * du, axis=1) + np.sum(u * ddu, axis=1) + dnz**2) / nz
        ddn = np.column_stack([ddu, ddnz])
        diff = n - axes
        g = np.sum(diff * dn, axis=1)
        hss = np.sum(dn * dn, axis=1) + np.sum(diff * ddn, axis=1)
        step = np.where(hss > 0.0, -g / np.where(hss > 0.0, hss, 1.0), 0.0)
        s = np.clip(s + step, lo, hi)
    return attitude.angle_between(axes, attitude.chart_to_axis(path.jets(s)[0]))


def _start_rates(bound, st):
    """|stroke velocity| [m/s] and |stroke acceleration| [m/s^2] per axis [2] of the start
    state ``st`` (s_dot [rad/s], s_ddot [rad/s^2]) at s = 0 of the bound path ``bound``."""
    P = bound.sample(np.array([0.0]))
    return np.abs(P.dd[0] * st.speed), np.abs(P.dd[0] * st.acceleration + P.ddd[0] * st.speed**2)


def _started(warm, st, width: float):
    """``warm`` (a profile (s, s_dot, s_ddot)(t) with ``.duration``) corrected to start at the
    state ``st`` (s_dot [rad/s], s_ddot [rad/s^2]): a Hermite blend of the speed error over the
    first ``width`` [s], which leaves the rest of the profile's speeds as they are (shifted by
    the blend's small distance). The stretched and smoothed v/a profile starts slower than a
    moving start; from that inconsistent guess both jerk-stage solvers were measured to end at
    a locally infeasible point on one in four re-targets of a cruising cone."""
    _, sd0, sdd0 = (float(v[0]) for v in warm(np.array([0.0])))
    dv, da = st.speed - sd0, st.acceleration - sdd0
    w = min(width, 0.5 * warm.duration)
    if w <= 0.0 or (dv == 0.0 and da == 0.0):
        return warm

    def started(t):
        s, sd, sdd = warm(t)
        u = np.clip(np.asarray(t, dtype=float) / w, 0.0, 1.0)
        # e(u) = dv h00(u) + da w h10(u): e(0) = dv, e'(0) = da, e(1) = e'(1) = 0
        e = dv * (2 * u**3 - 3 * u**2 + 1) + da * w * (u**3 - 2 * u**2 + u)
        de = (dv * (6 * u**2 - 6 * u) + da * w * (3 * u**2 - 4 * u + 1)) / w
        ie = w * (dv * (u**4 / 2 - u**3 + u) + da * w * (u**4 / 4 - 2 * u**3 / 3 + u**2 / 2))
        return s + ie, sd + e, sdd + de
    started.duration = warm.duration
    return started


def _smoothed(warm, length: float, width: float, samples: int = 4000):
    """The start profile ``warm`` (s, s_dot, s_ddot of t over [0, ``warm.duration``]) made
    dynamically consistent and jerk-bounded: extended before its start at its start speed
    and after its end at rest, its s_ddot averaged over a window of ``width`` [s] (one jerk
    phase a_max / j_max) and integrated again, then scaled to end at ``length`` [rad]. The
    result lasts ``warm.duration + width`` and ends exactly at rest.

    The v/a profile's s_ddot jumps at its switches (unbounded jerk) and at its two ends (from
    the start state and to rest). Averaged with edge padding, as the first version did, the
    guess kept a_max at its last node, where the plan must be at rest: the last interval's
    dynamics row was off by 30 (scaled) and IPOPT's cold solve spent ~45 iterations on steps of
    1e-7 before it reached that state. Padded with the states the profile is really in before
    (its own start speed) and after (rest), every row of the guess holds to the discretisation
    error; measured once (2026-12-15) over the six benchmark paths, with the coarse stage
    solved once instead of re-centred: 678 -> 426 IPOPT iterations in all, same durations.
    """
    T0 = warm.duration
    w = float(width)
    m = int(round(w / (T0 / samples)))
    if m < 2:
        return warm
    h = w / m
    t = -w + h * np.arange(int(math.ceil((T0 + 2 * w) / h)) + 1)
    _, sd_w, sdd = warm(np.clip(t, 0.0, T0))
    sdd[(t < 0.0) | (t > T0)] = 0.0
    sd0 = float(sd_w[0])  # the profile's own start speed (t[0] < 0 is clipped to 0)
    # window centred on each output time: averages over [t - w/2, t + w/2)
    sdd = np.convolve(sdd, np.ones(m) / m, mode="valid")
    sd = sd0 + np.concatenate([[0.0], np.cumsum((sdd[1:] + sdd[:-1]) * (h / 2))])
    sd = np.maximum(sd, 0.0)
    s = np.concatenate([[0.0], np.cumsum((sd[1:] + sd[:-1]) * (h / 2))])
    if not s[-1] > 0.0:
        return warm
    c = length / s[-1]
    tt = h * np.arange(s.size)
    prof = (s * c, sd * c, sdd * c)

    def smooth(tq):
        return tuple(np.interp(tq, tt, q) for q in prof)
    smooth.duration = float(tt[-1])
    return smooth


def _guess_along(positions, u0, u1):
    """Warm starts for forward kinematics along a stroke motion: the chart point interpolated
    linearly in the stroke-progress fraction (good enough for Newton, which then converges)."""
    d = np.asarray(positions)
    span = d[-1] - d[0]
    denom = float(np.dot(span, span))
    frac = np.clip((d - d[0]) @ span / denom, 0.0, 1.0) if denom > 0 else np.zeros(d.shape[0])
    return u0[None, :] + frac[:, None] * (u1 - u0)[None, :]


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

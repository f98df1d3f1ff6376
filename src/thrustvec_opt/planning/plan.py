"""The plan of a path: its time parameterisation before the ruckig pass, and how it is made to
hold its limits between its nodes.

* :class:`Plan` - the result (the v/a optimum, the plan's profile, its ratios on the dense
  re-sampling), sampled at the control ticks by :meth:`Plan.ticks`;
* :func:`force_limited_va` - the v/a optimum with the force rows (``f_max``);
* :func:`va_plan` - the v/a profile with its limits lowered at the nodes until they hold
  between them (``jerk=False``);
* :func:`jerk_plan` - the jerk stage, refined the same way against the acceptance test of a plan
  (:func:`~thrustvec_opt.planning.acceptance.plan_ratios`).

:meth:`~thrustvec_opt.planning.planner.Planner.parameterise` runs them after its checks of the
path and the start.
"""
from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass

import numpy as np

from ..native import va as va_check
from ..util.resources import check_memory
from .acceptance import DENSE_BLOCK, LIMIT_TOLERANCE, PLAN_TOLERANCE, dense_ratios, plan_ratios
from .forces import ForceModel
from .jerk import TimeProfile, intervals_for, sample_time_profile, solve_jerk
from .limits import AXES, ActuatorLimits, PlanningError
from .reachability import solve_force_limited
from .start import StartState, start_rates
from .topp import ToppResult, topp_solver
from .warm_start import profile_guess, va_guess

__all__ = ["Plan", "force_limited_va", "va_plan", "jerk_plan", "check_ticks", "QUICK_SAMPLES", "BYTES_PER_TICK",
           "BYTES_PER_DENSE_SAMPLE"]

#: Samples per jerk-stage interval of the refinement rounds' quick look at the plan (the full
#: re-sampling, ``dense`` per tick, decides; see :func:`jerk_plan`).
QUICK_SAMPLES = 16
#: Peak memory per control tick of emitting and verifying a path plan [bytes]: the ticks and
#: their stroke derivatives, ruckig's pass, the forward kinematics, the path deviation and the
#: trajectory's own arrays (~130 B), and an export of it. Measured 2026-12-18 on a 10 mm/s coning
#: manoeuvre of 293352 ticks at 2 kHz: ``follow`` 0.7 kB per tick above the imports, ``thrustvec
#: export`` (its JSON) 0.9 kB; with slack.
BYTES_PER_TICK = 2000
#: Ticks of :meth:`Plan.ticks` sampled at a time (memory bounded by the block, ~30 MB).
TICK_BLOCK = 100_000
#: Peak memory per sample of the dense re-sampling [bytes], of which one block
#: (:data:`~thrustvec_opt.planning.acceptance.DENSE_BLOCK`) is held at a time (measured ~550 B).
BYTES_PER_DENSE_SAMPLE = 700


def check_ticks(duration: float, rate: float, max_samples: int, what: str, *, memory: bool = True) -> int:
    """Refuse a plan of ``duration`` [s] whose ticks exceed ``max_samples`` or would not fit in memory.

    Parameters
    ----------
    duration : float
        The plan's duration [s], or a lower bound of it (the v/a optimum's).
    rate : float
        Control rate [Hz].
    max_samples : int
        Largest number of ticks allowed.
    what : str
        Names the plan in the message (``"path 'coning' at s=0 rad (...): the jerk-limited plan"``).
    memory : bool
        Also check the memory of emitting the ticks (default True; False for a plan that is not
        emitted, the v/a-only ``parameterise(jerk=False)``).

    Returns
    -------
    int
        The number of ticks, ceil(duration rate) + 1.

    Raises
    ------
    PlanningError
        More than ``max_samples`` ticks (``constraint="samples"``).
    ResourceLimitError
        With ``memory``, when emitting and verifying them (:data:`BYTES_PER_TICK` per tick and one
        dense block) would need more than half the available memory; names the control rate that
        would fit.
    """
    ticks = int(math.ceil(duration * rate - 1e-9)) + 1
    if ticks > max_samples:
        raise PlanningError(f"{what} takes {duration:.6g} s, {ticks} ticks at {rate:g} Hz (more than "
                            f"{max_samples}): raise the limits or lower the control rate", constraint="samples")
    if not memory:
        return ticks
    fixed = DENSE_BLOCK * BYTES_PER_DENSE_SAMPLE

    def fits(budget):
        if budget <= fixed:
            return f"a machine with more memory (the dense check alone holds ~{fixed / 2**20:.0f} MB)"
        return f"a control rate of at most {(budget - fixed) / BYTES_PER_TICK / duration:.3g} Hz or higher limits"
    check_memory(ticks * BYTES_PER_TICK + fixed,
                 f"{what} takes {duration:.6g} s: emitting and verifying its {ticks} ticks at {rate:g} Hz", fits)
    return ticks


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

    def ticks(self, dt: float):
        """The plan sampled at the control ticks k ``dt``, k = 0 .. ceil(duration / dt).

        Only for a jerk-limited plan (``profile`` a :class:`~thrustvec_opt.planning.jerk.TimeProfile`).

        Parameters
        ----------
        dt : float
            Control tick [s].

        Returns
        -------
        t : ndarray [N]
            Tick times [s].
        s : ndarray [N]
            Path parameters [rad] (the last tick's at or past the profile's end: its end state).
        strokes : ndarray [N, 2]
            Strokes (d2, d3) [m].
        velocity : ndarray [N, 2]
            Stroke velocities [m/s].
        acceleration : ndarray [N, 2]
            Stroke accelerations [m/s^2].
        chart : ndarray [N, 2]
            Chart points u of the planned attitudes (dimensionless).
        """
        prof = self.profile
        n = int(math.ceil(prof.duration / dt - 1e-9)) + 1
        t = np.arange(n) * dt
        s = np.empty(n)
        strokes, vel, acc, chart = (np.empty((n, 2)) for _ in range(4))
        # TICK_BLOCK ticks at a time: the path's jets and the stroke jets of all ticks at once
        # were ~300 B per tick at the peak (300 MB at 10^6 ticks) for 80 B of results
        for i0 in range(0, n, TICK_BLOCK):
            i1 = min(i0 + TICK_BLOCK, n)
            sb, sd, sdd, _ = sample_time_profile(prof, t[i0:i1])
            P = self.bound.sample(sb)
            s[i0:i1] = sb
            strokes[i0:i1] = P.d
            vel[i0:i1] = P.dd * sd[:, None]
            acc[i0:i1] = P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]
            chart[i0:i1] = P.u
        return t, s, strokes, vel, acc, chart


def force_limited_va(samples, va: ToppResult, state: StartState, limits: ActuatorLimits, forces: ForceModel, *,
                     describe=None, coefficients=None) -> ToppResult:
    """The v/a optimum with the force rows (:func:`~thrustvec_opt.planning.reachability.solve_force_limited`).

    Parameters
    ----------
    samples : PathSamples
        The v/a stage's grid (s [rad] and the stroke derivatives).
    va : ToppResult
        The v/a optimum without forces on that grid (the passes start from it).
    state : StartState
        The start (s_dot [rad/s]).
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2] and f_max [N].
    forces : ForceModel
        The force model.
    describe : callable, optional
        ``describe(s [rad]) -> str``: names a path point in an error message.
    coefficients : (A, B, C, D), optional
        ``forces.coefficients(samples)``, when the caller has them.

    Returns
    -------
    ToppResult
        The force-limited v/a optimum on the grid (duration [s]); its ``solve_time`` [s]
        includes ``va``'s.

    Raises
    ------
    PlanningError
        No force-feasible profile (as :func:`~thrustvec_opt.planning.reachability.solve_force_limited`).
    """
    t0 = time.perf_counter()
    coeffs = forces.coefficients(samples) if coefficients is None else coefficients
    x, passes = solve_force_limited(samples.s, samples.dd, samples.ddd, limits, coeffs, va.b,
                                    b_start=state.speed**2, describe=describe)
    h = np.diff(samples.s)
    rb = np.sqrt(np.maximum(x, 0.0))
    t = np.concatenate([[0.0], np.cumsum(2.0 * h / (rb[:-1] + rb[1:]))])
    return ToppResult(samples.s, x, (x[1:] - x[:-1]) / (2 * h), t, False,
                      va.solve_time + time.perf_counter() - t0,
                      f"{va.status} + force limits ({passes} passes)")


def va_plan(bound, samples, va: ToppResult, state: StartState, limits: ActuatorLimits, *, scheme: str = "collocation",
            sub: int = 8, rounds: int = 12) -> tuple[ToppResult, dict, int]:
    """The v/a plan: ``va`` re-solved with its limits lowered at nodes until it holds them between them.

    The v/a profile is checked at ``sub`` points per segment; where it exceeds v_max or a_max,
    both nodes of the segment get their limit scaled by 1 / (ratio (1 + 1e-6)) and the v/a stage
    is solved again, up to ``rounds`` times. The check points' stroke derivatives are computed
    once (compiled second-order stroke jets, kept per path object: :func:`_check_points`), each
    round's ratios are one C loop (:func:`thrustvec_opt.native.va.ratios`) and the re-solves share
    the grid's checks and rows (:func:`~thrustvec_opt.planning.topp.topp_solver`).

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism.
    samples : PathSamples
        The v/a stage's grid (``bound.sample`` of its nodes s [rad]).
    va : ToppResult
        The v/a optimum on that grid.
    state : StartState
        The start (s_dot [rad/s]; the plan starts at b = s_dot^2).
    limits : ActuatorLimits
        The actuators' v_max [m/s] and a_max [m/s^2].
    scheme : str
        Discretisation of the v/a stage (:func:`~thrustvec_opt.planning.topp.solve_topp`).
    sub : int
        Check points per segment (default 8).
    rounds : int
        Most re-solves (default 12).

    Returns
    -------
    profile : ToppResult
        The v/a plan (never shorter than ``va``) [s].
    ratios : dict
        Its largest ``"v_max"`` and ``"a_max"`` ratio at the check points (worst axis; dimensionless).
    refinements : int
        Re-solves it took.

    Raises
    ------
    PlanningError
        Still over a limit by more than ``LIMIT_TOLERANCE`` after ``rounds`` re-solves
        (``constraint="between nodes"``), or as :func:`~thrustvec_opt.planning.topp.solve_topp`.
    """
    path = bound.path
    n = samples.s.size - 1
    kv = np.ones(n + 1)
    ka = np.ones(n + 1)
    lim_v = np.asarray(limits.v_max)
    lim_a = np.asarray(limits.a_max)
    # the check points are the same in every round: their stroke derivatives are computed once
    # (and kept per path, see _check_points)
    ds, dd, ddd = _check_points(bound, samples, sub)
    resolve = None  # the re-solves share the grid's checks and rows (topp_solver)
    for it in range(rounds + 1):
        rv, ra = va_check.ratios(va.b, va.a, ds, dd, ddd, lim_v, lim_a)
        worst = max(float(rv.max()), float(ra.max()))
        ratios = {"v_max": float(rv.max()), "a_max": float(ra.max())}
        if worst <= 1.0 + LIMIT_TOLERANCE or it == rounds:
            break
        for r, scale in ((rv, kv), (ra, ka)):
            over = np.flatnonzero(r > 1.0 + LIMIT_TOLERANCE)
            f = 1.0 / (r[over] * (1.0 + 1e-6))
            # each index once per line (flatnonzero): np.minimum.at's result, without its slow loop
            scale[over] = np.minimum(scale[over], scale[over] * f)
            scale[over + 1] = np.minimum(scale[over + 1], scale[over + 1] * f)
        if resolve is None:
            resolve = topp_solver(samples, scheme=scheme, describe=path.describe)
        va = resolve(limits, b_start=state.speed**2, v_scale=kv, a_scale=ka)
    if worst > 1.0 + LIMIT_TOLERANCE:
        raise PlanningError(f"{path.describe(0.0)}: the v/a profile exceeds its limits between the nodes by "
                            f"{worst - 1:.3g} after {rounds} refinements (raise grid)", constraint="between nodes")
    return va, ratios, it


#: path -> {(geometry parameters, nodes, sub): (nodes s, ds, d', d'')} of :func:`va_plan`'s check points
_CHECK_JETS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _check_points(bound, samples, sub: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`va_plan`'s check points: ``sub + 1`` per segment of ``samples``, s_k + (i / sub) h_k.

    Returns their offsets s - s_k [rad] (n x (sub + 1)) and d' [m/rad], d'' [m/rad^2] there
    (n (sub + 1) x 2, segment by segment; :func:`_check_jets`). Kept per path object for the
    package's own paths (whose points are fixed when made; a user's path class may hold state),
    up to 10^6 check points and for the last 4 (geometry, grid) pairs: a path planned again (new
    limits, another start) on the same grid has the same check points, and the kept grid must
    equal ``samples.s`` exactly.
    """
    path = bound.path
    n = samples.s.size - 1
    own = type(path).__module__ == "thrustvec_opt.planning.path" and n * (sub + 1) <= 10**6
    key = (tuple(bound.mechanism.geometry.parameters), n, int(sub))
    if own:
        hit = _CHECK_JETS.get(path, {}).get(key)
        if hit is not None and np.array_equal(hit[0], samples.s):
            return hit[1:]
    frac = np.arange(sub + 1) / sub
    # s_k + (i / sub) h_k, segment by segment (the same operations per element as gathering
    # the nodes and steps point by point, without the gathers)
    s = samples.s[:-1, None] + frac[None, :] * np.diff(samples.s)[:, None]
    ds = s - samples.s[:-1, None]
    dd, ddd = _check_jets(bound, samples, s.ravel())
    if own:
        for a in (ds, dd, ddd):
            a.flags.writeable = False  # shared between calls
        kept = _CHECK_JETS.setdefault(path, {})
        if len(kept) >= 4:  # a sweep of many geometries along one path keeps only the last few
            del kept[next(iter(kept))]
        kept[key] = (samples.s.copy(), ds, dd, ddd)
    return ds, dd, ddd


def _check_jets(bound, samples, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """d' [m/rad] and d'' [m/rad^2] at the check points s [rad] of :func:`va_plan` (m per segment, in order).

    Compiled: a check point that is a node of ``samples`` (s_k + 0 h_k is s_k, and s_k + h_k is
    s_{k+1} in floating point wherever the subtraction h_k = s_{k+1} - s_k is exact) takes the
    node's derivatives, the others the second-order stroke jets
    (:func:`thrustvec_opt.native.va.jets2`, the same numbers as ``bound.sample``'s); without a
    compiler every point goes through ``bound.sample`` (the CasADi VM).
    """
    if va_check.va_library() is None:
        P = bound.sample(s)
        return P.dd, P.ddd
    n = samples.s.size - 1
    m = s.size // n
    grid = s.reshape(n, m)
    params = bound.mechanism.geometry.parameters
    dd, ddd = np.empty((n, m, 2)), np.empty((n, m, 2))
    # column 0 is s_k + 0 h_k = s_k; the last column is s_k + h_k, s_{k+1} where that rounds to it
    dd[:, 0], ddd[:, 0] = samples.dd[:-1], samples.ddd[:-1]
    dd[:, -1], ddd[:, -1] = samples.dd[1:], samples.ddd[1:]
    inner = grid[:, 1:-1].ravel()
    u, u1, u2, _ = bound.path.jets(inner)
    d1, d2 = va_check.jets2(params, u, u1, u2)
    dd[:, 1:-1], ddd[:, 1:-1] = d1.reshape(n, m - 2, 2), d2.reshape(n, m - 2, 2)
    for col, nodes in ((0, samples.s[:-1]), (m - 1, samples.s[1:])):
        off = np.flatnonzero(grid[:, col] != nodes)
        if off.size:
            u, u1, u2, _ = bound.path.jets(grid[off, col])
            dd[off, col], ddd[off, col] = va_check.jets2(params, u, u1, u2)
    return dd.reshape(-1, 2), ddd.reshape(-1, 2)


def jerk_plan(bound, va: ToppResult, state: StartState, limits: ActuatorLimits, plan_limits: ActuatorLimits, *,
              rate: float, dense: int, intervals: int | None = None, forces: ForceModel | None = None,
              max_rounds: int = 16, max_samples: int | None = None, progress=None, warm=None,
              deadline: float = math.inf) -> Plan:
    """The jerk-limited plan of a path, refined until it holds its limits between its nodes.

    The jerk stage (:func:`~thrustvec_opt.planning.jerk.solve_jerk`, limits at every node and
    interval middle) from :func:`~thrustvec_opt.planning.warm_start.va_guess` (through a coarse
    solve on a quarter of the intervals from 120 on), then checked on :func:`dense_ratios`
    (first :data:`QUICK_SAMPLES` per interval, then ``dense`` per tick); where a limit is
    exceeded between two nodes it is lowered at both by twice the measured excess and the stage
    re-solved (warm), up to ``max_rounds`` times, until :func:`~thrustvec_opt.planning.acceptance.plan_ratios`
    accepts it.

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism (s [rad]).
    va : ToppResult
        The v/a optimum (with ``f_max``, the force-limited one): the start guess and the
        default number of intervals.
    state : StartState
        s_dot [rad/s] and s_ddot [rad/s^2] at the start; the plan ends at rest.
    limits : ActuatorLimits
        The actuators' limits (the contract; v_max [m/s], a_max [m/s^2], j_max [m/s^3], f_max [N]).
    plan_limits : ActuatorLimits
        The limits planned with (:func:`~thrustvec_opt.planning.margins.planning_limits`).
    rate : float
        Control rate [Hz] (the dense re-sampling's tick).
    dense : int
        Samples per control tick of the dense re-sampling.
    intervals : int, optional
        Time intervals N of the jerk stage (default :func:`~thrustvec_opt.planning.jerk.intervals_for`).
    forces : ForceModel, optional
        The force model; required with ``limits.f_max``.
    max_rounds : int
        Most re-solves with lowered limits (default 16).
    max_samples : int, optional
        Largest number of control ticks: the first solve's plan is checked by
        :func:`check_ticks` before anything is sampled per tick (default: no check).
    progress : object, optional
        Told what is being done: ``progress.stage(what, total, unit)`` and
        ``progress.update(count)`` (the planner's progress bar; default none).
    warm : TimeProfile, optional
        A feasible profile to start from instead of the v/a optimum (the slow plan of
        :mod:`.fallback`); the coarse solve is then skipped.
    deadline : float
        ``time.monotonic()`` [s] after which no IPOPT solve goes on (default never; see
        :func:`~thrustvec_opt.planning.jerk.solve_jerk`).

    Returns
    -------
    Plan
        The jerk-limited plan; ``ratios`` against the actuators' limits, ``refinements`` the
        re-solves, ``solve_time`` [s] the v/a stage's and every jerk-stage solve's.

    Raises
    ------
    PlanningError
        A start state above what ruckig can reproduce (the planning limit, by more than
        ``PLAN_TOLERANCE``), a jerk stage without a feasible profile, a plan still over a
        limit between its nodes after ``max_rounds`` re-solves (names the limit and the path point),
        or more than ``max_samples`` ticks.
    ResourceLimitError
        A plan whose ticks would not fit in memory (:func:`check_ticks`).
    KeyboardInterrupt
        On SIGINT during the work (within about a second). SIGTERM goes to
        the handler in place: the CLI's ends the command with status 143, Python's default
        ends the process.
    """
    path = bound.path
    st = state
    dt = 1.0 / rate
    n = intervals or intervals_for(va.duration, limits)
    phase = min(a / j for a, j in zip(plan_limits.a_max, plan_limits.j_max))
    start = warm
    warm = va_guess(va, path.length, phase, st) if start is None else profile_guess(start)

    def jets(s):
        P = bound.sample(np.clip(s, 0.0, path.length))
        return P.dd, P.ddd, P.dddd

    force_model = None
    if limits.f_max is not None:
        def force_model(s):
            return forces.coefficients(bound.sample(np.clip(s, 0.0, path.length)))
    plim = plan_limits
    # the start state is fixed, and a running plan hands it over at its own limits to its
    # solver's tolerance (measured: a cruise at v_max, 1e-9 over): node 0's v/a limits admit
    # it, or the NLP is infeasible, and the refinement may lower them only down to it (the
    # actuators' limits were checked up front and the emitted motion is verified against them)
    vel, acc = start_rates(bound, st)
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
                f"ruckig's margin at {rate:g} Hz, ruckig_margins): start at most 1 + {PLAN_TOLERANCE:g} of it",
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
    if progress is not None:
        progress.stage("jerk stage", max_rounds + 2 + (n >= 120), "solves")
    if n >= 120 and start is None:
        # coarse to fine: a solve on a quarter of the intervals is cheap and a much better
        # start for the fine one than the v/a profile (measured: about half the total time)
        nc = max(40, int(math.ceil(n / 80)) * 20)
        coarse = solve_jerk(jets, plim, warm, length=path.length, intervals=nc, sd_start=st.speed,
                            sdd_start=st.acceleration, describe=path.describe, midpoints=True,
                            force_model=force_model, recentre=1, scales=scales_for(nc), deadline=deadline)
        solve_time += coarse.solve_time
        warm = profile_guess(coarse)
        if progress is not None:
            progress.update(1)
    prof = solve_jerk(jets, plim, warm, length=path.length, intervals=n, sd_start=st.speed,
                      sdd_start=st.acceleration, describe=path.describe, midpoints=True,
                      force_model=force_model, near=n >= 120 or start is not None, scales=scales,
                      deadline=deadline)
    solve_time += prof.solve_time
    if max_samples is not None:
        # the optimum of the first solve: the refinement only lowers limits, so the plan is never
        # shorter than this (a true bound of what the emission would need)
        check_ticks(prof.duration, rate, max_samples, f"{path.describe(0.0)}: the jerk-limited plan")
    for rnd in range(max_rounds + 1):
        if progress is not None:
            progress.update(1)
        # a quick look at QUICK_SAMPLES per interval first: while it finds an excess, it is what
        # the limits are lowered by; only a plan it passes pays for the full re-sampling,
        # which alone decides (so the quick look changes the cost, never the verdict)
        per = dense_ratios(bound, prof, plim, dt, dense, forces=forces, per_interval=QUICK_SAMPLES)
        ok, worst, ratios = plan_ratios(per, plim, limits)
        if ok:
            full = None
            if progress is not None:
                m = max(int(math.ceil(prof.duration / dt)) * dense, n * 4) + 1
                progress.stage("dense check of the plan", m, "samples")
                full = progress.update
            per = dense_ratios(bound, prof, plim, dt, dense, forces=forces, progress=full)
            ok, worst, ratios = plan_ratios(per, plim, limits)
            if progress is not None and not ok:
                progress.stage("jerk stage", max_rounds + 1 - rnd, "solves")
        if ok:
            return Plan(bound, va, prof, ratios, rnd, n, solve_time)
        if rnd == max_rounds:
            break
        for q, name in enumerate(("v_max", "a_max", "j_max", "f_max")[:len(scales)]):
            r = per[name]
            # what plan_ratios() accepts: the plan's limits to PLAN_TOLERANCE and the actuators' to
            # LIMIT_TOLERANCE (ruckig's margin can be below PLAN_TOLERANCE: a plan between the
            # two was never lowered and the rounds repeated the same solve)
            accept = np.minimum(1.0 + PLAN_TOLERANCE, (1.0 + LIMIT_TOLERANCE) * np.asarray(
                limits.field(name)) / np.asarray(plim.field(name)))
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
        if force_model is not None:
            # at rest at the end the force row is the constant D(L): lowered below it, the NLP
            # has no solution (the static need itself was checked before any solve)
            rest = np.abs(force_model(np.array([path.length]))[3][0]) / np.asarray(plim.f_max)
            scales[3][-1] = np.maximum(scales[3][-1], rest * (1.0 + 1e-9))
        prof = solve_jerk(jets, plim, warm, length=path.length, intervals=n, sd_start=st.speed,
                          sdd_start=st.acceleration, scales=scales, previous=prof, describe=path.describe,
                          midpoints=True, force_model=force_model, deadline=deadline)
        solve_time += prof.solve_time
    name = max(per, key=lambda q: per[q].max())
    k = int(np.unravel_index(np.argmax(per[name]), per[name].shape)[0])
    raise PlanningError(f"the jerk-limited plan still exceeds {name} between its nodes by {worst - 1:.3g} after "
                        f"{max_rounds} refinements near {path.describe(float(prof.s[k]))}", constraint=name,
                        s=float(prof.s[k]))

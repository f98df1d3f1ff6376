"""The slow plan: a jerk-limited motion along a path that is feasible by construction.

When the jerk stage's solvers end without a plan (an iteration budget, a local infeasibility, a
refinement that does not settle, a plan ruckig does not reproduce), that is no proof that the
request is infeasible. From rest it never is for the kinematic limits: along a path with
bounded stroke derivatives d', d'', d''' every limit is met at a low enough speed, because
slowing a motion down by a factor k in time divides the stroke velocities by k, the
accelerations by k^2 and the jerks by k^3 *exactly*:

    v = d' s_dot,  a = d' s_ddot + d'' s_dot^2,  j = d' s_dddot + 3 d'' s_dot s_ddot + d''' s_dot^3.

:func:`slow_plan` builds such a motion and proves it on the planner's own dense re-sampling:

1. path-space limits (V, A, J) [rad/s, rad/s^2, rad/s^3] from the largest |d'|, |d''|, |d'''|
   along the path (:func:`path_limits`): V |d'| <= v_max, A |d'| + V^2 |d''| <= a_max, and the
   jerk in the same way, per axis;
2. ruckig's time-optimal one-dimensional motion in s under (V, A, J), from the start state to
   rest at the end, as an exact piecewise-cubic :class:`~.jerk.TimeProfile` (:func:`s_curve`);
3. the dense re-sampling of the plan (:func:`~.acceptance.dense_ratios`, ``dense`` samples per
   control tick, exact path derivatives); from rest, the plan slowed by the factor that the
   measured ratios call for (k = max(r_v, r_a^1/2, r_j^1/3), exact by the scaling above) and,
   with a force limit, by the factor each dense sample's force needs (f = A s_ddot + B s_dot^2
   + C s_dot + D, whose dynamic part shrinks with k; the static part D is what the path needs
   at vanishing speed);
4. checked once more on the dense re-sampling; only a plan that holds every limit is returned.

What it refuses, it refuses for a cause that is true and checked: a force limit that the path
needs to hold even at vanishing speed (the static force D, or at a rest end the force at rest,
exceeds f_max: :func:`static_force_need`, naming the path point and the actuator), or a moving
start from which the slow motion cannot be made to hold the limits.

The slow plan is feasible, not time-optimal; the planner uses it as the start of one more
jerk-stage solve and returns it only when that solve fails too, saying so in the trajectory's
notes (``docs/planning.md``, "The fallback chain").
"""
from __future__ import annotations

import math
import time

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from ..util.interrupt import checkpoint
from .acceptance import DENSE_BLOCK, LIMIT_TOLERANCE, dense_ratios, plan_ratios
from .jerk import TimeProfile, sample_time_profile
from .limits import AXES, ActuatorLimits, PlanningError
from .margins import FORCE_MARGIN

__all__ = ["path_limits", "s_curve", "slow_plan", "slowed", "static_force_need", "refuse_static_force", "SLOW",
           "PATH_SAMPLES"]

#: ``TimeProfile.status`` of a slow plan.
SLOW = "slow plan (feasible by construction)"
#: Samples along the path of the largest stroke derivatives (:func:`path_limits`); the dense
#: re-sampling of the plan decides, this only sets the first guess.
PATH_SAMPLES = 4001
#: Samples of the quick look at the slow plan that sets its time factor before the full dense
#: re-sampling decides.
ESTIMATE_SAMPLES = 40_000
#: Safety factor on the path-space limits of the first guess (dimensionless).
FIRST_GUESS = 0.98


def path_limits(samples, limits: ActuatorLimits) -> tuple[float, float, float]:
    """Path-space limits under which any motion along the sampled path holds the stroke limits.

    Parameters
    ----------
    samples : PathSamples
        The path sampled along s [rad] (``dd``, ``ddd``, ``dddd``: d', d'', d''' [m/rad^k]).
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3].

    Returns
    -------
    (V, A, J) : tuple of float
        Largest |s_dot| [rad/s], |s_ddot| [rad/s^2] and |s_dddot| [rad/s^3] such that at every
        sample and per axis V D1 <= v_max, A D1 + V^2 D2 <= a_max and
        J D1 + 3 V A D2 + V^3 D3 <= j_max, with D_k the largest |d^(k)| along the path (half
        of a_max and a third of j_max kept for the curvature terms, then
        :data:`FIRST_GUESS`); all positive and finite.

    Raises
    ------
    PlanningError
        When no positive finite limits follow from the samples (non-finite stroke
        derivatives; ``constraint="solver"``).
    """
    tiny = 1e-300
    d1 = np.max(np.abs(samples.dd), axis=0)
    d2 = np.max(np.abs(samples.ddd), axis=0)
    d3 = np.max(np.abs(samples.dddd), axis=0)
    v, a, j = (np.asarray(limits.field(n), dtype=float) for n in ("v_max", "a_max", "j_max"))
    V = float(np.min(np.minimum.reduce([v / np.maximum(d1, tiny), np.sqrt(a / (2 * np.maximum(d2, tiny))),
                                        np.cbrt(j / (3 * np.maximum(d3, tiny)))])))
    A = float(np.min((a - d2 * V**2) / np.maximum(d1, tiny)))
    # the cross term 3 V A d'' takes at most a third of j_max
    A = min(A, float(np.min(j / (9 * np.maximum(d2 * V, tiny)))))
    J = float(np.min((j - 3 * V * A * d2 - d3 * V**3) / np.maximum(d1, tiny)))
    V, A, J = (FIRST_GUESS * x for x in (V, A, J))
    if not all(math.isfinite(x) and x > 0.0 for x in (V, A, J)):
        raise PlanningError(f"no path-space limits for the slow plan (V={V!r}, A={A!r}, J={J!r} from the path's "
                            "stroke derivatives)", constraint="solver")
    return V, A, J


def s_curve(length: float, V: float, A: float, J: float, speed: float = 0.0, acceleration: float = 0.0
            ) -> TimeProfile:
    """ruckig's time-optimal motion of s from (0, ``speed``, ``acceleration``) to rest at ``length``.

    Parameters
    ----------
    length : float
        Path length [rad] (> 0).
    V, A, J : float
        Limits of |s_dot| [rad/s], |s_ddot| [rad/s^2], |s_dddot| [rad/s^3].
    speed, acceleration : float
        s_dot [rad/s] and s_ddot [rad/s^2] at the start (default at rest). A start above V or
        A is braked by ruckig's brake profile first.

    Returns
    -------
    TimeProfile
        The motion as constant-jerk phases (at most 9: ruckig's brake phases and its seven),
        status :data:`SLOW`; nodes at the phase boundaries (not equally spaced).

    Raises
    ------
    PlanningError
        ruckig finds no motion (``constraint="solver"``).
    """
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [float(speed)], [float(acceleration)]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [float(length)], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [float(V)], [float(A)], [float(J)]
    traj = Trajectory(1)
    res = Ruckig(1).calculate(inp, traj)
    if res not in (Result.Working, Result.Finished):
        raise PlanningError(f"ruckig finds no one-dimensional motion along the path ({res}; V={V:.6g} rad/s, "
                            f"A={A:.6g} rad/s^2, J={J:.6g} rad/s^3)", constraint="solver")
    prof = traj.profiles[0][0]
    # the brake phases (a start above V or A) and then the profile's own, the empty ones dropped
    phases = [(dt, jk) for part in (prof.brake, prof) for dt, jk in zip(part.t, part.j) if dt > 0.0]
    durations = [dt for dt, _ in phases]
    jerks = [jk for _, jk in phases]
    t = np.concatenate([[0.0], np.cumsum(durations)])
    # the nodes re-integrated from the start with ruckig's phase jerks, so that the cubics are
    # continuous to rounding; the end is the exact rest state at the path's end
    s, sd, sdd = [0.0], [float(speed)], [float(acceleration)]
    for dt, jk in zip(durations, jerks):
        s.append(s[-1] + sd[-1] * dt + sdd[-1] * dt**2 / 2 + jk * dt**3 / 6)
        sd.append(sd[-1] + sdd[-1] * dt + jk * dt**2 / 2)
        sdd.append(sdd[-1] + jk * dt)
    end_error = max(abs(s[-1] - length) / length, abs(sd[-1]) / max(V, 1e-300), abs(sdd[-1]) / max(A, 1e-300))
    if not end_error < 1e-6:
        raise PlanningError(f"ruckig's one-dimensional motion does not end at rest at the path's end (relative "
                            f"error {end_error:.3g})", constraint="solver")
    s[-1], sd[-1], sdd[-1] = float(length), 0.0, 0.0
    return TimeProfile(t, np.asarray(s), np.asarray(sd), np.asarray(sdd), np.asarray(jerks, dtype=float), 0.0, SLOW)


def _forward(profile: TimeProfile) -> bool:
    """Whether a profile's nodes stay on [0, L] and never move backwards (between the nodes
    :func:`~.acceptance.check_profile`, in every dense re-sampling, checks the same)."""
    L = float(profile.s[-1])
    return bool(np.min(profile.sd) >= 0.0 and np.max(profile.s) <= L * (1.0 + 1e-12)
                and np.min(profile.s) >= 0.0)


def slowed(profile: TimeProfile, k: float) -> TimeProfile:
    """``profile`` run ``k`` times slower (t -> k t): s_dot / k, s_ddot / k^2, s_dddot / k^3.

    Parameters
    ----------
    profile : TimeProfile
        A profile from rest (a moving start would not stay the same start state).
    k : float
        Time factor (>= 1, dimensionless).

    Returns
    -------
    TimeProfile
        The slowed profile (same path parameters at the nodes).
    """
    return TimeProfile(profile.t * k, profile.s.copy(), profile.sd / k, profile.sdd / k**2, profile.sigma / k**3,
                       profile.solve_time, profile.status, profile.iterations)


def static_force_need(bound, forces, f_max, *, samples: int = PATH_SAMPLES, at_rest_ends=(True, True),
                      path_samples=None, coefficients=None):
    """The force the path needs at vanishing speed, and where it exceeds ``f_max``.

    Moving slowly, an actuator supplies the static load along the path and the Coulomb
    friction against the motion: the coefficient D of f = A s_ddot + B s_dot^2 + C s_dot + D
    (:meth:`~.forces.ForceModel.coefficients`). At rest (the end, and a start at rest) the
    friction carries no load and the actuator holds the static load alone: the force of
    :meth:`~.forces.ForceModel.actuator_forces` at zero velocity and acceleration, the model of
    the acceptance test of every emitted sample.

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism (s [rad]).
    forces : ForceModel
        The force model.
    f_max : sequence of float
        Per-axis force limit [N].
    samples : int
        Points along the path (default :data:`PATH_SAMPLES`).
    at_rest_ends : (bool, bool)
        Whether the start and the end are at rest (default both).
    path_samples : PathSamples, optional
        The path already sampled from s = 0 to its length (the planner's v/a grid), instead of
        ``samples`` new points.
    coefficients : (A, B, C, D), optional
        The force coefficients at ``path_samples`` (:meth:`~.forces.ForceModel.coefficients`),
        when the caller has them.

    Returns
    -------
    ratio : float
        The largest static need / f_max along the path and at the rest ends (dimensionless).
    where : (float, int, str)
        s [rad], axis index and ``"moving"`` or ``"at rest"`` of that largest need.
    """
    P = bound.sample(np.linspace(0.0, bound.path.length, samples)) if path_samples is None else path_samples
    s = P.s
    D = (forces.coefficients(P) if coefficients is None else coefficients)[3]
    fm = np.asarray(f_max, dtype=float)[None, :]
    r = np.abs(D) / fm
    k = np.unravel_index(int(np.argmax(r)), r.shape)
    best = (float(r[k]), (float(s[k[0]]), int(k[1]), "moving"))
    for end, rest in zip((0, -1), at_rest_ends):
        if not rest:
            continue
        f = forces.actuator_forces(P.u[[end]], np.zeros((1, 2)), np.zeros((1, 2)))[0]
        rr = np.abs(f) / fm[0]
        ax = int(np.argmax(rr))
        if rr[ax] > best[0]:
            best = (float(rr[ax]), (float(s[end]), ax, "at rest"))
    return best


def refuse_static_force(bound, forces, f_max, *, moving: bool = False, path_samples=None,
                        coefficients=None) -> None:
    """Refuse a force limit below the static need of the path (:func:`static_force_need`):
    no motion along it, however slow, holds the limit there.

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism (s [rad]).
    forces : ForceModel
        The force model.
    f_max : sequence of float
        Per-axis force limit the plan is made with [N] (the actuators' less the planning margin).
    moving : bool
        The start is moving (then only the end is a rest end; default False).
    path_samples, coefficients : optional
        As :func:`static_force_need`.

    Raises
    ------
    PlanningError
        ``constraint="f_max[dN]"``, naming the path point, the actuator, the ratio and whether
        the need is at rest or at vanishing speed.
    """
    ratio, (s_at, axis, how) = static_force_need(bound, forces, f_max, at_rest_ends=(not moving, True),
                                                 path_samples=path_samples, coefficients=coefficients)
    if ratio >= 1.0:
        what = ("at rest (the static load; friction carries none at rest)" if how == "at rest"
                else "at vanishing speed (the static load and the Coulomb friction against the motion)")
        raise PlanningError(
            f"{bound.path.describe(s_at)}: actuator {AXES[axis]} needs {ratio:.6g} x f_max[{AXES[axis]}] {what}, "
            f"f_max less the planning margin {FORCE_MARGIN:g}: no motion along this path, however slow, holds the "
            "force limit there", constraint=f"f_max[{AXES[axis]}]", s=s_at)


def _force_factor(bound, profile: TimeProfile, forces, f_plan, dt: float, dense: int,
                  samples: int | None = None) -> float:
    """The time factor k after which every dense sample of ``profile`` run k times slower holds
    ``f_plan``: per sample |D| + |A s_ddot + B s_dot^2| / k^2 + |C s_dot| / k <= f_plan (the
    triangle inequality: a bound on the slowed force; k < 1 where the profile may run faster).
    Infinite where |D| alone exceeds it. ``samples``: at most that many (a quick look)."""
    m = max(int(math.ceil(profile.duration / dt)) * dense, 4 * (profile.t.size - 1)) + 1
    if samples is not None:
        m = min(m, samples + 1)
    step = profile.duration / (m - 1)
    fm = np.asarray(f_plan, dtype=float)[None, :]
    x_min = math.inf
    for i0 in range(0, m, DENSE_BLOCK):
        t = np.arange(i0, min(i0 + DENSE_BLOCK, m)) * step
        s, sd, sdd, _ = sample_time_profile(profile, t)
        A, B, C, D = forces.coefficients(bound.sample(s))
        X = np.abs(A * sdd[:, None] + B * (sd**2)[:, None])
        Y = np.abs(C * sd[:, None])
        room = fm - np.abs(D)
        if np.any(room <= 0.0):
            return math.inf
        # the largest x = 1/k with X x^2 + Y x <= room (x <= 1)
        disc = np.sqrt(Y**2 + 4.0 * X * room)
        with np.errstate(divide="ignore"):
            x = 2.0 * room / (Y + disc)   # the positive root, rationalised: exact at X = 0 too
        x_min = min(x_min, float(np.min(x)))
        checkpoint()
    return 1.0 / x_min if x_min > 0.0 else math.inf   # x_min = inf: no dynamic force at all, k = 0


def _first_slow_profile(bound, state, plan_limits: ActuatorLimits, forces) -> TimeProfile:
    """The slow plan before its scaling: the static force need refused (with ``forces``), ruckig's
    motion of s under :func:`path_limits`, refused from a moving start it cannot stop within the path."""
    path = bound.path
    moving = bool(state.speed or state.acceleration)
    if forces is not None:
        refuse_static_force(bound, forces, plan_limits.f_max, moving=moving)
    V, A, J = path_limits(bound.sample(np.linspace(0.0, path.length, PATH_SAMPLES)), plan_limits)
    prof = s_curve(path.length, V, A, J, state.speed, state.acceleration)
    if moving and not _forward(prof):
        # ruckig's motion brakes past the end and comes back: under these limits the start
        # cannot stop within the path (not a proof: the path-space limits are conservative)
        raise PlanningError(
            f"{path.describe(0.0)}: from the start state (s_dot={state.speed:.6g} rad/s, s_ddot="
            f"{state.acceleration:.6g} rad/s^2) the slow plan cannot brake to rest within the path (its motion "
            f"would run {float(np.max(prof.s)) - path.length:.3g} rad past the end and back)",
            constraint="start state", s=0.0)
    return prof


def slow_plan(bound, state, limits: ActuatorLimits, plan_limits: ActuatorLimits, *, rate: float, dense: int,
              forces=None, verify: bool = True, start: TimeProfile | None = None):
    """A jerk-limited profile of ``bound`` that holds every limit on the dense re-sampling.

    See the module doc for the construction.

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism (s [rad]).
    state : StartState
        s_dot [rad/s] and s_ddot [rad/s^2] at the start; the plan ends at rest.
    limits : ActuatorLimits
        The actuators' limits (v_max [m/s], a_max [m/s^2], j_max [m/s^3], f_max [N]).
    plan_limits : ActuatorLimits
        The limits planned with (the actuators' less ruckig's margins).
    rate : float
        Control rate [Hz] of the dense re-sampling.
    dense : int
        Samples per control tick of the dense re-sampling.
    forces : ForceModel, optional
        The force model (with ``limits.f_max``).
    verify : bool
        Decide on the full dense re-sampling (default True); False: only the quick look of
        :data:`ESTIMATE_SAMPLES` samples (a start point for a solve, not a plan to emit).
    start : TimeProfile, optional
        The profile an earlier call with ``verify=False`` returned for the same request: its
        construction and quick look are not repeated, only the full re-sampling (and the
        scaling it calls for) remains.

    Returns
    -------
    profile : TimeProfile
        The slow profile (status :data:`SLOW`; nodes at its phase boundaries).
    ratios : dict
        Its largest |quantity| / limit per limit and axis on the dense re-sampling (the quick
        look without ``verify``), against the actuators' limits (keys ``"v_max[d2]"``, ...).
    solve_time : float
        Wall time of the construction [s].

    Raises
    ------
    PlanningError
        A force limit the path needs even at vanishing speed (``constraint="f_max[dN]"``,
        naming the path point: a true cause, :func:`static_force_need`), a moving start from
        which the slow motion does not hold the limits or cannot stop within the path
        (``constraint="start state"``), or a slow plan that still exceeds a limit after its
        scaling (``constraint="slow plan"``: a force peak between the static need's samples).
    """
    t0 = time.perf_counter()
    path = bound.path
    dt = 1.0 / rate
    moving = bool(state.speed or state.acceleration)
    with_forces = forces is not None and limits.f_max is not None
    if start is not None:
        prof = start
    else:
        prof = _first_slow_profile(bound, state, plan_limits, forces if with_forces else None)
    quick = ESTIMATE_SAMPLES // max(prof.t.size - 1, 1)
    ratios: dict = {}
    for rnd in range(2 if start is not None else 0, 6):
        # the time factor from a quick look (ESTIMATE_SAMPLES in all), then the full dense
        # re-sampling decides (and, where it finds a peak the quick look missed, sets the factor);
        # from a moving start nothing can be scaled: one look, the full one when verifying
        full = rnd >= 2 or (moving and verify)
        if full and not verify:
            return prof, ratios, time.perf_counter() - t0
        per = dense_ratios(bound, prof, plan_limits, dt, dense, forces=forces if with_forces else None,
                           per_interval=None if full else quick)
        ok, worst, ratios = plan_ratios(per, plan_limits, limits)
        if moving:
            if ok or not verify:
                return prof, ratios, time.perf_counter() - t0
            break
        # from rest the ratios scale exactly with the time factor: the factor that puts the
        # worst of them at 1 (below 1 a faster plan: the first guess keeps a margin)
        rv, ra, rj = (float(per[n].max()) for n in ("v_max", "a_max", "j_max"))
        k = max(rv, math.sqrt(ra), math.cbrt(rj))
        if with_forces:
            k = max(k, _force_factor(bound, prof, forces, plan_limits.f_max, dt, dense,
                                     None if full else ESTIMATE_SAMPLES))
        if full and ok and 0.999 <= k:
            return prof, ratios, time.perf_counter() - t0
        if not (math.isfinite(k) and k > 0.0):
            break
        if not (0.999 <= k <= 1.0):
            prof = slowed(prof, k * (1.0 + 1e-6))
    name = max(per, key=lambda q: per[q].max())
    raise PlanningError(f"{path.describe(0.0)}: the slow plan from the start state (s_dot={state.speed:.6g} rad/s, "
                        f"s_ddot={state.acceleration:.6g} rad/s^2) still exceeds {name} by {worst - 1:.3g} "
                        f"(beyond {LIMIT_TOLERANCE:g})", constraint="start state" if moving else "slow plan")

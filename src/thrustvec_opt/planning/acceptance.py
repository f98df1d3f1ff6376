"""The acceptance test: what a plan and an emitted trajectory must hold before they are returned.

The contract (``docs/planning.md``): every returned trajectory is within
:data:`PATH_TOLERANCE_DEG` of its path and of its plan, within (1 + :data:`LIMIT_TOLERANCE`) of
every actuator limit on the dense re-sampling of its plan, inside the workspace, and its ticks
hold the limits to :data:`EMITTED_TOLERANCE`. Nothing in between: what fails is re-planned by the
caller, then refused with a :class:`~thrustvec_opt.planning.limits.PlanningError`.

* Of a plan: :func:`dense_ratios` (the re-sampling ``dense`` times per control tick with the
  exact path derivatives, per jerk-stage interval) and :func:`plan_ratios` (the verdict against
  the planning and the actuators' limits).
* Of the emitted samples: :func:`tick_ratios` (finite differences of the ticks and ruckig's
  samples between them, the stroke range) and :class:`AcceptanceTest` (those, the workspace,
  the forces and the deviation from the path, then the
  :class:`~thrustvec_opt.planning.trajectory.Trajectory`).
"""
from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..model import attitude
from ..native import dense as native_dense
from ..util.interrupt import checkpoint
from .deviation import path_deviation
from .forces import ForceModel
from .jerk import sample_time_profile
from .limits import AXES, ActuatorLimits, PlanningError
from .trajectory import Trajectory, Verification, axes_and_euler, forward_blocks
from .workspace import WorkspaceModel

__all__ = ["AcceptanceTest", "dense_ratios", "check_profile", "plan_ratios", "tick_ratios", "PATH_TOLERANCE_DEG",
           "LIMIT_TOLERANCE", "PLAN_TOLERANCE", "EMITTED_TOLERANCE", "CERTIFY_TOLERANCE", "DENSE_BLOCK"]

#: A returned trajectory is within this angle of its path and of its plan [deg].
PATH_TOLERANCE_DEG = 1e-6
#: ... and within (1 + this) of every limit on the dense re-sampling of its plan.
LIMIT_TOLERANCE = 1e-9
#: The plan may exceed the limits it is planned with (the actuators' less ruckig's margins,
#: :func:`~thrustvec_opt.planning.margins.ruckig_margins`) by this much between its nodes; ruckig
#: then certifies every tick.
PLAN_TOLERANCE = 1e-6
#: The emitted samples (finite differences of the ticks, ruckig's samples between them, the
#: forces) may exceed a limit by this much [relative]: a direct ruckig motion saturates its
#: limits to its own rounding.
EMITTED_TOLERANCE = 1e-6
#: Largest distance [m] of ruckig's tick from the planned one for a plan to count as reproduced
#: (:meth:`~thrustvec_opt.planning.enforce.Certificate.ok`).
CERTIFY_TOLERANCE = 5e-9


# ----------------------------------------------------------------------------- the plan
#: Samples of the dense re-sampling evaluated at a time (:func:`dense_ratios`): ~0.5 kB each at
#: the peak (the path's jets and stroke derivatives, the profile, the three quantities), so a
#: block costs ~50 MB and ~0.2 s instead of the whole re-sampling at once (measured 2026-12-18:
#: 1.47e6 samples of a 147 s plan at 1 kHz, 450 MB in one batch).
DENSE_BLOCK = 100_000
#: Threads of the compiled dense re-sampling's C loop (at most; one per
#: :data:`DENSE_THREAD_SAMPLES` samples of a block): the machine's usable cores, up to 4.
DENSE_THREADS = max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                           else (os.cpu_count() or 1)))
#: Fewest samples of a block per thread of the compiled dense re-sampling (below, a thread's
#: start costs more than its share: ~20000 samples take ~4 ms).
DENSE_THREAD_SAMPLES = 20_000


#: Largest backward path speed [relative to the profile's largest s_dot] a profile may have
#: between its nodes (a solver meets its s_dot >= 0 bound only at the nodes, to its tolerance).
BACKWARD_TOLERANCE = 1e-6


def check_profile(profile, describe=None) -> None:
    """Refuse a jerk-stage profile that is not one: non-finite values, a duration <= 0, or a
    motion that leaves [0, L] or runs backwards along the path.

    Parameters
    ----------
    profile : TimeProfile
        The profile (t [s], s [rad], s_dot [rad/s], s_ddot [rad/s^2], sigma [rad/s^3]).
    describe : callable, optional
        ``describe(s [rad]) -> str``: names the path's start in the message.

    Raises
    ------
    PlanningError
        ``constraint="solver"``: the solver returned non-finite node values or a non-positive
        duration, or a profile whose path speed is negative somewhere (the smallest s_dot of
        every interval's quadratic, below -:data:`BACKWARD_TOLERANCE` x its largest) or whose
        nodes leave [0, L]: a motion past the path's end and back, which sampling (s clipped
        to [0, L]) would otherwise hide (a failed solve, never a plan to sample).
    """
    parts = (profile.t, profile.s, profile.sd, profile.sdd, profile.sigma)
    where = describe(0.0) if describe else "the path"
    if all(np.all(np.isfinite(p)) for p in parts) and profile.duration > 0.0:
        # s_dot(tau) = sd + sdd tau + sigma tau^2 / 2 on each interval: its minimum at an end or
        # at tau* = -sdd / sigma (sigma > 0)
        h = np.diff(profile.t)
        sd0, sdd0, sg = profile.sd[:-1], profile.sdd[:-1], profile.sigma
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(sg > 0.0, np.clip(-sdd0 / sg, 0.0, h), 0.0)
        inner = sd0 + sdd0 * tau + sg * tau**2 / 2
        lowest = float(min(np.min(inner), np.min(profile.sd)))
        scale = float(np.max(np.abs(profile.sd))) or 1.0
        length = float(profile.s[-1])
        if lowest >= -BACKWARD_TOLERANCE * scale and float(np.min(profile.s)) >= -1e-9 * length \
                and float(np.max(profile.s)) <= length * (1.0 + 1e-9):
            return
        raise PlanningError(f"{where}: the jerk stage's solver ({profile.status}) returned a profile that runs "
                            f"backwards along the path (s_dot down to {lowest:.3g} rad/s) or leaves it (s in "
                            f"[{float(np.min(profile.s)):.6g}, {float(np.max(profile.s)):.6g}] of [0, "
                            f"{length:.6g}] rad): no plan", constraint="solver", s=0.0)
    raise PlanningError(f"{where}: the jerk stage's solver ({profile.status}) returned a profile with "
                        f"non-finite values or a duration of {profile.duration!r} s: the solve failed",
                        constraint="solver", s=0.0)


def dense_ratios(bound, profile, limits: ActuatorLimits, dt: float, dense: int, *, forces: ForceModel | None = None,
                 per_interval: int | None = None, progress=None) -> dict:
    """Largest |v|, |a|, |j| (and |f|) / ``limits`` per interval of a jerk-limited ``profile``.

    Sampled ``dense`` times per control tick (the contract's re-sampling), or at
    ``per_interval`` samples per interval when that is fewer (the refinement rounds' quick
    look), with the exact stroke derivatives of the path; at least four samples per interval.
    Evaluated :data:`DENSE_BLOCK` samples at a time (memory bounded by the block, not the plan).

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism.
    profile : TimeProfile
        The plan s(t) [rad] on its time intervals.
    limits : ActuatorLimits
        The limits to compare with: v_max [m/s], a_max [m/s^2], j_max [m/s^3] (and f_max [N]).
    dt : float
        Control tick [s].
    dense : int
        Samples per control tick.
    forces : ForceModel, optional
        The force model; with it and ``limits.f_max`` the forces are compared too.
    per_interval : int, optional
        Samples per interval of the quick look (at least 4).
    progress : callable, optional
        ``progress(samples)``: called after each block with the number of samples it held.

    Returns
    -------
    dict
        ``"v_max"``, ``"a_max"``, ``"j_max"`` (and ``"f_max"``): ndarray [N, 2] of the largest
        ratio per interval and axis (dimensionless; the sample on the next node is counted in
        the interval too).

    Raises
    ------
    PlanningError
        A profile with non-finite values or a duration <= 0 (:func:`check_profile`).
    """
    check_profile(profile, bound.path.describe)
    n = profile.t.size - 1
    m = max(int(math.ceil(profile.duration / dt)) * dense, n * 4) + 1
    if per_interval is not None:
        m = min(m, n * max(per_interval, 4) + 1)
    step = profile.duration / (m - 1)
    names = ["v_max", "a_max", "j_max"]
    with_forces = limits.f_max is not None and forces is not None
    if with_forces:
        names.append("f_max")
    lims = {name: np.asarray(limits.field(name))[None, :] for name in names}
    if not with_forces and native_dense.dense_available():
        return _dense_ratios_native(bound, profile, limits, m, step, n, progress)
    out = {name: np.zeros((n, 2)) for name in names}
    prev = -1  # the interval of the last sample of the previous block
    for i0 in range(0, m, DENSE_BLOCK):
        i1 = min(i0 + DENSE_BLOCK, m)
        # the samples of np.linspace(0, duration, m), a block at a time (the same numbers)
        t = np.arange(i0, i1) * step
        if i1 == m:
            t[-1] = profile.duration
        s, sd, sdd, sddd = sample_time_profile(profile, t)
        P = bound.sample(s)
        quantities = [P.dd * sd[:, None], P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None],
                      P.dd * sddd[:, None] + 3 * P.ddd * (sd * sdd)[:, None] + P.dddd * (sd**3)[:, None]]
        if with_forces:
            A, B, C, D = forces.coefficients(P)
            quantities.append(A * sdd[:, None] + B * (sd**2)[:, None] + C * sd[:, None] + D)
        # samples are sorted in time: the interval of each, the runs of one interval in the block
        # (per-interval maxima by one reduceat), and the first sample of each interval, which is
        # counted in the interval before too (a sample on a node belongs to both; one just past
        # it only errs towards tightening)
        k = np.clip(np.searchsorted(profile.t, t, side="right") - 1, 0, n - 1)
        runs = np.flatnonzero(np.diff(k, prepend=k[0] - 1))
        opened = runs[(k[runs] != np.concatenate([[prev], k[runs[1:] - 1]])) & (k[runs] > 0)]
        for name, q in zip(names, quantities):
            r = np.abs(q) / lims[name]
            o = out[name]
            o[k[runs]] = np.maximum(o[k[runs]], np.maximum.reduceat(r, runs, axis=0))
            o[k[opened] - 1] = np.maximum(o[k[opened] - 1], r[opened])
        prev = int(k[-1])
        if progress is not None:
            progress(i1 - i0)
        checkpoint()
    return out


def _dense_ratios_native(bound, profile, limits: ActuatorLimits, m: int, step: float, n: int, progress) -> dict:
    """:func:`dense_ratios` without forces in the planner library's C (``native.dense``): per
    block, the profile's cubics in C, the path's jet in numpy, then the stroke jets, the three
    quantities and their per-interval maxima in one C loop (no temporaries per quantity). The
    same samples, formulas and node rule as the numpy code below it (the tests compare them).

    The C loop (~0.2 us per sample, the stroke jets' kernel) runs on :data:`DENSE_THREADS`
    threads, each on a contiguous part of the block with its own maxima (ctypes releases the
    GIL; the kernel keeps its work on the stack), merged by ``np.maximum``: a maximum does not
    depend on the order, so the result is the one-thread result exactly (NaN kept). The path's
    jet stays in the calling thread (a ChartPath may evaluate CasADi)."""
    prof = profile
    lim = np.concatenate([np.asarray(limits.field(q), float) for q in ("v_max", "a_max", "j_max")])
    params = tuple(bound.mechanism.geometry.parameters)
    workers = max(1, min(DENSE_THREADS, int(math.ceil(min(m, DENSE_BLOCK) / DENSE_THREAD_SAMPLES))))
    outs = [np.zeros((n, 6)) for _ in range(workers)]
    pool = ThreadPoolExecutor(workers) if workers > 1 else None
    prev = -1
    try:
        for i0 in range(0, m, DENSE_BLOCK):
            i1 = min(i0 + DENSE_BLOCK, m)
            s, sd, sdd, sddd, k = native_dense.profile_sample(prof.t, prof.s, prof.sd, prof.sdd, prof.sigma, i0,
                                                              i1 - i0, step, prof.duration, i1 == m)
            jets = bound.jets(s)
            del s
            cuts = np.linspace(0, i1 - i0, workers + 1).astype(int)

            def part(w, jets=jets, sd=sd, sdd=sdd, sddd=sddd, k=k, cuts=cuts, prev=prev):
                a, b = cuts[w], cuts[w + 1]
                if a < b:
                    native_dense.dense_ratios_block(params, *(x[a:b] for x in jets), sd[a:b], sdd[a:b], sddd[a:b],
                                                    k[a:b], int(k[a - 1]) if a else prev, lim, outs[w])
            if pool is None:
                part(0)
            else:
                for f in [pool.submit(part, w) for w in range(workers)]:
                    f.result()
            prev = int(k[-1])
            if progress is not None:
                progress(i1 - i0)
            checkpoint()
    finally:
        if pool is not None:
            pool.shutdown(wait=True)
    out = outs[0]
    for o in outs[1:]:
        np.maximum(out, o, out=out)   # NaN-propagating, order-independent
    return {"v_max": out[:, 0:2].copy(), "a_max": out[:, 2:4].copy(), "j_max": out[:, 4:6].copy()}


def plan_ratios(per: dict, plan_limits: ActuatorLimits, limits: ActuatorLimits) -> tuple[bool, float, dict]:
    """The verdict on a plan's :func:`dense_ratios` (measured against ``plan_limits``).

    The contract is the actuators' limits to 1 + :data:`LIMIT_TOLERANCE`; ruckig's margins need
    only hold to :data:`PLAN_TOLERANCE` of themselves (IPOPT meets its node limits to its own
    tolerance, ~1e-8).

    Parameters
    ----------
    per : dict
        :func:`dense_ratios` against ``plan_limits``: name -> ndarray [N, 2].
    plan_limits : ActuatorLimits
        The limits the plan was made with (the actuators' less the margins).
    limits : ActuatorLimits
        The actuators' limits.

    Returns
    -------
    ok : bool
        Whether the plan is accepted.
    worst : float
        Its largest ratio to ``plan_limits`` (dimensionless).
    ratios : dict
        Its largest ratio to the actuators' limits per limit and axis, ``"v_max[d2]"``, ...
        (dimensionless).
    """
    worst = max(float(per[name].max()) for name in per)
    ratios = {f"{name}[{ax}]": float(per[name][:, j].max()) * plan_limits.field(name)[j] / limits.field(name)[j]
              for name in per for j, ax in enumerate(AXES)}
    ok = max(ratios.values()) <= 1.0 + LIMIT_TOLERANCE and worst <= 1.0 + PLAN_TOLERANCE
    return ok, worst, ratios


# ----------------------------------------------------------------------------- the emitted samples
def tick_ratios(emitted, limits: ActuatorLimits, dt: float, geometry) -> dict:
    """Largest |v|, |a|, |j| / limit of emitted samples, and their use of the stroke range.

    v, a and j by finite differences of the ticks (independent of ruckig's own reports), v
    and a also at ruckig's samples between the ticks.

    Parameters
    ----------
    emitted : EnforcedSamples
        The ticks and ruckig's dense samples (:class:`~thrustvec_opt.planning.enforce.EnforcedSamples`).
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    dt : float
        Control tick [s].
    geometry : Geometry
        Its ``stroke_min`` and ``stroke_max`` [m].

    Returns
    -------
    dict
        ``"v_max[d2]"``, ..., ``"j_max[d3]"`` and ``"stroke[d2]"``, ``"stroke[d3]"`` (the
        larger of d / stroke_max and d / stroke_min): dimensionless, <= 1 holds.
    """
    enforced = emitted
    ratios = {}
    # one finite difference at a time (all three at once held 48 B per tick, and their absolute values as much)
    fd = {"v_max": enforced.position, "a_max": enforced.velocity, "j_max": enforced.acceleration}
    direct = {"v_max": enforced.dense_velocity, "a_max": enforced.dense_acceleration, "j_max": None}
    for name in ("v_max", "a_max", "j_max"):
        lim = np.asarray(limits.field(name))
        diff = np.diff(fd[name], axis=0)
        np.abs(diff, out=diff)
        q = diff.max(axis=0, initial=0.0) / dt / lim
        del diff
        if direct[name] is not None:
            q = np.maximum(q, np.abs(direct[name]).max(axis=0, initial=0.0) / lim)
        for k, ax in enumerate(AXES):
            ratios[f"{name}[{ax}]"] = float(q[k])
    g = geometry
    for k, ax in enumerate(AXES):
        ratios[f"stroke[{ax}]"] = float(max(np.max(enforced.position[:, k]) / g.stroke_max,
                                            np.max(enforced.position[:, k] / g.stroke_min)))
    return ratios


@dataclass(frozen=True, eq=False)
class AcceptanceTest:
    """The acceptance test of emitted samples: passed, they become a verified :class:`Trajectory`.

    The constructor's parameters are the attributes.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism (forward kinematics, the stroke range, the trajectory's geometry).
    limits : ActuatorLimits
        The actuators' limits the samples must hold.
    rate : float
        Control rate [Hz] of the samples.
    dense : int
        Samples per control tick of the plan's re-sampling (reported in ``planned_verification``).
    workspace : WorkspaceModel
        The workspace the samples must stay in.
    forces : ForceModel, optional
        The force model, required when ``limits`` has ``f_max``.

    Raises
    ------
    PlanningError
        ``limits.f_max`` without a force model (``constraint="f_max"``).
    """

    mechanism: object
    limits: ActuatorLimits
    rate: float
    dense: int
    workspace: WorkspaceModel
    forces: ForceModel | None = None

    def __post_init__(self):
        if self.limits.f_max is not None and self.forces is None:
            raise PlanningError("limits with f_max need a ForceModel to be verified", constraint="f_max")

    def accept(self, emitted, chart, *, route: str, notes, planned_duration: float, planned_ratios, path_dev: float,
               track_dev: float, solve_time: float, margin=None) -> Trajectory:
        """Verify emitted samples and return them as a :class:`Trajectory`, or refuse them.

        The limits by :func:`tick_ratios`, the forces at the ticks (with ``f_max``) and the
        plan's own ratios combined, and the workspace by
        :meth:`~thrustvec_opt.planning.workspace.WorkspaceModel.scan` of ``chart`` (unless
        ``margin`` is given).

        Parameters
        ----------
        emitted : EnforcedSamples
            The ticks (strokes [m] and their rates) and ruckig's samples between them.
        chart : ndarray [N, 2]
            Chart points of the ticks (dimensionless), by forward kinematics.
        route : str
            How the motion was found (the trajectory's ``route``).
        notes : sequence of str
            What the planning did (the trajectory's ``notes``).
        planned_duration : float
            Duration of the plan [s].
        planned_ratios : dict or None
            The plan's ratios on its dense re-sampling (:func:`plan_ratios`); None for a
            direct ruckig motion.
        path_dev, track_dev : float
            Largest deviation of the ticks from the path and from the plan [deg].
        solve_time : float
            Wall time of the planning [s].
        margin : (float, str, float), optional
            (smallest workspace margin, its constraint, its time [s]) when already measured.

        Returns
        -------
        Trajectory
            The samples with their attitudes, ``verification`` and ``planned_verification``.

        Raises
        ------
        PlanningError
            A workspace margin below zero (names the constraint and the time), or a limit
            ratio above 1 + :data:`EMITTED_TOLERANCE` (the stroke range aside, which the
            workspace margins hold).
        """
        enforced, u = emitted, chart
        ratios = tick_ratios(enforced, self.limits, 1.0 / self.rate, self.mechanism.geometry)
        val, name, when = margin if margin is not None else self.workspace.scan(u, enforced.time)
        forces = None
        if self.limits.f_max is not None:
            forces = self.forces.actuator_forces(u, enforced.velocity, enforced.acceleration)
            for k, ax in enumerate(AXES):
                ratios[f"f_max[{ax}]"] = float(np.abs(forces[:, k]).max(initial=0.0) / self.limits.f_max[k])
        if planned_ratios:
            for key, r in planned_ratios.items():
                ratios[key] = max(ratios.get(key, 0.0), r)
        ver = Verification(ratios, val, name, when, int(enforced.time.size))
        over = {k: r for k, r in ratios.items() if r > 1.0 + EMITTED_TOLERANCE and not k.startswith("stroke")}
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

    def accept_plan(self, emitted, u_plan, s_plan, path, *, planned_duration: float, planned_ratios: dict,
                    solve_time: float, route: str, notes) -> Trajectory:
        """:meth:`accept` for the ticks of a path plan, after measuring them against the path.

        Every tick's attitude, by forward kinematics from its strokes, must lie within
        :data:`PATH_TOLERANCE_DEG` of the planned attitude at that tick and of the path.

        Parameters
        ----------
        emitted : EnforcedSamples
            The plan's tick states (and ruckig's samples between them).
        u_plan : ndarray [M, 2]
            The planned chart points at the ticks (the forward kinematics' start guesses; the
            last one is repeated where there are more ticks).
        s_plan : ndarray [M]
            The planned path parameters at the ticks [rad] (the last tick's beyond: the path's end).
        path : ChartPath
            The path.
        planned_duration : float
            Duration of the plan [s].
        planned_ratios : dict
            The plan's ratios on its dense re-sampling.
        solve_time : float
            Wall time of the planning [s].
        route : str
            The trajectory's ``route``.
        notes : sequence of str
            The trajectory's ``notes``.

        Returns
        -------
        Trajectory
            As :meth:`accept`, with the measured path and tracking deviations [deg].

        Raises
        ------
        PlanningError
            An emitted attitude more than :data:`PATH_TOLERANCE_DEG` off its plan or its path
            (``constraint="path deviation"``), or as :meth:`accept`.
        """
        enforced = emitted
        n = enforced.time.size
        m, ms = u_plan.shape[0], s_plan.size
        u = np.empty((n, 2))
        track = path_dev = np.float64(0.0)

        def guess(i0, i1):   # the planned chart points, the last one repeated past the plan's ticks
            return u_plan[np.minimum(np.arange(i0, i1), m - 1)]

        # a block at a time: the attitudes of every tick by forward kinematics, their angles to the
        # plan and to the path (the path deviation's Newton on all ticks at once held ~250 B per
        # tick of temporaries); np.maximum keeps a NaN, which the test below refuses
        for i0, i1, ub in forward_blocks(self.mechanism, enforced.position, guess, enforced.time):
            u[i0:i1] = ub
            axis = attitude.chart_to_axis(ub)
            track = np.maximum(track, attitude.angle_between(axis, attitude.chart_to_axis(guess(i0, i1))).max())
            idx = np.arange(i0, i1)
            sb = np.where(idx < ms, s_plan[np.minimum(idx, ms - 1)], path.length)
            path_dev = np.maximum(path_dev, path_deviation(path, axis, sb).max())
        track, path_dev = float(np.degrees(track)), float(np.degrees(path_dev))
        if not (track <= PATH_TOLERANCE_DEG and path_dev <= PATH_TOLERANCE_DEG):   # NaN fails too
            raise PlanningError(f"{path.describe(0.0)}: the emitted attitude is {max(track, path_dev):.3g} deg off its "
                                f"plan (tolerance {PATH_TOLERANCE_DEG:g} deg)", constraint="path deviation")
        return self.accept(enforced, u, route=route, notes=notes, planned_duration=planned_duration,
                           planned_ratios=planned_ratios, path_dev=path_dev, track_dev=track, solve_time=solve_time)

    def accept_direct(self, emitted, chart, margin, *, route: str, notes) -> Trajectory:
        """:meth:`accept` for a direct ruckig motion (its own geometric path: no deviation to measure).

        Parameters
        ----------
        emitted : EnforcedSamples
            ruckig's ticks and dense samples.
        chart : ndarray [N, 2]
            Chart points of the ticks (dimensionless).
        margin : (float, str, float)
            (smallest workspace margin, its constraint, its time [s]), measured on the ticks and
            between them (:func:`~thrustvec_opt.planning.point_to_point.leaves_workspace`).
        route : str
            The trajectory's ``route``.
        notes : sequence of str
            The trajectory's ``notes``.

        Returns
        -------
        Trajectory
            As :meth:`accept`; its planned duration is its own [s].

        Raises
        ------
        PlanningError
            As :meth:`accept`.
        """
        return self.accept(emitted, chart, route=route, notes=notes, planned_duration=float(emitted.time[-1]),
                           planned_ratios=None, path_dev=0.0, track_dev=0.0, solve_time=0.0, margin=margin)

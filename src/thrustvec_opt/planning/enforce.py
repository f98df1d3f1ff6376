"""ruckig at the control rate: the last gate of every trajectory (online pass, point to point).

* :func:`certify_ticks` - the planner's pass at the control rate: for every tick, ruckig
  (community edition; no position limits, no intermediate waypoints) starts from the *planned*
  state of the previous tick and targets the planned state of this one with
  ``minimum_duration`` = one tick; the verdict is how far ruckig lands from the plan. Starting
  from the plan, not from ruckig's own output, matters: the two agree to ~1e-11 m, but ruckig's
  fixed-duration profiles sit next to "blocked" duration intervals when the time-optimal
  connection of a tick takes almost exactly one tick (generic for a smooth plan), and a
  1e-13 m rounding difference then tips open-loop tracking into a lag it never recovers
  (measured: 0.027 m behind, 0.37 s late).
* :func:`enforce_limits` - that open-loop tracking (online ruckig fed the next planned tick),
  kept to show the above and for plans that are not the planner's.
* :func:`ruckig_motion` - ruckig's own time-optimal, time-synchronised motion to a target state
  (point to point, braking), computed once offline and sampled at the ticks and, for the
  verification, ``dense`` times per tick.

ruckig's result codes become :class:`~thrustvec_opt.planning.limits.PlanningError` with a
sentence (:func:`ruckig_message`), never a raw ``RuckigError`` or "-101 is not a valid Result".
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import ruckig

from ..util.interrupt import checkpoint
from .limits import AXES, ActuatorLimits, PlanningError

__all__ = ["EnforcedSamples", "Certificate", "certify_ticks", "enforce_limits", "ruckig_motion", "ruckig_to_rest",
           "concatenate", "ruckig_message", "numerical_failure", "NUMERICAL_FAILURES", "RETRY_TIGHTENING",
           "MAX_SAMPLES", "sample_ruckig"]

#: Largest number of control ticks a trajectory may have (refused up front beyond).
MAX_SAMPLES = 1_000_000
#: Relative tightenings of all of ruckig's limits with which :func:`certify_ticks` retries a tick
#: transition on which ruckig's own calculation failed (:func:`numerical_failure`). A profile
#: within tighter limits is within the actuators' too, so a retry that succeeds certifies the
#: transition; the plan keeps at least 5e-9 of v_max below them at 20 kHz (``ruckig_margins``).
#: Measured (2026-12-18): a 10 mm/s coning manoeuvre at 1 kHz, a cruise at 0.9999875 v_max, has
#: one tick (65796 of 146677) where ruckig 0.19's step 1 fails; a change of 5e-10 m/s in the
#: start velocity or of 1e-9 in v_max makes it succeed.
RETRY_TIGHTENING = (1e-9, 1e-7)

_MESSAGES = {
    -1: "ruckig reported an unclassified error",
    -100: "the input is invalid (a state outside the kinematic limits, or a non-finite value)",
    -101: "the trajectory would be longer than ruckig's 7e3 s limit (the limits are too small for this motion)",
    -102: "the positional limits cannot be met",
    -104: "a limit is zero",
    -110: "ruckig's calculation of the minimum-time profile of one axis failed (ErrorExecutionTimeCalculation: a "
          "numerical failure inside ruckig, seen with limits far out of scale with the distance and on rare "
          "near-degenerate inputs)",
    -111: "ruckig could not time-synchronise the axes (ErrorSynchronizationCalculation: a numerical failure "
          "inside ruckig)",
}


#: ruckig's exception texts (``RuckigError``; the input dump after "input:" left out) and their
#: sentences; ``{axis}`` is the axis of ruckig's "dof", ``{t}`` its synchronised duration [s].
_TEXTS = (
    (r"error in step 1, dof: (?P<dof>\d+)",
     "ruckig could not calculate the time-optimal profile of {axis} (step 1 of its algorithm failed: a numerical "
     "failure inside ruckig on these states, not a limit they violate)"),
    (r"error in step 2 in dof: (?P<dof>\d+) for t sync: (?P<t>\S+)",
     "ruckig could not stretch the profile of {axis} to the synchronised duration {t} s (step 2 of its algorithm "
     "failed: a numerical failure inside ruckig on these states, not a limit they violate)"),
    (r"error in time synchronization: (?P<t>\S+)",
     "ruckig could not find a duration common to both axes (its time synchronisation failed at {t} s)"),
    (r"zero limits conflict in step 1, dof: (?P<dof>\d+)",
     "a zero limit of {axis} leaves ruckig no profile to the target"),
    (r"zero limits conflict with other degrees of freedom",
     "a zero limit of one axis leaves ruckig no duration common to both axes"),
)
#: Result codes of ruckig's own numerical failures (not a property of the input): -110
#: (ErrorExecutionTimeCalculation, "error in step 1"), -111 (ErrorSynchronizationCalculation,
#: "error in step 2", "error in time synchronization").
NUMERICAL_FAILURES = (-110, -111)


def _axis(dof: str) -> str:
    k = int(dof)
    return f"axis {AXES[k]}" if 0 <= k < len(AXES) else f"degree of freedom {k}"


def ruckig_message(code) -> str:
    """A sentence for a ruckig result code or for the text of a ruckig exception.

    Parameters
    ----------
    code : int, ruckig.Result, Exception or str
        ruckig's result code (negative for an error), or a ``RuckigError`` (or its text, which
        begins with a newline and ends with a dump of ruckig's input after "input:").

    Returns
    -------
    str
        What the code or the error means, as a whole sentence: ruckig's known failures translated
        (the axis named d2 / d3), any other text in full without ruckig's input dump; an unknown
        result code as ``"ruckig failed with result code <code>"``.
    """
    if isinstance(code, (BaseException, str)):
        text = str(code)
        number = _code_of(text)
        if number is not None:
            return ruckig_message(number)
        for pattern, sentence in _TEXTS:
            m = re.search(pattern, text)
            if m:
                groups = m.groupdict()
                return sentence.format(axis=_axis(groups.get("dof", "0")), t=groups.get("t", ""))
        # the rest (ruckig's input checks: "target velocity 0.020000 of DoF 0 exceeds its maximum
        # velocity limit 0.010000."): the whole text up to the input dump, on one line, axes named
        body = " ".join(re.split(r"\binput:", text)[0].replace("[ruckig]", " ").split())
        body = re.sub(r"\bDoF (\d+)", lambda g: _axis(g.group(1)), body).rstrip(" :,")
        if not body:
            return "ruckig reported an error without a message"
        return f"ruckig rejected the state: {body}" + ("" if body.endswith(".") else ".")
    return _MESSAGES.get(int(code), f"ruckig failed with result code {int(code)}")


def numerical_failure(code) -> bool:
    """Whether a ruckig result code or exception is one of ruckig's own numerical failures.

    Parameters
    ----------
    code : int, ruckig.Result, Exception or str
        As :func:`ruckig_message`.

    Returns
    -------
    bool
        True for the result codes :data:`NUMERICAL_FAILURES` and for the exceptions of ruckig's
        steps 1 and 2 and of its time synchronisation: failures of ruckig's calculation on that
        input, which say nothing about whether the motion is feasible.
    """
    if isinstance(code, (BaseException, str)):
        text = str(code)
        number = _code_of(text)
        if number is not None:
            return number in NUMERICAL_FAILURES
        return bool(re.search(r"error in step [12]\b|error in time synchronization", text))
    return int(code) in NUMERICAL_FAILURES


#: ruckig.RuckigError derives from Exception (not RuntimeError) in ruckig 0.19; an unknown
#: result code surfaces as ValueError ("-101 is not a valid Result").
_RUCKIG_ERRORS = (getattr(ruckig, "RuckigError", RuntimeError), RuntimeError, ValueError)


def _code_of(exc) -> int | None:
    m = re.search(r"(-?\d+) is not a valid Result", str(exc))
    return int(m.group(1)) if m else None


def _why(exc: Exception) -> str:
    """One sentence for a ruckig exception (:func:`ruckig_message`): ruckig's text begins with a
    newline and ends with its input dump, and its first line alone was cut at "input:"."""
    return ruckig_message(exc)


@dataclass(frozen=True)
class EnforcedSamples:
    """Output of :func:`enforce_limits` / :func:`ruckig_motion`.

    ``time`` [N] s; ``position``, ``velocity``, ``acceleration``, ``jerk`` [N, 2] (SI) at the
    ticks; ``dense_time`` [M] and ``dense_*`` [M, 2]: ruckig's profile between the ticks (for
    :func:`ruckig_motion`; the online pass of a verified plan repeats the ticks there).
    The constructor's parameters are the attributes.

    Parameters
    ----------
    time : ndarray [N]
        Tick times [s], k dt from 0.
    position : ndarray [N, 2]
        Strokes (d2, d3) at the ticks [m].
    velocity : ndarray [N, 2]
        Stroke velocities at the ticks [m/s].
    acceleration : ndarray [N, 2]
        Stroke accelerations at the ticks [m/s^2].
    jerk : ndarray [N, 2]
        Mean stroke jerk over the tick ending at each sample [m/s^3] (0 at the first).
    dense_time : ndarray [M]
        Times of the dense samples [s] (``dense`` per tick for :func:`ruckig_motion`; the
        ticks themselves for :func:`enforce_limits`).
    dense_position, dense_velocity, dense_acceleration : ndarray [M, 2]
        Strokes [m], stroke velocities [m/s] and accelerations [m/s^2] at ``dense_time``.
    """

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    dense_time: np.ndarray
    dense_position: np.ndarray
    dense_velocity: np.ndarray
    dense_acceleration: np.ndarray


def _tick_jerk(acc: np.ndarray, dt: float) -> np.ndarray:
    """Mean jerk over the tick ending at each sample (0 at the first)."""
    j = np.zeros_like(acc)
    j[1:] = np.diff(acc, axis=0) / dt
    return j


def _configure(inp, limits):
    inp.max_velocity = list(limits.v_max)
    inp.max_acceleration = list(limits.a_max)
    inp.max_jerk = list(limits.j_max)
    inp.synchronization = ruckig.Synchronization.Time


def _check_state(v0, a0, limits, what="start"):
    for k, ax in enumerate(AXES):
        if not (math.isfinite(v0[k]) and math.isfinite(a0[k])):
            raise PlanningError(f"{what} state of {ax} is not finite (v={v0[k]!r} m/s, a={a0[k]!r} m/s^2)",
                                constraint="finite")
        if abs(v0[k]) > limits.v_max[k] * (1 + 1e-9):
            raise PlanningError(f"{what} velocity of {ax} {v0[k]:.6g} m/s exceeds v_max[{ax}] = "
                                f"{limits.v_max[k]:.6g} m/s", constraint=f"v_max[{ax}]")
        if abs(a0[k]) > limits.a_max[k] * (1 + 1e-9):
            raise PlanningError(f"{what} acceleration of {ax} {a0[k]:.6g} m/s^2 exceeds a_max[{ax}] = "
                                f"{limits.a_max[k]:.6g} m/s^2", constraint=f"a_max[{ax}]")


def enforce_limits(position, velocity, acceleration, limits: ActuatorLimits, dt: float, *, initial=None,
                   max_extra: float = 2.0) -> EnforcedSamples:
    """Run planned tick samples ([N, 2] each, SI, one per ``dt`` [s]) through online ruckig.

    ``initial`` = (p, v, a) [2] each: the actuators' state at the first tick (default: the first
    planned sample). After the last sample ruckig keeps the last one (at rest) as its target
    until it arrives. Open-loop tracking: the planner uses :func:`certify_ticks` instead (see the
    module doc for why).

    Parameters
    ----------
    position : array_like [N, 2]
        Planned strokes (d2, d3) at the ticks [m].
    velocity : array_like [N, 2]
        Planned stroke velocities [m/s] (the last one is taken as 0: every plan ends at rest).
    acceleration : array_like [N, 2]
        Planned stroke accelerations [m/s^2] (the last one is taken as 0).
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3] given to ruckig.
    dt : float
        Control tick [s].
    initial : (p, v, a), optional
        The actuators' state at the first tick, [2] each [m, m/s, m/s^2] (default: the first
        planned sample).
    max_extra : float
        ruckig must arrive within ``max_extra`` x N ticks (+ 10) (default 2).

    Returns
    -------
    EnforcedSamples
        ruckig's states at the ticks (N or more: until it arrives), the last one the final
        target at rest; the dense fields repeat the ticks.

    Raises
    ------
    PlanningError
        The initial state violates a limit, ruckig rejects a state (its message translated),
        or it does not settle within ``max_extra`` times the planned duration.
    """
    position = np.asarray(position, float)
    velocity = np.asarray(velocity, float)
    acceleration = np.asarray(acceleration, float)
    n = position.shape[0]
    otg = ruckig.Ruckig(2, dt)
    inp = ruckig.InputParameter(2)
    out = ruckig.OutputParameter(2)
    _configure(inp, limits)
    if initial is None:
        initial = (position[0], velocity[0], acceleration[0])
    p0, v0, a0 = (np.asarray(x, float).reshape(2) for x in initial)
    _check_state(v0, a0, limits)
    inp.current_position = p0.tolist()
    inp.current_velocity = v0.tolist()
    inp.current_acceleration = a0.tolist()
    tp, tv, ta = position.tolist(), velocity.tolist(), acceleration.tolist()
    # every plan ends at rest
    tv[-1] = [0.0, 0.0]
    ta[-1] = [0.0, 0.0]
    P = [p0.tolist()]
    V = [v0.tolist()]
    A = [a0.tolist()]
    limit_steps = int(math.ceil(n * max_extra)) + 10
    working, finished = ruckig.Result.Working, ruckig.Result.Finished
    k = 1
    while True:
        i = k if k < n else n - 1
        inp.target_position = tp[i]
        inp.target_velocity = tv[i]
        inp.target_acceleration = ta[i]
        inp.minimum_duration = dt if i < n - 1 else None
        try:
            res = otg.update(inp, out)
        except _RUCKIG_ERRORS as exc:
            why = _why(exc)
            raise PlanningError(f"ruckig rejected the planned state at tick {k} (t={k * dt:.6g} s): {why}",
                                constraint="ruckig") from None
        if res != working and res != finished:
            raise PlanningError(f"ruckig failed at tick {k} (t={k * dt:.6g} s): {ruckig_message(int(res))}",
                                constraint="ruckig")
        P.append(out.new_position)
        V.append(out.new_velocity)
        A.append(out.new_acceleration)
        out.pass_to_input(inp)
        k += 1
        if k >= n and res == finished:
            break
        if k > limit_steps:
            raise PlanningError(f"ruckig did not reach the final target within {max_extra} x the planned "
                                f"duration ({n * dt:.6g} s)", constraint="ruckig settling")
    Pa, Va, Aa = np.array(P), np.array(V), np.array(A)
    # ruckig ends within its own tolerance of the target (seen: 1e-10 m/s); the last sample is
    # the target itself, at rest
    gap = (np.max(np.abs(Pa[-1] - tp[-1])), np.max(np.abs(Va[-1])), np.max(np.abs(Aa[-1])))
    if gap[0] > 1e-9 or gap[1] > 0.1 * max(limits.a_max) * dt or gap[2] > 0.1 * max(limits.j_max) * dt:
        raise PlanningError(f"ruckig finished {gap[0]:.3g} m, {gap[1]:.3g} m/s, {gap[2]:.3g} m/s^2 away from the "
                            "final rest state", constraint="ruckig settling")
    Pa[-1], Va[-1], Aa[-1] = tp[-1], 0.0, 0.0
    time = np.arange(Pa.shape[0]) * dt
    return EnforcedSamples(time, Pa, Va, Aa, _tick_jerk(Aa, dt), time, Pa, Va, Aa)


@dataclass(frozen=True)
class Certificate:
    """What :func:`certify_ticks` found: ruckig's largest deviation from the plan over all tick
    transitions (position [m], velocity [m/s], acceleration [m/s^2]), the tick where the
    position deviation is largest, and the first tick ruckig refused (None: none).

    The constructor's parameters are the attributes.

    Parameters
    ----------
    position : float
        Largest |ruckig's stroke - planned stroke| over the ticks and axes [m].
    velocity : float
        Largest stroke-velocity deviation [m/s].
    acceleration : float
        Largest stroke-acceleration deviation [m/s^2].
    worst_tick : int
        Index of the tick with the largest position deviation.
    refused_tick : int or None
        First tick whose transition ruckig refused (the deviations cover the ticks before it);
        None when ruckig reproduced every transition.
    refused_reason : str
        ruckig's refusal as a sentence (:func:`ruckig_message`); empty without a refusal.
    retried : tuple of int
        Ticks on which ruckig's own calculation failed with the actuators' limits and that it
        reproduced with limits tightened by one of :data:`RETRY_TIGHTENING` (default none).
    retry_reason : str
        ruckig's first such failure as a sentence (default empty).
    """

    position: float
    velocity: float
    acceleration: float
    worst_tick: int
    refused_tick: int | None = None
    refused_reason: str = ""
    retried: tuple = ()
    retry_reason: str = ""

    def ok(self, position_tol: float, limits: ActuatorLimits, dt: float) -> bool:
        """Every transition reproduced within ``position_tol`` [m], and velocity and acceleration
        within 1e-5 v_max + position_tol / dt and 1e-3 a_max + position_tol / dt^2: what a
        position difference of ``position_tol`` means over one tick (near rest at 5 kHz a tick
        moves 3e-12 m and ruckig resolves its acceleration only to ~1e-3 m/s^2).

        Parameters
        ----------
        position_tol : float
            Largest accepted position deviation [m].
        limits : ActuatorLimits
            The limits the ticks were certified against (the smaller axis's v_max [m/s] and
            a_max [m/s^2] set the velocity and acceleration tolerances).
        dt : float
            Control tick [s].

        Returns
        -------
        bool
            True when no tick was refused and all three deviations are within their tolerances.
        """
        return (self.refused_tick is None and self.position <= position_tol
                and self.velocity <= 1e-5 * min(limits.v_max) + position_tol / dt
                and self.acceleration <= 1e-3 * min(limits.a_max) + position_tol / dt**2)


#: Ticks of :func:`certify_ticks` per chunk: made into ruckig's Python lists at a time, and
#: between two calls of its ``progress`` callback.
PROGRESS_TICKS = 10_000


def _make_otg(limits: ActuatorLimits, dt: float):
    otg = ruckig.Ruckig(2, dt)
    inp = ruckig.InputParameter(2)
    _configure(inp, limits)
    inp.minimum_duration = dt
    return otg, inp


def certify_ticks(position, velocity, acceleration, limits: ActuatorLimits, dt: float, *,
                  progress=None) -> Certificate:
    """ruckig's verdict on every transition of a planned tick sequence ([N, 2] each, SI).

    For each tick k, ruckig (``Synchronization.Time``, ``minimum_duration`` = one tick) starts
    from the planned state of tick k-1 and targets the planned state of tick k (the last one at
    rest); the result records how far its state after one tick is from the plan. A plan that
    respects v/a/j between its ticks is reached to ~1e-11 m. The planner emits the plan's own
    states once ruckig has certified every transition: emitting ruckig's outputs instead would
    inject that 1e-11 m rounding, which a third finite difference at 1 kHz (the export's check)
    amplifies into a jerk excursion of several per cent (measured). Where ruckig's own
    calculation fails (:func:`numerical_failure`: its step 1 or 2, on rare near-degenerate
    inputs), the transition is tried again with all limits tightened by :data:`RETRY_TIGHTENING`;
    only a transition that fails every time is refused.

    Parameters
    ----------
    position, velocity, acceleration : array_like [N, 2]
        The plan at the ticks: strokes (d2, d3) [m], their velocities [m/s] and accelerations
        [m/s^2]; the last velocity and acceleration are taken as 0 (the plan ends at rest).
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3] given to ruckig.
    dt : float
        Control tick [s].
    progress : callable, optional
        ``progress(ticks)``: called with the number of ticks done since its last call, every
        :data:`PROGRESS_TICKS` ticks (a progress bar's ``update``).

    Returns
    -------
    Certificate
        The largest deviations and the refused tick, if any (a refusal is recorded, not raised:
        the planner re-plans on it), and the ticks certified under tightened limits.
    """
    position = np.asarray(position, float)
    n = position.shape[0]
    otg, inp = _make_otg(limits, dt)
    out = ruckig.OutputParameter(2)
    vel = np.array(velocity, float)
    acc = np.array(acceleration, float)
    vel[-1] = 0.0
    acc[-1] = 0.0
    plan = (position, vel, acc)
    # ruckig's states after each tick, compared with the plan in numpy afterwards: the loop does
    # only what ruckig needs (the Python per tick was ~40 % of the pass); ruckig takes and gives
    # Python lists, made and collected a chunk of ticks at a time (a list per tick and state was
    # ~0.8 kB per tick held for the whole pass: 240 MB of a 2 kHz plan of 293352 ticks)
    got = np.empty((3, n, 2))
    got[:, 0] = position[0], vel[0], acc[0]
    update = otg.update
    working, finished = ruckig.Result.Working, ruckig.Result.Finished
    refused = None
    retried, retry_reason = [], ""
    m = n
    for c0 in range(1, n, PROGRESS_TICKS):
        c1 = min(c0 + PROGRESS_TICKS, n)
        tp, tv, ta = (q[c0 - 1:c1].tolist() for q in plan)
        gp, gv, ga = [], [], []
        for k in range(c0, c1):
            i = k - c0 + 1   # tick k in the chunk's lists (tick k - 1 at i - 1)
            inp.current_position, inp.current_velocity, inp.current_acceleration = tp[i - 1], tv[i - 1], ta[i - 1]
            inp.target_position, inp.target_velocity, inp.target_acceleration = tp[i], tv[i], ta[i]
            last = k == n - 1
            if last:
                inp.minimum_duration = None
            why = None
            try:
                res = update(inp, out)
            except _RUCKIG_ERRORS as exc:
                res, why = None, exc
            if res not in (working, finished) and numerical_failure(why if res is None else int(res)):
                first = why if res is None else int(res)
                res = _retry(inp, out, limits, dt, last)
                if res is not None:
                    retried.append(k)
                    retry_reason = retry_reason or ruckig_message(first)
                else:
                    res, why = None, first
            if res not in (working, finished):
                if last and _tiny_remainder(tp[i - 1], tv[i - 1], ta[i - 1], tp[i], limits, dt):
                    # ruckig's synchronisation fails on a sub-nanometre approach to rest
                    gp.append(tp[i])
                    gv.append(tv[i])
                    ga.append(ta[i])
                    continue
                refused = (k, ruckig_message(why if res is None else int(res)))
                break
            gp.append(out.new_position)
            gv.append(out.new_velocity)
            ga.append(out.new_acceleration)
        if gp:
            got[0, c0:c0 + len(gp)], got[1, c0:c0 + len(gp)], got[2, c0:c0 + len(gp)] = gp, gv, ga
        if refused is not None:
            m = refused[0]
            break
        if progress is not None:
            progress(c1 - c0)
        checkpoint()
    dev = [np.abs(got[q, :m] - plan[q][:m]).max(axis=1) for q in range(3)]
    worst = int(np.argmax(dev[0]))
    ep, ev, ea = (float(d.max()) for d in dev)
    extra = {"retried": tuple(retried), "retry_reason": retry_reason}
    if refused is not None:
        return Certificate(ep, ev, ea, worst, *refused, **extra)
    return Certificate(ep, ev, ea, worst, **extra)


def _retry(inp, out, limits: ActuatorLimits, dt: float, last: bool):
    """ruckig's result for ``inp`` with all limits tightened by each of :data:`RETRY_TIGHTENING`
    in turn (``out`` filled by the first that succeeds), or None when every one fails."""
    for eps in RETRY_TIGHTENING:
        f = 1.0 - eps
        tight = ActuatorLimits(*(tuple(x * f for x in limits.field(q)) for q in ("v_max", "a_max", "j_max")),
                               derived=True)
        otg, retry_inp = _make_otg(tight, dt)
        retry_inp.minimum_duration = None if last else dt
        retry_inp.current_position, retry_inp.current_velocity = inp.current_position, inp.current_velocity
        retry_inp.current_acceleration = inp.current_acceleration
        retry_inp.target_position, retry_inp.target_velocity = inp.target_position, inp.target_velocity
        retry_inp.target_acceleration = inp.target_acceleration
        try:
            res = otg.update(retry_inp, out)
        except _RUCKIG_ERRORS:
            continue
        if res in (ruckig.Result.Working, ruckig.Result.Finished):
            return res
    return None


def _tiny_remainder(p, v, a, target, limits: ActuatorLimits, dt: float) -> bool:
    """A state one tick from rest at ``target`` that one tick's limits can absorb."""
    return (max(abs(x - y) for x, y in zip(p, target)) <= 1e-9
            and all(abs(x) <= 0.1 * am * dt for x, am in zip(v, limits.a_max))
            and all(abs(x) <= 0.6 * jm * dt for x, jm in zip(a, limits.j_max)))


def ruckig_motion(p0, v0, a0, limits: ActuatorLimits, dt: float, *, target=None, dense: int = 10,
                  max_samples: int = MAX_SAMPLES, dense_budget: int = 200_000) -> EnforcedSamples:
    """Time-optimal, time-synchronised jerk-limited motion from (p0, v0, a0) ([2] each, SI) to
    rest at ``target`` [m] (position interface), or to rest anywhere (velocity interface) when
    ``target`` is None. Calculated once (offline), then sampled at the ticks of ``dt`` [s] and
    ``dense`` times per tick (fewer when that would exceed ``dense_budget`` samples); O(samples).

    Parameters
    ----------
    p0, v0, a0 : array_like [2]
        Start strokes [m], stroke velocities [m/s] and accelerations [m/s^2] (d2, d3).
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    dt : float
        Control tick [s].
    target : array_like [2], optional
        Final strokes [m]; None: brake to rest wherever that ends.
    dense : int
        Dense samples per tick (default 10; at least 1).
    max_samples : int
        Largest number of ticks (default :data:`MAX_SAMPLES`).
    dense_budget : int
        Largest number of dense samples (default 200000): ``dense`` is lowered to fit.

    Returns
    -------
    EnforcedSamples
        The motion at the ticks (the last one exactly at rest at ``target``) and at the dense
        times.

    Raises
    ------
    PlanningError
        A start state over the limits, a ruckig failure (translated), or a motion that would
        need more than ``max_samples`` ticks (refused before sampling).
    """
    p0, v0, a0 = (np.asarray(x, float).reshape(2) for x in (p0, v0, a0))
    _check_state(v0, a0, limits)
    otg = ruckig.Ruckig(2)
    inp = ruckig.InputParameter(2)
    tr = ruckig.Trajectory(2)
    _configure(inp, limits)
    inp.current_position = p0.tolist()
    inp.current_velocity = v0.tolist()
    inp.current_acceleration = a0.tolist()
    if target is None:
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.target_velocity = [0.0, 0.0]
    else:
        inp.target_position = list(np.asarray(target, float).reshape(2))
    inp.target_acceleration = [0.0, 0.0]
    try:
        res = otg.calculate(inp, tr)
    except _RUCKIG_ERRORS as exc:
        raise PlanningError(f"ruckig could not plan the motion: {_why(exc)}", constraint="ruckig") from None
    if res not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise PlanningError(f"ruckig could not plan the motion: {ruckig_message(int(res))}", constraint="ruckig")
    T = float(tr.duration)
    n = int(math.ceil(T / dt - 1e-9)) + 1
    if n > max_samples:
        raise PlanningError(f"the motion takes {T:.6g} s, {n} ticks at {1 / dt:g} Hz (more than {max_samples}): "
                            "raise the limits or lower the control rate", constraint="samples")
    t = np.minimum(np.arange(n) * dt, T)
    dense = max(1, min(int(dense), dense_budget // max(n, 1)))
    td = np.minimum(np.arange((n - 1) * max(dense, 1) + 1) * (dt / max(dense, 1)), T)

    P, V, A = sample_ruckig(tr, t)
    P[-1] = P[-1] if target is None else np.asarray(target, float)
    V[-1] = 0.0
    A[-1] = 0.0
    dP, dV, dA = sample_ruckig(tr, td)
    time = np.arange(n) * dt
    return EnforcedSamples(time, P, V, A, _tick_jerk(A, dt), np.arange(td.size) * (dt / max(dense, 1)), dP, dV, dA)


def sample_ruckig(trajectory, times):
    """(position, velocity, acceleration) [M, n_dof] of a calculated ``ruckig.Trajectory`` at
    ``times`` [M] s, vectorised from its phase data (each DoF: an optional two-phase brake
    pre-profile, then seven constant-jerk phases; the final state is held after the end). The
    same numbers as ``Trajectory.at_time`` (checked in the tests), in O(M) numpy operations.

    Parameters
    ----------
    trajectory : ruckig.Trajectory
        A trajectory filled by ``Ruckig.calculate`` (one section: no intermediate waypoints).
    times : array_like [M]
        Sample times [s] from the start of the trajectory.

    Returns
    -------
    position, velocity, acceleration : ndarray [M, n_dof]
        Per DoF, in ruckig's units (here strokes: m, m/s, m/s^2).
    """
    times = np.asarray(times, dtype=float)
    dof = trajectory.degrees_of_freedom
    out = [np.empty((times.size, dof)) for _ in range(3)]
    for k, prof in enumerate(trajectory.profiles[0]):
        durs, jerks, starts = [], [], []
        b = prof.brake
        if b.duration > 0.0:
            for i in range(2):
                if b.t[i] > 0.0:
                    durs.append(b.t[i])
                    jerks.append(b.j[i])
                    starts.append((b.p[i], b.v[i], b.a[i]))
        for i in range(7):
            durs.append(prof.t[i])
            jerks.append(prof.j[i])
            starts.append((prof.p[i], prof.v[i], prof.a[i]))
        edges = np.concatenate([[0.0], np.cumsum(durs)])
        p0, v0, a0 = (np.array([st[q] for st in starts]) for q in range(3))
        j = np.array(jerks)
        i = np.clip(np.searchsorted(edges, times, side="right") - 1, 0, len(durs) - 1)
        tau = np.clip(times - edges[i], 0.0, np.array(durs)[i])
        end = times >= edges[-1]
        out[0][:, k] = np.where(end, prof.p[7], p0[i] + tau * (v0[i] + tau * (a0[i] / 2 + tau * j[i] / 6)))
        out[1][:, k] = np.where(end, prof.v[7], v0[i] + tau * (a0[i] + tau * j[i] / 2))
        out[2][:, k] = np.where(end, prof.a[7], a0[i] + tau * j[i])
    return tuple(out)


def ruckig_to_rest(p0, v0, a0, limits: ActuatorLimits, dt: float, *, target=None, dense: int = 10,
                   max_samples: int = MAX_SAMPLES) -> EnforcedSamples:
    """Alias of :func:`ruckig_motion` (kept for callers of the first generation).

    Parameters
    ----------
    p0, v0, a0 : array_like [2]
        Start strokes [m], stroke velocities [m/s] and accelerations [m/s^2].
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    dt : float
        Control tick [s].
    target : array_like [2], optional
        Final strokes [m]; None: brake to rest.
    dense : int
        Dense samples per tick (default 10).
    max_samples : int
        Largest number of ticks (default :data:`MAX_SAMPLES`).

    Returns
    -------
    EnforcedSamples
        As :func:`ruckig_motion` (with its default ``dense_budget``).

    Raises
    ------
    PlanningError
        As :func:`ruckig_motion`.
    """
    return ruckig_motion(p0, v0, a0, limits, dt, target=target, dense=dense, max_samples=max_samples)


def concatenate(first: EnforcedSamples, second: EnforcedSamples) -> EnforcedSamples:
    """``second`` appended after ``first`` (its first sample, equal to first's last, dropped).

    Parameters
    ----------
    first : EnforcedSamples
        The earlier motion.
    second : EnforcedSamples
        The later motion, starting at ``first``'s final state; its times [s] are shifted by
        ``first``'s duration.

    Returns
    -------
    EnforcedSamples
        Both motions, one time axis (ticks and dense samples).
    """
    t0 = first.time[-1]
    return EnforcedSamples(
        np.concatenate([first.time, second.time[1:] + t0]),
        *(np.concatenate([getattr(first, f), getattr(second, f)[1:]])
          for f in ("position", "velocity", "acceleration", "jerk")),
        np.concatenate([first.dense_time, second.dense_time[1:] + first.dense_time[-1]]),
        *(np.concatenate([getattr(first, f), getattr(second, f)[1:]])
          for f in ("dense_position", "dense_velocity", "dense_acceleration")),
    )

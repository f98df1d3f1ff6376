"""ruckig at the control rate: the last gate of every trajectory (online pass, point to point).

* :func:`certify_ticks` - the planner's pass at the control rate: for every tick, ruckig
  (community edition; no position limits, no intermediate waypoints) starts from the *planned*
  state of the previous tick and targets the planned state of this one with
  ``minimum_duration`` = one tick; the verdict is how far ruckig lands from the plan. Starting
  from the plan, not from ruckig's own output, matters: the two agree to ~1e-11 m, but ruckig's
  fixed-duration profiles sit next to "blocked" duration intervals when the time-optimal
  connection of a tick takes almost exactly one tick (generic for a smooth plan), and a
  1e-13 m rounding difference then tips open-loop tracking into a lag it never recovers
  (measured: 0.027 m behind, 0.37 s late). Most transitions are proven instead of computed:
  :func:`witness_ratios` gives an explicit profile within the limits (ruckig's own question,
  answered without its ~10 us per call); ruckig computes the rest, a regular sample and the
  ends (the argument and its test are in :func:`certify_ticks`).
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

from ..native import witness as native_witness
from ..util.interrupt import checkpoint
from .limits import AXES, ActuatorLimits, PlanningError

__all__ = ["EnforcedSamples", "Certificate", "certify_ticks", "enforce_limits", "ruckig_motion", "ruckig_to_rest",
           "concatenate", "ruckig_message", "numerical_failure", "NUMERICAL_FAILURES", "RETRY_TIGHTENING",
           "MAX_SAMPLES", "sample_ruckig", "witness_ratios", "RUCKIG_EVERY", "NEAR_LIMIT"]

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
    ruckig_ticks : int
        Transitions ruckig itself computed (default 0); :func:`certify_ticks` proved the others
        by :func:`witness_ratios`.
    """

    position: float
    velocity: float
    acceleration: float
    worst_tick: int
    refused_tick: int | None = None
    refused_reason: str = ""
    retried: tuple = ()
    retry_reason: str = ""
    ruckig_ticks: int = 0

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


#: Ticks of :func:`certify_ticks` per chunk: the witness is evaluated a chunk at a time (memory
#: bounded by the chunk, not the plan), and its ``progress`` callback and the signal checkpoint
#: run between chunks.
PROGRESS_TICKS = 10_000
#: Every transition into a tick whose index is a multiple of this is computed by ruckig even where
#: the witness proves it (:func:`certify_ticks`): ruckig stays the authority on a regular sample of
#: the bulk, and any disagreement is ruckig's verdict (a refusal, or a landing off the plan).
#: 100 costs ~0.1 us per tick (ruckig takes ~10 us per call from Python).
RUCKIG_EVERY = 100
#: A transition is proven by the witness only when every |v|, |a|, |j| of it, with its rounding
#: bound, is at most (1 - this) of the limit; above that ruckig computes it. 1e-6 is
#: ``PLAN_TOLERANCE``: a plan holds its planning limits (ruckig's margins below the actuators',
#: 1e-4..1e-3 of them at 1 kHz) to that, so only a tick beyond its own plan's limits, or a plan
#: whose margin is below 1e-6 (low j_max at high rates), reaches ruckig on this count. It is also
#: well above :data:`RETRY_TIGHTENING`: a proven transition stays feasible under the tightest
#: limits ruckig is retried with.
NEAR_LIMIT = 1e-6

#: The witness's three equal phases: (Delta a / h, Delta v / h^2, 6 Delta p / h^3) = M (j1, j2, j3)
#: for jerks j1..j3 on [0, h], [h, 2h], [2h, 3h] (the moments of (T - t)^k / k! over each third);
#: its inverse (exact rationals; det M = -6).
_WITNESS_INV = np.array([[1.0 / 3.0, -1.0, 1.0 / 6.0],
                         [-7.0 / 6.0, 3.0, -1.0 / 3.0],
                         [11.0 / 6.0, -2.0, 1.0 / 6.0]])
_UNIT = 2.0 ** -53


def witness_ratios(position, velocity, acceleration, limits: ActuatorLimits, dt: float, *,
                   native: bool = True) -> np.ndarray:
    """The largest |v|, |a|, |j| / limit of an explicit jerk profile joining consecutive tick states.

    For each transition k-1 -> k and each axis, the *witness* is the profile of three constant
    jerks on the equal thirds of the tick (h = ``dt`` / 3) that starts at the state (p, v, a)
    of tick k-1 and ends exactly at that of tick k: the three end conditions are linear in the
    jerks, M j = (Delta a / h, Delta v / h^2, 6 Delta p / h^3) with Delta a = a1 - a0,
    Delta v = v1 - v0 - a0 dt, Delta p = p1 - p0 - v0 dt - a0 dt^2 / 2, and M is constant and
    invertible. Its acceleration is piecewise linear (largest at the phase ends) and its
    velocity piecewise quadratic (largest at the phase ends or where the acceleration crosses
    zero inside a phase), so its largest |v|, |a|, |j| are found exactly, not sampled. Each is
    increased by a bound of its floating-point error (unit roundoff propagated through every
    operation, from the given tick states, which are exact; p1 - p0 is exact by Sterbenz's lemma
    when the strokes are within a factor two of each other, else its rounding is counted), so the
    ratio bounds that of the exact witness.

    Why it certifies what ruckig certifies: ruckig's pass asks for a profile within v_max, a_max,
    j_max that reaches the next tick state in exactly one tick (``minimum_duration`` = dt).
    ruckig's step 2 is complete for that question (it finds a profile of a given duration
    whenever one exists within the limits, the duration being outside its blocked intervals
    exactly when one exists), so a witness within the limits is a proof that ruckig's answer is
    "reachable" and that its profile lands on the target (to its rounding). The witness proves
    nothing when it is over a limit (a profile of another shape may still exist): those
    transitions go to ruckig. It is not the motion that is emitted (that is the plan's tick
    states themselves), only the proof that one within the limits exists.

    Parameters
    ----------
    position, velocity, acceleration : array_like [N, 2]
        Tick states: strokes (d2, d3) [m], velocities [m/s], accelerations [m/s^2].
    limits : ActuatorLimits
        Per-axis v_max [m/s], a_max [m/s^2], j_max [m/s^3].
    dt : float
        Control tick [s].
    native : bool
        Use the compiled loop (``native.witness``, the same operations) when the planner library
        is available (default True); False runs the numpy code.

    Returns
    -------
    ndarray [N - 1]
        Per transition (into tick 1 .. N-1), the largest of |v| / v_max, |a| / a_max and
        |j| / j_max over both axes and the whole witness, its rounding bound included
        (dimensionless; NaN or inf where a state is not finite). At most 1 proves that a
        profile within the limits joins the two states in exactly ``dt``.
    """
    if native:
        lim = np.concatenate([np.asarray(limits.field(q), float) for q in ("v_max", "a_max", "j_max")])
        got = native_witness.witness(position, velocity, acceleration, _WITNESS_INV, lim, float(dt))
        if got is not None:
            return got
    # a non-finite state gives NaN ratios (never proven), not warnings
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return _witness(np.asarray(position, float), np.asarray(velocity, float), np.asarray(acceleration, float),
                        limits, float(dt))


def _inexact(x0, x1, diff):
    """A bound of the rounding of ``diff`` = fl(x1 - x0): 0 where Sterbenz's lemma makes it exact
    (x1 and x0 of one sign and within a factor two), else one unit roundoff of it."""
    exact = ((x0 >= 0.0) & (x1 >= 0.5 * x0) & (x1 <= 2.0 * x0)) | ((x0 <= 0.0) & (x1 <= 0.5 * x0) & (x1 >= 2.0 * x0))
    return np.where(exact, 0.0, _UNIT * np.abs(diff))


def _witness(p, v, a, limits: ActuatorLimits, dt: float) -> np.ndarray:
    u = _UNIT
    T = float(dt)
    h = T / 3.0
    p0, v0, a0, p1, v1, a1 = p[:-1], v[:-1], a[:-1], p[1:], v[1:], a[1:]
    # ratios by the limits' reciprocals (a division per quantity was most of the C loop's time),
    # raised by 4 units of roundoff so that x * (1 / L) and its own rounding never fall below x / L
    vlim, alim, jlim = ((1.0 / np.asarray(limits.field(q), float)[None, :]) * (1.0 + 4.0 * u)
                        for q in ("v_max", "a_max", "j_max"))
    # the residuals of the end conditions after the start state's own motion, and their rounding
    dp = p1 - p0
    dv = v1 - v0
    ra = a1 - a0
    rv = dv - a0 * T
    rp = (dp - v0 * T) - a0 * (T * T * 0.5)
    e_ra = u * np.abs(ra)
    # a difference of two floats within a factor two of each other is exact (Sterbenz), else it
    # is rounded once; then each product and difference once more
    e_rv = _inexact(v0, v1, dv) + 2.0 * u * (np.abs(dv) + np.abs(a0) * T)
    e_rp = _inexact(p0, p1, dp) + 4.0 * u * (np.abs(dp) + np.abs(v0) * T + np.abs(a0) * T * T)
    rhs = (ra / h, rv / (h * h), rp * (6.0 / (h * h * h)))
    e_rhs = (e_ra / h + 2.0 * u * np.abs(rhs[0]), e_rv / (h * h) + 3.0 * u * np.abs(rhs[1]),
             e_rp * (6.0 / (h * h * h)) + 4.0 * u * np.abs(rhs[2]))
    W = _WITNESS_INV
    jerks, e_j = [], []
    for i in range(3):
        jerks.append(W[i, 0] * rhs[0] + W[i, 1] * rhs[1] + W[i, 2] * rhs[2])
        size = abs(W[i, 0]) * np.abs(rhs[0]) + abs(W[i, 1]) * np.abs(rhs[1]) + abs(W[i, 2]) * np.abs(rhs[2])
        e_j.append(abs(W[i, 0]) * e_rhs[0] + abs(W[i, 1]) * e_rhs[1] + abs(W[i, 2]) * e_rhs[2] + 6.0 * u * size)
    # the ends of the phases: accelerations (piecewise linear) and velocities, with error bounds;
    # the tick states themselves are exact, and checked like the rest
    worst = np.maximum(np.abs(v0) * vlim, np.abs(a0) * alim)
    worst = np.maximum(worst, np.maximum(np.abs(v1) * vlim, np.abs(a1) * alim))
    ak, vk, e_a, e_v = a0, v0, np.zeros_like(a0), np.zeros_like(v0)
    for i in range(3):
        j, ej = jerks[i], e_j[i]
        worst = np.maximum(worst, (np.abs(j) + ej) * jlim)
        an = ak + j * h
        vn = vk + ak * h + j * (h * h * 0.5)
        e_an = e_a + h * ej + 3.0 * u * (np.abs(an) + np.abs(j) * h)
        e_vn = e_v + h * e_a + 0.5 * h * h * ej + 4.0 * u * (np.abs(vn) + np.abs(ak) * h + np.abs(j) * h * h)
        # the velocity's extremum inside the phase, where the acceleration crosses zero: v - a^2 / (2 j)
        # (a crossing the rounding hides is within h e_a of an end, and counted in the bound)
        cross = (ak * an < 0.0)
        safe_j = np.where(cross, j, 1.0)
        v_ext = np.where(cross, vk - ak * ak / (2.0 * safe_j), 0.0)
        e_ext = np.maximum(e_v, e_vn) + h * (e_a + e_an) + h * h * ej + 4.0 * u * (np.abs(vk) + np.abs(v_ext))
        if i < 2:   # the last phase ends at tick k's own state (exact, checked above)
            worst = np.maximum(worst, (np.abs(an) + e_an) * alim)
            worst = np.maximum(worst, (np.abs(vn) + e_vn) * vlim)
        worst = np.maximum(worst, np.where(cross, (np.abs(v_ext) + e_ext) * vlim, 0.0))
        # the last phase's computed end differs from tick k's by rounding only; its bound widens
        # the check of the interior extremum above, nothing else is taken from it
        ak, vk, e_a, e_v = an, vn, e_an, e_vn
    # NaN propagates through np.maximum: a non-finite state is never proven
    return worst.max(axis=1)


def _make_otg(limits: ActuatorLimits, dt: float):
    otg = ruckig.Ruckig(2, dt)
    inp = ruckig.InputParameter(2)
    _configure(inp, limits)
    inp.minimum_duration = dt
    return otg, inp


def certify_ticks(position, velocity, acceleration, limits: ActuatorLimits, dt: float, *,
                  progress=None, ruckig_every: int = RUCKIG_EVERY) -> Certificate:
    """The verdict on every transition of a planned tick sequence ([N, 2] each, SI): ruckig's
    question, answered by ruckig or by a proof.

    The question, for each tick k: does a profile within v_max, a_max, j_max lead from the
    planned state of tick k-1 to the planned state of tick k in exactly one tick (the last one
    at rest)? ruckig (``Synchronization.Time``, ``minimum_duration`` = one tick) answers it by
    computing such a profile and landing on the target; a plan that respects v/a/j between its
    ticks is reached to ~1e-11 m. Calling it from Python costs ~10 us per tick, so the bulk of
    the ticks is answered by :func:`witness_ratios` instead: an explicit three-phase profile
    between the two states whose largest |v|, |a|, |j| (with a bound of its rounding) are at
    most (1 - :data:`NEAR_LIMIT`) of the limits proves that ruckig's answer is "reachable"
    (ruckig's fixed-duration step is complete: it finds a profile whenever one exists). ruckig
    computes every other transition: those the witness does not prove (near or over a limit,
    a jump, a non-finite state), the first and the last (the approach to rest, where ruckig has
    no duration to keep), and every ``ruckig_every``-th tick; on those its verdict is the
    verdict, as before, and a refusal is never overruled by the witness.
    ``tests/test_planning_enforce.py`` compares the two on adversarial transitions (states at
    and beyond each limit, jumps, ruckig's own failures): no transition the witness proves is
    refused by ruckig or reached off the plan.

    The planner emits the plan's own states once every transition is certified: emitting
    ruckig's outputs instead would inject its 1e-11 m rounding, which a third finite difference
    at 1 kHz (the export's check) amplifies into a jerk excursion of several per cent
    (measured). Where ruckig's own calculation fails (:func:`numerical_failure`: its step 1 or
    2, on rare near-degenerate inputs), the transition is tried again with all limits tightened
    by :data:`RETRY_TIGHTENING`; only a transition that fails every time is refused.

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
    ruckig_every : int
        Every transition into a tick index divisible by this is computed by ruckig too (default
        :data:`RUCKIG_EVERY`); 1 computes every transition by ruckig (the reference pass, no
        witness).

    Returns
    -------
    Certificate
        The largest deviations of ruckig's landings from the plan (a proven transition lands on
        it: deviation 0), the refused tick, if any (a refusal is recorded, not raised: the
        planner re-plans on it), the ticks certified under tightened limits, and how many
        transitions ruckig computed.
    """
    position = np.asarray(position, float)
    velocity = np.asarray(velocity, float)
    acceleration = np.asarray(acceleration, float)
    n = position.shape[0]
    every = max(int(ruckig_every), 1)
    otg, inp = _make_otg(limits, dt)
    out = ruckig.OutputParameter(2)
    update = otg.update
    working, finished = ruckig.Result.Working, ruckig.Result.Finished
    refused = None
    retried, retry_reason = [], ""
    ep = ev = ea = 0.0
    worst = 0
    computed = 0
    for c0 in range(1, n, PROGRESS_TICKS):
        c1 = min(c0 + PROGRESS_TICKS, n)
        # the chunk's states, ticks c0 - 1 .. c1 - 1 (copies of a chunk only: the last is at rest)
        P = position[c0 - 1:c1]
        V = velocity[c0 - 1:c1].copy()
        A = acceleration[c0 - 1:c1].copy()
        if c1 == n:
            V[-1] = 0.0
            A[-1] = 0.0
        ticks = np.arange(c0, c1)
        if every > 1:
            proven = witness_ratios(P, V, A, limits, dt) <= 1.0 - NEAR_LIMIT
            proven &= (ticks % every != 0) & (ticks != 1) & (ticks != n - 1)
            todo = ticks[~proven]
        else:
            todo = ticks
        for k in todo.tolist():
            i = k - c0 + 1   # tick k in the chunk's arrays (tick k - 1 at i - 1)
            cur = (P[i - 1].tolist(), V[i - 1].tolist(), A[i - 1].tolist())
            tgt = (P[i].tolist(), V[i].tolist(), A[i].tolist())
            inp.current_position, inp.current_velocity, inp.current_acceleration = cur
            inp.target_position, inp.target_velocity, inp.target_acceleration = tgt
            last = k == n - 1
            inp.minimum_duration = None if last else dt
            computed += 1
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
                if last and _tiny_remainder(*cur, tgt[0], limits, dt):
                    # ruckig's synchronisation fails on a sub-nanometre approach to rest
                    continue
                refused = (k, ruckig_message(why if res is None else int(res)))
                break
            dpos = max(abs(x - y) for x, y in zip(out.new_position, tgt[0]))
            ev = max(ev, max(abs(x - y) for x, y in zip(out.new_velocity, tgt[1])))
            ea = max(ea, max(abs(x - y) for x, y in zip(out.new_acceleration, tgt[2])))
            if dpos > ep:
                ep, worst = dpos, k
        if refused is not None:
            break
        if progress is not None:
            progress(c1 - c0)
        checkpoint()
    extra = {"retried": tuple(retried), "retry_reason": retry_reason, "ruckig_ticks": computed}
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

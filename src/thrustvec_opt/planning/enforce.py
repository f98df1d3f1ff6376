"""ruckig enforcement of the v/a/j limits on a sampled stroke trajectory (online, per tick).

Every control tick, ruckig (community edition, no position limits, no intermediate
waypoints: this module never uses either) receives the planned state (position, velocity,
acceleration) of the next tick as its target, with ``minimum_duration`` = one tick so that a
target it can reach in one tick is reached exactly at that tick, and advances one tick along
its jerk-limited profile. Each emitted sample therefore lies on a profile that respects
v_max, a_max and j_max; where the plan asks for more than the limits allow, ruckig lags
behind and the caller measures the deviation. Targets are first projected into the states
ruckig accepts (|v| <= v_max, |a| <= a_max and |v| + a^2 / (2 j_max) <= v_max: a target
acceleration implies that the velocity was higher a^2/(2 j) earlier).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ruckig

from .limits import ActuatorLimits, PlanningError

__all__ = ["EnforcedSamples", "enforce_limits", "feasible_target", "ruckig_to_rest", "concatenate"]

_OK = (ruckig.Result.Working, ruckig.Result.Finished)


@dataclass(frozen=True)
class EnforcedSamples:
    """Output of :func:`enforce_limits`.

    ``time`` [N] s; ``position``, ``velocity``, ``acceleration``, ``jerk`` [N, 2] (SI) at the
    ticks; ``dense_time`` [M] and ``dense_*`` [M, 2]: ruckig's own profile evaluated at
    ``dense`` sub-steps inside every tick (the motion between the emitted samples).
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
    """Mean jerk over the tick ending at each sample (0 at the first): ruckig reports the jerk
    *after* a profile ends, which is 0 when a target is reached within the tick."""
    j = np.zeros_like(acc)
    j[1:] = np.diff(acc, axis=0) / dt
    return j


def feasible_target(v, a, limits: ActuatorLimits):
    """Project target (velocity [m/s], acceleration [m/s^2]) pairs [..., 2] into ruckig's accepted set."""
    vmax = np.asarray(limits.v_max)
    amax = np.asarray(limits.a_max)
    jmax = np.asarray(limits.j_max)
    v = np.clip(v, -vmax * (1 - 1e-9), vmax * (1 - 1e-9))
    cap = np.minimum(amax, np.sqrt(2.0 * jmax * np.maximum(vmax - np.abs(v), 0.0)) * (1 - 1e-6))
    a = np.clip(a, -cap, cap)
    return v, a


def _configure(inp, limits):
    inp.max_velocity = list(limits.v_max)
    inp.max_acceleration = list(limits.a_max)
    inp.max_jerk = list(limits.j_max)
    inp.synchronization = ruckig.Synchronization.Time


def enforce_limits(position, velocity, acceleration, limits: ActuatorLimits, dt: float, *,
                   dense: int = 10, max_extra: float = 2.0, initial=None) -> EnforcedSamples:
    """Run planned samples (one per tick of ``dt`` [s], [N, 2] each, SI) through online ruckig.

    ``initial`` = (p, v, a) [2] each is the actuators' state at the first tick (default: the
    first planned sample, projected into the limits); after the last sample (taken as rest: v = a = 0), ruckig keeps the last
    sample as its target until it arrives (at rest if the plan ends at rest).

    Raises
    ------
    PlanningError
        If the initial state violates a limit, or ruckig does not settle on the final target
        within ``max_extra`` times the planned duration.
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
        v0, a0 = feasible_target(velocity[0], acceleration[0], limits)
        initial = (position[0], v0, a0)
    p0, v0, a0 = (np.asarray(x, float).reshape(2) for x in initial)
    for k, ax in enumerate(("d2", "d3")):
        if abs(v0[k]) > limits.v_max[k] * (1 + 1e-9):
            raise PlanningError(f"start velocity of {ax} {v0[k]:.6g} m/s exceeds v_max[{ax}] = "
                                f"{limits.v_max[k]:.6g} m/s", constraint=f"v_max[{ax}]")
        if abs(a0[k]) > limits.a_max[k] * (1 + 1e-9):
            raise PlanningError(f"start acceleration of {ax} {a0[k]:.6g} m/s^2 exceeds a_max[{ax}] = "
                                f"{limits.a_max[k]:.6g} m/s^2", constraint=f"a_max[{ax}]")
    inp.current_position = list(p0)
    inp.current_velocity = list(v0)
    inp.current_acceleration = list(a0)
    tv, ta = feasible_target(velocity, acceleration, limits)
    # every plan ends at rest; a v/a-only plan ends at v = 0 with a = -a_max, which is not rest
    tv[-1] = 0.0
    ta[-1] = 0.0
    P = [p0.copy()]; V = [v0.copy()]; A = [a0.copy()]; J = [np.zeros(2)]
    dts, dps, dvs, das = [0.0], [p0.copy()], [v0.copy()], [a0.copy()]
    taus = np.arange(1, dense + 1) / dense * dt
    k = 1
    limit_steps = int(np.ceil(n * max_extra)) + 10
    while True:
        i = min(k, n - 1)
        inp.target_position = list(position[i])
        inp.target_velocity = list(tv[i])
        inp.target_acceleration = list(ta[i])
        inp.minimum_duration = dt if i < n - 1 else None
        try:
            res = otg.update(inp, out)
        except RuntimeError as exc:  # ruckig.RuckigError derives from RuntimeError
            raise PlanningError(f"ruckig rejected the state at tick {k} (t={k * dt:.6g} s): {exc}",
                                constraint="ruckig input") from None
        if res not in _OK:
            raise PlanningError(f"ruckig failed at tick {k} (t={k * dt:.6g} s) with {res}", constraint="ruckig")
        t_end = out.time
        for tau in taus:
            p, v, a = out.trajectory.at_time(t_end - dt + tau)
            dts.append((k - 1) * dt + tau); dps.append(p); dvs.append(v); das.append(a)
        P.append(np.array(out.new_position)); V.append(np.array(out.new_velocity))
        A.append(np.array(out.new_acceleration)); J.append(np.array(out.new_jerk))
        out.pass_to_input(inp)
        k += 1
        if k >= n and res == ruckig.Result.Finished:
            break
        if k > limit_steps:
            raise PlanningError(f"ruckig did not reach the final target within {max_extra} x the planned "
                                f"duration ({n * dt:.6g} s)", constraint="ruckig settling")
    time = np.arange(len(P)) * dt
    J = _tick_jerk(np.array(A), dt)
    return EnforcedSamples(time, np.array(P), np.array(V), np.array(A), J,
                           np.array(dts), np.array(dps), np.array(dvs), np.array(das))


def ruckig_to_rest(p0, v0, a0, limits: ActuatorLimits, dt: float, *, target=None, dense: int = 10,
                   max_steps: int = 10_000_000) -> EnforcedSamples:
    """Time-optimal, time-synchronised jerk-limited motion from (p0, v0, a0) to rest (SI, [2] each).

    With ``target`` [m] the motion ends at rest there (ruckig's position interface,
    ``Synchronization.Time``: both strokes arrive together, each within its limits); without it,
    both strokes brake to rest as fast as the limits allow (velocity interface).
    """
    otg = ruckig.Ruckig(2, dt)
    inp = ruckig.InputParameter(2)
    out = ruckig.OutputParameter(2)
    _configure(inp, limits)
    inp.current_position = list(np.asarray(p0, float))
    inp.current_velocity = list(np.asarray(v0, float))
    inp.current_acceleration = list(np.asarray(a0, float))
    if target is None:
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.target_velocity = [0.0, 0.0]
    else:
        inp.target_position = list(np.asarray(target, float))
    inp.target_acceleration = [0.0, 0.0]
    P = [np.array(p0, float)]; V = [np.array(v0, float)]; A = [np.array(a0, float)]; J = [np.zeros(2)]
    dts, dps, dvs, das = [0.0], [P[0].copy()], [V[0].copy()], [A[0].copy()]
    taus = np.arange(1, dense + 1) / dense * dt
    k = 0
    while True:
        try:
            res = otg.update(inp, out)
        except RuntimeError as exc:
            raise PlanningError(f"ruckig rejected the point-to-point request: {exc}", constraint="ruckig input") from None
        if res not in _OK:
            raise PlanningError(f"ruckig failed with {res}", constraint="ruckig")
        t_end = out.time
        for tau in taus:
            tt = min(t_end - dt + tau, out.trajectory.duration)
            p, v, a = out.trajectory.at_time(tt)
            dts.append(k * dt + tau); dps.append(p); dvs.append(v); das.append(a)
        P.append(np.array(out.new_position)); V.append(np.array(out.new_velocity))
        A.append(np.array(out.new_acceleration)); J.append(np.array(out.new_jerk))
        out.pass_to_input(inp)
        k += 1
        if res == ruckig.Result.Finished or k > max_steps:
            break
    time = np.arange(len(P)) * dt
    J = _tick_jerk(np.array(A), dt)
    return EnforcedSamples(time, np.array(P), np.array(V), np.array(A), J,
                           np.array(dts), np.array(dps), np.array(dvs), np.array(das))


def concatenate(first: EnforcedSamples, second: EnforcedSamples) -> EnforcedSamples:
    """``second`` appended after ``first`` (its first sample, equal to first's last, dropped)."""
    t0 = first.time[-1]
    return EnforcedSamples(
        np.concatenate([first.time, second.time[1:] + t0]),
        *(np.concatenate([getattr(first, f), getattr(second, f)[1:]])
          for f in ("position", "velocity", "acceleration", "jerk")),
        np.concatenate([first.dense_time, second.dense_time[1:] + t0]),
        *(np.concatenate([getattr(first, f), getattr(second, f)[1:]])
          for f in ("dense_position", "dense_velocity", "dense_acceleration")),
    )

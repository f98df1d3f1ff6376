"""The start of a plan along a path: a :class:`StartState` (path speed and acceleration) and what
it means for the strokes.

* :class:`StartState` - s_dot [rad/s] and s_ddot [rad/s^2] at s = 0 (validated);
* :func:`as_start_state` - the ``start_state`` / ``start_speed`` arguments of the planner as one
  :class:`StartState`;
* :func:`start_rates` - the stroke velocity and acceleration of a start state;
* :func:`check_start` - a moving start must itself hold v_max and a_max;
* :func:`fit_start` - the start state that continues a stroke motion along a new path (the
  re-target onto a path).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .limits import AXES, ActuatorLimits, PlanningError

__all__ = ["StartState", "as_start_state", "start_rates", "check_start", "fit_start"]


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


def as_start_state(start_state=None, start_speed=None) -> StartState:
    """The start of a plan from the planner's two ways of giving it (default: at rest).

    Parameters
    ----------
    start_state : StartState or (float, float), optional
        (s_dot [rad/s], s_ddot [rad/s^2]) at the start.
    start_speed : float, optional
        s_dot at the start [rad/s] with s_ddot = 0; not together with ``start_state``.

    Returns
    -------
    StartState
        ``start_state`` itself when it is one, else the state built from the arguments.

    Raises
    ------
    PlanningError
        Both arguments given, a ``start_state`` that is neither a :class:`StartState` nor a pair,
        or values :class:`StartState` refuses (``constraint="start state"``).
    """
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


def start_rates(bound, state) -> tuple[np.ndarray, np.ndarray]:
    """|stroke velocity| and |stroke acceleration| per axis of a start state at s = 0.

    v = d' s_dot and a = d' s_ddot + d'' s_dot^2, with the path's stroke derivatives d', d''
    at its start.

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism (:meth:`~thrustvec_opt.planning.path.ChartPath.bind`).
    state : StartState
        s_dot [rad/s] and s_ddot [rad/s^2] at s = 0.

    Returns
    -------
    velocity, acceleration : ndarray (2,)
        |stroke velocity| [m/s] and |stroke acceleration| [m/s^2] of (d2, d3).
    """
    P = bound.sample(np.array([0.0]))
    return np.abs(P.dd[0] * state.speed), np.abs(P.dd[0] * state.acceleration + P.ddd[0] * state.speed**2)


def check_start(bound, state: StartState, limits: ActuatorLimits) -> None:
    """Refuse a moving start whose stroke rates exceed v_max or a_max (no plan can start there).

    Parameters
    ----------
    bound : BoundPath
        The path bound to the mechanism; its start is s = 0.
    state : StartState
        s_dot [rad/s] and s_ddot [rad/s^2] at the start; at rest (0, 0) is always accepted.
    limits : ActuatorLimits
        The actuators' v_max [m/s] and a_max [m/s^2] (held to 1 + 1e-9).

    Raises
    ------
    PlanningError
        A stroke rate over its limit (``constraint`` ``"v_max[d2]"``, ..., ``s=0``; the message
        names the start state, the rate and the path point).
    """
    if state.speed == 0.0 and state.acceleration == 0.0:
        return
    vel, acc = start_rates(bound, state)
    for q, lim, name, unit in ((vel, limits.v_max, "v_max", "m/s"), (acc, limits.a_max, "a_max", "m/s^2")):
        for k, ax in enumerate(AXES):
            if q[k] > lim[k] * (1 + 1e-9):
                raise PlanningError(f"the start state (s_dot={state.speed:.6g} rad/s, s_ddot={state.acceleration:.6g} "
                                    f"rad/s^2) gives |{name[0]}[{ax}]| = {q[k]:.6g} {unit} > {name}[{ax}] = "
                                    f"{lim[k]:.6g} {unit} at {bound.path.describe(0.0)}",
                                    constraint=f"{name}[{ax}]", s=0.0)


def fit_start(bound, chart, velocity, acceleration, limits: ActuatorLimits) -> StartState:
    """The path speed and acceleration that reproduce a stroke state at the start of a path.

    Least squares of v = d' s_dot and a = d' s_ddot + d'' s_dot^2 (d', d'' the path's stroke
    derivatives at s = 0); refused when the motion is not along the path.

    Parameters
    ----------
    bound : BoundPath
        The new path bound to the mechanism.
    chart : array_like (2,)
        The current chart point u (dimensionless); the path must start there (to 1e-9).
    velocity : array_like (2,)
        Current stroke velocity (d2, d3) [m/s].
    acceleration : array_like (2,)
        Current stroke acceleration (d2, d3) [m/s^2].
    limits : ActuatorLimits
        v_max [m/s] and a_max [m/s^2]: the fit must reproduce the state to 1e-6 of them.

    Returns
    -------
    StartState
        s_dot [rad/s] (>= 0) and s_ddot [rad/s^2] at the start of the path.

    Raises
    ------
    PlanningError
        The path starts elsewhere, or the stroke motion is not along it (a velocity or
        acceleration mismatch above 1e-6 of the limits, or a motion backwards along it);
        ``constraint="path start"``.
    """
    u, v, a = chart, velocity, acceleration
    u0 = bound.path.jets([0.0])[0][0]
    if np.linalg.norm(u0 - u) > 1e-9:
        raise PlanningError(f"the new path starts {np.degrees(np.linalg.norm(u0 - u)):.3g} deg (chart) away "
                            "from the current attitude", constraint="path start")
    P = bound.sample([0.0])
    d1, d2 = P.dd[0], P.ddd[0]
    sd = float(np.dot(d1, v) / np.dot(d1, d1))
    sdd = float(np.dot(d1, a - d2 * sd * sd) / np.dot(d1, d1))
    rv = np.abs(d1 * sd - v) / np.asarray(limits.v_max)
    ra = np.abs(d1 * sdd + d2 * sd * sd - a) / np.asarray(limits.a_max)
    if rv.max() > 1e-6 or ra.max() > 1e-6 or sd < 0.0:
        raise PlanningError("the current stroke motion is not along the new path (velocity mismatch "
                            f"{rv.max():.3g}, acceleration mismatch {ra.max():.3g} of the limits)",
                            constraint="path start")
    return StartState(max(sd, 0.0), sdd)

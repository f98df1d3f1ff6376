"""The margins a plan keeps below the actuators' limits, so that ruckig reproduces it tick by tick.

* :func:`ruckig_margins` - the v/a/j limits the jerk stage plans with at one control tick;
* :func:`planning_limits` - those, plus :data:`FORCE_MARGIN` below ``f_max`` when the
  actuators have a force limit: what a :class:`~thrustvec_opt.planning.planner.Planner` plans with
  (its ``plan_limits``).

A plan that holds these margins (to ``PLAN_TOLERANCE``, :mod:`.acceptance`) is certified by
ruckig at every tick, and the emitted trajectory, the plan's own tick states, holds the
actuators' limits.
"""
from __future__ import annotations

from .limits import ActuatorLimits

__all__ = ["ruckig_margins", "planning_limits", "FORCE_MARGIN"]

#: Relative margin below ``f_max`` [dimensionless] of a force-limited plan: the emitted ticks are
#: the plan's own states, so a plan at f_max (1 - 2e-6) stays below f_max after the solvers'
#: tolerances.
FORCE_MARGIN = 2e-6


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
        The reduced v_max, a_max, j_max; without ``f_max`` (:func:`planning_limits` adds the
        force margin).
    """
    v = tuple(max(vm - 0.05 * jm * dt * dt, 0.98 * vm) for vm, jm in zip(limits.v_max, limits.j_max))
    a = tuple(max(am - 0.05 * jm * dt, 0.98 * am) for am, jm in zip(limits.a_max, limits.j_max))
    j = tuple(jm * (1.0 - 1e-3) for jm in limits.j_max)
    return ActuatorLimits(v, a, j, derived=True)


def planning_limits(limits: ActuatorLimits, dt: float) -> ActuatorLimits:
    """The limits a plan is made with at control tick ``dt`` [s]: :func:`ruckig_margins`, and
    ``f_max`` (1 - :data:`FORCE_MARGIN`) when ``limits`` has a force limit.

    Parameters
    ----------
    limits : ActuatorLimits
        The actuators' v_max [m/s], a_max [m/s^2], j_max [m/s^3] and optionally f_max [N].
    dt : float
        Control tick [s].

    Returns
    -------
    ActuatorLimits
        v_max [m/s], a_max [m/s^2], j_max [m/s^3] of :func:`ruckig_margins`; f_max [N] reduced by
        :data:`FORCE_MARGIN` where ``limits`` has one, else none.
    """
    plan = ruckig_margins(limits, dt)
    if limits.f_max is None:
        return plan
    return ActuatorLimits(plan.v_max, plan.a_max, plan.j_max, tuple(f * (1.0 - FORCE_MARGIN) for f in limits.f_max),
                          derived=True)

"""The vehicle: a 6-DOF underwater vehicle steered by the vectored thruster (issue 27).

One concept per module, lowest first: ``checks`` (argument checks), ``frames`` (rotation
matrices), ``added_mass`` (the prolate spheroid's), ``hull`` (the frozen
:class:`Vehicle`: rigid body, added mass, damping, restoring forces, Fossen's equations of
motion as CasADi functions, the REMUS 100 preset), ``thruster`` (:class:`Thruster`: open-water
propeller, mounting, wrench with the gyroscopic torque), ``fins`` (:class:`Fins`: rudder and
stern planes), ``system`` (:func:`auv_system`, the 13-state model with the device's chart as
input), ``rk4`` (its RK4 roll: compiled C through the package's one loader, the CasADi VM
without a compiler), ``simulate`` (:func:`simulate`, fixed-step RK4 of strokes through the
mechanism's forward kinematics, :class:`VehicleRun`), ``manoeuvre`` (the optimal control problem),
``closed_loop`` (:func:`track_manoeuvre`: the OCP re-solved from a disturbed plant's measured state)
and ``performance`` (the turning performance with the device against the same hull's rudder:
:func:`steady_turn`, :func:`turning_performance`, :class:`VehicleMetrics` for design sweeps).

See ``docs/vehicle.md`` for the equations, every parameter's source and the measured checks.

May import: ``errors``, ``util``, ``model``, ``native``, ``kinematics``, ``analysis``,
``dynamics``, ``io``, ``planning`` (never ``plotting`` or ``cli``).
"""
from __future__ import annotations

from .added_mass import spheroid_added_mass
from .closed_loop import ClosedLoopRun, track_manoeuvre
from .fins import Fins
from .goals import DepthChange, HeadingChange, Helix, ManoeuvreLimits, ReachPoint, TurningCircle
from .hull import STATE_NAMES, STATE_UNITS, Vehicle
from .manoeuvre import ManoeuvrePlan, plan_manoeuvre
from .performance import SteadyTurn, VehicleMetrics, steady_turn, turning_performance, yaw_tilt
from .simulate import VehicleRun, simulate
from .system import SYSTEM_STATE_NAMES, auv_system
from .thruster import Thruster

__all__ = ["Vehicle", "Thruster", "Fins", "auv_system", "spheroid_added_mass", "STATE_NAMES", "STATE_UNITS",
           "SYSTEM_STATE_NAMES", "simulate", "VehicleRun", "plan_manoeuvre", "ManoeuvrePlan", "ManoeuvreLimits",
           "HeadingChange", "DepthChange", "Helix", "TurningCircle", "ReachPoint", "SteadyTurn", "steady_turn",
           "yaw_tilt", "turning_performance", "VehicleMetrics", "track_manoeuvre", "ClosedLoopRun"]

"""Forces: the inverse dynamics of the mechanism with its propeller load and the statics at rest.

One concept per module, lowest first: ``checks`` (the API's argument checks), ``loads``
(``Payload``, ``PropellerLoad``, disc added mass, vehicle gravity, the default constants),
``model`` (the symbolic inverse-dynamics model and its CasADi functions per geometry),
``kernels`` (their compiled batch library, the VM fallback), ``forces`` (the numeric API:
actuator forces, bulkhead wrench, power, motor torque), ``force_map`` (worst-case forces over
the attitudes), ``force_coefficients`` (the planner's force coefficients along a path) and
``statics`` (forces at rest).

May import: ``errors``, ``util``, ``model``, ``native``, ``kinematics``.

The names of the former module ``thrustvec_opt.dynamics`` are importable from here.
"""
from __future__ import annotations

from .force_coefficients import path_force_coefficients
from .force_map import DynamicForceMap, dynamic_force_map
from .forces import (
    actuator_forces,
    actuator_forces_chart,
    bulkhead_wrench,
    bulkhead_wrench_chart,
    mechanical_power,
    motor_torque,
)
from .loads import (
    DEFAULT_KQ,
    DEFAULT_KT,
    GRAVITY,
    SEAWATER_DENSITY,
    Payload,
    PropellerLoad,
    disc_added_mass,
    vehicle_gravity,
)

__all__ = ["Payload", "PropellerLoad", "actuator_forces", "actuator_forces_chart", "bulkhead_wrench",
           "bulkhead_wrench_chart", "disc_added_mass", "vehicle_gravity", "mechanical_power", "motor_torque",
           "DynamicForceMap", "dynamic_force_map", "path_force_coefficients", "DEFAULT_KT", "DEFAULT_KQ",
           "SEAWATER_DENSITY", "GRAVITY"]

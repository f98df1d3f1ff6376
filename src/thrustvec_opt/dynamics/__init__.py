"""Forces: the inverse dynamics of the mechanism with its propeller load (``inverse``: loads,
the symbolic model, its compiled kernels and the numeric API) and the statics at rest
(``statics``).

May import: ``errors``, ``util``, ``model``, ``native``, ``kinematics``.

The names of the former module ``thrustvec_opt.dynamics`` are importable from here.
"""
from __future__ import annotations

from .inverse import (
    DEFAULT_KQ,
    DEFAULT_KT,
    GRAVITY,
    SEAWATER_DENSITY,
    DynamicForceMap,
    Payload,
    PropellerLoad,
    actuator_forces,
    actuator_forces_chart,
    bulkhead_wrench,
    bulkhead_wrench_chart,
    disc_added_mass,
    dynamic_force_map,
    mechanical_power,
    motor_torque,
    path_force_coefficients,
    vehicle_gravity,
)

__all__ = ["Payload", "PropellerLoad", "actuator_forces", "actuator_forces_chart", "bulkhead_wrench",
           "bulkhead_wrench_chart", "disc_added_mass", "vehicle_gravity", "mechanical_power", "motor_torque",
           "DynamicForceMap", "dynamic_force_map", "path_force_coefficients", "DEFAULT_KT", "DEFAULT_KQ",
           "SEAWATER_DENSITY", "GRAVITY"]

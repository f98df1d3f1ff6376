"""The planner's force coefficients (:mod:`thrustvec_opt.dynamics.force_coefficients`): along a
path u(s), A s_ddot + B s_dot^2 + C s_dot + D are the actuator forces of that motion."""

from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics.force_coefficients import path_force_coefficients
from thrustvec_opt.dynamics.forces import actuator_forces_chart
from thrustvec_opt.dynamics.loads import Payload, PropellerLoad, vehicle_gravity
from thrustvec_opt.errors import InputError, ShapeError


def test_coefficients_give_the_forces_of_the_motion_along_the_path():
    g = Geometry.paper()
    mech = Mechanism(g)
    payload = Payload(mass=0.6, coulomb=0.7, viscous=4.0)
    load = PropellerLoad(thrust=3.0, torque=0.05, spin_rate=600.0, rotor_inertia=5e-5, added_mass=0.2)
    grav = vehicle_gravity(0.2, 0.1)
    s = np.linspace(0.0, 1.0, 9)
    # a curved path in the chart and its derivatives in s
    u = np.column_stack([0.3 * np.cos(2 * s) - 0.1, 0.25 * np.sin(2 * s)])
    du = np.column_stack([-0.6 * np.sin(2 * s), 0.5 * np.cos(2 * s)])
    ddu = np.column_stack([-1.2 * np.cos(2 * s), -1.0 * np.sin(2 * s)])
    dd = np.einsum("nij,nj->ni", mech.jacobian_chart(u), du)
    A, B, C, D = path_force_coefficients(mech, payload, load, u, du, ddu, dd, gravity=grav)
    for sd, sdd in ((0.7, 0.0), (1.3, -2.0), (0.2, 5.0)):
        f = actuator_forces_chart(mech, payload, load, u, du * sd, du * sdd + ddu * sd**2, gravity=grav)
        np.testing.assert_allclose(A * sdd + B * sd**2 + C * sd + D, f, rtol=1e-9, atol=1e-9 * np.abs(f).max())


def test_bad_input_is_named():
    u = np.zeros((3, 2))
    with pytest.raises(ShapeError, match="one shape"):
        path_force_coefficients(None, Payload(), PropellerLoad(), u, u[:2], u, u)
    with pytest.raises(InputError, match="payload and load"):
        path_force_coefficients(None, PropellerLoad(), Payload(), u, u, u, u)

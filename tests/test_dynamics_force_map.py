"""Worst-case slider forces over the attitudes (:mod:`thrustvec_opt.dynamics.force_map`, issue 16):
the closed-form worst case over acceleration directions against a search over them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics.force_map import dynamic_force_map
from thrustvec_opt.dynamics.forces import actuator_forces_chart
from thrustvec_opt.dynamics.loads import Payload, PropellerLoad, vehicle_gravity
from thrustvec_opt.errors import InputError
from thrustvec_opt.model import attitude


def test_dynamic_force_map_is_the_worst_case_over_acceleration_directions():
    g = Geometry.paper()
    payload, load = Payload(mass=0.8), PropellerLoad(thrust=20.0, torque=0.2)
    grav = vehicle_gravity(0.1, 0.0)
    acc = 300.0
    fm = dynamic_force_map(g, payload, load, angular_acceleration=acc, n_alpha=6, n_beta=3, gravity=grav)
    mech = Mechanism(g)
    for i, j in [(1, 2), (2, 5), (0, 0)]:
        u = attitude.euler_to_chart(fm.alpha[i, j], fm.beta[i, j])
        nz = math.sqrt(1 - u @ u)
        N = np.array([[1, 0], [0, 1], [-u[0] / nz, -u[1] / nz]])
        best = np.zeros(2)
        for phi in np.linspace(0, 2 * np.pi, 721):
            # u_ddot with |n_ddot| = acc in direction phi of the tangent plane
            udd = np.linalg.lstsq(
                N, np.array([np.cos(phi), np.sin(phi), 0.0]) @ _tangent(N).T * acc, rcond=None
            )[0]
            f = actuator_forces_chart(mech, payload, load, u, (0.0, 0.0), udd, gravity=grav)[0]
            best = np.maximum(best, np.abs(f))
        np.testing.assert_array_less(best, fm.worst[i, j] * (1 + 1e-9))
        np.testing.assert_allclose(best, fm.worst[i, j], rtol=1e-4)
    assert fm.max_abs == pytest.approx(fm.worst.max())
    np.testing.assert_allclose(
        fm.static,
        actuator_forces_chart(
            mech, payload, load, attitude.euler_to_chart(fm.alpha.ravel(), fm.beta.ravel()), gravity=grav
        ).reshape(fm.static.shape),
    )


def _tangent(N):
    """Orthonormal basis [3, 3] whose first two columns span the columns of N."""
    q, _ = np.linalg.qr(np.column_stack([N, np.cross(N[:, 0], N[:, 1])]))
    return q


def test_bad_grid_is_named():
    with pytest.raises(InputError, match="n_beta >= 2"):
        dynamic_force_map(None, Payload(), PropellerLoad(), n_beta=1)
    with pytest.raises(InputError, match="beta_max"):
        dynamic_force_map(None, Payload(), PropellerLoad(), beta_max=math.pi / 2)
    with pytest.raises(InputError, match="angular_acceleration"):
        dynamic_force_map(None, Payload(), PropellerLoad(), angular_acceleration=-1.0)

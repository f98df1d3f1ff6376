"""Actuator forces by virtual work (issue 9)."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics.statics import actuator_forces, actuator_forces_chart, force_map
from thrustvec_opt.errors import WorkspaceError


def _vee_log(R):
    """Rotation vector of a small rotation matrix."""
    return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2


@pytest.mark.parametrize("alpha_deg, beta_deg", [(127.5, 36.6), (232.7, 30.0), (10.0, 5.0), (300.0, 36.6)])
def test_forces_match_finite_difference_virtual_work(alpha_deg, beta_deg):
    g = Geometry.paper()
    mech = Mechanism(g)
    a, b = np.radians(alpha_deg), np.radians(beta_deg)
    F, tau, h = 50.0, 1.5, 0.04
    f = actuator_forces(g, a, b, thrust=F, torque=tau, offset=h)
    d0 = mech.inverse(a, b)
    p0 = mech.pose(a, b)
    c0 = p0.origin + h * p0.axis

    def work(dd):
        p = mech.forward(d0 + dd, pose=True).pose
        c = p.origin + h * p.axis
        return F * p0.axis @ (c - c0) + tau * p0.axis @ _vee_log(p.rotation @ p0.rotation.T)

    eps = 1e-6
    fd = [-(work(eps * e) - work(-eps * e)) / (2 * eps) for e in np.eye(2)]
    np.testing.assert_allclose(f, fd, rtol=1e-6, atol=1e-6)


def test_home_pose_shares_thrust_equally():
    # At home the three bars are symmetric and the moment balance about x and y forces equal
    # vertical bar loads: each slider carries F/3. A torque about the axis does no work there.
    for g in (Geometry.paper(), Geometry.table1()):
        np.testing.assert_allclose(actuator_forces_chart(g, np.zeros(2), thrust=50.0), [50 / 3, 50 / 3], rtol=1e-12)
        np.testing.assert_allclose(actuator_forces_chart(g, np.zeros(2), torque=1.0), [0.0, 0.0], atol=1e-12)


def test_force_along_its_line_of_action_is_the_same_wrench():
    a, b = np.radians([40.0, 200.0]), np.radians([20.0, 36.6])
    np.testing.assert_allclose(actuator_forces(None, a, b, thrust=50.0, offset=0.0),
                               actuator_forces(None, a, b, thrust=50.0, offset=0.3), rtol=1e-12)


def test_mirror_symmetry_of_the_force_map():
    # The mechanism is symmetric about the xz-plane: slider 2 at alpha sees what slider 3 sees
    # at -alpha (the spin torque changes sign under the mirror).
    a = np.radians(np.arange(0, 360, 20.0))
    b = np.full_like(a, np.radians(30.0))
    f = actuator_forces(None, a, b, thrust=50.0)
    fm = actuator_forces(None, -a, b, thrust=50.0)
    np.testing.assert_allclose(f, fm[:, ::-1], rtol=1e-10)
    t = actuator_forces(None, a, b, torque=1.0)
    tm = actuator_forces(None, -a, b, torque=1.0)
    np.testing.assert_allclose(t, -tm[:, ::-1], atol=1e-10)


def test_force_map_maximum_is_on_the_grid_and_above_home():
    fm = force_map(Geometry.paper(), thrust=50.0, n_alpha=36, n_beta=5)
    assert fm.forces.shape == (5, 36, 2)
    a, b, s = fm.argmax
    assert fm.max_abs == pytest.approx(abs(actuator_forces(None, a, b, thrust=50.0)[s - 2]), rel=1e-12)
    assert fm.max_abs > 50 / 3


def test_bad_input():
    with pytest.raises(ValueError, match="thrust"):
        actuator_forces(None, 0.1, 0.2, thrust=np.nan)
    with pytest.raises(WorkspaceError, match="90"):
        actuator_forces(None, 0.1, 2.0, thrust=1.0)
    with pytest.raises(ValueError, match="beta_max"):
        force_map(beta_max=2.0)


def test_statics_is_the_dynamics_at_rest():
    # masses do no work at rest without gravity: a full payload at rest needs the statics' forces;
    # the statics' torque on the platform is minus the dynamics' shaft torque
    from thrustvec_opt.dynamics import Payload, PropellerLoad
    from thrustvec_opt.dynamics import actuator_forces_chart as dyn_forces

    g = Geometry.table1()
    rng = np.random.default_rng(5)
    u = rng.uniform(-0.35, 0.35, size=(8, 2))
    heavy = Payload(mass=2.0, bar_mass=0.3, carriage_mass=0.5, coulomb=3.0, viscous=40.0, volume=1e-3)
    load = PropellerLoad(thrust=37.0, torque=1.3, offset=0.02, spin_rate=900.0, rotor_inertia=1e-4,
                         added_mass=0.4)
    np.testing.assert_allclose(dyn_forces(g, heavy, load, u),
                               actuator_forces_chart(g, u, thrust=37.0, torque=-1.3, offset=0.02), rtol=1e-12,
                               atol=1e-12)

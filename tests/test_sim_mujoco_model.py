"""MuJoCo model: replay a stroke trajectory and compare with the kinematics (issue 9)."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics.statics import actuator_forces
from thrustvec_opt.model import attitude
from thrustvec_opt.sim.mujoco_model import coning_trajectory, mjcf, replay, write_mjcf

mujoco = pytest.importorskip("mujoco")


def test_mjcf_structure_without_simulation():
    root = ET.fromstring(mjcf(Geometry.paper()))
    assert [c.get("body1") for c in root.iter("connect")] == ["bar2", "bar3"]
    assert [a.get("joint") for a in root.iter("position")] == ["P2", "P3"]


def test_model_has_two_degrees_of_freedom():
    m = mujoco.MjModel.from_xml_string(mjcf(Geometry.paper()))
    # 1 (R1) + 3 (S1) + 2 x (slide + hinge) dofs, closed by 2 x 3 connect equations
    assert m.nv - 3 * m.neq == 2


def test_coning_replay_matches_kinematics():
    g = Geometry.paper()
    mech = Mechanism(g)
    t, d, ab = coning_trajectory(mech, math.radians(30.0), ramp=0.5, period=4.0, rate=25.0)
    rp = replay(g, t, d)
    fk = mech.forward(rp.strokes)
    n_fk = attitude.euler_to_axis(fk.alpha, fk.beta)
    n_cmd = attitude.euler_to_axis(ab[:, 0], ab[:, 1])
    # Kinematic consistency: the simulated platform sits where the forward kinematics of the
    # simulated slider positions puts it (soft loop-closure constraints: < 0.1 deg in motion).
    assert np.degrees(attitude.angle_between(rp.axis, n_fk)).max() < 0.1
    # Tracking of the planned attitude by the position servos.
    assert np.degrees(attitude.angle_between(rp.axis, n_cmd)).max() < 0.2
    assert rp.closure_error < 1e-4


def test_static_hold_is_exact(tmp_path):
    g = Geometry.table1()
    mech = Mechanism(g)
    path = write_mjcf(g, tmp_path / "rs2prs.xml")
    assert path.read_text() == mjcf(g)
    d0 = mech.inverse(math.radians(232.7), math.radians(36.6))
    t = np.linspace(0.0, 2.0, 41)
    d = np.outer(np.clip(t / 1.0, 0.0, 1.0), d0)
    rp = replay(g, t, d)
    fk = mech.forward(rp.strokes[-1])
    assert math.degrees(float(attitude.angle_between(rp.axis[-1], attitude.euler_to_axis(fk.alpha, fk.beta)))) < 1e-4
    np.testing.assert_allclose(rp.strokes[-1], d0, atol=1e-6)


def test_actuator_forces_match_simulated_equilibrium():
    # Third method for the statics: hold the platform in MuJoCo against a thrust and torque
    # applied to it and read the position servos' forces at equilibrium.
    g = Geometry.paper()
    mech = Mechanism(g)
    m = mujoco.MjModel.from_xml_string(mjcf(g))
    data = mujoco.MjData(m)
    pid = m.body("platform").id
    adr = [m.joint(f"P{k}").qposadr[0] for k in (2, 3)]
    d0 = mech.inverse(math.radians(127.5), math.radians(30.0))
    F, tau = 50.0, 2.0
    for s in np.linspace(0.0, 1.0, 1500):
        data.ctrl[:] = s * d0
        mujoco.mj_step(m, data)
    for _ in range(4000):
        n = data.xmat[pid].reshape(3, 3)[:, 2]
        data.xfrc_applied[pid, :3] = F * n  # at the platform's centre of mass, on the axis
        data.xfrc_applied[pid, 3:] = tau * n
        mujoco.mj_step(m, data)
    fk = mech.forward(data.qpos[adr])  # the servos deflect ~1 mm under load
    expected = actuator_forces(g, fk.alpha, fk.beta, thrust=F, torque=tau)
    np.testing.assert_allclose(data.actuator_force, expected, rtol=2e-3)


# ---------------------------------------------------------------------------- dynamics (issue 16)
@pytest.mark.parametrize("ff_scale", [1.0, 0.7])
def test_replayed_manoeuvre_needs_the_forces_of_the_dynamics(ff_scale):
    # MuJoCo's servos (with a feed-forward that keeps the motion smooth; scaled by 0.7 the
    # servos make up 30 % of the force themselves) exert what MuJoCo's own rigid-body model
    # needs for the simulated motion; the dynamics must give the same at the simulated states
    from dynamics_reference import mujoco_dynamic

    err, peak, share, closure = mujoco_dynamic(ff_scale)
    assert share > 0.3  # the motion, not the statics, dominates the forces
    assert err <= 0.02
    assert closure < 1e-5


def test_static_hold_needs_the_forces_of_the_statics_with_gravity_and_buoyancy():
    from dynamics_reference import mujoco_static

    assert mujoco_static() <= 0.005

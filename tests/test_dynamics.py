"""Inverse dynamics (issue 16): checked against Lagrange's equations built from the energies
(:mod:`dynamics_reference`), momentum balance, and physics (gyroscopic forces do no work)."""

from __future__ import annotations

import numpy as np
import pytest
from dynamics_reference import EnergyModel, _fd, _full_model, lagrange_errors

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import (
    Payload,
    PropellerLoad,
    actuator_forces_chart,
    bulkhead_wrench_chart,
    vehicle_gravity,
)
from thrustvec_opt.errors import InputError, WorkspaceError


def test_forces_match_lagrange_equations_of_the_energies():
    # full model (platform, bars, carriages, gyroscope, added mass, thrust, torque, gravity,
    # buoyancy, friction) on random states
    errors = lagrange_errors(range(4))
    assert max(errors) <= 1e-6, errors


def test_each_term_matches_lagrange_on_its_own():
    # a wrong term could hide behind a large thrust: check the inertial, gyroscopic and
    # added-mass parts with nothing else acting
    g = Geometry.table1()
    rng = np.random.default_rng(7)
    u, ud, udd = np.array([0.2, -0.35]), rng.normal(size=2) * 3.0, rng.normal(size=2) * 30.0
    cases = {
        "platform": (
            Payload(mass=0.4, coulomb=0, viscous=0, bar_mass=0, carriage_mass=0, volume=0),
            PropellerLoad(),
        ),
        "bars+carriages": (Payload(mass=0, inertia=(0, 0), coulomb=0, viscous=0, volume=0), PropellerLoad()),
        "gyroscopic": (Payload.massless(), PropellerLoad(spin_rate=500.0, rotor_inertia=3e-5)),
        "added mass": (Payload.massless(), PropellerLoad(added_mass=0.3, added_inertia=2e-5, offset=-0.08)),
    }
    for name, (payload, load) in cases.items():
        f = actuator_forces_chart(g, payload, load, u, ud, udd)[0]
        f_ref = EnergyModel(g, payload, load, np.zeros(3)).forces(u, ud, udd)
        assert np.max(np.abs(f_ref)) > 1e-3, name
        assert np.max(np.abs(f - f_ref)) <= 1e-6 * np.max(np.abs(f_ref)), (name, f, f_ref)


def test_gyroscopic_forces_do_no_work():
    # the gyroscopic generalized force is skew in u_dot: it changes no energy
    rng = np.random.default_rng(3)
    load = PropellerLoad(spin_rate=600.0, rotor_inertia=4e-5)
    mech = Mechanism(Geometry.paper())
    for _ in range(5):
        u = rng.uniform(-0.35, 0.35, size=2)
        ud = rng.normal(size=2)
        f = actuator_forces_chart(mech, Payload.massless(), load, u, ud)[0]
        dd = mech.jacobian_chart(u) @ ud
        assert abs(f @ dd) <= 1e-12 * np.abs(f).max() * np.abs(dd).max()
        assert np.abs(f).max() > 0.01


def test_static_bulkhead_wrench_is_the_sum_of_external_loads():
    g = Geometry.paper()
    payload, load = _full_model()
    load = PropellerLoad(thrust=30.0, torque=0.4, offset=-0.05)
    grav = vehicle_gravity(pitch=0.3, roll=-0.2)
    u = np.array([[0.1, 0.3], [-0.4, 0.1]])
    W = bulkhead_wrench_chart(g, payload, load, u, gravity=grav)
    n = Mechanism(g).pose_chart(u).axis
    total_mass = payload.mass + 3 * payload.bar_mass + 2 * payload.carriage_mass
    expected_force = load.thrust * n + (total_mass - load.rho * payload.volume) * grav
    np.testing.assert_allclose(W[:, :3], expected_force, rtol=1e-12, atol=1e-10)


def test_bulkhead_wrench_is_minus_the_rate_of_momentum_in_free_motion():
    # with no external load the mechanism pushes on the bulkhead exactly -dP/dt and -dH/dt
    g = Geometry.paper()
    payload = Payload(coulomb=0.0, viscous=0.0, volume=0.0)
    load = PropellerLoad(spin_rate=400.0, rotor_inertia=2e-5)
    ref = EnergyModel(g, payload, load, np.zeros(3))
    u0, ud, udd = np.array([0.25, -0.15]), np.array([1.5, -2.0]), np.array([10.0, 5.0])

    def momenta(t):
        u = u0 + ud * t + 0.5 * udd * t * t
        v = ud + udd * t
        J, Om = ref.jacobians(u)
        pts, T, n = ref.points(u)
        w = Om @ v
        P = payload.mass * J["c"] @ v
        H = np.cross(pts["c"], payload.mass * J["c"] @ v) + T @ np.asarray(payload.inertia) @ T.T @ w
        H = H + load.rotor_inertia * load.spin_rate * n
        for i in range(3):
            A, B, vA, vB = pts[f"A{i}"], pts[f"B{i}"], J[f"A{i}"] @ v, J[f"B{i}"] @ v
            P = P + payload.bar_mass * (vA + vB) / 2
            H = H + payload.bar_mass * (
                np.cross(A, vA) / 3 + (np.cross(A, vB) + np.cross(B, vA)) / 6 + np.cross(B, vB) / 3
            )
            if i:
                P = P + payload.carriage_mass * vA
                H = H + np.cross(A, payload.carriage_mass * vA)
        return np.concatenate([P, H])

    rate = _fd(momenta, 0.0, 1.0, h=1e-3)
    W = bulkhead_wrench_chart(g, payload, load, u0, ud, udd)[0]
    np.testing.assert_allclose(W, -rate, rtol=0, atol=1e-7 * np.abs(rate).max())


def test_stroke_rate_variant_equals_chart_variant():
    from thrustvec_opt.dynamics import actuator_forces

    g = Geometry.paper()
    mech = Mechanism(g)
    payload, load = _full_model()
    rng = np.random.default_rng(11)
    u = rng.uniform(-0.3, 0.3, size=(6, 2))
    ud = rng.normal(size=(6, 2))
    udd = rng.normal(size=(6, 2)) * 10
    J = mech.jacobian_chart(u)
    # stroke rates of the chart motion: d_dot = J u_dot, d_ddot = J u_ddot + (dJ/dt) u_dot
    h = 1e-4
    Jp, Jm = mech.jacobian_chart(u + h * ud), mech.jacobian_chart(u - h * ud)
    vd = np.einsum("nij,nj->ni", J, ud)
    vdd = np.einsum("nij,nj->ni", J, udd) + np.einsum("nij,nj->ni", (Jp - Jm) / (2 * h), ud)

    class Traj:
        chart, velocity, acceleration = u, vd, vdd

    f1 = actuator_forces(mech, payload, load, Traj())
    f2 = actuator_forces_chart(mech, payload, load, u, ud, udd)
    np.testing.assert_allclose(f1, f2, rtol=1e-6, atol=1e-6 * np.abs(f2).max())


def test_bad_input_is_named():
    with pytest.raises(InputError, match="Payload.mass"):
        Payload(mass=-1.0)
    with pytest.raises(InputError, match="positive semi-definite"):
        Payload(inertia=[[1e-4, 0, 0], [0, -1e-4, 0], [0, 0, 1e-4]])
    with pytest.raises(InputError, match="PropellerLoad.thrust"):
        PropellerLoad(thrust=float("nan"))
    with pytest.raises(InputError, match="gravity"):
        actuator_forces_chart(None, Payload(), PropellerLoad(), [0.1, 0.1], gravity=[0, 1])
    with pytest.raises(WorkspaceError):
        actuator_forces_chart(None, Payload(), PropellerLoad(), [0.9, 0.0])
    with pytest.raises(InputError, match="u_dot"):
        actuator_forces_chart(None, Payload(), PropellerLoad(), [[0.1, 0.1]], [[np.inf, 0.0]])

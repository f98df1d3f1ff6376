"""The vehicle model (issue 27, section 1): matrices, properties, coefficients, refusals.

Expected values are computed here independently of the package (other formulas of the same
quantities, or the published numbers), never read back from it. The mass-matrix and Coriolis
checks measure through ``tests/vehicle_checks.py`` (docs/vehicle.md quotes the same figures).
"""
from __future__ import annotations

import dataclasses
import json
import math

import casadi as ca
import numpy as np
import pytest
import vehicle_checks

from thrustvec_opt.errors import InputError, InputTypeError, ShapeError
from thrustvec_opt.vehicle import Fins, Thruster, Vehicle, auv_system

RNG = np.random.default_rng(27)


@pytest.fixture(scope="module")
def remus():
    return Vehicle.remus100()


def test_remus_preset_numbers(remus):
    # neutrally buoyant spheroid of L = 1.6 m, D = 0.19 m in rho = 1026 kg/m^3 (remus100.m)
    m = 4 / 3 * math.pi * 1026 * 0.8 * 0.095**2
    assert remus.mass == pytest.approx(m, rel=1e-12)
    assert 30.5 < remus.mass < 31.5
    assert remus.buoyancy == pytest.approx(remus.weight, rel=1e-12)
    assert remus.r_g == (0.0, 0.0, 0.02)
    assert np.allclose(np.diag(remus.inertia), [0.4 * m * 0.095**2, 0.2 * m * (0.64 + 0.095**2),
                                               0.2 * m * (0.64 + 0.095**2)])


def test_added_mass_imlay_form(remus):
    # Fossen 2021 eq. 8.163 (Imlay's form of the pitch/yaw added inertia), not Lamb's k' form
    a, b, rho = 0.8, 0.095, 1026.0
    m = 4 / 3 * math.pi * rho * a * b * b
    e = math.sqrt(1 - (b / a) ** 2)
    log = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e * e) / (2 * e**3) * log
    a55 = 0.2 * m * (b * b - a * a) ** 2 * (alpha0 - beta0) / (
        2 * (b * b - a * a) + (b * b + a * a) * (beta0 - alpha0))
    MA = np.asarray(remus.added_mass)
    assert MA[4, 4] == pytest.approx(a55, rel=1e-10)
    assert MA[5, 5] == pytest.approx(a55, rel=1e-10)
    assert MA[0, 0] == pytest.approx(alpha0 / (2 - alpha0) * m, rel=1e-12)
    # slender body: axial added mass small, transverse close to the displaced mass
    assert MA[0, 0] < 0.05 * m < MA[1, 1] and MA[1, 1] == pytest.approx(m, rel=0.1)


def test_mass_matrix_spd(remus):
    M = remus.mass_matrix
    m = vehicle_checks.mass_matrix()          # quoted in docs/vehicle.md
    assert m["asymmetry"] <= 1e-12 * m["eig_max"]
    assert m["eig_min"] > 0
    # the CG offset couples surge-pitch and sway-roll with m z_g (Fossen 2021 eq. 3.44)
    assert M[0, 4] == pytest.approx(remus.mass * 0.02)
    assert M[1, 3] == pytest.approx(-remus.mass * 0.02)


@pytest.mark.parametrize("munk", [False, True])
def test_coriolis_does_no_work(munk):
    m = vehicle_checks.coriolis(munk)          # quoted in docs/vehicle.md
    assert m["work"] < vehicle_checks.TOL["coriolis"]
    assert m["damping"] == 0


def test_damping_dissipates(remus):
    for _ in range(20):
        nu = RNG.normal(size=6)
        _, damp = (np.asarray(o, float).ravel() for o in remus.hydrodynamics(nu))
        assert nu @ damp > 0


def test_axial_drag_is_allen_cd(remus):
    # at speed the linear surge term has faded: X = -1/2 rho Cd pi (D/2)^2 U^2, Cd = 0.42
    U = 2.0
    _, damp = remus.hydrodynamics([U, 0, 0, 0, 0, 0])
    quad = 0.5 * 1026 * 0.42 * math.pi * 0.095**2 * U * U
    lin = remus.mass_matrix[0, 0] / 20 * math.exp(-3 * U) * U
    assert float(damp[0]) == pytest.approx(quad + lin, rel=1e-9)


def test_restoring_is_pendulum(remus):
    # neutrally buoyant with BG = 0.02 m: g = (0, 0, 0, W BG sin(phi), W BG sin(theta), 0) for
    # pure roll and pure pitch
    W = remus.weight
    g = np.asarray(remus.restoring([0, 0, 0, 0.3, 0, 0]), float).ravel()
    assert np.allclose(g, [0, 0, 0, W * 0.02 * math.sin(0.3), 0, 0], atol=1e-12)
    g = np.asarray(remus.restoring([0, 0, 0, 0, -0.2, 0]), float).ravel()
    assert np.allclose(g, [0, 0, 0, 0, W * 0.02 * math.sin(-0.2), 0], atol=1e-12)


def test_dynamics_signature_and_rest(remus):
    f = remus.dynamics
    assert f.name() == "vehicle_dynamics" and f.size1_in(0) == 12 and f.size1_in(1) == 6
    assert np.allclose(np.asarray(f(np.zeros(12), np.zeros(6))), 0)
    fc = remus.dynamics_current
    # a vehicle drifting with the current feels no hydrodynamic force
    x = np.zeros(12)
    x[5] = 0.7
    vc = np.array([0.3, -0.2, 0.0])
    R = np.array([[math.cos(0.7), -math.sin(0.7), 0], [math.sin(0.7), math.cos(0.7), 0], [0, 0, 1]])
    x[6:9] = R.T @ vc
    xd = np.asarray(fc(x, np.zeros(6), vc), float).ravel()
    assert np.allclose(xd[:3], vc, atol=1e-14)
    assert np.allclose(xd[6:], 0, atol=1e-14)
    # derivatives are finite at rest (the OCP starts there)
    xs = ca.SX.sym("x", 12)
    J = ca.Function("J", [xs], [ca.jacobian(f(xs, ca.DM.zeros(6)), xs)])
    assert np.all(np.isfinite(np.asarray(J(np.zeros(12)))))


def test_parameters_plain_and_rebuild(remus):
    p = remus.parameters()
    json.dumps(p)
    names = [f.name for f in dataclasses.fields(Vehicle)]
    assert Vehicle(**{k: p[k] for k in names}) == remus
    assert p["state_names"][:3] == ["x", "y", "z"]


def test_from_hull_heavy_and_defaults():
    v = Vehicle.from_hull(2.0, 0.3, mass=80.0)
    displaced = 4 / 3 * math.pi * 1026 * 1.0 * 0.15**2
    assert v.buoyancy == pytest.approx(displaced * v.gravity)
    assert v.weight == pytest.approx(80 * v.gravity)
    assert Vehicle.from_hull(1.6, 0.19).mass == pytest.approx(Vehicle.remus100().mass)


@pytest.mark.parametrize("change, err", [
    (dict(mass=-1.0), InputError), (dict(mass=float("nan")), InputError), (dict(length=0.1), InputError),
    (dict(r_g=(0, 0)), ShapeError), (dict(r_g=(0, 0, 5.0)), InputError), (dict(r_g="up"), InputTypeError),
    (dict(inertia=np.diag([1.0, -1.0, 1.0])), InputError), (dict(strips=True), InputError),
    (dict(damping="no"), InputError), (dict(added_mass=-np.eye(6)), InputError),
    (dict(t_yaw=0.0), InputError),
])
def test_vehicle_refuses(remus, change, err):
    with pytest.raises(err) as info:
        dataclasses.replace(remus, **change)
    assert isinstance(info.value, ValueError)
    assert next(iter(change)) in str(info.value)


# ----------------------------------------------------------------------------- thruster
def test_mounting_is_proper_rotation():
    th = Thruster()
    R = np.asarray(th.R_bd)
    assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(th.axis_body([0.0, 0.0]), [1, 0, 0])
    # device y -> body -y, device x -> body z
    s = math.sin(0.1)
    assert np.allclose(th.axis_body([0.0, s]), [math.cos(0.1), -s, 0])
    assert np.allclose(th.axis_body([s, 0.0]), [math.cos(0.1), 0, s])
    with pytest.raises(InputError, match="proper rotation"):
        Thruster(R_bd=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InputError, match="kt_max"):
        Thruster(kt_max=0.5)


def test_axis_rate_matches_finite_difference():
    th = Thruster()
    u, ud = np.array([0.1, -0.2]), np.array([0.3, 0.5])
    h = 1e-6
    fd = (th.axis_body(u + h * ud) - th.axis_body(u - h * ud)) / (2 * h)
    assert np.allclose(th.axis_rate_body(u, ud), fd, atol=1e-8)
    us, uds = ca.SX.sym("u", 2), ca.SX.sym("ud", 2)
    f = ca.Function("f", [us, uds], [th.axis_rate_body(us, uds)])
    assert np.allclose(np.asarray(f(u, ud)).ravel(), fd, atol=1e-8)


def test_open_water_published_fit_and_continuation():
    th = Thruster()
    rho, D = 1026.0, 0.14
    n = 1525 / 60
    for J in (0.0, 0.3, 0.6632):
        KT = 0.4566 + (0.1798 - 0.4566) / 0.6632 * J
        KQ = 0.0700 + (0.0312 - 0.0700) / 0.6632 * J
        T, Q = th.open_water(n, J * n * D)
        assert T == pytest.approx(rho * n * n * D**4 * KT, rel=1e-12)
        assert Q == pytest.approx(rho * n * n * D**5 * KQ, rel=1e-12)
    # beyond J_max: positive, decaying, continuous with a continuous slope
    Ts = [th.open_water(n, J * n * D)[0] for J in np.linspace(0.6632 - 1e-4, 3.0, 200)]
    assert min(Ts) > 0 and np.all(np.diff(Ts) < 0)
    h = 1e-7
    left = (th.open_water(n, (0.6632 - h) * n * D)[0] - th.open_water(n, (0.6632 - 2 * h) * n * D)[0]) / h
    right = (th.open_water(n, (0.6632 + 2 * h) * n * D)[0] - th.open_water(n, (0.6632 + h) * n * D)[0]) / h
    assert left == pytest.approx(right, rel=1e-4)
    assert th.open_water(0.0, 1.0) == (0.0, 0.0)


def test_wrench_moment_and_gyroscope():
    th = dataclasses.replace(Thruster(), torque_factor=0.0)
    n, a = 20.0, np.array([math.cos(0.1), -math.sin(0.1), 0.0])
    tau = np.asarray(th.wrench(np.zeros(6), n, a, np.zeros(3), 0.0), float).ravel()
    T = th.open_water(n, 0.0)[0]
    F = 0.9 * T * a
    assert np.allclose(tau[:3], F)
    assert np.allclose(tau[3:], np.cross([-0.8, 0, 0], F))
    # tilting the spinning rotor: torque -J_r s omega_s a_dot on the hull
    ad = np.array([0.0, 0.0, 0.5])
    tau2 = np.asarray(th.wrench(np.zeros(6), n, a, ad, 0.0), float).ravel()
    assert np.allclose(tau2[3:] - tau[3:], -3e-4 * (-1) * 2 * math.pi * n * ad)
    # spinning up: reaction -J_r s omega_s_dot a
    tau3 = np.asarray(th.wrench(np.zeros(6), n, a, np.zeros(3), 5.0), float).ravel()
    assert np.allclose(tau3[3:] - tau[3:], 3e-4 * 2 * math.pi * 5.0 * a)


def test_fins_and_system_signature(remus):
    th = Thruster.for_vehicle(remus)
    fins = Fins.for_vehicle(remus)
    f = auv_system(remus, th, fins)
    assert f.name() == "auv"
    assert [f.size1_in(i) for i in range(6)] == [13, 2, 2, 1, 2, 3] and f.size1_out(0) == 13
    x = np.zeros(13)
    x[6], x[12] = 2.0, 20.0
    base = np.asarray(f(x, [0, 0], [0, 0], 0, [0, 0], [0, 0, 0]), float).ravel()
    rud = np.asarray(f(x, [0, 0], [0, 0], 0, [0.1, 0], [0, 0, 0]), float).ravel()
    nofin = np.asarray(auv_system(remus, th)(x, [0, 0], [0, 0], 0, [0.1, 0], [0, 0, 0]), float).ravel()
    assert np.allclose(nofin, base)                 # fins=None: the input has no effect
    # rudder force Y = -1/2 rho U^2 (2 S_fin) CL delta at x = -0.8: yaw moment x Y
    Y = -0.5 * 1026 * 4.0 * 2 * 0.00665 * 0.5 * 0.1
    tau = np.zeros(6)
    tau[0], tau[1], tau[5] = -0.5 * 1026 * 4 * 2 * 0.00665 * 0.5 * 0.01, Y, -0.8 * Y
    d = np.linalg.solve(remus.mass_matrix, tau)
    assert np.allclose(rud[6:12] - base[6:12], d, atol=1e-12)
    with pytest.raises(InputTypeError):
        auv_system(remus, "propeller")

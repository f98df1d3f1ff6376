"""Independent references of the vehicle simulation's physical checks (issue 27, section 2).

Each computes what :func:`thrustvec_opt.vehicle.simulate.simulate` must reproduce, another way:
the straight-line speed by a scalar root find of the thrust-drag balance written from the
published coefficients (``remus100.m``), the steady turn of the model linearised by central
differences about straight motion, and the impulse of the ideal-fluid (Kirchhoff) body from the
mass matrix. Used by ``tests/vehicle_checks.py`` (the checks as measurements: the tests assert on
them, ``docs/make_vehicle_checks.py`` quotes them in docs/vehicle.md). Uses scipy (a test
dependency).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from thrustvec_opt.vehicle import Thruster, Vehicle, auv_system
from thrustvec_opt.vehicle.simulate import VehicleRun

#: The published open-water line of ``remus100.m`` (K_T at J = 0 and at J_max, J_max) and the
#: model's wake factor 1 - w, thrust deduction t, axial C_d, planform factor and surge time
#: constant T1 [s], written out here rather than read from the package.
KT0, KT_MAX, J_MAX = 0.4566, 0.1798, 0.6632
WAKE, DEDUCTION, CD_AXIAL, PLANFORM, T_SURGE = 0.944, 0.1, 0.42, 0.7, 20.0


def advance_ratio(thruster: Thruster, speed: float) -> float:
    """J = V_a / (n D) at n_max, V_a = (1 - w) U."""
    return WAKE * speed / (thruster.n_max * thruster.diameter)


def straight_speed(v: Vehicle, th: Thruster) -> float:
    """U with (1 - t) T(U) = X_drag(U) from the published coefficients (remus100.m)."""
    rho, D, n = v.rho, th.diameter, th.n_max
    b = v.diameter / 2
    S = PLANFORM * v.length * v.diameter
    cd0 = CD_AXIAL * math.pi * b * b / S

    slope = (KT_MAX - KT0) / J_MAX

    def thrust(U):
        J = advance_ratio(th, U)
        # the published line up to J_max, the documented exponential continuation beyond
        kt = KT0 + slope * J if J <= J_MAX else KT_MAX * math.exp(slope * (J - J_MAX) / KT_MAX)
        return rho * n * n * D**4 * kt

    m11 = v.mass + np.asarray(v.added_mass)[0, 0]

    def drag(U):
        return 0.5 * rho * S * cd0 * U * U + m11 / T_SURGE * math.exp(-3 * U) * U

    return brentq(lambda U: (1 - DEDUCTION) * thrust(U) - drag(U), 0.1, 3.5, xtol=1e-14)


def steady_turn_linear(remus: Vehicle, th: Thruster, x0, uy: float) -> float:
    """Steady yaw rate [rad/s] of the model linearised (central differences) about the straight
    motion ``x0`` (13 states) for the chart input u = (0, ``uy``).

    Raises
    ------
    ArithmeticError
        If the straight motion is not stable (no steady turn of the linear model).
    """
    f = auv_system(remus, th)

    def F(x, u):
        return np.asarray(f(x, [0, u], [0, 0], 0, [0, 0], [0, 0, 0]), float).ravel()

    idx = [3, 4, 6, 7, 8, 9, 10, 11]                        # phi, theta, u ... r
    h = 1e-6
    A = np.zeros((8, 8))
    for j, c in enumerate(idx):
        e = np.zeros(13)
        e[c] = h
        A[:, j] = (F(x0 + e, 0) - F(x0 - e, 0))[idx] / (2 * h)
    B = (F(x0, h) - F(x0, -h))[idx] / (2 * h)
    if not np.all(np.linalg.eigvals(A).real < 0):
        raise ArithmeticError("the straight motion is not stable: the linear model has no steady turn")
    return float(np.linalg.solve(A, -B * uy)[7])


def impulse(v: Vehicle, run: VehicleRun) -> tuple[np.ndarray, np.ndarray]:
    """Linear impulse (NED) [N s] and its vertical angular impulse about the NED origin [N m s]
    at every sample of ``run``: M nu rotated into NED (Fossen's R_zyx written out)."""
    M = v.mass_matrix
    out_p, out_h = [], []
    for eta, nu in zip(run.eta, run.nu, strict=True):
        f, t, s = eta[3:]
        cf, sf, ct, st, cp, sp = math.cos(f), math.sin(f), math.cos(t), math.sin(t), math.cos(s), math.sin(s)
        R = np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                      [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf], [-st, ct * sf, ct * cf]])
        imp = M @ nu
        p = R @ imp[:3]
        h = R @ imp[3:] + np.cross(eta[:3], p)
        out_p.append(p)
        out_h.append(h[2])
    return np.array(out_p), np.array(out_h)

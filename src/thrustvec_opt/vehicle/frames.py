"""Frames of the vehicle: ZYX Euler rotation, Euler-rate matrix, cross-product matrix (CasADi).

Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., 2021, §2.2:
body -> NED rotation R_zyx (eq. 2.18), Theta_dot = T(Theta) omega (eq. 2.28; singular at
theta = +-90 deg) and S(a) b = a x b.
"""
from __future__ import annotations

import casadi as ca

__all__ = ["skew", "rotation_zyx", "euler_rate_matrix"]


def skew(a):
    """The cross-product matrix S(a), S(a) b = a x b (Fossen 2021 eq. 2.10).

    Parameters
    ----------
    a : casadi.SX or sequence (3,)
        The vector (any unit).

    Returns
    -------
    casadi.SX (3, 3)
        S(a), skew-symmetric.
    """
    return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]), ca.horzcat(-a[1], a[0], 0))


def rotation_zyx(phi, theta, psi):
    """Rotation body -> NED of ZYX Euler angles (Fossen 2021 eq. 2.18), as a CasADi matrix.

    Parameters
    ----------
    phi, theta, psi : casadi.SX or float
        Roll, pitch, yaw [rad].

    Returns
    -------
    casadi.SX, shape (3, 3)
        R_b^n (dimensionless).
    """
    cf, sf, ct, st, cp, sp = ca.cos(phi), ca.sin(phi), ca.cos(theta), ca.sin(theta), ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st),
        ca.horzcat(sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf),
        ca.horzcat(-st, ct * sf, ct * cf))


def euler_rate_matrix(phi, theta):
    """T(Theta) with Theta_dot = T omega (Fossen 2021 eq. 2.28); singular at theta = +-90 deg.

    Parameters
    ----------
    phi, theta : casadi.SX or float
        Roll, pitch [rad].

    Returns
    -------
    casadi.SX, shape (3, 3)
        T (1/rad per rad/s, i.e. dimensionless).
    """
    cf, sf, ct, tt = ca.cos(phi), ca.sin(phi), ca.cos(theta), ca.tan(theta)
    return ca.vertcat(ca.horzcat(1, sf * tt, cf * tt), ca.horzcat(0, cf, -sf), ca.horzcat(0, sf / ct, cf / ct))

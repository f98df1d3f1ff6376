"""The vehicle with its vectored thruster (and optionally fins) as one CasADi function.

State x[13] = the 12 of :attr:`Vehicle.dynamics` (x, y, z [m, NED], phi, theta, psi [rad],
u, v, w [m/s], p, q, r [rad/s]) and the shaft speed n [rev/s]. Inputs: the device's chart point
u = (n_x, n_y) and its rate [1/s], the shaft acceleration ndot [rev/s^2], the fin deflections
(delta_r, delta_s) [rad] and the ocean current v_c (NED) [m/s].
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from ..errors import InputTypeError
from .fins import Fins
from .hull import Vehicle
from .thruster import Thruster

__all__ = ["auv_system", "SYSTEM_STATE_NAMES"]

#: Names of the 13 states of :func:`auv_system`, in order.
SYSTEM_STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "n")


def auv_system(vehicle: Vehicle, thruster: Thruster, fins: Fins | None = None) -> ca.Function:
    """``auv(x[13], u_chart[2], u_chart_rate[2], ndot, fins[2], v_c[3]) -> xdot[13]`` (cached).

    The thruster's wrench (:attr:`Thruster.wrench`, with the velocity relative to the water) and
    the fins' (:attr:`Fins.wrench`; no effect when ``fins`` is None) drive
    :attr:`Vehicle.dynamics_current`; n_dot = ndot.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.
    fins : Fins, optional
        Rudder and stern planes; None: the ``fins`` input is ignored.

    Returns
    -------
    casadi.Function
        ``auv`` (SX, exact derivatives).

    Raises
    ------
    InputTypeError
        If an argument is not of its class.
    """
    if not isinstance(vehicle, Vehicle):
        raise InputTypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    if not isinstance(thruster, Thruster):
        raise InputTypeError(f"thruster must be a Thruster, got {type(thruster).__name__}")
    if fins is not None and not isinstance(fins, Fins):
        raise InputTypeError(f"fins must be Fins or None, got {type(fins).__name__}")
    return _system(vehicle, thruster, fins)


@lru_cache(maxsize=64)
def _system(vehicle: Vehicle, thruster: Thruster, fins: Fins | None) -> ca.Function:
    x, uc, ucd = ca.SX.sym("x", 13), ca.SX.sym("u_chart", 2), ca.SX.sym("u_chart_rate", 2)
    nd, df, vc = ca.SX.sym("ndot"), ca.SX.sym("fins", 2), ca.SX.sym("v_c", 3)
    x12, n = x[:12], x[12]
    nu_r = vehicle.relative_velocity(x12, vc)
    a = thruster.axis_body(uc)
    ad = thruster.axis_rate_body(uc, ucd)
    tau = thruster.wrench(nu_r, n, a, ad, nd)
    if fins is not None:
        tau = tau + fins.wrench(nu_r, df)
    xdot = ca.vertcat(vehicle.dynamics_current(x12, tau, vc), nd)
    return ca.Function("auv", [x, uc, ucd, nd, df, vc], [xdot],
                       ["x", "u_chart", "u_chart_rate", "ndot", "fins", "v_c"], ["xdot"])

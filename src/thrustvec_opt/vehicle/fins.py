"""The hull's own steering fins: a rudder and stern planes (remus100.m), for comparison.

Forces of the deflections delta_r (rudder) and delta_s (stern planes) [rad], with the relative
speeds U_rh^2 = u_r^2 + v_r^2 and U_rv^2 = u_r^2 + w_r^2 (Fossen's MSS ``remus100.m``)::

    Y_r = -1/2 rho U_rh^2 A_r C_L_dr delta_r          X_r = -1/2 rho U_rh^2 A_r C_L_dr delta_r^2
    Z_s = -1/2 rho U_rv^2 A_s C_L_ds delta_s          X_s = -1/2 rho U_rv^2 A_s C_L_ds delta_s^2

at (x_fin, 0, 0); the moments are r x F: N = x_fin Y_r, M = -x_fin Z_s. (remus100.m writes
M = x_s Z_s; r x F gives the opposite sign, kept here so that a stern-plane force behaves like
any other force at the stern.)

==========================  ==================  =============================================
quantity                    value               source
==========================  ==================  =============================================
fin area S_fin              0.00665 m^2         remus100.m (2024); A_r = A_s = 2 S_fin
C_L_dr, C_L_ds              0.5, 0.7            remus100.m
max deflection              15 deg              issue 27 (remus100.m saturates at 20 deg)
x_fin                       -0.8 m              remus100.m (x = -L/2)
==========================  ==================  =============================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca

from .checks import number

__all__ = ["Fins"]


@dataclass(frozen=True)
class Fins:
    """Rudder and stern planes, SI units (validated).

    Parameters
    ----------
    fin_area : float
        Area of one fin S_fin [m^2]; rudder and stern planes have 2 S_fin each.
    lift_rudder, lift_stern : float
        Lift slopes C_L_dr, C_L_ds [1/rad].
    max_deflection : float
        Largest |delta| [rad] (the simulation refuses more; the optimal control bounds it).
    x_fin : float
        Longitudinal position of the fins [m] (< 0: aft of the origin).
    rho : float
        Water density [kg/m^3].

    Raises
    ------
    InputError
        A field out of range.
    """

    fin_area: float = 0.00665
    lift_rudder: float = 0.5
    lift_stern: float = 0.7
    max_deflection: float = math.radians(15.0)
    x_fin: float = -0.8
    rho: float = 1026.0

    def __post_init__(self) -> None:
        for f in ("fin_area", "lift_rudder", "lift_stern", "rho"):
            object.__setattr__(self, f, number("Fins", f, getattr(self, f), positive=True))
        object.__setattr__(self, "max_deflection",
                           number("Fins", "max_deflection", self.max_deflection, positive=True, maximum=math.pi / 2))
        object.__setattr__(self, "x_fin", number("Fins", "x_fin", self.x_fin))

    @classmethod
    def for_vehicle(cls, vehicle, **changes) -> Fins:
        """The remus100.m fins at x = -L/2 of ``vehicle`` (its rho).

        Parameters
        ----------
        vehicle : Vehicle
            The hull.
        **changes
            Further fields.

        Returns
        -------
        Fins
            The fins at the vehicle's stern, in its water.
        """
        changes.setdefault("x_fin", -0.5 * vehicle.length)
        changes.setdefault("rho", vehicle.rho)
        return replace(cls(), **changes)

    @property
    def wrench(self) -> ca.Function:
        """``fin_wrench(nu[6], fins[2]) -> tau[6]``: nu relative to the water [m/s, rad/s], fins =
        (delta_r, delta_s) [rad]; tau force [N] and moment about the body origin [N m]."""
        return _wrench(self)


@lru_cache(maxsize=64)
def _wrench(f: Fins) -> ca.Function:
    nu, d = ca.SX.sym("nu", 6), ca.SX.sym("fins", 2)
    u, v, w = nu[0], nu[1], nu[2]
    kr = 0.5 * f.rho * (u * u + v * v) * 2 * f.fin_area * f.lift_rudder
    ks = 0.5 * f.rho * (u * u + w * w) * 2 * f.fin_area * f.lift_stern
    Y, Z = -kr * d[0], -ks * d[1]
    X = -kr * d[0] ** 2 - ks * d[1] ** 2
    tau = ca.vertcat(X, Y, Z, 0, -f.x_fin * Z, f.x_fin * Y)
    return ca.Function("fin_wrench", [nu, d], [tau], ["nu", "fins"], ["tau"])

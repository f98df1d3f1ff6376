"""The vectored thruster: open-water propeller, its mounting at the stern, its wrench on the hull.

The device tilts the propeller; its thrust axis is the device's axis n of
:mod:`thrustvec_opt.model.attitude` (chart u = (n_x, n_y), n_z = sqrt(1 - |u|^2) > 0), mapped
into the body by the mounting rotation ``R_bd`` (device frame -> body frame). The propeller:

* thrust T = rho D^4 n|n| K_T(J), shaft torque Q = rho D^5 n|n| K_Q(J), J = V_a / (n D),
  V_a = (1 - w) a . (v_r + omega x r_p), the inflow along the axis at the propeller;
* K_T, K_Q linear in J between the bollard values (K_T0, K_Q0) and (K_T_max, K_Q_max) at
  J_max = 0.6632, the fit of remus100.m (Wageningen B3-71.8 at P/D = 1, Allen et al. 2000);
  the fit is only valid up to J_max: beyond it (a propeller overrun by the flow) K_T and K_Q
  continue as K_max exp(slope (J - J_max) / K_max), which joins the line with the same value
  and slope (C^1) and decays to zero without ever turning negative. For n <= 0 (braking)
  K_T = K_T0, K_Q = K_Q0 as in remus100.m;
* the hull force (1 - t) T a at r_p (thrust deduction t) and its moment r_p x F;
* the shaft torque's reaction on the hull, -s k_Q Q a, with s = ``spin`` (+1: the rotor turns
  about +a for n > 0) and k_Q = ``torque_factor`` (remus100.m scales the roll moment by 1/10
  "to match experimental results"; s = -1 gives its sign, a positive roll moment);
* the rotor's gyroscopic torque on the hull: the rotor's angular momentum relative to the hull
  is h = J_r s omega_s a, omega_s = 2 pi n; the hull receives -dh/dt (inertial) =
  -J_r s (omega_s_dot a + omega_s a_dot + omega x omega_s a), which contains the spin-up
  reaction (the motor's extra torque) and the gyroscopic torque of the tilting rotor.

==========================  ==================  =============================================
quantity                    value               source
==========================  ==================  =============================================
diameter D                  0.14 m              remus100.m (5.5 in), Allen et al. (2000)
K_T0, K_Q0 (J = 0)          0.4566, 0.0700      remus100.m (MSS ``wageningen(0, 1, 0.718, 3)``)
K_T_max, K_Q_max            0.1798, 0.0312      remus100.m at J_max = 0.6632
J_max                       0.6632              remus100.m (0.944 * 2.5 / (0.14 * 1525/60))
wake: V_a = 0.944 U         w = 0.056           remus100.m, Allen et al. (2000)
thrust deduction t          0.1                 remus100.m
n_max                       1525 rpm            remus100.m
torque_factor               0.1                 remus100.m (roll moment scaled by 1/10)
ndot_max                    10 rev/s^2          **assumed** (0 to n_max in 2.5 s)
rotor inertia J_r           3e-4 kg m^2         **assumed** (rotor and motor armature)
r_p                         (-0.8, 0, 0) m      stern, x = -L/2 of the REMUS 100 preset
R_bd                        z_d->x_b, x_d->z_b,  **assumed** mounting (proper rotation)
                            y_d->-y_b
==========================  ==================  =============================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import InputError, ShapeError
from ..model.attitude import real_array
from .checks import matrix, number, vector

__all__ = ["Thruster", "HOME_MOUNTING"]

#: Default mounting R_bd (columns: the device's x, y, z axes in the body): the home thrust
#: axis (device z) along body +x, device x along body z (down), device y along body -y.
HOME_MOUNTING = ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0))


@dataclass(frozen=True)
class Thruster:
    """The tilting propeller and its mounting, SI units (validated).

    Parameters
    ----------
    diameter : float
        Propeller diameter D [m].
    kt0, kq0 : float
        K_T and K_Q at J = 0.
    kt_max, kq_max : float
        K_T and K_Q at ``j_max`` (0 < k_max < k0).
    j_max : float
        The advance ratio up to which the linear fit holds.
    wake_factor : float
        1 - w: V_a = wake_factor * (inflow speed along the axis) (default 0.944).
    thrust_deduction : float
        t in [0, 1): the hull feels (1 - t) T.
    n_max : float
        Largest shaft speed [rev/s] (default 1525 rpm).
    ndot_max : float
        Largest shaft acceleration [rev/s^2] (assumed).
    rotor_inertia : float
        Polar inertia J_r of rotor and motor armature [kg m^2] (assumed).
    torque_factor : float
        Scale k_Q of the shaft torque's reaction on the hull (default 0.1, remus100.m).
    spin : int
        +1: the rotor turns about +a for n > 0; -1 (default): about -a (remus100.m's roll sign).
    r_p : array_like (3,)
        Device centre (thrust application point) in the body frame [m].
    R_bd : array_like (3, 3)
        Rotation device frame -> body frame (a proper rotation, det +1).
    rho : float
        Water density [kg/m^3].

    Raises
    ------
    InputError, ShapeError
        A field out of range (names it and the limit), R_bd not a proper rotation.
    """

    diameter: float = 0.14
    kt0: float = 0.4566
    kq0: float = 0.0700
    kt_max: float = 0.1798
    kq_max: float = 0.0312
    j_max: float = 0.6632
    wake_factor: float = 0.944
    thrust_deduction: float = 0.1
    n_max: float = 1525.0 / 60.0
    ndot_max: float = 10.0
    rotor_inertia: float = 3e-4
    torque_factor: float = 0.1
    spin: int = -1
    r_p: tuple = (-0.8, 0.0, 0.0)
    R_bd: tuple = HOME_MOUNTING
    rho: float = 1026.0

    def __post_init__(self) -> None:
        own = "Thruster"
        put = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen: set once, here)
        for f in ("diameter", "kt0", "kq0", "kt_max", "kq_max", "j_max", "n_max", "ndot_max", "rho"):
            put(f, number(own, f, getattr(self, f), positive=True))
        put("wake_factor", number(own, "wake_factor", self.wake_factor, positive=True, maximum=1.5))
        put("thrust_deduction", number(own, "thrust_deduction", self.thrust_deduction, minimum=0.0))
        if not self.thrust_deduction < 1.0:
            raise InputError(f"Thruster.thrust_deduction must be < 1, got {self.thrust_deduction!r}")
        for f in ("rotor_inertia", "torque_factor"):
            put(f, number(own, f, getattr(self, f), minimum=0.0))
        if not self.kt_max < self.kt0:
            raise InputError(f"Thruster.kt_max = {self.kt_max:g} must be below kt0 = {self.kt0:g} "
                             "(K_T falls with the advance ratio)")
        if not self.kq_max < self.kq0:
            raise InputError(f"Thruster.kq_max = {self.kq_max:g} must be below kq0 = {self.kq0:g}")
        if self.spin not in (1, -1) or isinstance(self.spin, bool):
            raise InputError(f"Thruster.spin must be +1 or -1, got {self.spin!r}")
        put("spin", int(self.spin))
        put("r_p", vector(own, "r_p", self.r_p, 3))
        R = np.asarray(matrix(own, "R_bd", self.R_bd, 3))
        err = float(np.max(np.abs(R.T @ R - np.eye(3))))
        if err > 1e-9:
            raise InputError(f"Thruster.R_bd must be a rotation (R^T R = I), got an error of {err:.3g}")
        det = float(np.linalg.det(R))
        if det < 0:
            raise InputError(f"Thruster.R_bd must be a proper rotation (det +1), got det {det:.6g}")
        put("R_bd", tuple(tuple(r) for r in R.tolist()))

    @classmethod
    def for_vehicle(cls, vehicle, **changes) -> Thruster:
        """The REMUS-class thruster at the stern of ``vehicle`` (r_p = (-L/2, 0, 0), its rho).

        Parameters
        ----------
        vehicle : Vehicle
            The hull.
        **changes
            Further fields to change.

        Returns
        -------
        Thruster
            The thruster mounted at the vehicle's stern, in its water.
        """
        changes.setdefault("r_p", (-0.5 * vehicle.length, 0.0, 0.0))
        changes.setdefault("rho", vehicle.rho)
        return replace(cls(), **changes)

    # ------------------------------------------------------------------ open water
    @property
    def kt_slope(self) -> float:
        """dK_T/dJ of the linear fit, (K_T_max - K_T0) / J_max (negative)."""
        return (self.kt_max - self.kt0) / self.j_max

    @property
    def kq_slope(self) -> float:
        """dK_Q/dJ of the linear fit, (K_Q_max - K_Q0) / J_max (negative)."""
        return (self.kq_max - self.kq0) / self.j_max

    def _coefficient_times_n2(self, n, va, k0, kmax, slope):
        """n|n| K(J) without dividing by n (CasADi), K as in the module docstring."""
        D = self.diameter
        lin = k0 * n * n + slope * (va / D) * n             # = n^2 (k0 + slope J) for n > 0
        j = va / (D * ca.fmax(n, 1e-9))
        over = n * n * kmax * ca.exp(slope * (j - self.j_max) / kmax)
        forward = ca.if_else(va / D <= self.j_max * n, lin, over)
        return ca.if_else(n > 0, forward, k0 * n * ca.fabs(n))

    def open_water(self, n, va):
        """Thrust and shaft torque of the open-water model (numpy or CasADi).

        Parameters
        ----------
        n : float or casadi.SX
            Shaft speed [rev/s].
        va : float or casadi.SX
            Advance speed V_a [m/s] (already including the wake factor).

        Returns
        -------
        (T, Q)
            Thrust [N] along the axis and torque [N m] (floats for float inputs).
        """
        sym = isinstance(n, (ca.SX, ca.MX)) or isinstance(va, (ca.SX, ca.MX))
        N, V = (n, va) if sym else (ca.DM(float(n)), ca.DM(float(va)))
        rho, D = self.rho, self.diameter
        T = rho * D**4 * self._coefficient_times_n2(N, V, self.kt0, self.kt_max, self.kt_slope)
        Q = rho * D**5 * self._coefficient_times_n2(N, V, self.kq0, self.kq_max, self.kq_slope)
        return (T, Q) if sym else (float(T), float(Q))

    # ------------------------------------------------------------------ axis
    def axis_body(self, u_chart):
        """Thrust axis in the body frame of a device chart point, a = R_bd (u_x, u_y, sqrt(1 - |u|^2)).

        Parameters
        ----------
        u_chart : array_like (..., 2) or casadi.SX/MX (2,)
            Chart point u = (n_x, n_y) of :mod:`thrustvec_opt.model.attitude`, |u| < 1.

        Returns
        -------
        numpy.ndarray (..., 3) or casadi expression (3,)
            Unit axis, body frame (dimensionless).

        Raises
        ------
        ShapeError
            Last dimension not 2.
        InputError
            Non-finite or |u| >= 1 (numpy input).
        """
        R = np.asarray(self.R_bd)
        if isinstance(u_chart, (ca.SX, ca.MX)):
            nz = ca.sqrt(1 - u_chart[0] ** 2 - u_chart[1] ** 2)
            return ca.mtimes(ca.DM(R), ca.vertcat(u_chart[0], u_chart[1], nz))
        u = real_array("u_chart", u_chart).astype(float)
        if u.shape[-1:] != (2,):
            raise ShapeError(f"u_chart must end in a dimension of 2, got shape {u.shape}")
        r2 = np.sum(u * u, axis=-1)
        if not np.all(np.isfinite(u)) or np.any(r2 >= 1.0):
            bad = np.flatnonzero(~(np.isfinite(r2) & (r2 < 1.0)))[0]
            raise InputError(f"u_chart must be finite with |u| < 1, got |u| = {math.sqrt(r2.flat[bad]):.6g} "
                             f"at sample {bad}")
        n = np.concatenate([u, np.sqrt(1 - r2)[..., None]], axis=-1)
        return n @ R.T

    def axis_rate_body(self, u_chart, u_rate):
        """Time derivative of :meth:`axis_body`: R_bd (u_x', u_y', -(u . u') / n_z).

        Parameters
        ----------
        u_chart : array_like (..., 2) or casadi (2,)
            Chart point, |u| < 1.
        u_rate : array_like (..., 2) or casadi (2,)
            Its rate [1/s].

        Returns
        -------
        numpy.ndarray (..., 3) or casadi expression (3,)
            a_dot in the body frame [1/s].
        """
        R = np.asarray(self.R_bd)
        if isinstance(u_chart, (ca.SX, ca.MX)) or isinstance(u_rate, (ca.SX, ca.MX)):
            nz = ca.sqrt(1 - u_chart[0] ** 2 - u_chart[1] ** 2)
            dz = -(u_chart[0] * u_rate[0] + u_chart[1] * u_rate[1]) / nz
            return ca.mtimes(ca.DM(R), ca.vertcat(u_rate[0], u_rate[1], dz))
        a = self.axis_body(u_chart)  # validates u
        u = np.asarray(u_chart, float)
        ud = real_array("u_rate", u_rate).astype(float)
        nz = (a @ R)[..., 2]
        dz = -np.sum(u * ud, axis=-1) / nz
        return np.concatenate([np.broadcast_to(ud, u.shape), dz[..., None]], axis=-1) @ R.T

    # ------------------------------------------------------------------ wrench
    @property
    def wrench(self) -> ca.Function:
        """``thruster_wrench(nu[6], n, axis_b[3], axis_rate_b[3], ndot) -> tau[6]`` (cached).

        nu: body velocity relative to the water (u, v, w [m/s], p, q, r [rad/s]); n: shaft speed
        [rev/s]; axis_b: unit thrust axis in the body; axis_rate_b its rate [1/s]; ndot [rev/s^2].
        tau: force [N] and moment about the body origin [N m] on the hull: (1 - t) T a at r_p,
        r_p x F, the shaft torque's reaction and the rotor's gyroscopic torque (module docstring).
        """
        return _wrench(self)

    @property
    def thrust(self) -> ca.Function:
        """``thruster_thrust(nu[6], n, axis_b[3]) -> (T, Q)``: thrust [N] and shaft torque [N m]."""
        return _thrust(self)


def _va(th: Thruster, nu, a):
    rp = ca.DM(th.r_p)
    vp = nu[:3] + ca.cross(nu[3:], rp)
    return th.wake_factor * ca.dot(a, vp)


@lru_cache(maxsize=64)
def _thrust(th: Thruster) -> ca.Function:
    nu, n, a = ca.SX.sym("nu", 6), ca.SX.sym("n"), ca.SX.sym("axis_b", 3)
    T, Q = th.open_water(n, _va(th, nu, a))
    return ca.Function("thruster_thrust", [nu, n, a], [T, Q], ["nu", "n", "axis_b"], ["T", "Q"])


@lru_cache(maxsize=64)
def _wrench(th: Thruster) -> ca.Function:
    nu, n, a = ca.SX.sym("nu", 6), ca.SX.sym("n"), ca.SX.sym("axis_b", 3)
    ad, nd = ca.SX.sym("axis_rate_b", 3), ca.SX.sym("ndot")
    T, Q = th.open_water(n, _va(th, nu, a))
    F = (1 - th.thrust_deduction) * T * a
    rp = ca.DM(th.r_p)
    ws, wsd = 2 * math.pi * n, 2 * math.pi * nd
    omega = nu[3:]
    gyro = -th.rotor_inertia * th.spin * (wsd * a + ws * ad + ca.cross(omega, ws * a))
    moment = ca.cross(rp, F) - th.spin * th.torque_factor * Q * a + gyro
    return ca.Function("thruster_wrench", [nu, n, a, ad, nd], [ca.vertcat(F, moment)],
                       ["nu", "n", "axis_b", "axis_rate_b", "ndot"], ["tau"])

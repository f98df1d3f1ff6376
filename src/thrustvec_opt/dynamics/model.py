"""The symbolic inverse dynamics of the RS+2PRS mechanism, and its CasADi functions per geometry.

Generalized coordinates are the axis chart u = (n_x, n_y) (:mod:`thrustvec_opt.model.symbolic`):
every point and the platform rotation T(u) are exact CasADi expressions of u, so every
Jacobian below is exact (no finite differences). For a virtual motion du the strokes move by
dd = J_u du and a point p of the mechanism by (dp/du) du; the platform turns by
Omega du with Omega_j = vee(dT/du_j T^T).

d'Alembert's principle (virtual work of the applied and the inertial forces vanishes for every
admissible virtual motion; the joints' constraint forces do no work) gives

    J_u^T f + Q(u, u_dot, u_ddot) = 0       =>      f = -J_u^-T Q   (+ friction, below)

with Q_j the generalized force of everything but the actuators:

* platform assembly (platform, motor, propeller; mass m, centre of mass c = o + h_c n,
  inertia I about c, fixed in the platform): -m a_c . dc/du_j - (I alpha + omega x I omega) . Omega_j
  (Newton-Euler), with a_c = (dc/du) u_ddot + d/du((dc/du) u_dot) u_dot and likewise alpha;
* bars as uniform slender rods between their joints A (bulkhead side) and B = S_i: the
  inertial force density is linear along the rod, so
  -m [a_A . dA/du_j / 3 + (a_A . dB/du_j + a_B . dA/du_j) / 6 + a_B . dB/du_j / 3];
* slider carriages (mass m_c, moving along -z with the stroke): -m_c a_R . dR/du_j;
* gravity g (given in the bulkhead frame) on every mass, buoyancy -rho V g at the centre of
  buoyancy c_b = o + h_b n of the platform assembly (the carriages are inside the dry hull; the
  bars' displacement is neglected);
* thrust T along n at c_t = o + h_t n: T n . dc_t/du_j; shaft torque: the motor drives the
  rotor with Q about +n and the platform carries -Q n: -Q n . Omega_j;
* gyroscopic term of the spinning rotor (polar inertia J_r, spin omega_p relative to the
  platform, constant): the platform must supply d/dt(J_r omega_p n) = J_r omega_p omega x n, so
  -J_r omega_p (omega x n) . Omega_j;
* hydrodynamic added mass of the propeller disc (axial m_a, transverse added inertia I_a) at
  c_t, by Kirchhoff's equations: F = -dp/dt, M = -(dh/dt + v_t x p) with p = m_a (v_t . n) n and
  h = I_a (omega - (omega . n) n).

Friction of the slider guides acts in stroke space: f += F_c sign(d_dot) + b d_dot (no
stiction model: sign(0) = 0).

Sign convention: f_i > 0 is the force actuator i exerts on its carriage in the +d direction
(towards -z, away from the bulkhead), as in the zero-velocity case :mod:`thrustvec_opt.dynamics.statics`.
The bulkhead wrench is the force and moment about the bulkhead origin that the mechanism exerts
on the vehicle (the vehicle is taken as an inertial frame).

The functions here are the model; :mod:`thrustvec_opt.dynamics.kernels` compiles them into a
batch library, and :mod:`thrustvec_opt.dynamics.forces` is the numeric API over both.
"""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from ..errors import InputError
from ..model.geometry import Geometry
from ..model.symbolic import axis_expressions
from .loads import Payload, PropellerLoad

__all__ = ["parameter_vector", "dynamics_functions"]

_NP = 25  # length of the parameter vector


def parameter_vector(payload: Payload, load: PropellerLoad, gravity) -> np.ndarray:
    """The parameter input ``p`` of the functions of :func:`dynamics_functions`.

    Parameters
    ----------
    payload : Payload
        Masses, inertias, buoyancy and slider friction of the moving parts.
    load : PropellerLoad
        The propeller's load.
    gravity : array_like [3] or None
        Gravity in the bulkhead frame [m/s^2]; None: no gravity.

    Returns
    -------
    ndarray [25]
        m [kg], h_c [m], I_xx, I_yy, I_zz, I_xy, I_xz, I_yz [kg m^2], bar mass, carriage mass [kg],
        volume [m^3], h_b [m], rho [kg/m^3], thrust [N], torque [N m], h_t [m], rotor inertia
        [kg m^2], spin rate [rad/s], added mass [kg], added inertia [kg m^2], g_x, g_y, g_z [m/s^2],
        Coulomb [N] and viscous [N s/m] friction.

    Raises
    ------
    InputError
        If ``gravity`` is not a finite 3-vector.
    """
    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float).reshape(-1)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise InputError(f"gravity must be a finite 3-vector in the bulkhead frame [m/s^2], got {gravity!r}")
    inertia = np.asarray(payload.inertia)
    p = [
        payload.mass,
        payload.com_offset,
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
        payload.bar_mass,
        payload.carriage_mass,
        payload.volume,
        payload.buoyancy_offset,
        load.rho,
        load.thrust,
        load.torque,
        load.offset,
        load.rotor_inertia,
        load.spin_rate,
        load.added_mass,
        load.added_inertia,
        *g,
        payload.coulomb,
        payload.viscous,
    ]
    return np.array(p, dtype=float)


def _vee(M):
    return ca.vertcat(M[2, 1], M[0, 2], M[1, 0])


class _Kin:
    """Velocity and acceleration of chart-dependent expressions (exact CasADi Jacobians)."""

    def __init__(self, u, ud, udd):
        self.u, self.ud, self.udd = u, ud, udd

    def point(self, p):
        J = ca.jacobian(p, self.u)
        v = ca.mtimes(J, self.ud)
        a = ca.mtimes(J, self.udd) + ca.mtimes(ca.jacobian(v, self.u), self.ud)
        return J, v, a

    def rotation(self, T):
        Om = ca.horzcat(
            *[_vee(ca.mtimes(ca.jacobian(ca.vec(T), self.u[j]).reshape((3, 3)), T.T)) for j in range(2)]
        )
        w = ca.mtimes(Om, self.ud)
        al = ca.mtimes(Om, self.udd) + ca.mtimes(ca.jacobian(w, self.u), self.ud)
        return Om, w, al


def _model(geometry: Geometry):
    """CasADi expressions of the generalized force Q, J_u and the bulkhead wrench."""
    u, ud, udd = ca.SX.sym("u", 2), ca.SX.sym("ud", 2), ca.SX.sym("udd", 2)
    P = ca.SX.sym("p", _NP)
    (
        m,
        hc,
        Ixx,
        Iyy,
        Izz,
        Ixy,
        Ixz,
        Iyz,
        mb,
        mc,
        vol,
        hb,
        rho,
        thrust,
        torque,
        ht,
        Jr,
        wp,
        ma,
        ia,
        gx,
        gy,
        gz,
        fc,
        visc,
    ) = [P[i] for i in range(_NP)]
    g = ca.vertcat(gx, gy, gz)
    e = axis_expressions(u[0], u[1], ca.sqrt(1 - u[0] ** 2 - u[1] ** 2), geometry.parameters)
    T, o, n = e["rotation"], e["origin"], e["axis"]
    k = _Kin(u, ud, udd)
    Om, w, al = k.rotation(T)
    Ib = ca.vertcat(ca.horzcat(Ixx, Ixy, Ixz), ca.horzcat(Ixy, Iyy, Iyz), ca.horzcat(Ixz, Iyz, Izz))
    IS = ca.mtimes([T, Ib, T.T])
    nd = ca.cross(w, n)
    Q = ca.SX.zeros(2, 1)
    rate_P = ca.SX.zeros(3, 1)  # d/dt of the linear momentum of the mechanism
    rate_H = ca.SX.zeros(3, 1)  # d/dt of the angular momentum about the bulkhead origin
    F_ext = ca.SX.zeros(3, 1)  # external forces other than the bulkhead's
    M_ext = ca.SX.zeros(3, 1)  # their moment about the bulkhead origin
    # platform assembly: Newton-Euler about its centre of mass
    c = o + hc * n
    Jc, vc, ac = k.point(c)
    tau_in = ca.mtimes(IS, al) + ca.cross(w, ca.mtimes(IS, w)) + Jr * wp * nd
    Q -= m * ca.mtimes(Jc.T, ac) + ca.mtimes(Om.T, tau_in)
    rate_P += m * ac
    rate_H += ca.cross(c, m * ac) + tau_in
    Q += m * ca.mtimes(Jc.T, g)
    F_ext += m * g
    M_ext += ca.cross(c, m * g)
    cb = o + hb * n
    Jb = ca.jacobian(cb, u)
    fb = -rho * vol * g
    Q += ca.mtimes(Jb.T, fb)
    F_ext += fb
    M_ext += ca.cross(cb, fb)
    # propeller load at c_t: thrust, shaft-torque reaction, added mass (Kirchhoff)
    ct = o + ht * n
    Jt, vt, at = k.point(ct)
    vn = ca.dot(vt, n)
    p_a = ma * vn * n
    dp_a = ma * ((ca.dot(at, n) + ca.dot(vt, nd)) * n + vn * nd)
    wn = ca.dot(w, n)
    dh_a = ia * (al - (ca.dot(al, n) + ca.dot(w, nd)) * n - wn * nd)
    F_h = thrust * n - dp_a
    M_h = -torque * n - dh_a - ca.cross(vt, p_a)
    Q += ca.mtimes(Jt.T, F_h) + ca.mtimes(Om.T, M_h)
    F_ext += F_h
    M_ext += ca.cross(ct, F_h) + M_h
    # bars (uniform slender rods A -> B) and carriages
    S, Rj = e["S"], e["Rj"]
    for i in range(3):
        JA, vA, aA = k.point(Rj[:, i])
        JB, vB, aB = k.point(S[:, i])
        Q -= mb * (
            ca.mtimes(JA.T, aA) / 3
            + (ca.mtimes(JB.T, aA) + ca.mtimes(JA.T, aB)) / 6
            + ca.mtimes(JB.T, aB) / 3
        )
        Q += mb * ca.mtimes((JA + JB).T, g) / 2
        A, B = Rj[:, i], S[:, i]
        rate_P += mb * (aA + aB) / 2
        rate_H += mb * (ca.cross(A, aA) / 3 + (ca.cross(A, aB) + ca.cross(B, aA)) / 6 + ca.cross(B, aB) / 3)
        F_ext += mb * g
        M_ext += ca.cross((A + B) / 2, mb * g)
        if i > 0:
            Q -= mc * ca.mtimes(JA.T, aA)
            Q += mc * ca.mtimes(JA.T, g)
            rate_P += mc * aA
            rate_H += ca.cross(A, mc * aA)
            F_ext += mc * g
            M_ext += ca.cross(A, mc * g)
    Ju = ca.jacobian(e["strokes"], u)
    dd = ca.mtimes(Ju, ud)
    f = -ca.solve(Ju.T, Q) + fc * ca.sign(dd) + visc * dd
    # what the mechanism exerts on the bulkhead: minus what the bulkhead exerts on the mechanism
    wrench = ca.vertcat(F_ext - rate_P, M_ext - rate_H)
    return {
        "u": u,
        "ud": ud,
        "udd": udd,
        "p": P,
        "f": f,
        "Q": Q,
        "Ju": Ju,
        "wrench": wrench,
        "strokes": e["strokes"],
        "dd": dd,
    }


@functools.lru_cache(maxsize=8)
def dynamics_functions(geometry: Geometry) -> dict[str, ca.Function]:
    """The compiled CasADi functions of the inverse dynamics of ``geometry`` (cached, 8 geometries).

    Each maps (u [2], rates [2], accelerations [2], p [25]) to (f [2] [N], wrench [6] [N, N m],
    J_u [2, 2] [m]); ``p`` is :func:`parameter_vector`. The motion is given in the chart
    (u_dot [1/s], u_ddot [1/s^2]) or in stroke rates (d_dot [m/s], d_ddot [m/s^2]).

    Parameters
    ----------
    geometry : Geometry
        The mechanism's parameters, baked into the expressions.

    Returns
    -------
    dict of str to casadi.Function
        ``chart`` and ``strokes`` (forces only: the wrench output is zero, so its operations
        are not evaluated), ``chart_w`` and ``strokes_w`` (with the bulkhead wrench).
    """
    ex = _model(geometry)
    u, ud, udd, P = ex["u"], ex["ud"], ex["udd"], ex["p"]
    nil = ca.SX.zeros(6, 1)

    def fn(name, inputs, outputs, names_in):
        # common subexpression elimination: the Jacobian chains share most of their terms
        # (measured: 4479 -> 1670 instructions for the stroke-rate kernel)
        return ca.Function(name, inputs, ca.cse(outputs), names_in, ["f", "wrench", "Ju"])

    out = {
        "chart_w": fn(
            "dyn_chart_w", [u, ud, udd, P], [ex["f"], ex["wrench"], ex["Ju"]], ["u", "ud", "udd", "p"]
        ),
        "chart": fn("dyn_chart", [u, ud, udd, P], [ex["f"], nil, ex["Ju"]], ["u", "ud", "udd", "p"]),
    }
    # the same in stroke rates: u_dot = J^-1 d_dot, u_ddot = J^-1 (d_ddot - (dJ/dt) u_dot)
    vd, vdd = ca.SX.sym("vd", 2), ca.SX.sym("vdd", 2)
    Ju = ex["Ju"]
    ud_e = ca.solve(Ju, vd)
    Jdot_ud = ca.mtimes(ca.jacobian(ca.mtimes(Ju, ud), u), ud)
    Jdot_ud = ca.substitute(Jdot_ud, ud, ud_e)
    udd_e = ca.solve(Ju, vdd - Jdot_ud)
    f_e, w_e = (
        ca.substitute(ex[key], ca.vertcat(ud, udd), ca.vertcat(ud_e, udd_e)) for key in ("f", "wrench")
    )
    out["strokes_w"] = fn("dyn_strokes_w", [u, vd, vdd, P], [f_e, w_e, Ju], ["u", "vd", "vdd", "p"])
    out["strokes"] = fn("dyn_strokes", [u, vd, vdd, P], [f_e, nil, Ju], ["u", "vd", "vdd", "p"])
    return out

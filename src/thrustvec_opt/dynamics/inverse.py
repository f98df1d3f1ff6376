"""Inverse dynamics of the RS+2PRS mechanism: actuator forces along any motion (SI units).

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
The bulkhead wrench (:func:`bulkhead_wrench`) is the force and moment about the bulkhead
origin that the mechanism exerts on the vehicle (the vehicle is taken as an inertial frame).
"""

from __future__ import annotations

import ctypes
import functools
import math
import threading
from dataclasses import dataclass, fields
from string import Template

import casadi as ca
import numpy as np

from ..errors import InputError, ShapeError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..model.drive import DriveTrain
from ..model.geometry import Geometry
from ..model.symbolic import axis_expressions
from ..native.batch import geometry_key
from ..native.codegen import casadi_c_source
from ..native.toolchain import open_library
from ..util.resources import check_samples

__all__ = [
    "Payload",
    "PropellerLoad",
    "actuator_forces",
    "actuator_forces_chart",
    "bulkhead_wrench",
    "bulkhead_wrench_chart",
    "disc_added_mass",
    "vehicle_gravity",
    "mechanical_power",
    "motor_torque",
    "DynamicForceMap",
    "dynamic_force_map",
    "path_force_coefficients",
    "DEFAULT_KT",
    "DEFAULT_KQ",
    "SEAWATER_DENSITY",
    "GRAVITY",
]

#: Density of sea water [kg/m^3].
SEAWATER_DENSITY = 1025.0
#: Standard gravity [m/s^2].
GRAVITY = 9.80665
#: Linear open-water fits K_T(J) = a0 + a1 J and K_Q(J) = b0 + b1 J. ASSUMED values (no published
#: small-AUV fit with numbers was found; see docs/dynamics.md): typical of a small 3-4 blade
#: propeller of pitch ratio ~1 (bollard K_T 0.40, K_Q 0.060, zero thrust near J = 1.1).
DEFAULT_KT = (0.40, -0.36)
DEFAULT_KQ = (0.060, -0.040)


def _number(owner: str, name: str, value, *, minimum: float | None = None, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{owner}.{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{owner}.{name} must be finite, got {value!r}")
    if positive and not v > 0.0:
        raise InputError(f"{owner}.{name} must be > 0, got {value!r}")
    if minimum is not None and v < minimum:
        raise InputError(f"{owner}.{name} must be >= {minimum:g}, got {value!r}")
    return v


@dataclass(frozen=True)
class Payload:
    """Masses and inertias of the moving parts (SI). Defaults are ASSUMED values plausible for the
    paper's 3D-printed prototype (docs/dynamics.md lists them); every field may be 0.

    Parameters
    ----------
    mass : float
        Platform + motor + propeller [kg] (default 0.40).
    com_offset : float
        Centre of mass along the propeller axis n from the platform origin [m] (default -0.02;
        n points towards the bulkhead, so negative values lie on the propeller's side).
    inertia : (I_t, I_a) or 3x3
        Inertia about the centre of mass in the platform frame [kg m^2]: a pair (transverse,
        axial) for an axisymmetric assembly, or a symmetric positive semi-definite 3x3 matrix
        (default (6e-4, 8e-4); includes the rotor's own inertia).
    bar_mass : float
        Mass of each of the three bars [kg] (default 0.02: 140 mm aluminium rod, 8 mm).
    carriage_mass : float
        Mass of each slider carriage with its rack [kg] (default 0.06).
    coulomb : float
        Coulomb friction of each slider guide [N] (default 1.0).
    viscous : float
        Viscous friction of each slider guide [N s/m] (default 5.0).
    volume : float
        Displaced volume of the platform assembly [m^3] (default 2.5e-4).
    buoyancy_offset : float
        Centre of buoyancy along the axis from the platform origin [m] (default -0.02).

    Raises
    ------
    InputError
        A negative or non-finite value, or an inertia that is not symmetric positive semi-definite.
    """

    mass: float = 0.40
    com_offset: float = -0.02
    inertia: object = (6e-4, 8e-4)
    bar_mass: float = 0.02
    carriage_mass: float = 0.06
    coulomb: float = 1.0
    viscous: float = 5.0
    volume: float = 2.5e-4
    buoyancy_offset: float = -0.02

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "inertia":
                continue
            signed = f.name in ("com_offset", "buoyancy_offset")
            object.__setattr__(
                self,
                f.name,
                _number("Payload", f.name, getattr(self, f.name), minimum=None if signed else 0.0),
            )
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape == (2,):
            inertia = np.diag([inertia[0], inertia[0], inertia[1]])
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise InputError(
                f"Payload.inertia must be (I_t, I_a) or a finite 3x3 matrix [kg m^2], got {self.inertia!r}"
            )
        if np.max(np.abs(inertia - inertia.T)) > 1e-12 * max(np.max(np.abs(inertia)), 1e-30):
            raise InputError(f"Payload.inertia must be symmetric, got {inertia.tolist()}")
        if np.linalg.eigvalsh(inertia).min() < -1e-12 * max(np.max(np.abs(inertia)), 1e-30):
            raise InputError(
                f"Payload.inertia must be positive semi-definite, got eigenvalues "
                f"{np.linalg.eigvalsh(inertia).tolist()}"
            )
        object.__setattr__(self, "inertia", tuple(map(tuple, inertia.tolist())))

    @classmethod
    def massless(cls) -> Payload:
        """A payload without mass, buoyancy or friction: only the propeller load acts (statics).

        Returns
        -------
        Payload
            Every mass, inertia, friction coefficient and the volume 0; the offsets at their
            defaults (they do not matter without mass or volume).
        """
        return cls(
            mass=0.0,
            inertia=(0.0, 0.0),
            bar_mass=0.0,
            carriage_mass=0.0,
            coulomb=0.0,
            viscous=0.0,
            volume=0.0,
        )

    def as_dict(self) -> dict:
        """JSON-serialisable fields (SI).

        Returns
        -------
        dict
            Field name to value: floats [kg, m, N, N s/m, m^3], ``inertia`` as a 3x3 tuple of
            tuples [kg m^2]; ``Payload(**d)`` rebuilds the payload.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}


def disc_added_mass(diameter: float, rho: float = SEAWATER_DENSITY) -> tuple[float, float]:
    """Added mass and added inertia of a thin disc in an ideal fluid.

    Potential flow: (8/3) rho a^3 and (16/45) rho a^5, a the radius (Newman, Marine
    Hydrodynamics, 1977, table 4.2). An upper bound for a propeller, whose blades cover only
    part of its disc.

    Parameters
    ----------
    diameter : float
        Disc diameter [m], > 0.
    rho : float, optional
        Fluid density [kg/m^3], > 0 (default :data:`SEAWATER_DENSITY`).

    Returns
    -------
    added_mass : float
        Axial added mass (along the disc normal) [kg].
    added_inertia : float
        Added moment of inertia about a diameter (transverse axis) [kg m^2].

    Raises
    ------
    InputError
        If ``diameter`` or ``rho`` is not a finite number > 0.
    """
    a = 0.5 * _number("disc_added_mass", "diameter", diameter, positive=True)
    rho = _number("disc_added_mass", "rho", rho, positive=True)
    return 8.0 / 3.0 * rho * a**3, 16.0 / 45.0 * rho * a**5


@dataclass(frozen=True)
class PropellerLoad:
    """Propeller load on the platform (SI).

    Parameters
    ----------
    thrust : float
        Thrust T [N] along +n (pushing the platform along its axis).
    torque : float
        Shaft torque Q [N m]: the motor drives the rotor with Q about +n; the platform carries -Q n.
    offset : float
        Propeller centre (thrust application point and added-mass reference) along the axis from
        the platform origin [m].
    spin_rate : float
        Rotor spin relative to the platform, about +n [rad/s] (gyroscopic term), taken constant.
    rotor_inertia : float
        Polar inertia of the rotor [kg m^2].
    added_mass, added_inertia : float
        Hydrodynamic added mass along n [kg] and added inertia about transverse axes [kg m^2]
        of the propeller disc (see :func:`disc_added_mass`).
    rho : float
        Fluid density [kg/m^3] (buoyancy, open-water model).
    """

    thrust: float = 0.0
    torque: float = 0.0
    offset: float = -0.05
    spin_rate: float = 0.0
    rotor_inertia: float = 0.0
    added_mass: float = 0.0
    added_inertia: float = 0.0
    rho: float = SEAWATER_DENSITY

    def __post_init__(self) -> None:
        for f in fields(self):
            nonneg = f.name in ("rotor_inertia", "added_mass", "added_inertia")
            object.__setattr__(
                self,
                f.name,
                _number(
                    "PropellerLoad",
                    f.name,
                    getattr(self, f.name),
                    minimum=0.0 if nonneg else None,
                    positive=f.name == "rho",
                ),
            )

    @classmethod
    def open_water(
        cls,
        revolutions: float,
        *,
        diameter: float,
        advance_speed: float = 0.0,
        kt=DEFAULT_KT,
        kq=DEFAULT_KQ,
        rho: float = SEAWATER_DENSITY,
        rotor_inertia: float = 0.0,
        offset: float = -0.05,
        added_mass: bool = False,
    ) -> PropellerLoad:
        """The open-water model T = rho n^2 D^4 K_T(J), Q = rho n^2 D^5 K_Q(J), J = V_a / (n D).

        Parameters
        ----------
        revolutions : float
            Shaft speed n [rev/s] (> 0; the spin rate is 2 pi n rad/s about +n).
        diameter : float
            Propeller diameter D [m].
        advance_speed : float
            Inflow speed V_a [m/s] (>= 0).
        kt, kq : (float, float)
            Linear fits (a0, a1), (b0, b1) of K_T and K_Q in J (default :data:`DEFAULT_KT`,
            :data:`DEFAULT_KQ`, assumed values).
        rho, rotor_inertia, offset : float
            As in the class.
        added_mass : bool
            Add the thin-disc added mass and inertia of :func:`disc_added_mass`.

        Returns
        -------
        PropellerLoad
            Thrust T [N], torque Q [N m], spin rate 2 pi n [rad/s] and the given offset, rotor
            inertia, density (and added mass and inertia when ``added_mass``).

        Raises
        ------
        InputError
            Non-positive n or D, negative V_a, or an advance ratio beyond the fits' zero thrust
            or zero torque (the linear fits are not valid there).
        """
        n = _number("open_water", "revolutions", revolutions, positive=True)
        D = _number("open_water", "diameter", diameter, positive=True)
        Va = _number("open_water", "advance_speed", advance_speed, minimum=0.0)
        J = Va / (n * D)
        KT = kt[0] + kt[1] * J
        KQ = kq[0] + kq[1] * J
        if KT < 0 or KQ <= 0:
            raise InputError(
                f"advance ratio J = {J:.4g} is beyond the open-water fit (K_T = {KT:.4g}, "
                f"K_Q = {KQ:.4g}); the linear model holds only while both are > 0"
            )
        ma, ia = disc_added_mass(D, rho) if added_mass else (0.0, 0.0)
        return cls(
            thrust=rho * n**2 * D**4 * KT,
            torque=rho * n**2 * D**5 * KQ,
            offset=offset,
            spin_rate=2 * math.pi * n,
            rotor_inertia=rotor_inertia,
            added_mass=ma,
            added_inertia=ia,
            rho=rho,
        )

    def as_dict(self) -> dict:
        """JSON-serialisable fields (SI).

        Returns
        -------
        dict
            Field name to float [N, N m, m, rad/s, kg m^2, kg, kg/m^3]; ``PropellerLoad(**d)``
            rebuilds the load.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}


def vehicle_gravity(pitch: float = 0.0, roll: float = 0.0, g: float = GRAVITY) -> np.ndarray:
    """Gravity in the bulkhead frame S of a pitched and rolled vehicle.

    Convention: S's z-axis points forward (the paper's AUV forward direction) and S's x-axis
    points up when the vehicle is level; level, gravity is (-g, 0, 0).

    Parameters
    ----------
    pitch : float, optional
        Pitch of the vehicle [rad], bow up positive (default 0).
    roll : float, optional
        Roll about the vehicle's axis [rad] (default 0).
    g : float, optional
        Magnitude of gravity [m/s^2], >= 0 (default :data:`GRAVITY`).

    Returns
    -------
    numpy.ndarray, shape (3,)
        g (-cos(pitch) cos(roll), -cos(pitch) sin(roll), -sin(pitch)) [m/s^2].

    Raises
    ------
    InputError
        If an argument is not a finite number, or ``g`` < 0.
    """
    p = _number("vehicle_gravity", "pitch", pitch)
    r = _number("vehicle_gravity", "roll", roll)
    g = _number("vehicle_gravity", "g", g, minimum=0.0)
    # level: down = -x; pitch bow-up tips forward (+z) upward, so down gains a -z component
    down = np.array([-math.cos(p) * math.cos(r), -math.cos(p) * math.sin(r), -math.sin(p)])
    return g * down


# ---------------------------------------------------------------------------- symbolic model
_NP = 25  # length of the parameter vector


def _params(payload: Payload, load: PropellerLoad, gravity) -> np.ndarray:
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
def _functions(geometry: Geometry) -> dict:
    """The kernels: ``chart`` / ``strokes`` (forces only; the wrench output is zero, so its
    operations are not evaluated) and ``chart_w`` / ``strokes_w`` (with the bulkhead wrench)."""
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


_BATCH = Template(
    r"""/* Batch loops over the generated inverse dynamics, for thrustvec_opt.dynamics.inverse (ctypes). */
#include <stdint.h>
#include "tvd_dyn.h"

#define SZ_ARG ${SZ_ARG}
#define SZ_RES ${SZ_RES}
#define SZ_IW ${SZ_IW}
#define SZ_W ${SZ_W}

static int64_t run(int (*fn)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int),
                   const double* u, const double* a, const double* b, int64_t n, const double* p,
                   double* f, double* wr, double* J) {
    const casadi_real* arg[SZ_ARG];
    casadi_real* res[SZ_RES];
    casadi_int iw[SZ_IW];
    casadi_real w[SZ_W];
    for (int k = 0; k < SZ_RES; ++k) res[k] = 0;  /* outputs beyond the third are not wanted */
    for (int64_t i = 0; i < n; ++i) {
        arg[0] = u + 2 * i; arg[1] = a + 2 * i; arg[2] = b + 2 * i; arg[3] = p;
        res[0] = f + 2 * i; res[1] = wr + 6 * i; res[2] = J + 4 * i;
        if (fn(arg, res, iw, w, 0)) return i;
    }
    return -1;
}

#define BATCH(K) int64_t tvd_batch_##K(const double* u, const double* a, const double* b, int64_t n, \
                                   const double* p, double* f, double* wr, double* J) { \
    return run(tvd_##K, u, a, b, n, p, f, wr, J); }
BATCH(chart)
BATCH(strokes)
BATCH(chart_w)
BATCH(strokes_w)
"""
)

_lock = threading.Lock()
_libraries: dict = {}


def _library(geometry: Geometry):
    """The compiled batch library of ``geometry`` (cached on disk like :mod:`.compiled`), or None
    without one (no compiler, or it failed: the process's one fallback warning says which; then
    the CasADi VM evaluates, ~50x slower, same results)."""
    if geometry in _libraries:  # without the lock: a dict read is atomic, and the common case
        return _libraries[geometry]
    with _lock:
        if geometry not in _libraries:
            opened = open_library("thrustvec_dyn", lambda: _sources(geometry), _declare_for(geometry),
                                  what="the dynamics library", parts=geometry_key(geometry))
            _libraries[geometry] = None if opened is None else opened[0]
        return _libraries[geometry]


def _sources(geometry: Geometry) -> dict[str, str]:
    kernels = {f"tvd_{k}": fn for k, fn in _functions(geometry).items()}
    src, hdr = casadi_c_source(kernels, "tvd_dyn")
    sizes = {
        k: max(max(getattr(f, m)() for f in kernels.values()), 1)
        for k, m in (("SZ_ARG", "sz_arg"), ("SZ_RES", "sz_res"), ("SZ_IW", "sz_iw"), ("SZ_W", "sz_w"))
    }
    return {"tvd_dyn.c": src, "tvd_dyn.h": hdr, "tvd_batch.c": _BATCH.substitute(sizes)}


def _declare_for(geometry: Geometry):
    def declare(lib: ctypes.CDLL) -> None:
        vp, i64 = ctypes.c_void_p, ctypes.c_int64
        for name in (f"tvd_batch_{k}" for k in _functions(geometry)):
            fn = getattr(lib, name)
            fn.argtypes = [vp, vp, vp, i64, vp, vp, vp, vp]
            fn.restype = i64
    return declare


def _run(kind: str, geometry: Geometry, u, a, b, p):
    """(f [N, 2], wrench [N, 6], J_u [N, 2, 2]) by the compiled loop, else by the CasADi VM."""
    n = u.shape[0]
    lib = _library(geometry)
    if lib is None:
        out = _functions(geometry)[kind](u.T, a.T, b.T, p)
        return np.asarray(out[0]).T, np.asarray(out[1]).T, _unstack(out[2], n, 2, 2).transpose(0, 2, 1)
    args = [np.ascontiguousarray(x, dtype=np.float64) for x in (u, a, b, p)]
    f, w, J = np.empty((n, 2)), np.empty((n, 6)), np.empty((n, 2, 2))
    getattr(lib, f"tvd_batch_{kind}")(
        *(x.ctypes.data for x in args[:3]),
        n,
        args[3].ctypes.data,
        f.ctypes.data,
        w.ctypes.data,
        J.ctypes.data,
    )
    return f, w, J  # J is stored column-major per sample: J[k, col, row]


# ---------------------------------------------------------------------------- numeric API
def _geometry(mechanism) -> Geometry:
    if isinstance(mechanism, Mechanism):
        return mechanism.geometry
    if isinstance(mechanism, Geometry):
        return mechanism
    if mechanism is None:
        return Geometry.paper()
    raise InputError(f"mechanism must be a Mechanism or a Geometry, got {type(mechanism).__name__}")


def _rows(name: str, x, n: int | None = None) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 2 or (n is not None and a.shape[0] != n):
        want = f"[{n}, 2]" if n is not None else "[N, 2]"
        raise ShapeError(f"{name} must have shape {want}, got {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        i = int(np.flatnonzero(~np.all(np.isfinite(a), axis=1))[0])
        raise InputError(f"{name} must be finite, got {a[i].tolist()} at sample {i}")
    return a


def _check_chart(mech: Mechanism, u: np.ndarray) -> None:
    r2 = np.sum(u * u, axis=1)
    if np.any(r2 >= 1.0):
        i = int(np.argmax(r2 >= 1.0))
        raise WorkspaceError(
            f"chart point {u[i].tolist()} at sample {i} is outside the hemisphere |u| < 1", index=i
        )
    mech.inverse_chart(u)  # raises WorkspaceError (named bar or stroke limit) when unreachable


def _check_singular(Ju: np.ndarray, u: np.ndarray) -> None:
    a, b, c, d = (np.abs(Ju[:, i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    # explicit 2x2 forms: np.linalg.det and reductions over the 2x2 axes cost ~1 us per sample
    det = Ju[:, 0, 0] * Ju[:, 1, 1] - Ju[:, 0, 1] * Ju[:, 1, 0]
    scale = np.maximum(np.maximum(a, b), np.maximum(c, d)) ** 2
    bad = np.abs(det) <= 1e-12 * scale
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise WorkspaceError(
            f"the stroke Jacobian is singular at chart point {u[i].tolist()} (sample {i}): "
            "the actuators cannot hold a general load there",
            index=i,
            branch="singular",
        )


def _unstack(m, n, r, c):
    return np.asarray(m).reshape(r, n, c).transpose(1, 0, 2)


def _evaluate(kind, mechanism, payload, load, u, a, b, gravity):
    if not isinstance(payload, Payload):
        raise InputError(f"payload must be a Payload, got {type(payload).__name__}")
    if not isinstance(load, PropellerLoad):
        raise InputError(f"load must be a PropellerLoad, got {type(load).__name__}")
    geom = _geometry(mechanism)
    mech = mechanism if isinstance(mechanism, Mechanism) else Mechanism(geom)
    u = _rows("u", u)
    n = u.shape[0]
    names = ("u_dot", "u_ddot") if kind.startswith("chart") else ("stroke velocity", "stroke acceleration")
    a = np.broadcast_to(_rows(names[0], a), (n, 2)) if np.ndim(a) == 1 else _rows(names[0], a, n)
    b = np.broadcast_to(_rows(names[1], b), (n, 2)) if np.ndim(b) == 1 else _rows(names[1], b, n)
    check_samples(float(n), f"a dynamics evaluation of {n} samples")
    _check_chart(mech, u)
    p = _params(payload, load, gravity)
    f, w, Jt = _run(kind, geom, u, a, b, p)
    _check_singular(Jt, u)  # the determinant of J^T is that of J
    return f, w


def actuator_forces_chart(
    mechanism, payload: Payload, load: PropellerLoad, u, u_dot=(0.0, 0.0), u_ddot=(0.0, 0.0), *, gravity=None
) -> np.ndarray:
    """Actuator forces (f2, f3) [N] along a motion given in the axis chart.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload : Payload
        Masses, inertias, buoyancy and slider friction of the moving parts.
    load : PropellerLoad
        Thrust, shaft torque, gyroscopic and added-mass terms of the propeller.
    u, u_dot, u_ddot : array_like [N, 2] (or [2])
        Chart points (n_x, n_y) [1], their rates [1/s] and accelerations [1/s^2]; the rates
        broadcast when given as one pair (default: at rest, the statics).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] (see :func:`vehicle_gravity`); default none.

    Returns
    -------
    ndarray [N, 2]
        f_i > 0: the force actuator i exerts on its carriage in +d (towards -z) [N].

    Raises
    ------
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    InputError, ShapeError
        Non-finite values, wrong shapes or types.
    ResourceLimitError
        If the N samples would not fit in memory.
    """
    return _evaluate("chart", mechanism, payload, load, u, u_dot, u_ddot, gravity)[0]


def bulkhead_wrench_chart(
    mechanism, payload: Payload, load: PropellerLoad, u, u_dot=(0.0, 0.0), u_ddot=(0.0, 0.0), *, gravity=None
) -> np.ndarray:
    """Wrench the mechanism exerts on the vehicle along a motion given in the axis chart.

    The wrench passes through the bulkhead joints and the actuators; in a static hold it is
    thrust + weight + buoyancy.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        As in :func:`actuator_forces_chart`.
    payload : Payload
        As in :func:`actuator_forces_chart`.
    load : PropellerLoad
        As in :func:`actuator_forces_chart`.
    u, u_dot, u_ddot : array_like [N, 2] (or [2])
        Chart points [1], rates [1/s], accelerations [1/s^2], as in :func:`actuator_forces_chart`.
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    ndarray [N, 6]
        Force (columns 0-2) [N] and moment about the bulkhead origin (columns 3-5) [N m], in
        the bulkhead frame.

    Raises
    ------
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    InputError, ShapeError
        Non-finite values, wrong shapes or types.
    ResourceLimitError
        If the N samples would not fit in memory.
    """
    return _evaluate("chart_w", mechanism, payload, load, u, u_dot, u_ddot, gravity)[1]


def _trajectory_columns(trajectory):
    try:
        return trajectory.chart, trajectory.velocity, trajectory.acceleration
    except AttributeError:
        raise InputError(
            "trajectory must have chart [N, 2], velocity [N, 2] and acceleration [N, 2] "
            f"(a planning Trajectory), got {type(trajectory).__name__}"
        ) from None


def actuator_forces(
    mechanism, payload: Payload, load: PropellerLoad, trajectory, *, gravity=None
) -> np.ndarray:
    """Actuator forces along a planned :class:`~thrustvec_opt.planning.Trajectory`.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload : Payload
        Masses, inertias, buoyancy and slider friction of the moving parts.
    load : PropellerLoad
        Thrust, shaft torque, gyroscopic and added-mass terms of the propeller.
    trajectory : Trajectory
        Anything with ``chart`` [N, 2] (chart points), ``velocity`` [N, 2] (stroke velocities
        [m/s]) and ``acceleration`` [N, 2] (stroke accelerations [m/s^2]).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] (see :func:`vehicle_gravity`); default none.

    Returns
    -------
    ndarray [N, 2]
        f_i > 0: the force actuator i exerts on its carriage in +d (towards -z) [N]
        (as :func:`actuator_forces_chart`).

    Raises
    ------
    InputError
        If ``trajectory`` lacks those columns; non-finite values or wrong types.
    ShapeError
        Columns of wrong or different shapes.
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    """
    u, v, a = _trajectory_columns(trajectory)
    return _evaluate("strokes", mechanism, payload, load, u, v, a, gravity)[0]


def bulkhead_wrench(
    mechanism, payload: Payload, load: PropellerLoad, trajectory, *, gravity=None
) -> np.ndarray:
    """Bulkhead wrench along a planned trajectory (see :func:`bulkhead_wrench_chart`).

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        As in :func:`actuator_forces`.
    payload : Payload
        As in :func:`actuator_forces`.
    load : PropellerLoad
        As in :func:`actuator_forces`.
    trajectory : Trajectory
        With ``chart``, ``velocity`` [m/s] and ``acceleration`` [m/s^2], each [N, 2].
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    ndarray [N, 6]
        Force [N] and moment about the bulkhead origin [N m] that the mechanism exerts on the
        vehicle, in the bulkhead frame.

    Raises
    ------
    InputError
        If ``trajectory`` lacks those columns; non-finite values or wrong types.
    ShapeError
        Columns of wrong or different shapes.
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    """
    u, v, a = _trajectory_columns(trajectory)
    return _evaluate("strokes_w", mechanism, payload, load, u, v, a, gravity)[1]


def mechanical_power(forces, velocity) -> np.ndarray:
    """Mechanical power of each actuator, f_i d_dot_i.

    Parameters
    ----------
    forces : array_like [N, 2] (or [2])
        Actuator forces on the carriages [N] (:func:`actuator_forces`).
    velocity : array_like [N, 2]
        Stroke velocities [m/s], one row per row of ``forces``.

    Returns
    -------
    ndarray [N, 2]
        Power [W]; > 0 where the actuator drives, < 0 where the load drives it back.

    Raises
    ------
    ShapeError
        If the arrays are not [N, 2] with one N.
    InputError
        Non-finite values.
    """
    f = _rows("forces", forces)
    v = _rows("velocity", velocity, f.shape[0])
    return f * v


def motor_torque(forces, velocity, drive, efficiency: float = 0.9) -> np.ndarray:
    """Motor torque [N, 2] [N m] of each axis through its drive train.

    Parameters
    ----------
    forces : array_like [N, 2]
        Actuator forces on the carriages [N] (:func:`actuator_forces`).
    velocity : array_like [N, 2]
        Stroke velocities [m/s]: where the power f d_dot >= 0 the motor drives (torque
        f l / eta), elsewhere the load drives the motor back (torque f l eta).
    drive : thrustvec_opt.model.drive.DriveTrain
        Rack (l = pitch radius / gear ratio) or screw (l = lead / (2 pi gear ratio)), with the
        motor's sign convention (``direction``).
    efficiency : float
        Drive-train efficiency eta in (0, 1].

    Returns
    -------
    ndarray [N, 2]
        Motor torque [N m], signed like the motor's positive direction.

    Raises
    ------
    InputError
        An efficiency outside (0, 1] or bad arrays.
    """
    eta = _number("motor_torque", "efficiency", efficiency, positive=True)
    if eta > 1.0:
        raise InputError(f"motor_torque.efficiency must be in (0, 1], got {efficiency!r}")
    if not isinstance(drive, DriveTrain):
        raise InputError(f"drive must be a thrustvec_opt.model.drive.DriveTrain, got {type(drive).__name__}")
    f = _rows("forces", forces)
    v = _rows("velocity", velocity, f.shape[0])
    out = np.empty_like(f)
    for k, ax in enumerate(("d2", "d3")):
        ad = getattr(drive, ax)
        # torque per newton: metres of stroke per radian of motor
        lever = 1.0 / abs(ad.counts_per_metre / ad.counts_per_rev * 2 * math.pi)
        motoring = f[:, k] * v[:, k] >= 0.0
        out[:, k] = ad.direction * f[:, k] * lever * np.where(motoring, 1.0 / eta, eta)
    return out


@dataclass(frozen=True)
class DynamicForceMap:
    """Worst-case slider forces over a polar grid of attitudes, at rest but accelerating.

    The constructor's parameters are the attributes (made by :func:`dynamic_force_map`).

    Parameters
    ----------
    alpha, beta : ndarray [nb, na]
        Attitude grids [rad] (beta along the rows, alpha along the columns).
    static : ndarray [nb, na, 2]
        Slider forces at rest [N].
    worst : ndarray [nb, na, 2]
        Largest |f_i| over every direction of an angular acceleration of the thrust direction
        of the given magnitude [N].
    max_abs : float
        Maximum of ``worst`` [N].
    argmax : (float, float, int)
        (alpha [rad], beta [rad], slider number 2 or 3) of ``max_abs``.
    """

    alpha: np.ndarray
    beta: np.ndarray
    static: np.ndarray
    worst: np.ndarray
    max_abs: float
    argmax: tuple


def dynamic_force_map(
    mechanism,
    payload: Payload,
    load: PropellerLoad,
    *,
    angular_acceleration: float = 0.0,
    beta_max: float = math.radians(36.6),
    n_alpha: int = 73,
    n_beta: int = 13,
    gravity=None,
) -> DynamicForceMap:
    """Slider forces over alpha in [0, 360) x beta in [0, ``beta_max``] (both ends of beta).

    At each attitude the thrust direction is at rest and accelerates at ``angular_acceleration``
    [rad/s^2] in the worst direction: with u_dot = 0 the forces are affine in u_ddot,
    f = f_0 + A u_ddot, and |n_ddot| = |N u_ddot| (N = dn/du), so the worst |f_i| is
    |f_0,i| + a || (A (N^T N)^-1/2)_i ||.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload, load : Payload, PropellerLoad
        Moving masses and propeller load, as in :func:`actuator_forces_chart`.
    angular_acceleration : float
        Magnitude of the thrust direction's acceleration |n_ddot| [rad/s^2], >= 0.
    beta_max : float
        Largest tilt of the grid [rad], in (0, 90 deg).
    n_alpha, n_beta : int
        Grid size (n_alpha >= 1, n_beta >= 2).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    DynamicForceMap
        Grids [n_beta, n_alpha], the forces at rest and the worst case [N], its maximum and
        where it occurs.

    Raises
    ------
    InputError
        Bad grid, ``beta_max`` or acceleration.
    WorkspaceError
        Where the grid leaves the workspace or meets a singularity.
    ResourceLimitError
        If the grid would not fit in memory.
    """
    acc = _number("dynamic_force_map", "angular_acceleration", angular_acceleration, minimum=0.0)
    if not 0 < beta_max < np.pi / 2:
        raise InputError(f"beta_max must be in (0, 90) deg, got {np.degrees(beta_max):.6g} deg")
    if isinstance(n_alpha, bool) or isinstance(n_beta, bool) or n_alpha < 1 or n_beta < 2:
        raise InputError(f"need n_alpha >= 1 and n_beta >= 2, got {n_alpha}, {n_beta}")
    check_samples(3.0 * n_alpha * n_beta, f"a {n_alpha} x {n_beta} force map")
    A, B = np.meshgrid(
        np.linspace(0.0, 2 * np.pi, n_alpha, endpoint=False), np.linspace(0.0, beta_max, n_beta)
    )
    u = attitude.euler_to_chart(A.ravel(), B.ravel())
    zero = np.zeros_like(u)
    f0 = actuator_forces_chart(mechanism, payload, load, u, zero, zero, gravity=gravity)
    cols = [
        actuator_forces_chart(mechanism, payload, load, u, zero, np.broadcast_to(e, u.shape), gravity=gravity)
        - f0
        for e in np.eye(2)
    ]
    Am = np.stack(cols, axis=-1)  # [n, 2 sliders, 2 chart directions]
    nz = np.sqrt(1.0 - np.sum(u * u, axis=1))
    N = np.zeros((u.shape[0], 3, 2))
    N[:, 0, 0] = N[:, 1, 1] = 1.0
    N[:, 2, :] = -u / nz[:, None]
    w, V = np.linalg.eigh(np.einsum("nki,nkj->nij", N, N))
    G = np.einsum("nij,nj,nkj->nik", V, 1.0 / np.sqrt(w), V)  # (N^T N)^-1/2
    worst = np.abs(f0) + acc * np.linalg.norm(np.einsum("nij,njk->nik", Am, G), axis=-1)
    shape = A.shape
    worst = worst.reshape(*shape, 2)
    i, j, s = np.unravel_index(int(np.argmax(worst)), worst.shape)
    return DynamicForceMap(
        alpha=A,
        beta=B,
        static=f0.reshape(*shape, 2),
        worst=worst,
        max_abs=float(worst.max()),
        argmax=(float(A[i, j]), float(B[i, j]), int(s) + 2),
    )


def path_force_coefficients(
    mechanism, payload: Payload, load: PropellerLoad, u, du, ddu, dd, *, gravity=None
):
    """Coefficients of the actuator forces along a path: f = A s_ddot + B s_dot^2 + C s_dot + D.

    Along a path u(s), u_dot = u' s_dot and u_ddot = u' s_ddot + u'' s_dot^2; the forces are
    affine in u_ddot, quadratic in u_dot (inertia, added mass) plus linear in u_dot (gyroscope,
    viscous friction), so four evaluations give the coefficients exactly. The Coulomb friction
    is F_c sign(d' s_dot) with s_dot > 0, i.e. F_c sign(d') in D.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload : Payload
        Moving masses and slider friction (as in :func:`actuator_forces_chart`).
    load : PropellerLoad
        Propeller load (as in :func:`actuator_forces_chart`).
    u, du, ddu : array_like [N, 2]
        Chart points and their first two derivatives along the path [1/rad^k].
    dd : array_like [N, 2]
        Stroke derivatives d' [m/rad] (for the sign of the Coulomb friction).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    A : ndarray [N, 2]
        Coefficient of s_ddot [N s^2/rad].
    B : ndarray [N, 2]
        Coefficient of s_dot^2 [N s^2/rad^2].
    C : ndarray [N, 2]
        Coefficient of s_dot [N s/rad].
    D : ndarray [N, 2]
        Forces at vanishing speed, Coulomb friction included [N].

    Raises
    ------
    ShapeError
        If ``u``, ``du``, ``ddu`` are not [N, 2] of one shape.
    InputError
        Non-finite values, or ``payload`` / ``load`` of the wrong type.
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian.
    """
    u, du, ddu = (_rows(name, x) for name, x in (("u", u), ("du", du), ("ddu", ddu)))
    if not (du.shape == ddu.shape == u.shape):
        raise ShapeError(f"u, du, ddu must have one shape, got {u.shape}, {du.shape}, {ddu.shape}")
    if not isinstance(payload, Payload) or not isinstance(load, PropellerLoad):
        raise InputError("payload and load must be a Payload and a PropellerLoad")
    geom = _geometry(mechanism)
    mech = mechanism if isinstance(mechanism, Mechanism) else Mechanism(geom)
    n = u.shape[0]
    check_samples(4.0 * n, f"force coefficients at {n} path samples")
    _check_chart(mech, u)
    p = _params(Payload(**{**payload.as_dict(), "coulomb": 0.0}), load, gravity)
    zero = np.zeros_like(u)
    # one batch of four motions: at rest; s_dot = +1 and -1 (s_ddot = 0); s_ddot = 1 (s_dot = 0)
    f, _, Jt = _run(
        "chart",
        geom,
        np.vstack([u, u, u, u]),
        np.vstack([zero, du, -du, zero]),
        np.vstack([zero, ddu, ddu, du]),
        p,
    )
    _check_singular(Jt[:n], u)
    D, plus, minus, acc = f[:n], f[n : 2 * n], f[2 * n : 3 * n], f[3 * n :]
    A = acc - D
    B = 0.5 * (plus + minus) - D
    C = 0.5 * (plus - minus)
    D = D + payload.coulomb * np.sign(np.asarray(dd, dtype=float))
    return A, B, C, D

"""The vehicle's hull: rigid body, added mass, damping, restoring forces (Fossen's 6-DOF model).

Equations (Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., 2021,
eqs. 6.1-6.2 and 10.138 with the current)::

    eta_dot = J(eta) nu                                   (kinematics, ZYX Euler angles)
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau
    nu_dot = nu_r_dot + nu_c_dot,   nu_c = (R^T v_c, 0),  nu_c_dot = (-omega x R^T v_c, 0)

with M = M_RB + M_A, C = C_RB + C_A, nu_r = nu - nu_c the velocity relative to a constant,
irrotational current v_c (NED) [Fossen 2021, Property 10.1: with C_RB parametrised
independently of the linear velocity, M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r].
The body origin is the centre of buoyancy / hull centre (CO), x forward, y starboard, z down.

The damping D(nu_r) nu_r is the one of Fossen's MSS model ``remus100.m`` (2024):

* linear damping diag(M11/T1, M22/T2, M33/T2, 2 zeta4 w4 M44, 2 zeta5 w5 M55, M66/T6)
  (MSS ``Dmtrx``), the surge and sway terms faded by exp(-3 U_r) because quadratic drag and
  lift take over at speed;
* the hull's drag and lift (MSS ``forceLiftDrag``): C_D = C_D0 + C_L^2 / (pi e AR),
  C_L = C_L_alpha alpha, C_L_alpha = pi AR / (1 + sqrt(1 + (AR/2)^2)), AR = D^2 / S, on the
  planform area S = 0.7 L D, with C_D0 = C_d pi (D/2)^2 / S from the axial C_d = 0.42 of
  Allen et al. (2000). ``remus100.m`` applies the lift in the vertical plane only; this model
  applies the same law in the horizontal plane too (the hull is axisymmetric; **assumed**);
* the cross-flow drag by strip theory (MSS ``crossFlowDrag``) with the Hoerner 2D
  coefficient of a circular section, B/2T = 0.5: C_d,2D = 1.1977 (MSS ``Hoerner.m``,
  linear interpolation of its table), integrated here by the midpoint rule over ``strips``.

Following ``remus100.m`` the Munk moments and the pitching quadratic terms of C_A are set to
zero by default (entries (1,5), (5,1), (3,5), (5,3), (1,6), (6,1), (2,6), (6,2)); zeroing
pairs keeps C_A skew-symmetric, so nu^T C nu = 0 either way. ``munk_moments=True`` keeps
them (the ideal-fluid Kirchhoff form: momentum is then conserved without damping).

Parameter sources (every number of :meth:`Vehicle.remus100`):

==========================  ==========================  ==========================================
quantity                    value                       source
==========================  ==========================  ==========================================
length L, diameter D        1.6 m, 0.19 m               remus100.m (Fossen, MSS); Fossen 2021 §8.4.2
mass m                      4/3 pi rho a b^2 = 31.03 kg neutrally buoyant spheroid, remus100.m
inertia about CG            Ix = 2/5 m b^2,             spheroid (MSS ``spheroid``), Fossen 2021 §8.4.2
                            Iy = Iz = 1/5 m (a^2+b^2)
r_g, r_b                    (0, 0, 0.02) m, 0           remus100.m
rho                         1026 kg/m^3                 remus100.m
g                           9.80665 m/s^2               standard gravity (remus100.m uses 9.82 at
                                                        63.4 deg N; **assumed** here)
added mass                  Lamb's k-factors, A44 =     Fossen 2021 §8.4.2 (Imlay 1961), MSS
                            0.3 Ix                      ``imlay61``; r44 = 0.3 from remus100.m
axial drag C_d              0.42 on pi (D/2)^2          Allen et al. (2000), remus100.m
planform area S             0.7 L D                     remus100.m
Oswald efficiency e         0.7                         MSS ``forceLiftDrag``
cross-flow C_d,2D           1.1977                      Hoerner via MSS ``Hoerner.m`` at B/2T = 0.5
T1, T2, T6                  20 s, 20 s, 1 s             remus100.m (low-speed time constants)
zeta4, zeta5                0.3, 0.8                    remus100.m
fade of linear damping      exp(-3 U_r) on surge, sway  remus100.m
strips                      20                          MSS ``crossFlowDrag`` uses 20 strips
==========================  ==========================  ==========================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ..dynamics.loads import GRAVITY
from ..errors import InputError
from .added_mass import spheroid_added_mass
from .checks import matrix, number, vector
from .frames import euler_rate_matrix, rotation_zyx, skew

__all__ = ["Vehicle", "spheroid_added_mass", "rotation_zyx", "euler_rate_matrix", "HOERNER_CIRCLE",
           "STATE_NAMES", "STATE_UNITS"]

#: Hoerner's 2D cross-flow drag coefficient of a circular section (B/2T = 0.5), linear
#: interpolation of the table of MSS ``Hoerner.m`` between B/2T = 0.493252 (1.21082) and
#: 0.558473 (1.08356).
HOERNER_CIRCLE = 1.21082 + (0.5 - 0.493252) * (1.08356 - 1.21082) / (0.558473 - 0.493252)

#: Names of the 12 states of :attr:`Vehicle.dynamics`, in order.
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: Their units.
STATE_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")

#: Speed below which the drag direction and the angle of attack are taken as zero [m/s]: keeps
#: the model's derivatives finite at rest (the forces there are O(U^2), so nothing is lost).
_U_EPS = 1e-6


def _angle(y, x):
    """atan2(y, x), zero (with zero derivative) within _U_EPS of rest."""
    return ca.if_else(x * x + y * y > _U_EPS**2, ca.atan2(y, x), 0)


@dataclass(frozen=True)
class Vehicle:
    """A torpedo-shaped underwater vehicle, SI units (validated; see the module for the model).

    Parameters
    ----------
    length, diameter : float
        Hull length L and diameter D [m] (L > D); they set the lift, drag and cross-flow terms.
    mass : float
        Rigid-body mass m [kg].
    inertia : array_like (3, 3)
        Inertia tensor about the centre of gravity, body axes [kg m^2] (symmetric positive definite).
    r_g, r_b : array_like (3,)
        Centres of gravity and buoyancy from the body origin CO, body axes [m].
    weight, buoyancy : float, optional
        W and B [N]; default W = m g and B = W (neutrally buoyant).
    added_mass : array_like (6, 6), optional
        M_A about CO [kg, kg m, kg m^2] (symmetric positive semi-definite); default the prolate
        spheroid of :func:`spheroid_added_mass`.
    rho : float
        Water density [kg/m^3] (default 1026, remus100.m).
    gravity : float
        g [m/s^2] (default standard gravity).
    drag_coefficient : float
        Axial drag coefficient C_d on the frontal area pi D^2 / 4 (default 0.42, Allen et al. 2000).
    planform_area : float, optional
        S [m^2] of the lift and drag law; default 0.7 L D (remus100.m).
    oswald : float
        Oswald efficiency e of the induced drag (default 0.7, MSS forceLiftDrag).
    crossflow_cd : float
        2D cross-flow drag coefficient (default :data:`HOERNER_CIRCLE`).
    strips : int
        Strips of the cross-flow integral (default 20).
    t_surge, t_sway, t_yaw : float
        Time constants of the linear damping in surge, sway (and heave), yaw [s]
        (default 20, 20, 1: remus100.m).
    zeta_roll, zeta_pitch : float
        Relative damping ratios of roll and pitch (default 0.3, 0.8: remus100.m).
    linear_fade : float
        The surge and sway linear damping are multiplied by exp(-linear_fade U_r) [s/m]
        (default 3, remus100.m).
    munk_moments : bool
        Keep the Munk moments and pitching terms of C_A (default False, as remus100.m).
    damping : bool
        Include D(nu_r) (linear, lift and drag, cross-flow); False gives the ideal-fluid model
        whose energy and momentum balance (a check of the model).
    name : str
        A label.

    Raises
    ------
    InputError, InputTypeError, ShapeError
        A field of the wrong type, shape or range (the message names it and the limit).
    """

    length: float
    diameter: float
    mass: float
    inertia: tuple
    r_g: tuple = (0.0, 0.0, 0.0)
    r_b: tuple = (0.0, 0.0, 0.0)
    weight: float | None = None
    buoyancy: float | None = None
    added_mass: tuple | None = None
    rho: float = 1026.0
    gravity: float = GRAVITY
    drag_coefficient: float = 0.42
    planform_area: float | None = None
    oswald: float = 0.7
    crossflow_cd: float = HOERNER_CIRCLE
    strips: int = 20
    t_surge: float = 20.0
    t_sway: float = 20.0
    t_yaw: float = 1.0
    zeta_roll: float = 0.3
    zeta_pitch: float = 0.8
    linear_fade: float = 3.0
    munk_moments: bool = False
    damping: bool = True
    name: str = "custom"

    def __post_init__(self) -> None:
        own = "Vehicle"
        put = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen: set once, here)
        for f in ("length", "diameter", "mass", "rho", "gravity", "t_surge", "t_sway", "t_yaw"):
            put(f, number(own, f, getattr(self, f), positive=True))
        for f in ("drag_coefficient", "oswald", "crossflow_cd", "zeta_roll", "zeta_pitch", "linear_fade"):
            put(f, number(own, f, getattr(self, f), minimum=0.0))
        if not self.oswald > 0:
            raise InputError(f"Vehicle.oswald must be > 0, got {self.oswald!r}")
        if not self.length > self.diameter:
            raise InputError(f"Vehicle.length {self.length:g} m must exceed the diameter {self.diameter:g} m")
        if isinstance(self.strips, bool) or not isinstance(self.strips, (int, np.integer)) or self.strips < 2:
            raise InputError(f"Vehicle.strips must be an integer >= 2, got {self.strips!r}")
        put("strips", int(self.strips))
        for f in ("munk_moments", "damping"):
            if not isinstance(getattr(self, f), (bool, np.bool_)):
                raise InputError(f"Vehicle.{f} must be True or False, got {getattr(self, f)!r}")
            put(f, bool(getattr(self, f)))
        if not isinstance(self.name, str):
            raise InputError(f"Vehicle.name must be a string, got {self.name!r}")
        put("inertia", matrix(own, "inertia", self.inertia, 3, spd=True))
        put("r_g", vector(own, "r_g", self.r_g, 3))
        put("r_b", vector(own, "r_b", self.r_b, 3))
        half = 0.5 * self.length
        for f in ("r_g", "r_b"):
            if max(abs(c) for c in getattr(self, f)) > half:
                raise InputError(f"Vehicle.{f} = {getattr(self, f)} m lies outside the hull "
                                 f"(|component| <= L/2 = {half:g} m)")
        put("weight", self.mass * self.gravity if self.weight is None
            else number(own, "weight", self.weight, positive=True))
        put("buoyancy", self.weight if self.buoyancy is None
            else number(own, "buoyancy", self.buoyancy, minimum=0.0))
        if self.planform_area is None:
            put("planform_area", 0.7 * self.length * self.diameter)
        else:
            put("planform_area", number(own, "planform_area", self.planform_area, positive=True))
        if self.added_mass is None:
            put("added_mass", matrix(own, "added_mass",
                                     spheroid_added_mass(self.length, self.diameter, self.rho), 6))
        else:
            ma = np.asarray(matrix(own, "added_mass", self.added_mass, 6))
            if np.max(np.abs(ma - ma.T)) > 1e-9 * max(float(np.max(np.abs(ma))), 1e-300):
                raise InputError("Vehicle.added_mass must be symmetric")
            low = float(np.min(np.linalg.eigvalsh(ma)))
            if low < -1e-12 * max(float(np.max(np.abs(ma))), 1.0):
                raise InputError(f"Vehicle.added_mass must be positive semi-definite, got the "
                                 f"smallest eigenvalue {low:.6g}")
            put("added_mass", tuple(tuple(r) for r in ma.tolist()))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def remus100(cls, **changes) -> Vehicle:
        """The REMUS 100-class preset of Fossen's MSS ``remus100.m`` (see the module's table).

        L = 1.6 m, D = 0.19 m, the neutrally buoyant spheroid mass 31.03 kg,
        r_bg = (0, 0, 0.02) m, rho = 1026 kg/m^3.

        Parameters
        ----------
        **changes
            Fields to change (as :func:`dataclasses.replace`).

        Returns
        -------
        Vehicle
            The preset, named ``"REMUS 100"``.
        """
        base = cls.from_hull(1.6, 0.19, r_g=(0.0, 0.0, 0.02), r_b=(0.0, 0.0, 0.0), rho=1026.0, name="REMUS 100")
        return replace(base, **changes) if changes else base

    @classmethod
    def from_hull(cls, length: float, diameter: float, mass: float | None = None, r_g=(0.0, 0.0, 0.02),
                  r_b=(0.0, 0.0, 0.0), rho: float = 1026.0, **fields_) -> Vehicle:
        """A vehicle from a few numbers of a hull, modelled as a prolate spheroid.

        Parameters
        ----------
        length, diameter : float
            Hull length and diameter [m].
        mass : float, optional
            Mass [kg]; default the neutrally buoyant spheroid 4/3 pi rho (L/2) (D/2)^2. The
            buoyancy is always the displaced spheroid's weight, so another mass makes the
            vehicle heavy or light.
        r_g, r_b : array_like (3,)
            Centres of gravity and buoyancy from the hull centre [m].
        rho : float
            Water density [kg/m^3].
        **fields_
            Further :class:`Vehicle` fields (damping constants, ``name``, ...).

        Returns
        -------
        Vehicle
            Spheroid inertia about CG scaled to ``mass`` (Ix = 2/5 m b^2, Iy = Iz = 1/5 m (a^2+b^2)),
            spheroid added mass.

        Raises
        ------
        InputError
            Bad numbers (as :class:`Vehicle`).
        """
        L = number("Vehicle.from_hull", "length", length, positive=True)
        D = number("Vehicle.from_hull", "diameter", diameter, positive=True)
        rho = number("Vehicle.from_hull", "rho", rho, positive=True)
        a, b = L / 2, D / 2
        displaced = 4 / 3 * math.pi * rho * a * b * b
        m = displaced if mass is None else number("Vehicle.from_hull", "mass", mass, positive=True)
        g = fields_.pop("gravity", GRAVITY)
        inertia = np.diag([0.4 * m * b * b, 0.2 * m * (a * a + b * b), 0.2 * m * (a * a + b * b)])
        fields_.setdefault("buoyancy", displaced * number("Vehicle.from_hull", "gravity", g, positive=True))
        return cls(length=L, diameter=D, mass=m, inertia=inertia, r_g=r_g, r_b=r_b, rho=rho, gravity=g, **fields_)

    def perturbed(self, added_mass: float = 1.0, damping: float = 1.0) -> Vehicle:
        """The same hull with its added mass and damping scaled: a model error for a closed loop.

        Parameters
        ----------
        added_mass : float
            Factor on M_A (every entry), in [0.5, 2].
        damping : float
            Factor on the damping: the axial drag and cross-flow coefficients times it, the
            linear damping's time constants divided by it and its roll/pitch damping ratios
            times it (so every linear damping coefficient M_ii / T_i, 2 zeta w M_ii scales by
            it at the nominal added mass), in [0.5, 2]. The hull lift (a geometric law of the
            planform) is left as it is.

        Returns
        -------
        Vehicle
            The perturbed hull, named ``"<name>+perturbed"``.

        Raises
        ------
        InputError
            A factor outside [0.5, 2] or not a number.
        """
        a = number("Vehicle.perturbed", "added_mass", added_mass, minimum=0.5, maximum=2.0)
        d = number("Vehicle.perturbed", "damping", damping, minimum=0.5, maximum=2.0)
        return replace(self, added_mass=tuple(tuple(a * x for x in row) for row in self.added_mass),
                       drag_coefficient=self.drag_coefficient * d, crossflow_cd=self.crossflow_cd * d,
                       t_surge=self.t_surge / d, t_sway=self.t_sway / d, t_yaw=self.t_yaw / d,
                       zeta_roll=self.zeta_roll * d, zeta_pitch=self.zeta_pitch * d,
                       name=f"{self.name}+perturbed")

    # ------------------------------------------------------------------ matrices
    @property
    def rigid_body_mass(self) -> np.ndarray:
        """M_RB about CO = H(r_g)^T diag(m I, I_g) H(r_g) (Fossen 2021 eq. 3.44) [kg, kg m, kg m^2], (6, 6)."""
        m, rg = self.mass, np.asarray(self.r_g)
        S = np.array([[0, -rg[2], rg[1]], [rg[2], 0, -rg[0]], [-rg[1], rg[0], 0]])
        H = np.eye(6)
        H[:3, 3:] = S.T
        Mcg = np.zeros((6, 6))
        Mcg[:3, :3] = m * np.eye(3)
        Mcg[3:, 3:] = np.asarray(self.inertia)
        return H.T @ Mcg @ H

    @property
    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A about CO [kg, kg m, kg m^2], (6, 6), symmetric positive definite."""
        return self.rigid_body_mass + np.asarray(self.added_mass)

    @property
    def linear_damping(self) -> np.ndarray:
        """Diagonal linear damping at U_r = 0 (MSS ``Dmtrx``) [kg/s, kg m^2/s], (6, 6).

        Roll and pitch: 2 zeta w M_ii with w = sqrt(W (z_g - z_b) / M_ii), zero when the
        centre of gravity is not below the centre of buoyancy (no restoring, no natural frequency).
        """
        M = self.mass_matrix
        bg = max(self.weight * (self.r_g[2] - self.r_b[2]), 0.0)
        w4, w5 = math.sqrt(bg / M[3, 3]), math.sqrt(bg / M[4, 4])
        return np.diag([M[0, 0] / self.t_surge, M[1, 1] / self.t_sway, M[2, 2] / self.t_sway,
                        2 * self.zeta_roll * w4 * M[3, 3], 2 * self.zeta_pitch * w5 * M[4, 4],
                        M[5, 5] / self.t_yaw])

    @property
    def lift_slope(self) -> float:
        """Hull lift slope C_L_alpha = pi AR / (1 + sqrt(1 + (AR/2)^2)), AR = D^2/S [1/rad]."""
        ar = self.diameter**2 / self.planform_area
        return math.pi * ar / (1 + math.sqrt(1 + (ar / 2) ** 2))

    @property
    def zero_lift_drag(self) -> float:
        """C_D0 = C_d pi (D/2)^2 / S, the drag coefficient on the planform area S (dimensionless)."""
        return self.drag_coefficient * math.pi * (self.diameter / 2) ** 2 / self.planform_area

    def parameters(self) -> dict:
        """Every number of the model as plain floats and lists (JSON-serialisable), SI units.

        Returns
        -------
        dict
            The fields (``length``, ``diameter`` [m], ``mass`` [kg], ``inertia`` [kg m^2] about CG,
            ``r_g``, ``r_b`` [m], ``weight``, ``buoyancy`` [N], ``added_mass`` 6x6 [kg, kg m,
            kg m^2], ``rho`` [kg/m^3], ``gravity`` [m/s^2], ``drag_coefficient``, ``planform_area``
            [m^2], ``oswald``, ``crossflow_cd``, ``strips``, ``t_surge``/``t_sway``/``t_yaw`` [s],
            ``zeta_roll``, ``zeta_pitch``, ``linear_fade`` [s/m], ``munk_moments``, ``damping``,
            ``name``) and derived values: ``mass_matrix`` 6x6, ``linear_damping`` 6x6 diagonal
            [kg/s, kg m^2/s], ``lift_slope`` [1/rad], ``zero_lift_drag``, ``state_names``,
            ``state_units``. ``Vehicle(**{k: d[k] for k in fields})`` rebuilds the vehicle.
        """
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = [list(r) for r in v] if f.name in ("inertia", "added_mass") else (
                list(v) if isinstance(v, tuple) else v)
        out["mass_matrix"] = self.mass_matrix.tolist()
        out["linear_damping"] = self.linear_damping.tolist()
        out["lift_slope"] = self.lift_slope
        out["zero_lift_drag"] = self.zero_lift_drag
        out["state_names"] = list(STATE_NAMES)
        out["state_units"] = list(STATE_UNITS)
        return out

    # ------------------------------------------------------------------ CasADi functions
    @property
    def dynamics(self) -> ca.Function:
        """``vehicle_dynamics(x[12], tau[6]) -> xdot[12]`` without current (cached per vehicle).

        x = (x, y, z [m, NED], phi, theta, psi [rad, ZYX], u, v, w [m/s], p, q, r [rad/s], body);
        tau = the external body wrench (X, Y, Z [N], K, M, N [N m] about the body origin CO):
        propulsion, fins, anything but the hull's own hydrodynamics and restoring forces.
        """
        return _functions(self)[0]

    @property
    def dynamics_current(self) -> ca.Function:
        """``vehicle_dynamics_current(x[12], tau[6], v_c[3]) -> xdot[12]``, v_c the constant ocean
        current in NED [m/s] (irrotational); otherwise as :attr:`dynamics`."""
        return _functions(self)[1]

    @property
    def relative_velocity(self) -> ca.Function:
        """``relative_velocity(x[12], v_c[3]) -> nu_r[6]`` = nu - (R^T v_c, 0) [m/s, rad/s]."""
        return _functions(self)[2]

    @property
    def hydrodynamics(self) -> ca.Function:
        """``hull_forces(nu_r[6]) -> (coriolis[6], damping[6])``: C(nu_r) nu_r and D(nu_r) nu_r
        [N, N m] about CO (the terms on the left of the equation of motion)."""
        return _functions(self)[3]

    @property
    def restoring(self) -> ca.Function:
        """``restoring(eta[6]) -> g[6]``, g(eta) of Fossen 2021 eq. 4.6 [N, N m]."""
        return _functions(self)[4]

    def dynamics_with_current(self, current_ned) -> ca.Function:
        """:attr:`dynamics_current` with a fixed current: ``f(x[12], tau[6]) -> xdot[12]``.

        Parameters
        ----------
        current_ned : array_like (3,)
            Ocean current (north, east, down) [m/s].

        Returns
        -------
        casadi.Function
            ``vehicle_dynamics_current_fixed``.
        """
        vc = vector("Vehicle.dynamics_with_current", "current_ned", current_ned, 3)
        x, tau = ca.SX.sym("x", 12), ca.SX.sym("tau", 6)
        return ca.Function("vehicle_dynamics_current_fixed", [x, tau],
                           [self.dynamics_current(x, tau, ca.DM(vc))], ["x", "tau"], ["xdot"])

    def energy(self, x) -> np.ndarray:
        """Kinetic energy 1/2 nu^T M nu (added mass included) plus potential energy [J].

        The potential is -W z_G + B z_B (NED z down, G and B the centres in NED).

        Parameters
        ----------
        x : array_like (..., 12)
            States (see :attr:`dynamics`).

        Returns
        -------
        numpy.ndarray (...)
            Energy [J] relative to the body origin at z = 0.
        """
        x = np.asarray(x, float)
        nu = x[..., 6:]
        kin = 0.5 * np.einsum("...i,ij,...j->...", nu, self.mass_matrix, nu)
        phi, theta = x[..., 3], x[..., 4]
        # third row of R (NED z of a body vector): (-sin theta, cos theta sin phi, cos theta cos phi)
        row = np.stack([-np.sin(theta), np.cos(theta) * np.sin(phi), np.cos(theta) * np.cos(phi)], axis=-1)
        zg = x[..., 2] + row @ np.asarray(self.r_g)
        zb = x[..., 2] + row @ np.asarray(self.r_b)
        return kin - self.weight * zg + self.buoyancy * zb


def _hull_terms(v: Vehicle, nu_r):
    """C(nu_r) nu_r and D(nu_r) nu_r (CasADi SX) of vehicle ``v``."""
    m = v.mass
    w = nu_r[3:]
    # C_RB about CO = H^T C_RB^CG H (Fossen 2021 eq. 3.63), C_RB^CG = diag(m S(w), -S(I_g w))
    Ig = ca.DM(np.asarray(v.inertia))
    H = ca.DM(np.eye(6))
    H[:3, 3:] = ca.DM(np.array([[0, -v.r_g[2], v.r_g[1]], [v.r_g[2], 0, -v.r_g[0]], [-v.r_g[1], v.r_g[0], 0]]).T)
    Ccg = ca.SX.zeros(6, 6)
    Ccg[:3, :3] = m * skew(w)
    Ccg[3:, 3:] = -skew(ca.mtimes(Ig, w))
    Crb = ca.mtimes([H.T, Ccg, H])
    # C_A(nu_r) of a (generally full) symmetric M_A (Fossen 2021 eq. 6.43, MSS m2c)
    MA = ca.DM(np.asarray(v.added_mass))
    a1 = ca.mtimes(MA[:3, :3], nu_r[:3]) + ca.mtimes(MA[:3, 3:], w)
    a2 = ca.mtimes(MA[3:, :3], nu_r[:3]) + ca.mtimes(MA[3:, 3:], w)
    Ca = ca.SX.zeros(6, 6)
    Ca[:3, 3:] = -skew(a1)
    Ca[3:, :3] = -skew(a1)
    Ca[3:, 3:] = -skew(a2)
    if not v.munk_moments:
        # remus100.m: these terms destabilise the model without quadratic rotational damping;
        # pairs are zeroed so C_A stays skew-symmetric (no energy created or lost)
        for i, j in ((0, 4), (2, 4), (0, 5), (1, 5)):
            Ca[i, j] = 0
            Ca[j, i] = 0
    cor = ca.mtimes(Crb + Ca, nu_r)
    if not v.damping:
        return cor, ca.SX.zeros(6)
    u, vv, ww = nu_r[0], nu_r[1], nu_r[2]
    U2 = u * u + vv * vv + ww * ww
    Us = ca.sqrt(U2 + _U_EPS**2)
    Dl = np.diag(v.linear_damping)
    fade = ca.exp(-v.linear_fade * Us)
    lin = ca.vertcat(Dl[0] * fade * u, Dl[1] * fade * vv, Dl[2] * ww, Dl[3] * nu_r[3], Dl[4] * nu_r[4], Dl[5] * nu_r[5])
    # hull lift and drag (MSS forceLiftDrag), in both planes of the axisymmetric hull
    S, rho = v.planform_area, v.rho
    ar = v.diameter**2 / S
    cla = v.lift_slope
    al, be = _angle(ww, u), _angle(vv, u)
    cd = v.zero_lift_drag + (cla * cla) * (al * al + be * be) / (math.pi * v.oswald * ar)
    q = 0.5 * rho * S
    drag = q * cd * Us * ca.vertcat(u, vv, ww)           # along the flow, |.| = q C_D U^2
    lift_z = q * U2 * cla * al                            # vertical plane, opposing w
    lift_y = q * U2 * cla * be                            # horizontal plane, opposing v
    lift = ca.vertcat(-lift_z * ca.sin(al) - lift_y * ca.sin(be), lift_y * ca.cos(be), lift_z * ca.cos(al))
    # cross-flow drag by strip theory (MSS crossFlowDrag), midpoint rule
    n = v.strips
    dx = v.length / n
    k = 0.5 * rho * v.diameter * v.crossflow_cd * dx
    Y = Z = Mm = N = 0
    for i in range(n):
        xs = -v.length / 2 + (i + 0.5) * dx
        vh = vv + xs * nu_r[5]
        vz = ww - xs * nu_r[4]
        fy, fz = -k * ca.fabs(vh) * vh, -k * ca.fabs(vz) * vz
        Y, Z = Y + fy, Z + fz
        Mm, N = Mm - xs * fz, N + xs * fy
    # D(nu_r) nu_r is on the left-hand side: the lift, drag and cross-flow forces enter negated
    damp = lin + ca.vertcat(drag + lift, 0, 0, 0) - ca.vertcat(0, Y, Z, 0, Mm, N)
    return cor, damp


def _restoring(v: Vehicle, eta):
    phi, theta = eta[3], eta[4]
    W, B = v.weight, v.buoyancy
    xg, yg, zg = v.r_g
    xb, yb, zb = v.r_b
    sf, cf, st, ct = ca.sin(phi), ca.cos(phi), ca.sin(theta), ca.cos(theta)
    return ca.vertcat(
        (W - B) * st,
        -(W - B) * ct * sf,
        -(W - B) * ct * cf,
        -(yg * W - yb * B) * ct * cf + (zg * W - zb * B) * ct * sf,
        (zg * W - zb * B) * st + (xg * W - xb * B) * ct * cf,
        -(xg * W - xb * B) * ct * sf - (yg * W - yb * B) * st)


@lru_cache(maxsize=64)
def _functions(v: Vehicle):
    """The CasADi functions of vehicle ``v`` (built once per vehicle: it is hashable)."""
    x, tau, vc = ca.SX.sym("x", 12), ca.SX.sym("tau", 6), ca.SX.sym("v_c", 3)
    eta, nu = x[:6], x[6:]
    R = rotation_zyx(eta[3], eta[4], eta[5])
    vcb = ca.mtimes(R.T, vc)
    nu_r = nu - ca.vertcat(vcb, 0, 0, 0)
    nur_sym = ca.SX.sym("nu_r", 6)
    cor_s, damp_s = _hull_terms(v, nur_sym)
    hydro = ca.Function("hull_forces", [nur_sym], [cor_s, damp_s], ["nu_r"], ["coriolis", "damping"])
    eta_sym = ca.SX.sym("eta", 6)
    restoring = ca.Function("restoring", [eta_sym], [_restoring(v, eta_sym)], ["eta"], ["g"])
    cor, damp = hydro(nu_r)
    Minv = ca.DM(np.linalg.inv(v.mass_matrix))
    nur_dot = ca.mtimes(Minv, tau - cor - damp - restoring(eta))
    w = nu[3:]
    # the current is constant in NED, so in the body it turns with the vehicle
    nuc_dot = ca.vertcat(-ca.cross(w, vcb), 0, 0, 0)
    eta_dot = ca.vertcat(ca.mtimes(R, nu[:3]), ca.mtimes(euler_rate_matrix(eta[3], eta[4]), w))
    xdot = ca.vertcat(eta_dot, nur_dot + nuc_dot)
    with_current = ca.Function("vehicle_dynamics_current", [x, tau, vc], [xdot], ["x", "tau", "v_c"], ["xdot"])
    plain = ca.Function("vehicle_dynamics", [x, tau], [with_current(x, tau, ca.DM.zeros(3))], ["x", "tau"], ["xdot"])
    rel = ca.Function("relative_velocity", [x, vc], [nu_r], ["x", "v_c"], ["nu_r"])
    return plain, with_current, rel, hydro, restoring

"""Loads on the mechanism's moving parts (SI): the masses of the payload, the propeller's load,
the added mass of its disc, gravity in a tilted vehicle, and the constants they default to.

Plain data: the inverse dynamics (:mod:`thrustvec_opt.dynamics.model`,
:mod:`thrustvec_opt.dynamics.forces`) take a :class:`Payload` and a :class:`PropellerLoad`;
``as_dict()`` of either is JSON and rebuilds it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import InputError
from .checks import check_number

__all__ = ["Payload", "PropellerLoad", "disc_added_mass", "vehicle_gravity", "DEFAULT_KT", "DEFAULT_KQ",
           "SEAWATER_DENSITY", "GRAVITY"]

#: Density of sea water [kg/m^3].
SEAWATER_DENSITY = 1025.0
#: Standard gravity [m/s^2].
GRAVITY = 9.80665
#: Linear open-water fits K_T(J) = a0 + a1 J and K_Q(J) = b0 + b1 J. ASSUMED values (no published
#: small-AUV fit with numbers was found; see docs/dynamics.md): typical of a small 3-4 blade
#: propeller of pitch ratio ~1 (bollard K_T 0.40, K_Q 0.060, zero thrust near J = 1.1).
DEFAULT_KT = (0.40, -0.36)
DEFAULT_KQ = (0.060, -0.040)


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
                check_number("Payload", f.name, getattr(self, f.name), minimum=None if signed else 0.0),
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
    a = 0.5 * check_number("disc_added_mass", "diameter", diameter, positive=True)
    rho = check_number("disc_added_mass", "rho", rho, positive=True)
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
                check_number(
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
        n = check_number("open_water", "revolutions", revolutions, positive=True)
        D = check_number("open_water", "diameter", diameter, positive=True)
        Va = check_number("open_water", "advance_speed", advance_speed, minimum=0.0)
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
    p = check_number("vehicle_gravity", "pitch", pitch)
    r = check_number("vehicle_gravity", "roll", roll)
    g = check_number("vehicle_gravity", "g", g, minimum=0.0)
    # level: down = -x; pitch bow-up tips forward (+z) upward, so down gains a -z component
    down = np.array([-math.cos(p) * math.cos(r), -math.cos(p) * math.sin(r), -math.sin(p)])
    return g * down

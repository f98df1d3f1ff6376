"""Manoeuvre goals of the vehicle planner and the limits they are planned under (SI units).

Each goal is a frozen, validated dataclass; :func:`~thrustvec_opt.vehicle.manoeuvre.plan_manoeuvre`
turns it into the terminal conditions of an optimal control problem. Every manoeuvre starts from
a straight, level run at ``speed`` [m/s] (surge; the propeller rate where thrust equals drag) with
the device at home, and ends with the device at home and at rest:

=====================  =====================================================================
goal                   terminal conditions (relative to the start)
=====================  =====================================================================
``HeadingChange``      psi = delta_psi, r = 0
``DepthChange``        z = delta_z (NED: + is deeper), theta = 0, q = 0, w = 0
``Helix``              psi = delta_psi and z = delta_z (yaw and pitch together), r = 0, q = 0
``TurningCircle``      psi = 2 pi turns (one or more full circles), r = 0
``ReachPoint``         (x, y) = (x, y) in the start's NED frame, psi = psi, r = 0
=====================  =====================================================================

Bad goals are refused here (:class:`~thrustvec_opt.errors.InputError` naming the field, its
value and the accepted range); goals the vehicle cannot reach under the limits are refused by
the planner (:class:`~thrustvec_opt.errors.PlanningError` naming the limit).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

from ..analysis.device_limits import DeviceLimits
from ..dynamics.loads import Payload
from ..errors import InputError, InputTypeError
from ..planning.limits import ActuatorLimits

__all__ = ["Goal", "HeadingChange", "DepthChange", "Helix", "TurningCircle", "ReachPoint", "ManoeuvreLimits",
           "SPEED_RANGE", "ZERO_ANGLE", "ZERO_DISTANCE", "default_actuator_limits"]

#: Accepted cruising speeds [m/s]: below 5 cm/s a propeller-driven hull barely steers, above
#: 10 m/s the number is a unit slip (knots or km/h for m/s).
SPEED_RANGE = (0.05, 10.0)
#: A heading change below this [rad] (0.01 deg) is no manoeuvre.
ZERO_ANGLE = math.radians(0.01)
#: A depth change or point distance below this [m] is no manoeuvre.
ZERO_DISTANCE = 1e-3


def _real(cls: str, name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputTypeError(f"{cls}.{name} must be a real number, got {type(value).__name__} {value!r:.40}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{cls}.{name} must be finite, got {v!r}")
    return v


def _speed(cls: str, value) -> float:
    v = _real(cls, "speed", value)
    lo, hi = SPEED_RANGE
    if not lo <= v <= hi:
        raise InputError(f"{cls}.speed must be in [{lo:g}, {hi:g}] m/s, got {v!r} m/s")
    return v


class Goal:
    """Base class of the manoeuvre goals (``speed`` [m/s] is the start's surge speed)."""

    speed: float

    def describe(self) -> str:
        """One line in degrees and metres, for messages.

        Returns
        -------
        str
            The goal's name and its values (deg, m, m/s).

        Raises
        ------
        NotImplementedError
            On the base class (every goal says what it is).
        """
        raise NotImplementedError


@dataclass(frozen=True)
class HeadingChange(Goal):
    """Turn by ``delta_psi`` [rad] (positive: starboard, NED yaw) from a straight run at ``speed`` [m/s].

    Parameters
    ----------
    delta_psi : float
        Heading change [rad], 0.01 deg <= |delta_psi| <= 4 pi.
    speed : float
        Surge speed at the start [m/s], in :data:`SPEED_RANGE`.

    Raises
    ------
    InputError
        NaN, infinite, zero (below :data:`ZERO_ANGLE`) or too large a change, or a speed out of range.
    """

    delta_psi: float
    speed: float = 1.5

    def __post_init__(self):
        d = _real("HeadingChange", "delta_psi", self.delta_psi)
        if abs(d) < ZERO_ANGLE:
            raise InputError(f"HeadingChange.delta_psi = {math.degrees(d):.3g} deg is a zero-length manoeuvre: "
                             f"|delta_psi| must be >= {math.degrees(ZERO_ANGLE):g} deg")
        if abs(d) > 4 * math.pi:
            raise InputError(f"HeadingChange.delta_psi = {math.degrees(d):.6g} deg: |delta_psi| must be <= 720 deg "
                             "(use TurningCircle for more turns)")
        object.__setattr__(self, "delta_psi", d)
        object.__setattr__(self, "speed", _speed("HeadingChange", self.speed))

    def describe(self) -> str:
        """One line in degrees and metres, for messages.

        Returns
        -------
        str
            The goal, e.g. ``"heading change 90 deg at 1.5 m/s"``.
        """
        return f"heading change {math.degrees(self.delta_psi):.6g} deg at {self.speed:g} m/s"


@dataclass(frozen=True)
class DepthChange(Goal):
    """Change depth by ``delta_z`` [m] (NED: positive is deeper), ending level, at ``speed`` [m/s].

    Parameters
    ----------
    delta_z : float
        Depth change [m], 1 mm <= |delta_z| <= 1000 m.
    speed : float
        Surge speed at the start [m/s], in :data:`SPEED_RANGE`.

    Raises
    ------
    InputError
        NaN, infinite, zero (below :data:`ZERO_DISTANCE`) or too large a change, or a speed out of range.
    """

    delta_z: float
    speed: float = 1.5

    def __post_init__(self):
        d = _real("DepthChange", "delta_z", self.delta_z)
        if abs(d) < ZERO_DISTANCE:
            raise InputError(f"DepthChange.delta_z = {d:.3g} m is a zero-length manoeuvre: |delta_z| must be "
                             f">= {ZERO_DISTANCE:g} m")
        if abs(d) > 1000.0:
            raise InputError(f"DepthChange.delta_z = {d:.6g} m: |delta_z| must be <= 1000 m")
        object.__setattr__(self, "delta_z", d)
        object.__setattr__(self, "speed", _speed("DepthChange", self.speed))

    def describe(self) -> str:
        """One line in degrees and metres, for messages.

        Returns
        -------
        str
            The goal, e.g. ``"heading change 90 deg at 1.5 m/s"``.
        """
        return f"depth change {self.delta_z:.6g} m at {self.speed:g} m/s"


@dataclass(frozen=True)
class Helix(Goal):
    """Yaw by ``delta_psi`` [rad] and change depth by ``delta_z`` [m] together (a helical track).

    Parameters
    ----------
    delta_psi : float
        Heading change [rad], 0.01 deg <= |delta_psi| <= 4 pi.
    delta_z : float
        Depth change [m] (positive deeper), 1 mm <= |delta_z| <= 1000 m.
    speed : float
        Surge speed at the start [m/s], in :data:`SPEED_RANGE`.

    Raises
    ------
    InputError
        As :class:`HeadingChange` and :class:`DepthChange`, naming the field.
    """

    delta_psi: float
    delta_z: float
    speed: float = 1.5

    def __post_init__(self):
        # the same ranges as the two single-axis goals, named as fields of Helix
        try:
            h = HeadingChange(self.delta_psi, self.speed)
            d = DepthChange(self.delta_z, self.speed)
        except InputError as exc:
            msg = str(exc).replace("HeadingChange.", "Helix.").replace("DepthChange.", "Helix.")
            raise type(exc)(msg) from None
        object.__setattr__(self, "delta_psi", h.delta_psi)
        object.__setattr__(self, "delta_z", d.delta_z)
        object.__setattr__(self, "speed", h.speed)

    def describe(self) -> str:
        """One line in degrees and metres, for messages.

        Returns
        -------
        str
            The goal, e.g. ``"heading change 90 deg at 1.5 m/s"``.
        """
        return (f"helix {math.degrees(self.delta_psi):.6g} deg and {self.delta_z:.6g} m at {self.speed:g} m/s")


@dataclass(frozen=True)
class TurningCircle(Goal):
    """Fly ``turns`` full circles (heading change 2 pi turns, sign = direction) in minimum time.

    The plan reports the circle's tactical diameter (the largest lateral excursion of the track).

    Parameters
    ----------
    turns : float
        Number of circles, 0.25 <= |turns| <= 2 (negative: to port).
    speed : float
        Surge speed at the start [m/s], in :data:`SPEED_RANGE`.

    Raises
    ------
    InputError
        NaN, infinite or out of range ``turns``; a speed out of range.
    """

    turns: float = 1.0
    speed: float = 1.5

    def __post_init__(self):
        t = _real("TurningCircle", "turns", self.turns)
        if not 0.25 <= abs(t) <= 2.0:
            raise InputError(f"TurningCircle.turns must satisfy 0.25 <= |turns| <= 2, got {t!r}")
        object.__setattr__(self, "turns", t)
        object.__setattr__(self, "speed", _speed("TurningCircle", self.speed))

    @property
    def delta_psi(self) -> float:
        """The heading change 2 pi turns [rad]."""
        return 2 * math.pi * self.turns

    def describe(self) -> str:
        """One line in degrees and metres, for messages.

        Returns
        -------
        str
            The goal, e.g. ``"heading change 90 deg at 1.5 m/s"``.
        """
        return f"turning circle of {self.turns:g} turn(s) at {self.speed:g} m/s"


@dataclass(frozen=True)
class ReachPoint(Goal):
    """Reach the point (x, y) [m] of the start's NED frame with the final heading ``psi`` [rad].

    Parameters
    ----------
    x, y : float
        Goal position [m] relative to the start (x ahead, y to starboard), 1 mm <= distance <= 10 km.
    psi : float
        Final heading [rad] relative to the start, |psi| <= 2 pi.
    speed : float
        Surge speed at the start [m/s], in :data:`SPEED_RANGE`.

    Raises
    ------
    InputError
        NaN or infinite values, a point at the start (a zero-length manoeuvre) or beyond 10 km,
        |psi| > 2 pi, or a speed out of range.
    """

    x: float
    y: float
    psi: float = 0.0
    speed: float = 1.5

    def __post_init__(self):
        x = _real("ReachPoint", "x", self.x)
        y = _real("ReachPoint", "y", self.y)
        p = _real("ReachPoint", "psi", self.psi)
        dist = math.hypot(x, y)
        if dist < ZERO_DISTANCE:
            raise InputError(f"ReachPoint ({x:.3g}, {y:.3g}) m is {dist:.3g} m from the start: a zero-length "
                             f"manoeuvre (the distance must be >= {ZERO_DISTANCE:g} m)")
        if dist > 1e4:
            raise InputError(f"ReachPoint ({x:.6g}, {y:.6g}) m is {dist:.6g} m away: at most 10 km")
        if abs(p) > 2 * math.pi:
            raise InputError(f"ReachPoint.psi = {math.degrees(p):.6g} deg: |psi| must be <= 360 deg")
        for name, v in (("x", x), ("y", y), ("psi", p)):
            object.__setattr__(self, name, v)
        object.__setattr__(self, "speed", _speed("ReachPoint", self.speed))

    def describe(self) -> str:
        """One line in degrees and metres, for messages.

        Returns
        -------
        str
            The goal, e.g. ``"heading change 90 deg at 1.5 m/s"``.
        """
        return (f"reach ({self.x:.6g}, {self.y:.6g}) m with heading {math.degrees(self.psi):.6g} deg "
                f"at {self.speed:g} m/s")


def default_actuator_limits() -> ActuatorLimits:
    """The sliders' limits of the toolkit's manoeuvre examples: 50 mm/s, 200 mm/s^2, 2000 mm/s^3.

    Returns
    -------
    ActuatorLimits
        v_max = 0.05 m/s, a_max = 0.2 m/s^2, j_max = 2 m/s^3 on both axes (the report's manoeuvre).
    """
    return ActuatorLimits(0.05, 0.2, 2.0)


@dataclass(frozen=True)
class ManoeuvreLimits:
    """The limits a manoeuvre is planned under (SI; every field validated).

    Parameters
    ----------
    actuators : ActuatorLimits, optional
        The sliders' v/a/j limits (default :func:`default_actuator_limits`).
    device : DeviceLimits, optional
        The device's workspace constraints (default :class:`DeviceLimits`).
    workspace_margin : float, optional
        Every workspace constraint g(u) must hold g >= this at the OCP's nodes (default 2e-3, in
        each constraint's unit: m, rad or 1): the margin keeps the piecewise-cubic attitude
        between the nodes inside the workspace. In [0, 0.05].
    depth : (float, float), optional
        Allowed depth range (z_min, z_max) [m], NED (default (-inf, inf)), relative to the start.
    pitch_max : float, optional
        Largest |pitch| [rad] (default 30 deg), in (0, 80 deg].
    roll_max : float, optional
        Largest |roll| [rad] (default 30 deg), in (0, 80 deg].
    rpm_min : float, optional
        Smallest propeller rate [rpm] (default 0: the propeller does not reverse).
    rpm_max : float, optional
        Largest propeller rate [rpm] (default None: the thruster's ``n_max``).
    payload : Payload, optional
        The moving parts of the device (masses, inertias, slider friction) of the force model
        when ``actuators.f_max`` is set (default :class:`~thrustvec_opt.dynamics.Payload`).

    Raises
    ------
    InputError
        A value that is not finite or out of its range (names the field, the value and the range).
    InputTypeError
        ``actuators`` not an ActuatorLimits or ``device`` not a DeviceLimits.
    """

    actuators: ActuatorLimits = field(default_factory=default_actuator_limits)
    device: DeviceLimits = field(default_factory=DeviceLimits)
    workspace_margin: float = 2e-3
    depth: tuple = (-math.inf, math.inf)
    pitch_max: float = math.radians(30.0)
    roll_max: float = math.radians(30.0)
    rpm_min: float = 0.0
    rpm_max: float | None = None
    payload: Payload | None = None

    def __post_init__(self):
        if not isinstance(self.actuators, ActuatorLimits):
            raise InputTypeError(f"ManoeuvreLimits.actuators must be an ActuatorLimits, got "
                                 f"{type(self.actuators).__name__}")
        if not isinstance(self.device, DeviceLimits):
            raise InputTypeError(f"ManoeuvreLimits.device must be a DeviceLimits, got {type(self.device).__name__}")
        m = _real("ManoeuvreLimits", "workspace_margin", self.workspace_margin)
        if not 0.0 <= m <= 0.05:
            raise InputError(f"ManoeuvreLimits.workspace_margin must be in [0, 0.05], got {m!r}")
        object.__setattr__(self, "workspace_margin", m)
        try:
            lo, hi = (float(v) for v in self.depth)
        except (TypeError, ValueError):
            raise InputError(f"ManoeuvreLimits.depth must be a pair (z_min, z_max) in m, got {self.depth!r}") from None
        if math.isnan(lo) or math.isnan(hi) or not lo < hi:
            raise InputError(f"ManoeuvreLimits.depth must satisfy z_min < z_max, got ({lo!r}, {hi!r}) m")
        object.__setattr__(self, "depth", (lo, hi))
        for name in ("pitch_max", "roll_max"):
            v = _real("ManoeuvreLimits", name, getattr(self, name))
            if not 0.0 < v <= math.radians(80.0):
                raise InputError(f"ManoeuvreLimits.{name} must be in (0, 80] deg, got {math.degrees(v):.6g} deg")
            object.__setattr__(self, name, v)
        if self.payload is not None and not isinstance(self.payload, Payload):
            raise InputTypeError(f"ManoeuvreLimits.payload must be a Payload, got {type(self.payload).__name__}")
        if self.actuators.f_max is not None:
            coulomb = (self.payload or Payload()).coulomb
            low = min(self.actuators.f_max)
            if not low > coulomb:
                raise InputError(f"ManoeuvreLimits: f_max = {low:g} N must exceed the sliders' Coulomb friction "
                                 f"{coulomb:g} N (payload.coulomb): the friction alone would use it")
        rmin = _real("ManoeuvreLimits", "rpm_min", self.rpm_min)
        if rmin < 0.0:
            raise InputError(f"ManoeuvreLimits.rpm_min must be >= 0 rpm, got {rmin!r}")
        object.__setattr__(self, "rpm_min", rmin)
        if self.rpm_max is not None:
            rmax = _real("ManoeuvreLimits", "rpm_max", self.rpm_max)
            if not rmax > rmin:
                raise InputError(f"ManoeuvreLimits.rpm_max must be > rpm_min = {rmin:g} rpm, got {rmax!r}")
            object.__setattr__(self, "rpm_max", rmax)

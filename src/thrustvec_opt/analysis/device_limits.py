"""The device's constraint parameters beside its Geometry, and the names of the constraints they define.

:class:`DeviceLimits` holds what the named constraints g(u) >= 0 of
:mod:`thrustvec_opt.analysis.constraints` need beyond the :class:`~thrustvec_opt.model.geometry.Geometry`:
the closure margin, the spherical joints' cone limit and housing axes, the bars' radius, the
clearance, the bodies fixed to the platform (:class:`Capsule`), the singularity margin, and which
constraints or groups (:data:`GROUPS`) are disabled. :func:`constraint_names` lists the
constraints of a set of limits, in the order of every constraint vector. SI units.

Joint housing axes (cone limit). Default: the direction of each bar at the home pose,
expressed in the platform frame M (so the housing turns with the platform), i.e. each ball
joint is mounted centred on its bar at home. This is the usual design choice because it
gives the largest symmetric swing range about the home pose; a housing along the platform
normal would start ~32 deg off-centre for the paper's geometry and waste most of a typical
ball joint's range. Other axes can be given per joint in ``DeviceLimits.joint_axes``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import DeviceLimitsError

__all__ = ["Capsule", "DeviceLimits", "constraint_names", "GROUPS", "DEFAULT_BODIES", "SCALAR_RANGES",
           "validate_limits"]

#: Constraint groups; a group name in ``DeviceLimits.disabled`` disables all its members.
GROUPS = ("assembly", "stroke", "cone", "clearance", "singularity", "paper_s5", "paper_s5_spindle")


def _real(owner: str, name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise DeviceLimitsError(f"{owner}.{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise DeviceLimitsError(f"{owner}.{name} must be finite, got {value!r}")
    return value


#: Accepted range of each scalar field of :class:`DeviceLimits` (SI): name -> (low, high, whether
#: low is included, the SI unit); high is never included.
SCALAR_RANGES = {
    "assembly_margin": (0.0, math.inf, True, "m"),
    "cone_limit": (0.0, math.pi, False, "rad"),
    "bar_radius": (0.0, math.inf, True, "m"),
    "clearance": (0.0, math.inf, True, "m"),
    "singularity_margin": (0.0, 1.0, True, ""),
}


def validate_limits(values: dict, *, label=lambda name: f"DeviceLimits.{name}", units=None) -> dict:
    """Check scalar :class:`DeviceLimits` fields (:data:`SCALAR_RANGES`); return them as floats.

    The rule of the constructor, with messages that name the field through ``label(name)`` and
    state values in the caller's units (the command line speaks mm and degrees).

    Parameters
    ----------
    values : dict
        Field name (a key of :data:`SCALAR_RANGES`) -> value (SI: m, rad, 1).
    label : callable, optional
        ``label(name) -> str``: how a message names the field (default ``"DeviceLimits.<name>"``).
    units : dict, optional
        Field name -> (unit, factor from SI to it) for messages, e.g. ``{"cone_limit": ("deg",
        180 / pi)}``; default the SI unit.

    Returns
    -------
    dict
        The same keys, values as floats (SI).

    Raises
    ------
    DeviceLimitsError
        A value that is not a real number, not finite, or outside its range.
    """
    out = {}
    for name, value in values.items():
        lo, hi, low_included, si = SCALAR_RANGES[name]
        unit, scale = (units or {}).get(name, (si, 1.0))
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise DeviceLimitsError(f"{label(name)} must be a real number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise DeviceLimitsError(f"{label(name)} must be finite, got {value!r}")
        if not ((lo <= v if low_included else lo < v) and v < hi):
            u = f" {unit}" if unit else ""
            if hi == math.inf:
                rule = f"must be >= {lo * scale:g}{u}"
            else:
                top = "pi" if hi == math.pi and scale == 1.0 else f"{hi * scale:g}"
                rule = f"must be in {'[' if low_included else '('}{lo * scale:g}, {top}){u}"
            got = repr(v) if scale == 1.0 else f"{v * scale:.6g}"
            raise DeviceLimitsError(f"{label(name)} {rule}, got {got}{u}")
        out[name] = v
    return out


def _vec3(owner: str, name: str, value) -> tuple[float, float, float]:
    try:
        items = tuple(value)
    except TypeError:
        raise DeviceLimitsError(f"{owner}.{name} must be a 3-vector, got {value!r}") from None
    if len(items) != 3:
        raise DeviceLimitsError(f"{owner}.{name} must be a 3-vector, got {value!r}")
    return tuple(_real(owner, f"{name}[{k}]", v) for k, v in enumerate(items))


@dataclass(frozen=True)
class Capsule:
    """A body fixed to the platform: the set of points within ``radius`` of a segment.

    Parameters
    ----------
    name : str
        Used in constraint names (``clearance_bar1_<name>``); letters, digits and ``_``.
    start, end : 3-tuple of float
        Segment end points in the platform frame M [m] (z_M = platform normal = spindle axis,
        positive towards the bulkhead).
    radius : float
        Capsule radius [m], >= 0.
    """

    name: str
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or not self.name.replace("_", "").isalnum():
            raise DeviceLimitsError(f"Capsule.name must be a non-empty identifier, got {self.name!r}")
        owner = f"Capsule({self.name})"
        object.__setattr__(self, "start", _vec3(owner, "start", self.start))
        object.__setattr__(self, "end", _vec3(owner, "end", self.end))
        radius = _real(owner, "radius", self.radius)
        if radius < 0.0:
            raise DeviceLimitsError(f"{owner}.radius must be >= 0 m, got {radius!r} m")
        object.__setattr__(self, "radius", radius)
        if math.dist(self.start, self.end) <= 1e-9:
            raise DeviceLimitsError(f"{owner}: start and end must differ (length > 0), got {self.start} and {self.end}")


#: Default platform bodies (assumed: the paper gives no dimensions). The propeller motor and
#: its spindle sit on the bulkhead side of the platform, between the bars (Section 5: bar 1
#: "first interferes with the motor spindle"); the propeller hub is on the far side, where no
#: bar can reach it (kept so that the constraint set is complete for other layouts).
DEFAULT_BODIES = (
    Capsule("spindle", (0.0, 0.0, 0.0), (0.0, 0.0, 0.080), 0.006),
    Capsule("motor", (0.0, 0.0, 0.010), (0.0, 0.0, 0.050), 0.018),
    Capsule("hub", (0.0, 0.0, -0.060), (0.0, 0.0, -0.010), 0.025),
)


@dataclass(frozen=True)
class DeviceLimits:
    """Constraint parameters of the device, beside :class:`~thrustvec_opt.Geometry` (SI).

    The stroke range [stroke_min, stroke_max] is ``Geometry``'s. Defaults are assumptions
    typical of a small 3D-printed prototype (the paper states none of them).

    Parameters
    ----------
    assembly_margin : float
        Required closure margin of every bar, l_i - h_i >= margin to first order [m], >= 0.
    cone_limit : float
        Maximum angle between a bar and its spherical joint's housing axis [rad], in (0, pi).
        Default 50 deg (``math.radians(50.0)``; a common ball-joint/rod-end swing range).
    joint_axes : tuple of three 3-vectors or None
        Housing axes of S1, S2, S3 in the platform frame M (normalised here); ``None`` = each
        bar's direction at the home pose (see the module docstring for why).
    bar_radius : float
        Radius of the bars, modelled as capsules around R_i-S_i [m], >= 0.
    clearance : float
        Minimum gap between any two bodies (bar-bar and bar-platform body) [m], >= 0.
    bodies : tuple of Capsule
        Bodies fixed to the platform (spindle, motor, hub, ...).
    singularity_margin : float
        Lower bound of the normalised singularity measure mu, in [0, 1).
    disabled : tuple of str
        Constraint names or group names (:data:`GROUPS`) to leave out. The paper's criteria
        are disabled by default: they are a proxy of the interference constraints, kept for
        comparison with the paper. ``assembly`` cannot be disabled (the kinematics do not
        exist beyond it), but ``assembly_margin`` may be 0.
    """

    assembly_margin: float = 0.002
    cone_limit: float = math.radians(50.0)
    joint_axes: tuple | None = None
    bar_radius: float = 0.004
    clearance: float = 0.001
    bodies: tuple = DEFAULT_BODIES
    singularity_margin: float = 0.05
    disabled: tuple = ("paper_s5", "paper_s5_spindle")

    def __post_init__(self) -> None:
        owner = "DeviceLimits"
        for name, value in validate_limits({n: getattr(self, n) for n in SCALAR_RANGES}).items():
            object.__setattr__(self, name, value)
        if self.joint_axes is not None:
            axes = tuple(self.joint_axes)
            if len(axes) != 3:
                raise DeviceLimitsError(f"{owner}.joint_axes must hold three 3-vectors (S1, S2, S3), "
                                        f"got {self.joint_axes!r}")
            normed = []
            for k, a in enumerate(axes):
                v = _vec3(owner, f"joint_axes[{k}]", a)
                n = math.hypot(*v)
                if n == 0.0:
                    raise DeviceLimitsError(f"{owner}.joint_axes[{k}] must be a non-zero vector, got {v}")
                normed.append(tuple(c / n for c in v))
            object.__setattr__(self, "joint_axes", tuple(normed))
        bodies = tuple(self.bodies)
        for b in bodies:
            if not isinstance(b, Capsule):
                raise DeviceLimitsError(f"{owner}.bodies must be Capsule objects, got {b!r}")
        names = [b.name for b in bodies]
        if len(set(names)) != len(names):
            raise DeviceLimitsError(f"{owner}.bodies have duplicate names: {names}")
        object.__setattr__(self, "bodies", bodies)
        if isinstance(self.disabled, str):
            raise DeviceLimitsError(f"{owner}.disabled must be a sequence of names, got the string {self.disabled!r}")
        disabled = tuple(self.disabled)
        known = set(GROUPS) | set(constraint_names(self, include_disabled=True))
        for name in disabled:
            if name not in known:
                raise DeviceLimitsError(f"{owner}.disabled: unknown constraint or group {name!r}; known: "
                                  f"{sorted(known)}")
            if name == "assembly" or name.startswith("assembly_"):
                raise DeviceLimitsError(f"{owner}.disabled: {name!r} cannot be disabled (the kinematics end at "
                                  "closure); set assembly_margin=0 instead")
        object.__setattr__(self, "disabled", disabled)

    def replace(self, **changes) -> DeviceLimits:
        """A copy with some fields changed (validated like a new object).

        Parameters
        ----------
        **changes
            New field values by name (SI units, as the constructor).

        Returns
        -------
        DeviceLimits
            The validated copy.

        Raises
        ------
        DeviceLimitsError
            If a new value is non-physical (as the constructor).
        """
        return dataclasses.replace(self, **changes)

    def enabling(self, *names: str) -> DeviceLimits:
        """A copy with the given constraint or group names removed from ``disabled``.

        A name enables only what is listed in ``disabled`` under exactly that name: a constraint
        whose group is disabled stays disabled until the group is enabled.

        Parameters
        ----------
        *names : str
            Constraint or group names, as they appear in ``disabled``; others are ignored.

        Returns
        -------
        DeviceLimits
            The copy.
        """
        return self.replace(disabled=tuple(d for d in self.disabled if d not in names))

    def only(self, *groups: str) -> DeviceLimits:
        """A copy with every group disabled except ``assembly`` and the given ones.

        Parameters
        ----------
        *groups : str
            Group names of :data:`GROUPS` to keep enabled.

        Returns
        -------
        DeviceLimits
            The copy (its ``disabled`` lists whole groups only).

        Raises
        ------
        DeviceLimitsError
            If a name is not a group of :data:`GROUPS`.
        """
        for g in groups:
            if g not in GROUPS:
                raise DeviceLimitsError(f"unknown constraint group {g!r}; known: {list(GROUPS)}")
        return self.replace(disabled=tuple(g for g in GROUPS if g != "assembly" and g not in groups))


def _group_of(name: str) -> str:
    for g in sorted(GROUPS, key=len, reverse=True):
        if name == g or name.startswith(g + "_"):
            return g
    raise DeviceLimitsError(f"constraint {name!r} belongs to no group of {list(GROUPS)}")


def constraint_names(limits: DeviceLimits | None = None, *, include_disabled: bool = False) -> tuple[str, ...]:
    """Names of the constraints of ``limits`` (default :class:`DeviceLimits`), in order.

    Parameters
    ----------
    limits : DeviceLimits, optional
        Supplies the platform bodies and the disabled names. With None: the default bodies and
        every constraint (nothing disabled).
    include_disabled : bool, optional
        Also list the disabled constraints (default False).

    Returns
    -------
    tuple of str
        Names in the order of every constraint k-vector (``assembly_bar1`` ... ``paper_s5_spindle``).
    """
    bodies = limits.bodies if limits is not None else DEFAULT_BODIES
    names = [f"assembly_bar{i}" for i in (1, 2, 3)]
    names += ["stroke_min_d2", "stroke_max_d2", "stroke_min_d3", "stroke_max_d3"]
    names += [f"cone_S{i}" for i in (1, 2, 3)]
    names += [f"clearance_bar{i}_{b.name}" for i in (1, 2, 3) for b in bodies]
    names += ["clearance_bar1_bar2", "clearance_bar1_bar3", "clearance_bar2_bar3"]
    names += ["singularity", "paper_s5", "paper_s5_spindle"]
    if include_disabled or limits is None:
        return tuple(names)
    off = set(limits.disabled)
    return tuple(n for n in names if n not in off and _group_of(n) not in off)

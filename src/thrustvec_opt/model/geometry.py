"""The constant geometry of an RS+2PRS vector-propulsion mechanism (SI units).

Frames (the paper's, Section 2): the bulkhead frame S has its origin at the bulkhead centre and
its z-axis normal to the bulkhead; the fixed revolute joint R1 sits at (R, 0, 0) with its axis
parallel to y, the two prismatic joints P2, P3 at 120 and 240 deg on the circle of radius R and
slide parallel to z. The platform frame M carries the spherical joints S1, S2, S3 at 0, 120 and
240 deg on the circle of radius r. The platform hangs on the -z side of the bulkhead.

A :class:`Geometry` is immutable; everything computed from it lives elsewhere (Pinocchio's
Model/Data split), so a geometry can be hashed, compared and shared between processes.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ..errors import GeometryError, InputTypeError

__all__ = ["Geometry", "AXES", "PARAMETER_NAMES", "LENGTH_RANGE", "STROKE_RANGE", "PRESETS", "geometry_of",
           "validate_geometry"]

#: Names of the two actuated axes (the strokes of sliders 2 and 3), in stroke order: the one
#: spelling used by the planner, the export format and every table column.
AXES = ("d2", "d3")

#: The kinematic parameters, in the order used by parametric (CasADi) functions.
PARAMETER_NAMES = ("l1", "l2", "l3", "r", "R")
#: Physical range of the bar lengths and joint radii [m]: from a 0.1 mm model to a 10 m
#: machine. Outside it the closed form overflows or loses every digit (1e200 m overflows the
#: squares in the symbolic expressions), so such a value is a typo, not a design.
LENGTH_RANGE = (1e-4, 10.0)
#: Largest |stroke_min|, |stroke_max| [m] (the travel of a slider, with the same reasoning).
STROKE_RANGE = 10.0
_CHECKED = (*PARAMETER_NAMES, "stroke_min", "stroke_max")


#: The names of the presets (:meth:`Geometry.preset`).
PRESETS = ("paper", "table1")


def validate_geometry(values: dict, *, label=lambda name: f"Geometry.{name}", unit: str = "m",
                      scale: float = 1.0) -> dict:
    """Check geometry fields given in metres; return them as floats or raise GeometryError.

    The message names the parameter through ``label(name)`` and states values in ``unit`` (``scale``
    converts metres to it), so that the command line can report in millimetres and option names
    what the Python API reports in metres and field names.

    Parameters
    ----------
    values : dict
        Maps field names (``l1 ... R``, ``stroke_min``, ``stroke_max``; any subset) to values [m].
    label : callable, optional
        ``label(name) -> str``: how a message names the field (default ``"Geometry.<name>"``).
    unit : str, optional
        Unit in which messages state values (default ``"m"``).
    scale : float, optional
        Factor from metres to ``unit`` (default 1; 1000 for ``"mm"``).

    Returns
    -------
    dict
        The same keys, values as floats [m].

    Raises
    ------
    GeometryError
        If a value is not a real number (a string, a bool, ...), not finite, a length outside
        :data:`LENGTH_RANGE`, a stroke limit beyond +-:data:`STROKE_RANGE`, a stroke range that does
        not contain 0 strictly, or (all five lengths given) a bar not longer than ``|R - r|``, so
        that the mechanism cannot be assembled at home.
    """
    def q(v):
        return f"{v * scale:.6g} {unit}"

    out = {}
    for pname, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GeometryError(f"{label(pname)} must be a real number in {unit}, got {value!r}")
        if not math.isfinite(value):
            raise GeometryError(f"{label(pname)} must be finite, got {value!r}")
        out[pname] = float(value)
    lo, hi = LENGTH_RANGE
    for pname in PARAMETER_NAMES:
        if pname in out and not lo <= out[pname] <= hi:
            raise GeometryError(f"{label(pname)} = {q(out[pname])} is outside the physical range "
                                f"[{q(lo)}, {q(hi)}] of a length")
    for pname in ("stroke_min", "stroke_max"):
        if pname in out and abs(out[pname]) > STROKE_RANGE:
            raise GeometryError(f"{label(pname)} = {q(out[pname])} is outside the physical range "
                                f"[{q(-STROKE_RANGE)}, {q(STROKE_RANGE)}] of a stroke")
    if "stroke_min" in out and "stroke_max" in out and not out["stroke_min"] < 0.0 < out["stroke_max"]:
        raise GeometryError(
            f"the stroke range must contain the home stroke 0 strictly: got {label('stroke_min')} = "
            f"{q(out['stroke_min'])}, {label('stroke_max')} = {q(out['stroke_max'])}")
    if all(p in out for p in PARAMETER_NAMES):
        # At home every S_i lies at horizontal distance |R - r| from its bulkhead joint, so a
        # bar closes only if it is longer than that offset.
        offset = abs(out["R"] - out["r"])
        for pname in ("l1", "l2", "l3"):
            if out[pname] <= offset:
                raise GeometryError(
                    f"cannot assemble at the home pose: {label(pname)} = {q(out[pname])} must exceed "
                    f"|R - r| = {q(offset)} ({label('R')} = {q(out['R'])}, {label('r')} = {q(out['r'])})")
    return out


@dataclass(frozen=True)
class Geometry:
    """Bar lengths, joint radii and actuator stroke range of the mechanism (metres).

    Every length must lie in :data:`LENGTH_RANGE` (0.1 mm to 10 m) and each stroke limit within
    +-:data:`STROKE_RANGE`; anything else (a string, a bool, NaN, 1e300) raises GeometryError
    naming the parameter, its value and the range.

    Parameters
    ----------
    l1, l2, l3 : float
        Lengths of the fixed-length bars R1S1, R2S2, R3S3 [m].
    r : float
        Radius of the circle of the platform's spherical joints S_i [m].
    R : float
        Radius of the circle of the bulkhead joints R1, P2, P3 [m].
    stroke_min, stroke_max : float, optional
        Travel of each slider measured from its home position [m]; home (0) must lie inside.
        The default +-0.1 m is wider than the paper's +-80 mm so that it does not bind unless
        you set it.
    name : str, optional
        A label used in reports; not part of equality.

    Raises
    ------
    GeometryError
        If a parameter is not a finite real number in its range, the stroke range does not
        contain 0, or a bar is too short to assemble at home (see :func:`validate_geometry`).
    """

    l1: float
    l2: float
    l3: float
    r: float
    R: float
    stroke_min: float = -0.1
    stroke_max: float = 0.1
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        for pname, value in validate_geometry({p: getattr(self, p) for p in _CHECKED}).items():
            object.__setattr__(self, pname, value)

    # ------------------------------------------------------------------ presets
    @classmethod
    def paper(cls) -> Geometry:
        """The parameters stated in the paper's Section 6.1: l_i = 140 mm, r = 75 mm, R = 150 mm.

        Note: these do **not** reproduce the paper's Table 1; see :meth:`table1`.

        Returns
        -------
        Geometry
            l1 = l2 = l3 = 0.140 m, r = 0.075 m, R = 0.150 m, default strokes, named ``"paper"``.
        """
        return cls(l1=0.140, l2=0.140, l3=0.140, r=0.075, R=0.150, name="paper")

    @classmethod
    def table1(cls) -> Geometry:
        """The geometry that reproduces the paper's Table 1: as :meth:`paper` but r = 68.41 mm.

        Found by least squares over (l1, l2, l3, r, R) on the table's 20 consistent rows
        (see :func:`thrustvec_opt.studies.paper.fit_table1_geometry` and ``docs/paper.md``): the fit
        keeps l_i = 140 mm and R = 150 mm and moves only r, to 68.410 mm, and then matches
        every row to the table's 1e-4 mm rounding.

        Returns
        -------
        Geometry
            l1 = l2 = l3 = 0.140 m, r = 0.06841 m, R = 0.150 m, default strokes, named ``"table1"``.
        """
        return cls(l1=0.140, l2=0.140, l3=0.140, r=0.06841, R=0.150, name="table1")

    @classmethod
    def preset(cls, name: str) -> Geometry:
        """Return a named preset: ``"paper"`` or ``"table1"``.

        Parameters
        ----------
        name : str
            ``"paper"`` (:meth:`paper`) or ``"table1"`` (:meth:`table1`).

        Returns
        -------
        Geometry
            The preset.

        Raises
        ------
        GeometryError
            If ``name`` is not a known preset (the message lists them).
        """
        presets = {"paper": cls.paper, "table1": cls.table1}
        try:
            return presets[name]()
        except KeyError:
            raise GeometryError(f"unknown geometry preset {name!r}; choose one of {sorted(PRESETS)}") from None

    # ------------------------------------------------------------------ helpers
    @property
    def parameters(self) -> tuple[float, float, float, float, float]:
        """(l1, l2, l3, r, R) in metres, the order of :data:`PARAMETER_NAMES`."""
        return (self.l1, self.l2, self.l3, self.r, self.R)

    def replace(self, **changes) -> Geometry:
        """A copy with some fields changed (validated like a new geometry).

        A preset's name (``"paper"``, ``"table1"``) names the preset's numbers only: a copy with
        other numbers and no ``name`` given is named ``"<preset>+custom"``, so that reports never
        label a modified geometry as the paper's.

        Parameters
        ----------
        **changes : float or str
            New values of fields, by name (lengths and strokes in metres; ``name`` a string).

        Returns
        -------
        Geometry
            The changed copy; ``self`` is unchanged.

        Raises
        ------
        GeometryError
            If a field is unknown, or a new value is out of range (as the constructor).
        """
        fields = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - fields)
        if unknown:
            raise GeometryError(f"unknown Geometry field(s) {unknown}; fields: {sorted(fields)}")
        changed = any(getattr(self, k) != v for k, v in changes.items() if k != "name")
        if "name" not in changes and changed and self.name in PRESETS:
            changes["name"] = f"{self.name}+custom"
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """All fields as a JSON-serialisable dict (metres).

        Returns
        -------
        dict
            Field name -> value: the lengths and strokes as floats [m], ``name`` as a string.
        """
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Geometry:
        """Inverse of :meth:`to_dict`; unknown keys are rejected by name.

        Parameters
        ----------
        data : dict
            Field name -> value (lengths and strokes in metres); omitted strokes and name take
            their defaults.

        Returns
        -------
        Geometry
            The validated geometry.

        Raises
        ------
        GeometryError
            If ``data`` has a key that is not a field (the message lists the known ones) or a value
            out of range.
        """
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise GeometryError(f"unknown Geometry field(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)


def geometry_of(obj) -> Geometry:
    """The :class:`Geometry` of ``obj``: a Geometry itself, or anything with a ``geometry`` attribute.

    Parameters
    ----------
    obj : Geometry or object
        A Geometry, or an object with a ``geometry`` attribute holding one (a Mechanism, a
        ConstraintSet, ...).

    Returns
    -------
    Geometry
        ``obj`` itself or ``obj.geometry``.

    Raises
    ------
    InputTypeError
        If ``obj`` is neither (also a TypeError).
    """
    if isinstance(obj, Geometry):
        return obj
    geom = getattr(obj, "geometry", None)
    if not isinstance(geom, Geometry):
        raise InputTypeError(f"expected a Mechanism or Geometry, got {type(obj).__name__}")
    return geom

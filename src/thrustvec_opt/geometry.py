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

from .errors import GeometryError

__all__ = ["Geometry", "PARAMETER_NAMES", "geometry_of"]

#: The kinematic parameters, in the order used by parametric (CasADi) functions.
PARAMETER_NAMES = ("l1", "l2", "l3", "r", "R")


@dataclass(frozen=True)
class Geometry:
    """Bar lengths, joint radii and actuator stroke range of the mechanism (metres).

    Parameters
    ----------
    l1, l2, l3 : float
        Lengths of the fixed-length bars R1S1, R2S2, R3S3 [m].
    r : float
        Radius of the circle of the platform's spherical joints S_i [m].
    R : float
        Radius of the circle of the bulkhead joints R1, P2, P3 [m].
    stroke_min, stroke_max : float
        Travel of each slider measured from its home position [m]; home (0) must lie inside.
        The default +-0.1 m is wider than the paper's +-80 mm so that it does not bind unless
        you set it.
    name : str
        A label used in reports; not part of equality.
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
        for pname in (*PARAMETER_NAMES, "stroke_min", "stroke_max"):
            value = getattr(self, pname)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise GeometryError(f"Geometry.{pname} must be a real number in metres, got {value!r}")
            if not math.isfinite(value):
                raise GeometryError(f"Geometry.{pname} must be finite, got {value!r}")
            object.__setattr__(self, pname, float(value))
        for pname in PARAMETER_NAMES:
            value = getattr(self, pname)
            if value <= 0.0:
                raise GeometryError(f"Geometry.{pname} must be > 0 m, got {value!r} m")
        if not self.stroke_min < 0.0 < self.stroke_max:
            raise GeometryError(
                "the stroke range must contain the home stroke 0 strictly: got "
                f"stroke_min={self.stroke_min!r} m, stroke_max={self.stroke_max!r} m"
            )
        # At home every S_i lies at horizontal distance |R - r| from its bulkhead joint, so a
        # bar closes only if it is longer than that offset.
        offset = abs(self.R - self.r)
        for pname in ("l1", "l2", "l3"):
            length = getattr(self, pname)
            if length <= offset:
                raise GeometryError(
                    f"cannot assemble at the home pose: Geometry.{pname}={length!r} m must exceed "
                    f"|R - r| = {offset!r} m (R={self.R!r} m, r={self.r!r} m)"
                )

    # ------------------------------------------------------------------ presets
    @classmethod
    def paper(cls) -> "Geometry":
        """The parameters stated in the paper's Section 6.1: l_i = 140 mm, r = 75 mm, R = 150 mm.

        Note: these do **not** reproduce the paper's Table 1; see :meth:`table1`.
        """
        return cls(l1=0.140, l2=0.140, l3=0.140, r=0.075, R=0.150, name="paper")

    @classmethod
    def table1(cls) -> "Geometry":
        """The geometry that reproduces the paper's Table 1: as :meth:`paper` but r = 68.41 mm.

        Found by least squares over (l1, l2, l3, r, R) on the table's 20 consistent rows
        (see :func:`thrustvec_opt.paper.fit_table1_geometry` and ``docs/paper.md``): the fit
        keeps l_i = 140 mm and R = 150 mm and moves only r, to 68.410 mm, and then matches
        every row to the table's 1e-4 mm rounding.
        """
        return cls(l1=0.140, l2=0.140, l3=0.140, r=0.06841, R=0.150, name="table1")

    @classmethod
    def preset(cls, name: str) -> "Geometry":
        """Return a named preset: ``"paper"`` or ``"table1"``."""
        presets = {"paper": cls.paper, "table1": cls.table1}
        try:
            return presets[name]()
        except KeyError:
            raise GeometryError(f"unknown geometry preset {name!r}; choose one of {sorted(presets)}") from None

    # ------------------------------------------------------------------ helpers
    @property
    def parameters(self) -> tuple[float, float, float, float, float]:
        """(l1, l2, l3, r, R) in metres, the order of :data:`PARAMETER_NAMES`."""
        return (self.l1, self.l2, self.l3, self.r, self.R)

    def replace(self, **changes) -> "Geometry":
        """A copy with some fields changed (validated like a new geometry)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """All fields as a JSON-serialisable dict (metres)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "Geometry":
        """Inverse of :meth:`to_dict`; unknown keys are rejected by name."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise GeometryError(f"unknown Geometry field(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)


def geometry_of(obj) -> Geometry:
    """The :class:`Geometry` of ``obj``: a Geometry itself, or anything with a ``geometry``
    attribute (a Mechanism, a ConstraintSet, ...). TypeError otherwise."""
    if isinstance(obj, Geometry):
        return obj
    geom = getattr(obj, "geometry", None)
    if not isinstance(geom, Geometry):
        raise TypeError(f"expected a Mechanism or Geometry, got {type(obj).__name__}")
    return geom

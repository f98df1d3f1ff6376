"""Actuator limits of the two sliders and the planner's error type (SI units).

:class:`ActuatorLimits` is plain validated data (ruckig's style: inputs checked up front, then
passed around unchanged). The stroke range is not here: it belongs to the
:class:`~thrustvec_opt.model.geometry.Geometry` (``stroke_min``, ``stroke_max``).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import InitVar, dataclass

from ..errors import ActuatorLimitsError, PlanningError, renamed
from ..model.geometry import AXES

__all__ = ["ActuatorLimits", "ActuatorLimitsError", "PlanningError", "AXES", "LIMIT_RANGES", "LIMIT_UNITS"]

#: Physical ranges (SI, inclusive) of the limits: a slider between 0.01 mm/s and 10 m/s, 0.1 mm/s^2
#: and 1000 g, 1 mm/s^3 and 1e7 m/s^3, 1 mN and 1 MN. Outside them a value is a unit slip (mm/s
#: for m/s), and the planner's numbers would overflow or lose every digit.
LIMIT_RANGES = {"v_max": (1e-5, 10.0), "a_max": (1e-4, 1e4), "j_max": (1e-3, 1e7), "f_max": (1e-3, 1e6)}
#: The SI unit of each limit.
LIMIT_UNITS = {"v_max": "m/s", "a_max": "m/s^2", "j_max": "m/s^3", "f_max": "N"}


def _pair(name: str, value, derived: bool = False) -> tuple[float, float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        vals = (value, value)
    else:
        try:
            vals = tuple(value)
        except TypeError:
            raise ActuatorLimitsError(
                f"ActuatorLimits.{name} must be a number or a pair (d2, d3), got {value!r}") from None
        if len(vals) != 2:
            raise ActuatorLimitsError(f"ActuatorLimits.{name} must have one value per axis (d2, d3), got {value!r}")
    out = []
    # limits derived from validated ones (the planner's margins, a few % below) need only be > 0
    lo, hi = (0.0, math.inf) if derived else LIMIT_RANGES[name]
    for axis, v in zip(AXES, vals):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not (math.isfinite(v) and lo <= v <= hi) or v <= 0:
            raise ActuatorLimitsError(f"ActuatorLimits.{name}[{axis}] must be a number in [{lo:g}, {hi:g}] "
                                      f"{LIMIT_UNITS[name]}, got {v!r}")
        out.append(float(v))
    return (out[0], out[1])


@dataclass(frozen=True)
class ActuatorLimits:
    """Per-axis kinematic limits of the sliders (d2, d3).

    Each field accepts one number (both axes) or a pair (d2, d3) and is stored as a pair.

    Parameters
    ----------
    v_max : float or (float, float)
        Maximum |stroke velocity| [m/s], in [1e-5, 10] (:data:`LIMIT_RANGES`).
    a_max : float or (float, float)
        Maximum |stroke acceleration| [m/s^2], in [1e-4, 1e4].
    j_max : float or (float, float)
        Maximum |stroke jerk| [m/s^3], in [1e-3, 1e7].
    f_max : float or (float, float), optional
        Maximum |actuator force| [N], in [1e-3, 1e6] (default None: no force limit). Planned with
        the planner's payload and propeller load (:mod:`thrustvec_opt.dynamics`).
    derived : bool, optional
        True for limits computed from validated ones (the planner's margins below the actuators'
        limits): they need only be finite and > 0. Default False: the ranges apply.

    Raises
    ------
    ActuatorLimitsError
        A value that is not a number in its range of :data:`LIMIT_RANGES`, naming the field, the
        axis, the value and the range.
    """

    v_max: tuple[float, float]
    a_max: tuple[float, float]
    j_max: tuple[float, float]
    f_max: tuple[float, float] | None = None
    derived: InitVar[bool] = False

    def __post_init__(self, derived: bool) -> None:
        for name in ("v_max", "a_max", "j_max"):
            object.__setattr__(self, name, _pair(name, getattr(self, name), derived))
        if self.f_max is not None:
            object.__setattr__(self, "f_max", _pair("f_max", self.f_max, derived))

    @classmethod
    def from_mm(cls, v_max, a_max, j_max, f_max=None) -> ActuatorLimits:
        """Build from mm/s, mm/s^2, mm/s^3 (the CLI's units); ``f_max`` stays in newtons.

        Parameters
        ----------
        v_max : float or (float, float)
            Maximum |stroke velocity| [mm/s], both axes or (d2, d3).
        a_max : float or (float, float)
            Maximum |stroke acceleration| [mm/s^2].
        j_max : float or (float, float)
            Maximum |stroke jerk| [mm/s^3].
        f_max : float or (float, float), optional
            Maximum |actuator force| [N] (not converted); default None: no force limit.

        Returns
        -------
        ActuatorLimits
            The limits in SI (m/s, m/s^2, m/s^3, N).

        Raises
        ------
        ActuatorLimitsError
            A value out of its range of :data:`LIMIT_RANGES` (by the constructor, in SI).
        """
        def conv(x):
            if isinstance(x, (int, float)) and not isinstance(x, bool):
                return x / 1000.0
            try:
                return tuple(v / 1000.0 for v in x)
            except TypeError:
                # not a number nor a pair of numbers: the constructor names the field and the value
                return x
        return cls(conv(v_max), conv(a_max), conv(j_max), f_max)

    def as_dict(self) -> dict:
        """The limits as a JSON-serialisable dict (SI); ``f_max`` only when set.

        Returns
        -------
        dict of str to list of float
            ``v_max`` [m/s], ``a_max`` [m/s^2], ``j_max`` [m/s^3] and, when set, ``f_max`` [N],
            each ``[d2, d3]``.
        """
        out = {"v_max": list(self.v_max), "a_max": list(self.a_max), "j_max": list(self.j_max)}
        if self.f_max is not None:
            out["f_max"] = list(self.f_max)
        return out

    def field(self, name: str) -> tuple[float, float]:
        """The pair of one field by name.

        Parameters
        ----------
        name : str
            ``"v_max"``, ``"a_max"``, ``"j_max"`` or, when set, ``"f_max"``.

        Returns
        -------
        (float, float)
            The (d2, d3) limits, SI ([m/s], [m/s^2], [m/s^3] or [N]).

        Raises
        ------
        ActuatorLimitsError
            If ``name`` is not one of these fields, or is ``"f_max"`` while no force limit is set.
        """
        if name not in ("v_max", "a_max", "j_max", "f_max") or getattr(self, name) is None:
            raise ActuatorLimitsError("ActuatorLimits has the fields v_max, a_max, j_max (and f_max when set), "
                                      f"not {name!r}")
        return getattr(self, name)


# The old name stays importable for one release; it said less about which limits it meant.
__getattr__ = renamed(__name__, LimitError=ActuatorLimitsError)

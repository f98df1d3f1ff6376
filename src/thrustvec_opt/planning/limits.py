"""Actuator limits of the two sliders and the planner's error type (SI units).

:class:`ActuatorLimits` is plain validated data (ruckig's style: inputs checked up front, then
passed around unchanged). The stroke range is not here: it belongs to the
:class:`~thrustvec_opt.model.geometry.Geometry` (``stroke_min``, ``stroke_max``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ActuatorLimitsError, PlanningError, renamed
from ..model.geometry import AXES

__all__ = ["ActuatorLimits", "ActuatorLimitsError", "PlanningError", "AXES"]


def _pair(name: str, value) -> tuple[float, float]:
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
    for axis, v in zip(AXES, vals):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
            raise ActuatorLimitsError(f"ActuatorLimits.{name}[{axis}] must be a finite number > 0, got {v!r}")
        out.append(float(v))
    return (out[0], out[1])


@dataclass(frozen=True)
class ActuatorLimits:
    """Per-axis kinematic limits of the sliders (d2, d3).

    Each field accepts one number (both axes) or a pair (d2, d3) and is stored as a pair.

    Parameters
    ----------
    v_max : float or (float, float)
        Maximum |stroke velocity| [m/s].
    a_max : float or (float, float)
        Maximum |stroke acceleration| [m/s^2].
    j_max : float or (float, float)
        Maximum |stroke jerk| [m/s^3].
    f_max : float or (float, float), optional
        Maximum |actuator force| [N] (default None: no force limit). Planned with the
        planner's payload and propeller load (:mod:`thrustvec_opt.dynamics.inverse`).

    Raises
    ------
    ActuatorLimitsError
        A value <= 0 or non-finite, naming the field and axis.
    """

    v_max: tuple[float, float]
    a_max: tuple[float, float]
    j_max: tuple[float, float]
    f_max: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("v_max", "a_max", "j_max"):
            object.__setattr__(self, name, _pair(name, getattr(self, name)))
        if self.f_max is not None:
            object.__setattr__(self, "f_max", _pair("f_max", self.f_max))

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
            A value <= 0 or non-finite (by the constructor).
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

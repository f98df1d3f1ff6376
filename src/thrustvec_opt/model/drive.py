"""The drive trains of the sliders: strokes to motor units.

A :class:`DriveTrain` holds one :class:`AxisDrive` per slider: a rack-and-pinion (pitch radius)
or a lead screw (lead), a gear ratio, encoder counts (or steps) per motor revolution, a
direction and a zero offset. The setpoint files (:mod:`thrustvec_opt.io.setpoints`) write its
motor columns and the dynamics (:func:`thrustvec_opt.dynamics.motor_torque`) its torques.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from ..errors import ExportError
from .geometry import AXES

__all__ = ["AxisDrive", "DriveTrain"]


@dataclass(frozen=True)
class AxisDrive:
    """Drive train of one slider.

    Parameters
    ----------
    kind : {"rack", "screw"}, optional
        Rack and pinion (default) or lead screw.
    pitch_radius : float, optional
        Pinion pitch radius [m] (``kind="rack"``): one pinion turn moves 2 pi r.
    lead : float, optional
        Screw lead [m per screw turn] (``kind="screw"``).
    gear_ratio : float, optional
        Motor turns per pinion/screw turn (> 0).
    counts_per_rev : float, optional
        Encoder counts or motor steps per motor turn (> 0).
    direction : int, optional
        +1 if positive counts move the slider towards positive stroke (-z), else -1.
    zero_offset : float, optional
        Motor position [counts] at stroke 0 (the home pose).

    Raises
    ------
    ExportError
        If ``kind`` or ``direction`` is not one of its values, or a length, ratio or count is not
        a finite number > 0, or ``zero_offset`` is not finite.
    """

    kind: str = "rack"
    pitch_radius: float = 0.010
    lead: float = 0.002
    gear_ratio: float = 1.0
    counts_per_rev: float = 4096.0
    direction: int = 1
    zero_offset: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("rack", "screw"):
            raise ExportError(f"AxisDrive.kind must be 'rack' or 'screw', got {self.kind!r}")
        for name in ("pitch_radius", "lead", "gear_ratio", "counts_per_rev"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ExportError(f"AxisDrive.{name} must be a finite number > 0, got {v!r}")
        if self.direction not in (1, -1):
            raise ExportError(f"AxisDrive.direction must be +1 or -1, got {self.direction!r}")
        if not math.isfinite(self.zero_offset):
            raise ExportError(f"AxisDrive.zero_offset must be finite, got {self.zero_offset!r}")

    @property
    def counts_per_metre(self) -> float:
        """Signed motor counts per metre of stroke."""
        travel = 2 * math.pi * self.pitch_radius if self.kind == "rack" else self.lead
        return self.direction * self.gear_ratio * self.counts_per_rev / travel

    def to_motor(self, stroke, velocity, acceleration):
        """Motor units of stroke data.

        Parameters
        ----------
        stroke : array_like
            Strokes [m].
        velocity : array_like
            Stroke velocities [m/s].
        acceleration : array_like
            Stroke accelerations [m/s^2].

        Returns
        -------
        position : numpy.ndarray
            Motor position [counts], ``zero_offset`` at stroke 0.
        velocity : numpy.ndarray
            [counts/s].
        acceleration : numpy.ndarray
            [counts/s^2].
        """
        k = self.counts_per_metre
        return (np.asarray(stroke) * k + self.zero_offset, np.asarray(velocity) * k, np.asarray(acceleration) * k)


@dataclass(frozen=True)
class DriveTrain:
    """The drive trains of sliders 2 and 3.

    Parameters
    ----------
    d2, d3 : AxisDrive, optional
        Drive of each slider; default :class:`AxisDrive` ().
    """

    d2: AxisDrive = field(default_factory=AxisDrive)
    d3: AxisDrive = field(default_factory=AxisDrive)

    def to_dict(self) -> dict:
        """JSON-serialisable description.

        Returns
        -------
        dict
            ``{"d2": {...}, "d3": {...}}``, the fields of each :class:`AxisDrive` (SI, counts).
        """
        return {"d2": asdict(self.d2), "d3": asdict(self.d3)}

    @classmethod
    def from_dict(cls, data: dict) -> DriveTrain:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        data : dict
            ``{"d2": {...}, "d3": {...}}`` of AxisDrive fields.

        Returns
        -------
        DriveTrain
            The validated drive train.

        Raises
        ------
        ExportError
            If an axis is missing, a field is unknown or missing, or a value is invalid (as
            :class:`AxisDrive`).
        """
        if not isinstance(data, dict) or any(not isinstance(data.get(ax), dict) for ax in AXES):
            raise ExportError(f"a drive train needs one dict of AxisDrive fields per axis {list(AXES)}, "
                              f"got {data!r:.120}")
        known = {f.name for f in fields(AxisDrive)}
        for ax in AXES:
            unknown = sorted(set(data[ax]) - known)
            if unknown:
                raise ExportError(f"drive of {ax}: unknown field(s) {unknown}; fields: {sorted(known)}")
        try:
            return cls(d2=AxisDrive(**data["d2"]), d3=AxisDrive(**data["d3"]))
        except TypeError as exc:  # a required field is missing
            raise ExportError(f"drive train {data!r:.120}: {exc}") from None

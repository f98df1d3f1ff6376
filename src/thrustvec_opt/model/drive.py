"""The drive trains of the sliders: strokes to motor units.

A :class:`DriveTrain` holds one :class:`AxisDrive` per slider: a rack-and-pinion (pitch radius)
or a lead screw (lead), a gear ratio, encoder counts (or steps) per motor revolution, a
direction and a zero offset. The setpoint files (:mod:`thrustvec_opt.io.setpoints`) write its
motor columns and the dynamics (:func:`thrustvec_opt.dynamics.motor_torque`) its torques.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from ..errors import ExportError
from .geometry import AXES

__all__ = ["AxisDrive", "DriveTrain", "DRIVE_RANGES", "MAX_COUNTS"]

#: Physical ranges (SI) of the drive parameters, inclusive: a pinion of 0.5-200 mm pitch radius,
#: a screw of 0.1-100 mm lead per turn, a gearbox of 1:100 to 1000:1, an encoder or stepper of
#: 1 to 2**32 counts per motor turn (a whole number). Outside them a value is a typing error (a
#: lead in metres where mm were meant), not a drive: the motor columns would overflow or lose
#: every digit.
DRIVE_RANGES = {"pitch_radius": (0.5e-3, 0.2), "lead": (0.1e-3, 0.1), "gear_ratio": (0.01, 1000.0),
                "counts_per_rev": (1.0, 2.0**32)}
#: Largest |motor position| [counts] a drive may reach (zero offset included): 2**53, the end of
#: the integers a float64 column holds exactly.
MAX_COUNTS = 2.0**53


@dataclass(frozen=True)
class AxisDrive:
    """Drive train of one slider.

    Parameters
    ----------
    kind : {"rack", "screw"}, optional
        Rack and pinion (default) or lead screw.
    pitch_radius : float, optional
        Pinion pitch radius [m] (``kind="rack"``): one pinion turn moves 2 pi r; in [0.5 mm,
        200 mm] (:data:`DRIVE_RANGES`).
    lead : float, optional
        Screw lead [m per screw turn] (``kind="screw"``); in [0.1 mm, 100 mm].
    gear_ratio : float, optional
        Motor turns per pinion/screw turn; in [0.01, 1000].
    counts_per_rev : float, optional
        Encoder counts or motor steps per motor turn: a whole number in [1, 2**32].
    direction : int, optional
        +1 if positive counts move the slider towards positive stroke (-z), else -1.
    zero_offset : float, optional
        Motor position [counts] at stroke 0 (the home pose); |zero_offset| <= 2**53
        (:data:`MAX_COUNTS`).

    Raises
    ------
    ExportError
        If ``kind`` or ``direction`` is not one of its values, a parameter is not a finite
        number in its range of :data:`DRIVE_RANGES` (naming the parameter, the value and the
        range), ``counts_per_rev`` is not a whole number, or ``zero_offset`` is not finite or
        beyond :data:`MAX_COUNTS`.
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
        for name, (lo, hi) in DRIVE_RANGES.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not (math.isfinite(v) and lo <= v <= hi):
                raise ExportError(f"AxisDrive.{name} must be a number in [{lo:g}, {hi:g}], got {v!r}")
        if self.counts_per_rev != int(self.counts_per_rev):
            raise ExportError(f"AxisDrive.counts_per_rev must be a whole number of counts per motor turn, "
                              f"got {self.counts_per_rev!r}")
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise ExportError(f"AxisDrive.direction must be +1 or -1, got {self.direction!r}")
        z = self.zero_offset
        if isinstance(z, bool) or not isinstance(z, numbers.Real) or not (math.isfinite(z) and abs(z) <= MAX_COUNTS):
            raise ExportError(f"AxisDrive.zero_offset must be finite counts within +-2**53, got {z!r}")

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

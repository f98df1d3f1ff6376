"""Cheap custom metrics objects for the tests of the sweep's metric hook (module level: they pickle)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class ReachMetrics:
    """Stroke span and a scaled lever of a design point, with one extra parameter ``gain`` [1/s].

    ``span = stroke_max - stroke_min`` [m], ``lever = gain * r * weight`` [m/s] (``weight`` a field:
    two instances with other weights compute other numbers and have other identities);
    ``r`` < 0.062 m raises (a failing point).
    """

    weight: float = 1.0
    gain: float = 2.0
    names: ClassVar[tuple] = ("span", "lever")
    units: ClassVar[tuple] = ("m", "m/s")
    parameters: ClassVar[tuple] = ("gain",)
    parameter_units: ClassVar[tuple] = ("1/s",)

    def check_parameters(self, values):
        """Refuse a negative gain (names the value)."""
        if "gain" in values and values["gain"].min() < 0:
            raise ValueError(f"sweep value gain: {values['gain'].min():g} 1/s must be >= 0")

    def __call__(self, geometry, limits, **values):
        """The two metrics of a point."""
        if geometry.r < 0.062:
            raise RuntimeError(f"r = {geometry.r:g} m is too small for this metric")
        gain = values.get("gain", self.gain)
        return {"span": geometry.stroke_max - geometry.stroke_min, "lever": gain * geometry.r * self.weight}


@dataclass(frozen=True)
class WrongReturn:
    """Returns a dict without its declared second name."""

    names: ClassVar[tuple] = ("a", "b")
    units: ClassVar[tuple] = ("1", "1")

    def __call__(self, geometry, limits, **values):
        """Only ``a``."""
        return {"a": 1.0}


class Unstable:
    """No stable identity: the default object repr names a memory address."""

    names = ("a",)
    units = ("1",)

    def __call__(self, geometry, limits, **values):
        """One metric."""
        return {"a": 1.0}

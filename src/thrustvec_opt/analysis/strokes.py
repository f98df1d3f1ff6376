"""Stroke extremes over the workspace: the largest and smallest stroke of a slider on a cone.

On the cone of nutation beta about the home axis, the stroke of each slider is a smooth
periodic function of the precession alpha; its extremes over a full precession cycle are what
the sliders' travel must cover (the paper's Fig. 8 and its D = 80.063 mm, a design's required
stroke). :func:`stroke_extreme_on_cone` brackets an extreme on a 0.1-deg scan and refines it by
golden-section search on the closed-form inverse kinematics.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..kinematics.mechanism import Mechanism, mechanism_of
from ..model.geometry import Geometry

__all__ = ["stroke_extreme_on_cone"]


def stroke_extreme_on_cone(mech: Mechanism | Geometry, beta: float, slider: int = 2, kind: str = "max",
                           tol: float = 1e-12) -> tuple[float, float]:
    """Extreme stroke of a slider over a precession cycle at a given nutation.

    A 0.1-deg scan brackets the extreme, golden-section search refines it to ``tol``.

    Parameters
    ----------
    mech : Mechanism or Geometry
        The device (a Geometry is promoted with :func:`~thrustvec_opt.kinematics.mechanism_of`).
    beta : float
        Nutation [rad].
    slider : int
        2 or 3 (the prismatic joints).
    kind : str
        ``"max"`` or ``"min"``.
    tol : float
        Precession tolerance of the golden-section search [rad].

    Returns
    -------
    stroke, alpha : float
        The extreme stroke [m] and the precession where it occurs [rad, in [0, 2 pi)].

    Raises
    ------
    InputError
        ``slider`` not 2 or 3, or ``kind`` not ``"max"``/``"min"``.
    """
    if slider not in (2, 3) or kind not in ("max", "min"):
        raise InputError(f"slider must be 2 or 3 and kind 'max' or 'min', got {slider!r}, {kind!r}")
    mech = mechanism_of(mech)
    col, sign = slider - 2, (1.0 if kind == "max" else -1.0)
    step = math.radians(0.1)
    alpha = np.arange(3600) * step
    # the kinematics alone: at a rim limited by the stroke range the extreme is that limit
    k = int(np.argmax(sign * mech.inverse(alpha, beta, check_range=False)[:, col]))
    lo, hi = alpha[k] - step, alpha[k] + step
    golden = (math.sqrt(5) - 1) / 2

    def f(x):
        return sign * float(mech.inverse(x, beta, check_range=False)[col])

    c, e = hi - golden * (hi - lo), lo + golden * (hi - lo)
    fc, fe = f(c), f(e)
    while hi - lo > tol:
        if fc > fe:
            hi, e, fe = e, c, fc
            c = hi - golden * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, e, fe
            e = lo + golden * (hi - lo)
            fe = f(e)
    best = 0.5 * (lo + hi)
    return sign * f(best), float(np.mod(best, 2 * np.pi))

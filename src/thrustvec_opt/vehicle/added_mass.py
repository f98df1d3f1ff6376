"""Added mass of a prolate spheroid (Fossen 2021 §8.4.2, Imlay 1961), the hull's default M_A."""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .checks import number

__all__ = ["spheroid_added_mass"]


def spheroid_added_mass(length: float, diameter: float, rho: float, *, r44: float = 0.3) -> np.ndarray:
    """Added mass of a prolate spheroid about its centre (Fossen 2021 §8.4.2, Imlay 1961).

    Lamb's k-factors: with e = sqrt(1 - (b/a)^2), a = L/2, b = D/2,
    alpha0 = 2 (1 - e^2) / e^3 (ln((1+e)/(1-e)) / 2 - e),
    beta0 = 1/e^2 - (1 - e^2) / (2 e^3) ln((1+e)/(1-e)),
    A11 = alpha0 / (2 - alpha0) m, A22 = A33 = beta0 / (2 - beta0) m,
    A55 = A66 = k' Iy with k' = e^4 (beta0 - alpha0) / ((2 - e^2)(2 e^2 - (2 - e^2)(beta0 - alpha0))),
    A44 = r44 Ix (an axisymmetric body has none in potential flow; remus100.m takes 0.3 Ix),
    m = 4/3 pi rho a b^2, Ix = 2/5 m b^2, Iy = 1/5 m (a^2 + b^2).

    Parameters
    ----------
    length, diameter : float
        Spheroid length 2a and diameter 2b [m], length > diameter.
    rho : float
        Fluid density [kg/m^3].
    r44 : float, optional
        Roll added inertia as a share of Ix (default 0.3, remus100.m).

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        Diagonal M_A [kg, kg m^2].

    Raises
    ------
    InputError
        Non-positive sizes or density, or length <= diameter (not a prolate spheroid).
    """
    L = number("spheroid_added_mass", "length", length, positive=True)
    D = number("spheroid_added_mass", "diameter", diameter, positive=True)
    rho = number("spheroid_added_mass", "rho", rho, positive=True)
    r44 = number("spheroid_added_mass", "r44", r44, minimum=0.0)
    if not L > D:
        raise InputError(f"spheroid_added_mass: length {L:g} m must exceed diameter {D:g} m (prolate spheroid)")
    a, b = L / 2, D / 2
    m = 4 / 3 * math.pi * rho * a * b * b
    ix, iy = 0.4 * m * b * b, 0.2 * m * (a * a + b * b)
    e = math.sqrt(1 - (b / a) ** 2)
    log = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e * e) / (2 * e**3) * log
    k1, k2 = alpha0 / (2 - alpha0), beta0 / (2 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2 - e * e) * (2 * e * e - (2 - e * e) * (beta0 - alpha0)))
    return np.diag([m * k1, m * k2, m * k2, r44 * ix, kp * iy, kp * iy])

"""How far attitudes are from a path: :func:`path_deviation`, the angle [rad] from each thrust
axis to its nearest point of a :class:`~thrustvec_opt.planning.path.ChartPath`.

The acceptance test (:mod:`.acceptance`) measures every emitted attitude with it; a returned
trajectory reports the largest value as ``path_deviation_deg``.
"""
from __future__ import annotations

import numpy as np

from ..model import attitude
from .path import ChartPath

__all__ = ["path_deviation"]


def path_deviation(path: ChartPath, axes: np.ndarray, s_guess: np.ndarray, window: float | None = None) -> np.ndarray:
    """Angle [rad] from each unit axis [N, 3] to ``path``, near path parameters ``s_guess`` [N].

    Local projection (Newton on the squared chord distance, from the guess, clamped to the path
    and to +-``window`` rad around the guess), so the cost is linear in N and a closed path's
    coinciding ends are not confused; exact to rounding where the guess is near the foot point.

    Parameters
    ----------
    path : ChartPath
        The path (s [rad] along it).
    axes : ndarray [N, 3]
        Unit thrust axes to measure.
    s_guess : ndarray [N]
        Path parameters [rad] near each axis's foot point (clipped to [0, ``path.length``]).
    window : float, optional
        Largest move from the guess [rad] (default 5 % of the path length + 1e-3 rad).

    Returns
    -------
    ndarray [N]
        Angle [rad] from each axis to its nearest path point in the window (four Newton steps).
    """
    s = np.clip(np.asarray(s_guess, float), 0.0, path.length)
    lo = np.clip(s - (window if window is not None else 0.05 * path.length + 1e-3), 0.0, path.length)
    hi = np.clip(s + (window if window is not None else 0.05 * path.length + 1e-3), 0.0, path.length)
    for _ in range(4):
        u, du, ddu, _ = path.jets(s)
        n = attitude.chart_to_axis(u)
        # d/ds of the axis through the chart (n_z = sqrt(1 - |u|^2))
        nz = n[:, 2]
        dnz = -np.sum(u * du, axis=1) / nz
        dn = np.column_stack([du, dnz])
        ddnz = -(np.sum(du * du, axis=1) + np.sum(u * ddu, axis=1) + dnz**2) / nz
        ddn = np.column_stack([ddu, ddnz])
        diff = n - axes
        g = np.sum(diff * dn, axis=1)
        hss = np.sum(dn * dn, axis=1) + np.sum(diff * ddn, axis=1)
        step = np.where(hss > 0.0, -g / np.where(hss > 0.0, hss, 1.0), 0.0)
        s = np.clip(s + step, lo, hi)
    return attitude.angle_between(axes, attitude.chart_to_axis(path.jets(s)[0]))

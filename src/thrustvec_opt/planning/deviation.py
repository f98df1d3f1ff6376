"""How far attitudes are from a path: :func:`path_deviation`, the angle [rad] from each thrust
axis to its nearest point of a :class:`~thrustvec_opt.planning.path.ChartPath`.

The acceptance test (:mod:`.acceptance`) measures every emitted attitude with it; a returned
trajectory reports the largest value as ``path_deviation_deg``.
"""
from __future__ import annotations

import numpy as np

from ..model import attitude
from .path import ChartPath

__all__ = ["path_deviation", "STOP_STEP"]

#: A point of :func:`path_deviation` whose Newton step is at most this [rad] takes no more steps.
STOP_STEP = 1e-12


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
        Angle [rad] from each axis to its nearest path point in the window (at most four Newton
        steps; a point stops once its step is at most :data:`STOP_STEP`: the angle to any path
        point is an upper bound of the angle to the nearest, so stopping never underestimates).
    """
    axes = np.asarray(axes, float)
    s = np.clip(np.asarray(s_guess, float), 0.0, path.length)
    lo = np.clip(s - (window if window is not None else 0.05 * path.length + 1e-3), 0.0, path.length)
    hi = np.clip(s + (window if window is not None else 0.05 * path.length + 1e-3), 0.0, path.length)
    # Newton only on the points still moving: the angle to *any* path point bounds the angle to
    # the nearest one from above, so a point stopped early is measured conservatively, never
    # too small; a point whose step is below STOP_STEP is at its foot point to rounding (the
    # steps converge quadratically: the next one would be ~1e-20 rad). From the planned s of a
    # tick the first step is all there is, and the other three were ~60 % of the cost.
    active = np.arange(s.size)
    for _ in range(4):
        if active.size == 0:
            break
        sa = s[active]
        u, du, ddu, _ = path.jets(sa)
        n = attitude.chart_to_axis(u)
        # d/ds of the axis through the chart (n_z = sqrt(1 - |u|^2))
        nz = n[:, 2]
        dnz = -np.sum(u * du, axis=1) / nz
        dn = np.column_stack([du, dnz])
        ddnz = -(np.sum(du * du, axis=1) + np.sum(u * ddu, axis=1) + dnz**2) / nz
        ddn = np.column_stack([ddu, ddnz])
        diff = n - axes[active]
        g = np.sum(diff * dn, axis=1)
        hss = np.sum(dn * dn, axis=1) + np.sum(diff * ddn, axis=1)
        step = np.where(hss > 0.0, -g / np.where(hss > 0.0, hss, 1.0), 0.0)
        s[active] = np.clip(sa + step, lo[active], hi[active])
        active = active[~(np.abs(step) <= STOP_STEP)]   # NaN keeps iterating (and stays NaN)
    return attitude.angle_between(axes, attitude.chart_to_axis(path.jets(s)[0]))

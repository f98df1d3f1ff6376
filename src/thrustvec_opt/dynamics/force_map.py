"""Worst-case slider forces over a polar grid of attitudes, with the thrust direction at rest and
accelerating in the worst direction (SI units; ``thrustvec forces --map``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import attitude
from ..util.resources import check_samples
from .checks import check_number
from .forces import actuator_forces_chart
from .loads import Payload, PropellerLoad

__all__ = ["DynamicForceMap", "dynamic_force_map"]


@dataclass(frozen=True)
class DynamicForceMap:
    """Worst-case slider forces over a polar grid of attitudes, at rest but accelerating.

    The constructor's parameters are the attributes (made by :func:`dynamic_force_map`).

    Parameters
    ----------
    alpha, beta : ndarray [nb, na]
        Attitude grids [rad] (beta along the rows, alpha along the columns).
    static : ndarray [nb, na, 2]
        Slider forces at rest [N].
    worst : ndarray [nb, na, 2]
        Largest |f_i| over every direction of an angular acceleration of the thrust direction
        of the given magnitude [N].
    max_abs : float
        Maximum of ``worst`` [N].
    argmax : (float, float, int)
        (alpha [rad], beta [rad], slider number 2 or 3) of ``max_abs``.
    """

    alpha: np.ndarray
    beta: np.ndarray
    static: np.ndarray
    worst: np.ndarray
    max_abs: float
    argmax: tuple


def dynamic_force_map(
    mechanism,
    payload: Payload,
    load: PropellerLoad,
    *,
    angular_acceleration: float = 0.0,
    beta_max: float = math.radians(36.6),
    n_alpha: int = 73,
    n_beta: int = 13,
    gravity=None,
) -> DynamicForceMap:
    """Slider forces over alpha in [0, 360) x beta in [0, ``beta_max``] (both ends of beta).

    At each attitude the thrust direction is at rest and accelerates at ``angular_acceleration``
    [rad/s^2] in the worst direction: with u_dot = 0 the forces are affine in u_ddot,
    f = f_0 + A u_ddot, and |n_ddot| = |N u_ddot| (N = dn/du), so the worst |f_i| is
    |f_0,i| + a || (A (N^T N)^-1/2)_i ||.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload, load : Payload, PropellerLoad
        Moving masses and propeller load, as in :func:`actuator_forces_chart`.
    angular_acceleration : float
        Magnitude of the thrust direction's acceleration |n_ddot| [rad/s^2], >= 0.
    beta_max : float
        Largest tilt of the grid [rad], in (0, 90 deg).
    n_alpha, n_beta : int
        Grid size (n_alpha >= 1, n_beta >= 2).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    DynamicForceMap
        Grids [n_beta, n_alpha], the forces at rest and the worst case [N], its maximum and
        where it occurs.

    Raises
    ------
    InputError
        Bad grid, ``beta_max`` or acceleration.
    WorkspaceError
        Where the grid leaves the workspace or meets a singularity.
    ResourceLimitError
        If the grid would not fit in memory.
    """
    acc = check_number("dynamic_force_map", "angular_acceleration", angular_acceleration, minimum=0.0)
    if not 0 < beta_max < np.pi / 2:
        raise InputError(f"beta_max must be in (0, 90) deg, got {np.degrees(beta_max):.6g} deg")
    if isinstance(n_alpha, bool) or isinstance(n_beta, bool) or n_alpha < 1 or n_beta < 2:
        raise InputError(f"need n_alpha >= 1 and n_beta >= 2, got {n_alpha}, {n_beta}")
    check_samples(3.0 * n_alpha * n_beta, f"a {n_alpha} x {n_beta} force map")
    A, B = np.meshgrid(
        np.linspace(0.0, 2 * np.pi, n_alpha, endpoint=False), np.linspace(0.0, beta_max, n_beta)
    )
    u = attitude.euler_to_chart(A.ravel(), B.ravel())
    zero = np.zeros_like(u)
    f0 = actuator_forces_chart(mechanism, payload, load, u, zero, zero, gravity=gravity)
    cols = [
        actuator_forces_chart(mechanism, payload, load, u, zero, np.broadcast_to(e, u.shape), gravity=gravity)
        - f0
        for e in np.eye(2)
    ]
    Am = np.stack(cols, axis=-1)  # [n, 2 sliders, 2 chart directions]
    nz = np.sqrt(1.0 - np.sum(u * u, axis=1))
    N = np.zeros((u.shape[0], 3, 2))
    N[:, 0, 0] = N[:, 1, 1] = 1.0
    N[:, 2, :] = -u / nz[:, None]
    w, V = np.linalg.eigh(np.einsum("nki,nkj->nij", N, N))
    G = np.einsum("nij,nj,nkj->nik", V, 1.0 / np.sqrt(w), V)  # (N^T N)^-1/2
    worst = np.abs(f0) + acc * np.linalg.norm(np.einsum("nij,njk->nik", Am, G), axis=-1)
    shape = A.shape
    worst = worst.reshape(*shape, 2)
    i, j, s = np.unravel_index(int(np.argmax(worst)), worst.shape)
    return DynamicForceMap(
        alpha=A,
        beta=B,
        static=f0.reshape(*shape, 2),
        worst=worst,
        max_abs=float(worst.max()),
        argmax=(float(A[i, j]), float(B[i, j]), int(s) + 2),
    )

"""Actuator forces that hold the propeller against its thrust and reaction torque (virtual work).

The mechanism has two degrees of freedom, the axis chart u = (n_x, n_y). A virtual motion
du moves the strokes by dd = J_u du and the platform by the twist

    dc = (dc/du) du         (thrust application point c = o + h n, h along the axis)
    omega = sum_j vee(dT/du_j T^T) du_j

(all exact, from the CasADi expressions of :func:`thrustvec_opt.model.symbolic.axis_expressions`).
For a wrench on the platform of force F n at c and torque tau n, static equilibrium (zero
virtual work of all forces for every admissible virtual motion) reads

    f . J_u du + (F n . dc/du + tau n . Omega) du = 0   for all du
    =>  f = -J_u^-T Q,   Q_j = F n . dc/du_j + tau n . Omega_j.

Only the two components Q of the wrench that do work along the mechanism's two DOF reach the
actuators; the other four wrench components are carried by the bars and joints as constraint
forces (they do no virtual work). The thrust does work as the axis tilts because c moves
along n (the platform origin shifts, eqs. 9-12 of the paper) and the reaction torque does work
because the zero-twist rotation has a spin component omega . n = (cos beta - 1) d alpha.

Sign convention: f_i > 0 is a force on slider i in its +d direction (towards -z, away from
the bulkhead); F > 0 pushes the platform along +n (a propeller driving the vehicle forward
along the paper's +z); tau > 0 is a torque about +n on the platform. SI: N, N m, m.

This is the zero-velocity case of the inverse dynamics of :mod:`thrustvec_opt.dynamics.forces` with a
massless payload (one model, not two): the forces are linear in (F, tau), so the two unit loads
are evaluated there and combined. ``thrustvec forces`` prints the workspace maxima; the figure is
:func:`thrustvec_opt.plotting.force_map_figure`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..model.geometry import Geometry
from ..util.resources import check_samples
from . import forces
from .loads import Payload, PropellerLoad

__all__ = ["ForceMap", "actuator_forces_chart", "actuator_forces", "generalized_forces_chart", "force_map"]


def _check_inputs(name, value):
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {value!r}")
    return arr


def _unit_forces(u, geometry: Geometry, offset: float):
    """Slider forces [N, 2] for a unit thrust and for a unit torque on the platform about +n."""
    u = np.ascontiguousarray(u, dtype=float).reshape(-1, 2)
    free = Payload.massless()
    unit_thrust = PropellerLoad(thrust=1.0, offset=offset)
    f_thrust = forces.actuator_forces_chart(geometry, free, unit_thrust, u)
    # the platform carries minus the shaft torque (PropellerLoad.torque)
    f_torque = forces.actuator_forces_chart(geometry, free, PropellerLoad(torque=-1.0, offset=offset), u)
    return f_thrust, f_torque


def generalized_forces_chart(geometry: Geometry | None, u, *, thrust=0.0, torque=0.0, offset=0.0):
    """Generalized force of a propeller wrench in the chart and the stroke Jacobian.

    Parameters
    ----------
    u : array_like [..., 2]
        Chart points (n_x, n_y).
    geometry : Geometry, optional
        Default the paper's.
    thrust : float or array_like [...]
        Thrust [N] along n, applied ``offset`` [m] along the axis from the platform origin.
    torque : float or array_like [...]
        Torque on the platform about n [N m].
    offset : float
        See ``thrust`` [m].

    Returns
    -------
    (Q [..., 2], J_u [..., 2, 2])
        Q_j = F n . dc/du_j + tau n . Omega_j [N] and d strokes / du [m].

    Raises
    ------
    WorkspaceError
        Unreachable or singular chart points.
    """
    g = geometry if geometry is not None else Geometry.paper()
    u = np.asarray(u, dtype=float)
    Ju = Mechanism(g).jacobian_chart(u)
    f = actuator_forces_chart(g, u, thrust=thrust, torque=torque, offset=offset)
    return -np.einsum("...ji,...j->...i", Ju, f), Ju


def actuator_forces_chart(geometry: Geometry | None, u, *, thrust=0.0, torque=0.0,
                          offset=0.0) -> np.ndarray:
    """Slider forces (f2, f3) [N] holding chart points against a propeller wrench.

    Parameters
    ----------
    u : array_like [..., 2]
        Chart points (n_x, n_y).
    geometry : Geometry, optional
        Default the paper's.
    thrust : float or array_like [...]
        Thrust [N] along n (broadcast against u's leading shape).
    torque : float or array_like [...]
        Torque on the platform about n [N m] (broadcast likewise).
    offset : float
        Thrust application point along the axis from the platform origin [m].

    Returns
    -------
    ndarray [..., 2]
        f_i > 0 pushes slider i towards +d (-z) [N].

    Raises
    ------
    WorkspaceError
        Unreachable or singular points (names the point).
    InputError
        Non-finite thrust, torque or offset.
    """
    g = geometry if geometry is not None else Geometry.paper()
    u = np.asarray(u, dtype=float)
    shape = u.shape[:-1]
    F = np.broadcast_to(_check_inputs("thrust", thrust), shape)
    tau = np.broadcast_to(_check_inputs("torque", torque), shape)
    h = float(_check_inputs("offset", offset))
    f_thrust, f_torque = _unit_forces(u, g, h)
    return (F.reshape(-1, 1) * f_thrust + tau.reshape(-1, 1) * f_torque).reshape(*shape, 2)


def actuator_forces(geometry: Geometry | None, alpha, beta, *, thrust=0.0, torque=0.0,
                    offset=0.0) -> np.ndarray:
    """Slider forces (f2, f3) holding attitudes (alpha, beta) against a propeller wrench.

    Parameters
    ----------
    geometry : Geometry, optional
        Default the paper's.
    alpha, beta : float or array_like [...]
        Attitudes [rad] (broadcast against each other), |beta| < 90 deg.
    thrust : float or array_like [...]
        Thrust [N] along n (broadcast against the attitudes' shape).
    torque : float or array_like [...]
        Torque on the platform about n [N m] (broadcast likewise).
    offset : float
        Thrust application point along the axis from the platform origin [m].

    Returns
    -------
    ndarray [..., 2]
        f_i > 0 pushes slider i towards +d (-z) [N] (see :func:`actuator_forces_chart`).

    Raises
    ------
    WorkspaceError
        If |beta| >= 90 deg, or at unreachable or singular attitudes (names the point).
    InputError
        Non-finite alpha, beta, thrust, torque or offset.
    """
    a = _check_inputs("alpha", alpha)
    b = _check_inputs("beta", beta)
    if np.any(np.abs(b) >= np.pi / 2):
        raise WorkspaceError(f"|beta| must be < 90 deg, got max {np.degrees(np.max(np.abs(b))):.6g} deg")
    return actuator_forces_chart(geometry, attitude.euler_to_chart(a, b), thrust=thrust, torque=torque,
                                 offset=offset)


@dataclass(frozen=True)
class ForceMap:
    """Slider forces over a polar grid of attitudes.

    The constructor's parameters are the attributes (made by :func:`force_map`).

    Parameters
    ----------
    alpha, beta : ndarray [nb, na]
        Attitude grids [rad] (beta along the rows, alpha along the columns).
    forces : ndarray [nb, na, 2]
        Slider forces (f2, f3) [N].
    max_abs : float
        The largest |f_i| [N].
    argmax : (float, float, int)
        (alpha [rad], beta [rad], slider number 2 or 3) of ``max_abs``.
    """

    alpha: np.ndarray
    beta: np.ndarray
    forces: np.ndarray
    max_abs: float
    argmax: tuple


def force_map(geometry: Geometry | None = None, *, beta_max: float = np.radians(36.6), thrust=50.0, torque=0.0,
              offset=0.0, n_alpha: int = 73, n_beta: int = 13) -> ForceMap:
    """Slider forces over alpha in [0, 360) deg x beta in [0, ``beta_max``] (both ends of beta).

    Parameters
    ----------
    geometry : Geometry, optional
        Default the paper's.
    beta_max : float
        Largest tilt of the grid [rad], in (0, 90 deg) (default 36.6 deg).
    thrust : float
        Thrust [N] along n (default 50).
    torque : float
        Torque on the platform about n [N m] (default 0).
    offset : float
        Thrust application point along the axis from the platform origin [m] (default 0).
    n_alpha, n_beta : int
        Grid size (n_alpha >= 1, n_beta >= 2).

    Returns
    -------
    ForceMap
        Grids [n_beta, n_alpha], the forces [N], their largest |f_i| and where it occurs.

    Raises
    ------
    InputError
        If ``beta_max`` is outside (0, 90) deg or the grid is too small.
    ResourceLimitError
        If the grid would not fit in memory.
    WorkspaceError
        Where the grid leaves the workspace or meets a singularity.
    """
    if not 0 < beta_max < np.pi / 2:
        raise InputError(f"beta_max must be in (0, 90) deg, got {np.degrees(beta_max):.6g} deg")
    if n_alpha < 1 or n_beta < 2:
        raise InputError(f"need n_alpha >= 1 and n_beta >= 2, got {n_alpha}, {n_beta}")
    check_samples(float(n_alpha) * float(n_beta), f"a {n_alpha} x {n_beta} force map")
    a = np.linspace(0.0, 2 * np.pi, n_alpha, endpoint=False)
    b = np.linspace(0.0, beta_max, n_beta)
    A, B = np.meshgrid(a, b)
    f = actuator_forces(geometry, A, B, thrust=thrust, torque=torque, offset=offset)
    k = int(np.argmax(np.abs(f)))
    i, j, s = np.unravel_index(k, f.shape)
    return ForceMap(alpha=A, beta=B, forces=f, max_abs=float(np.abs(f).max()),
                    argmax=(float(A[i, j]), float(B[i, j]), int(s) + 2))

"""The planner's force coefficients: the actuator forces along a path as a function of the path
speed, f = A s_ddot + B s_dot^2 + C s_dot + D (SI units; used by the force-limited stages of
:mod:`thrustvec_opt.planning`).
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError, ShapeError
from ..util.resources import check_samples
from .checks import check_chart, check_singular, resolve_device, sample_rows
from .kernels import run_batch
from .loads import Payload, PropellerLoad
from .model import parameter_vector

__all__ = ["path_force_coefficients"]


def path_force_coefficients(
    mechanism, payload: Payload, load: PropellerLoad, u, du, ddu, dd, *, gravity=None, reachable: bool = False
):
    """Coefficients of the actuator forces along a path: f = A s_ddot + B s_dot^2 + C s_dot + D.

    Along a path u(s), u_dot = u' s_dot and u_ddot = u' s_ddot + u'' s_dot^2; the forces are
    affine in u_ddot, quadratic in u_dot (inertia, added mass) plus linear in u_dot (gyroscope,
    viscous friction), so four evaluations give the coefficients exactly. The Coulomb friction
    is F_c sign(d' s_dot) with s_dot > 0, i.e. F_c sign(d') in D.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload : Payload
        Moving masses and slider friction (as in :func:`actuator_forces_chart`).
    load : PropellerLoad
        Propeller load (as in :func:`actuator_forces_chart`).
    u, du, ddu : array_like [N, 2]
        Chart points and their first two derivatives along the path [1/rad^k].
    dd : array_like [N, 2]
        Stroke derivatives d' [m/rad] (for the sign of the Coulomb friction).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.
    reachable : bool
        The caller vouches that every u is inside the workspace (the planner's samples of a
        path it has checked): the inverse kinematics of that check is skipped (measured 45 % of
        the call). Points outside the hemisphere and singular stroke Jacobians are still
        refused. Default False.

    Returns
    -------
    A : ndarray [N, 2]
        Coefficient of s_ddot [N s^2/rad].
    B : ndarray [N, 2]
        Coefficient of s_dot^2 [N s^2/rad^2].
    C : ndarray [N, 2]
        Coefficient of s_dot [N s/rad].
    D : ndarray [N, 2]
        Forces at vanishing speed, Coulomb friction included [N].

    Raises
    ------
    ShapeError
        If ``u``, ``du``, ``ddu`` are not [N, 2] of one shape.
    InputError
        Non-finite values, or ``payload`` / ``load`` of the wrong type.
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian.
    """
    u, du, ddu = (sample_rows(name, x) for name, x in (("u", u), ("du", du), ("ddu", ddu)))
    if not (du.shape == ddu.shape == u.shape):
        raise ShapeError(f"u, du, ddu must have one shape, got {u.shape}, {du.shape}, {ddu.shape}")
    if not isinstance(payload, Payload) or not isinstance(load, PropellerLoad):
        raise InputError("payload and load must be a Payload and a PropellerLoad")
    geom, mech = resolve_device(mechanism)
    n = u.shape[0]
    check_samples(4.0 * n, f"force coefficients at {n} path samples")
    if reachable:
        r2 = np.sum(u * u, axis=1)
        if np.any(r2 >= 1.0):
            check_chart(mech, u)   # raises, naming the first point outside the hemisphere
    else:
        check_chart(mech, u)
    p = parameter_vector(Payload(**{**payload.as_dict(), "coulomb": 0.0}), load, gravity)
    zero = np.zeros_like(u)
    # one batch of four motions: at rest; s_dot = +1 and -1 (s_ddot = 0); s_ddot = 1 (s_dot = 0)
    f, _, Jt = run_batch(
        "chart",
        geom,
        np.vstack([u, u, u, u]),
        np.vstack([zero, du, -du, zero]),
        np.vstack([zero, ddu, ddu, du]),
        p,
    )
    check_singular(Jt[:n], u)
    D, plus, minus, acc = f[:n], f[n : 2 * n], f[2 * n : 3 * n], f[3 * n :]
    A = acc - D
    B = 0.5 * (plus + minus) - D
    C = 0.5 * (plus - minus)
    D = D + payload.coulomb * np.sign(np.asarray(dd, dtype=float))
    return A, B, C, D

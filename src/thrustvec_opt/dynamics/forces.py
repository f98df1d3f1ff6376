"""Actuator forces, bulkhead wrench, power and motor torque along a motion (the numeric API of
the inverse dynamics, SI units).

The motion is given in the axis chart (``*_chart``: u, u_dot, u_ddot) or as a planned trajectory
(chart points with stroke velocities and accelerations); the model is
:mod:`thrustvec_opt.dynamics.model`, evaluated by :func:`thrustvec_opt.dynamics.kernels.run_batch`.

Sign convention: f_i > 0 is the force actuator i exerts on its carriage in the +d direction
(towards -z, away from the bulkhead). The bulkhead wrench is the force and moment about the
bulkhead origin that the mechanism exerts on the vehicle (the vehicle is taken as an inertial
frame).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model.drive import DriveTrain
from ..util.resources import check_samples
from .checks import check_chart, check_number, check_singular, resolve_device, sample_rows
from .kernels import run_batch
from .loads import Payload, PropellerLoad
from .model import parameter_vector

__all__ = ["actuator_forces", "actuator_forces_chart", "bulkhead_wrench", "bulkhead_wrench_chart",
           "mechanical_power", "motor_torque"]


def _evaluate(kind, mechanism, payload, load, u, a, b, gravity):
    if not isinstance(payload, Payload):
        raise InputError(f"payload must be a Payload, got {type(payload).__name__}")
    if not isinstance(load, PropellerLoad):
        raise InputError(f"load must be a PropellerLoad, got {type(load).__name__}")
    geom, mech = resolve_device(mechanism)
    u = sample_rows("u", u)
    n = u.shape[0]
    names = ("u_dot", "u_ddot") if kind.startswith("chart") else ("stroke velocity", "stroke acceleration")
    a = np.broadcast_to(sample_rows(names[0], a), (n, 2)) if np.ndim(a) == 1 else sample_rows(names[0], a, n)
    b = np.broadcast_to(sample_rows(names[1], b), (n, 2)) if np.ndim(b) == 1 else sample_rows(names[1], b, n)
    check_samples(float(n), f"a dynamics evaluation of {n} samples")
    check_chart(mech, u)
    p = parameter_vector(payload, load, gravity)
    f, w, Jt = run_batch(kind, geom, u, a, b, p)
    check_singular(Jt, u)  # the determinant of J^T is that of J
    return f, w


def actuator_forces_chart(
    mechanism, payload: Payload, load: PropellerLoad, u, u_dot=(0.0, 0.0), u_ddot=(0.0, 0.0), *, gravity=None
) -> np.ndarray:
    """Actuator forces (f2, f3) [N] along a motion given in the axis chart.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload : Payload
        Masses, inertias, buoyancy and slider friction of the moving parts.
    load : PropellerLoad
        Thrust, shaft torque, gyroscopic and added-mass terms of the propeller.
    u, u_dot, u_ddot : array_like [N, 2] (or [2])
        Chart points (n_x, n_y) [1], their rates [1/s] and accelerations [1/s^2]; the rates
        broadcast when given as one pair (default: at rest, the statics).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] (see :func:`vehicle_gravity`); default none.

    Returns
    -------
    ndarray [N, 2]
        f_i > 0: the force actuator i exerts on its carriage in +d (towards -z) [N].

    Raises
    ------
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    InputError, ShapeError
        Non-finite values, wrong shapes or types.
    ResourceLimitError
        If the N samples would not fit in memory.
    """
    return _evaluate("chart", mechanism, payload, load, u, u_dot, u_ddot, gravity)[0]


def bulkhead_wrench_chart(
    mechanism, payload: Payload, load: PropellerLoad, u, u_dot=(0.0, 0.0), u_ddot=(0.0, 0.0), *, gravity=None
) -> np.ndarray:
    """Wrench the mechanism exerts on the vehicle along a motion given in the axis chart.

    The wrench passes through the bulkhead joints and the actuators; in a static hold it is
    thrust + weight + buoyancy.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        As in :func:`actuator_forces_chart`.
    payload : Payload
        As in :func:`actuator_forces_chart`.
    load : PropellerLoad
        As in :func:`actuator_forces_chart`.
    u, u_dot, u_ddot : array_like [N, 2] (or [2])
        Chart points [1], rates [1/s], accelerations [1/s^2], as in :func:`actuator_forces_chart`.
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    ndarray [N, 6]
        Force (columns 0-2) [N] and moment about the bulkhead origin (columns 3-5) [N m], in
        the bulkhead frame.

    Raises
    ------
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    InputError, ShapeError
        Non-finite values, wrong shapes or types.
    ResourceLimitError
        If the N samples would not fit in memory.
    """
    return _evaluate("chart_w", mechanism, payload, load, u, u_dot, u_ddot, gravity)[1]


def _trajectory_columns(trajectory):
    try:
        return trajectory.chart, trajectory.velocity, trajectory.acceleration
    except AttributeError:
        raise InputError(
            "trajectory must have chart [N, 2], velocity [N, 2] and acceleration [N, 2] "
            f"(a planning Trajectory), got {type(trajectory).__name__}"
        ) from None


def actuator_forces(
    mechanism, payload: Payload, load: PropellerLoad, trajectory, *, gravity=None
) -> np.ndarray:
    """Actuator forces along a planned :class:`~thrustvec_opt.planning.Trajectory`.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The mechanism (its geometry is used); None: :meth:`Geometry.paper`.
    payload : Payload
        Masses, inertias, buoyancy and slider friction of the moving parts.
    load : PropellerLoad
        Thrust, shaft torque, gyroscopic and added-mass terms of the propeller.
    trajectory : Trajectory
        Anything with ``chart`` [N, 2] (chart points), ``velocity`` [N, 2] (stroke velocities
        [m/s]) and ``acceleration`` [N, 2] (stroke accelerations [m/s^2]).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] (see :func:`vehicle_gravity`); default none.

    Returns
    -------
    ndarray [N, 2]
        f_i > 0: the force actuator i exerts on its carriage in +d (towards -z) [N]
        (as :func:`actuator_forces_chart`).

    Raises
    ------
    InputError
        If ``trajectory`` lacks those columns; non-finite values or wrong types.
    ShapeError
        Columns of wrong or different shapes.
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    """
    u, v, a = _trajectory_columns(trajectory)
    return _evaluate("strokes", mechanism, payload, load, u, v, a, gravity)[0]


def bulkhead_wrench(
    mechanism, payload: Payload, load: PropellerLoad, trajectory, *, gravity=None
) -> np.ndarray:
    """Bulkhead wrench along a planned trajectory (see :func:`bulkhead_wrench_chart`).

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        As in :func:`actuator_forces`.
    payload : Payload
        As in :func:`actuator_forces`.
    load : PropellerLoad
        As in :func:`actuator_forces`.
    trajectory : Trajectory
        With ``chart``, ``velocity`` [m/s] and ``acceleration`` [m/s^2], each [N, 2].
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; default none.

    Returns
    -------
    ndarray [N, 6]
        Force [N] and moment about the bulkhead origin [N m] that the mechanism exerts on the
        vehicle, in the bulkhead frame.

    Raises
    ------
    InputError
        If ``trajectory`` lacks those columns; non-finite values or wrong types.
    ShapeError
        Columns of wrong or different shapes.
    WorkspaceError
        A chart point outside the workspace or at a singularity of the stroke Jacobian (names it).
    """
    u, v, a = _trajectory_columns(trajectory)
    return _evaluate("strokes_w", mechanism, payload, load, u, v, a, gravity)[1]


def mechanical_power(forces, velocity) -> np.ndarray:
    """Mechanical power of each actuator, f_i d_dot_i.

    Parameters
    ----------
    forces : array_like [N, 2] (or [2])
        Actuator forces on the carriages [N] (:func:`actuator_forces`).
    velocity : array_like [N, 2]
        Stroke velocities [m/s], one row per row of ``forces``.

    Returns
    -------
    ndarray [N, 2]
        Power [W]; > 0 where the actuator drives, < 0 where the load drives it back.

    Raises
    ------
    ShapeError
        If the arrays are not [N, 2] with one N.
    InputError
        Non-finite values.
    """
    f = sample_rows("forces", forces)
    v = sample_rows("velocity", velocity, f.shape[0])
    return f * v


def motor_torque(forces, velocity, drive, efficiency: float = 0.9) -> np.ndarray:
    """Motor torque [N, 2] [N m] of each axis through its drive train.

    Parameters
    ----------
    forces : array_like [N, 2]
        Actuator forces on the carriages [N] (:func:`actuator_forces`).
    velocity : array_like [N, 2]
        Stroke velocities [m/s]: where the power f d_dot >= 0 the motor drives (torque
        f l / eta), elsewhere the load drives the motor back (torque f l eta).
    drive : thrustvec_opt.model.drive.DriveTrain
        Rack (l = pitch radius / gear ratio) or screw (l = lead / (2 pi gear ratio)), with the
        motor's sign convention (``direction``).
    efficiency : float
        Drive-train efficiency eta in (0, 1].

    Returns
    -------
    ndarray [N, 2]
        Motor torque [N m], signed like the motor's positive direction.

    Raises
    ------
    InputError
        An efficiency outside (0, 1] or bad arrays.
    """
    eta = check_number("motor_torque", "efficiency", efficiency, positive=True)
    if eta > 1.0:
        raise InputError(f"motor_torque.efficiency must be in (0, 1], got {efficiency!r}")
    if not isinstance(drive, DriveTrain):
        raise InputError(f"drive must be a thrustvec_opt.model.drive.DriveTrain, got {type(drive).__name__}")
    f = sample_rows("forces", forces)
    v = sample_rows("velocity", velocity, f.shape[0])
    out = np.empty_like(f)
    for k, ax in enumerate(("d2", "d3")):
        ad = getattr(drive, ax)
        # torque per newton: metres of stroke per radian of motor
        lever = 1.0 / abs(ad.counts_per_metre / ad.counts_per_rev * 2 * math.pi)
        motoring = f[:, k] * v[:, k] >= 0.0
        out[:, k] = ad.direction * f[:, k] * lever * np.where(motoring, 1.0 / eta, eta)
    return out

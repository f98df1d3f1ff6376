"""The force limit as the planner sees it: one :class:`ForceModel` (mechanism, payload, propeller
load, gravity) that gives the actuator forces along a path as coefficients of the path motion
(for the v/a and jerk stages and the dense re-sampling of a plan) and at emitted samples (for the
acceptance test).

Both are :mod:`thrustvec_opt.dynamics` (:func:`~thrustvec_opt.dynamics.path_force_coefficients`,
:func:`~thrustvec_opt.dynamics.actuator_forces`); the model only holds their common arguments.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ..dynamics import Payload, PropellerLoad, actuator_forces, path_force_coefficients
from .limits import PlanningError

__all__ = ["ForceModel"]


class ForceModel:
    """The dynamics model of a force limit ``f_max``: forces along a path and at samples.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism (its geometry is used).
    payload : thrustvec_opt.dynamics.Payload, optional
        Moving masses, inertias, buoyancy and slider friction (default ``Payload()``).
    load : thrustvec_opt.dynamics.PropellerLoad, optional
        The propeller's thrust, torque and rotor (default ``PropellerLoad()``).
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] (default none).

    Raises
    ------
    PlanningError
        ``payload`` or ``load`` of the wrong type (``constraint="payload"``).
    """

    def __init__(self, mechanism, payload=None, load=None, gravity=None):
        self.mechanism = mechanism
        self.payload = payload if payload is not None else Payload()
        self.load = load if load is not None else PropellerLoad()
        if not (isinstance(self.payload, Payload) and isinstance(self.load, PropellerLoad)):
            raise PlanningError("payload and load must be a dynamics.Payload and a "
                                "dynamics.PropellerLoad", constraint="payload")
        self.gravity = None if gravity is None else np.asarray(gravity, dtype=float)

    def __repr__(self) -> str:
        return f"ForceModel({self.mechanism!r}, {self.payload!r}, {self.load!r}, gravity={self.gravity!r})"

    def coefficients(self, samples):
        """Actuator forces along a path as f = A s_ddot + B s_dot^2 + C s_dot + D.

        Parameters
        ----------
        samples : PathSamples
            A bound path sampled at M parameters (:meth:`~thrustvec_opt.planning.path.BoundPath.sample`):
            its ``u``, ``du``, ``ddu`` and ``dd`` are used; a path whose workspace the planner
            has checked (its points are not checked again).

        Returns
        -------
        A, B, C, D : ndarray [M, 2]
            Coefficients [N s^2/rad], [N s^2/rad^2], [N s/rad] and [N] per actuator (see
            :func:`thrustvec_opt.dynamics.path_force_coefficients`).
        """
        P = samples
        # the samples of a bound path whose workspace the planner has checked (check_path)
        return path_force_coefficients(self.mechanism, self.payload, self.load, P.u, P.du, P.ddu, P.dd,
                                       gravity=self.gravity, reachable=True)

    def actuator_forces(self, chart, velocity, acceleration) -> np.ndarray:
        """Actuator forces at sampled states of the mechanism.

        Parameters
        ----------
        chart : ndarray [N, 2]
            Chart points u of the samples (dimensionless).
        velocity : ndarray [N, 2]
            Stroke velocities (d2, d3) [m/s].
        acceleration : ndarray [N, 2]
            Stroke accelerations (d2, d3) [m/s^2].

        Returns
        -------
        ndarray [N, 2]
            Force of each actuator on its carriage [N] (:func:`thrustvec_opt.dynamics.actuator_forces`).
        """
        samples = SimpleNamespace(chart=chart, velocity=velocity, acceleration=acceleration)
        return actuator_forces(self.mechanism, self.payload, self.load, samples, gravity=self.gravity)

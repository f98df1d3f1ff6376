"""The pose of the platform: rotation, origin, joint positions, strokes and margins at an attitude.

:class:`Pose` is the record :meth:`Mechanism.pose <thrustvec_opt.kinematics.mechanism.Mechanism.pose>`,
``pose_chart`` and ``forward(..., pose=True)`` return; :func:`pose_from_outputs` assembles it from the
outputs of the CasADi pose Functions (:data:`~thrustvec_opt.model.symbolic.POSE_OUTPUTS`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.symbolic import POSE_OUTPUTS
from .arrays import unstack

__all__ = ["Pose", "pose_from_outputs"]


@dataclass(frozen=True)
class Pose:
    """Pose of the platform at a batch of attitudes (leading dimensions = the input's shape).

    The constructor's parameters are the attributes (a frozen record, filled by
    :meth:`Mechanism.pose <thrustvec_opt.kinematics.mechanism.Mechanism.pose>`).

    Parameters
    ----------
    alpha, beta, gamma : ndarray
        Precession, nutation and spin [rad]; gamma = -alpha (zero twist). At beta = 0,
        alpha = gamma = 0 by convention.
    axis : ndarray [..., 3]
        Propeller (thrust) axis n = T e_z.
    rotation : ndarray [..., 3, 3]
        Rotation T from platform frame M to bulkhead frame S.
    origin : ndarray [..., 3]
        Platform origin (x_o, y_o, z_o) [m].
    spherical_joints : ndarray [..., 3, 3]
        Row i is S_{i+1} in frame S [m].
    bulkhead_joints : ndarray [..., 3, 3]
        Row 0 is R1 (fixed), rows 1, 2 the slider revolute joints R2, R3 [m].
    strokes : ndarray [..., 2]
        (d2, d3) [m], zero at home, positive towards -z (the paper's sign).
    margins : ndarray [..., 3]
        Closure margins l_i^2 - offset_i^2 [m^2] of the three bars (> 0 when reachable).
    """

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    axis: np.ndarray
    rotation: np.ndarray
    origin: np.ndarray
    spherical_joints: np.ndarray
    bulkhead_joints: np.ndarray
    strokes: np.ndarray
    margins: np.ndarray


def pose_from_outputs(outs, n: int, shape: tuple, alpha, beta) -> Pose:
    """The :class:`Pose` of N points from the outputs of a pose Function evaluated on N columns.

    Parameters
    ----------
    outs : sequence of array_like
        The Function's outputs in the order of :data:`~thrustvec_opt.model.symbolic.POSE_OUTPUTS`
        (SI units; N columns side by side).
    n : int
        Number of points N.
    shape : tuple of int
        The leading shape of the result (its product is N).
    alpha, beta : array_like
        Precession and nutation of the points [rad], N values.

    Returns
    -------
    Pose
        Leading shape ``shape``; gamma = -alpha.
    """
    vals = dict(zip(POSE_OUTPUTS, outs))
    rot = unstack(vals["rotation"], n, 3, 3)
    S = unstack(vals["S"], n, 3, 3).transpose(0, 2, 1)
    Rj = unstack(vals["Rj"], n, 3, 3).transpose(0, 2, 1)

    def vec(key, k):
        return np.asarray(vals[key]).T.reshape(*shape, k)

    alpha = np.asarray(alpha).reshape(shape)
    beta = np.asarray(beta).reshape(shape)
    return Pose(
        alpha=alpha, beta=beta, gamma=-alpha, axis=vec("axis", 3),
        rotation=rot.reshape(*shape, 3, 3), origin=vec("origin", 3),
        spherical_joints=S.reshape(*shape, 3, 3), bulkhead_joints=Rj.reshape(*shape, 3, 3),
        strokes=vec("strokes", 2), margins=vec("margins", 3),
    )

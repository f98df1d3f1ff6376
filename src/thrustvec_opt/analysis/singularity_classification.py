"""Singularity classification at chart points, on the six-DOF loop-closure model.

Classification (Gosselin & Angeles 1990, on the six-DOF model of :mod:`thrustvec_opt.model.loop_closure`)
-----------------------------------------------------------------------------------------------------------
With Phi(x, d) = 0, A = dPhi/dx (6x6), B = dPhi/dd (6x2):

* ``inverse`` (type 1): B loses rank -- bar 2 or 3 perpendicular to its slider (m_2 or m_3 = 0);
  the actuator has no first-order effect and the axis cannot move in some direction.
* ``direct`` (type 2): det A = 0 -- with the sliders locked the platform can move; in the
  chart, det J = 0 at finite J.
* ``bar1_fold``: bar 1 horizontal (m_1 = 0). See ``docs/singularity.md``: A and B are regular
  there (the pose passes smoothly into the S1-above-R1 assembly mode), but the axis map d -> u
  folds, so du/dd loses rank and mu = 0: for the thrust direction it acts as a type-1 boundary.

The measure mu of :mod:`thrustvec_opt.analysis.singularity_measure` is reported beside the three flags.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..kinematics.arrays import chart_inputs
from ..kinematics.mechanism import Mechanism
from ..model import loop_closure
from ..model.geometry import Geometry
from ..model.geometry import geometry_of as _geometry_of
from .singularity_measure import check_reachable, measure_functions

__all__ = ["Classification", "classify"]


@dataclass(frozen=True)
class Classification:
    """Singularity classification at a batch of chart points (leading dims = the input's).

    The constructor's parameters are the attributes (filled by :func:`classify`).

    Parameters
    ----------
    margins : ndarray [..., 3]
        Closure margins m_i = l_i^2 - offset_i^2 [m^2].
    det_A : ndarray [...]
        det dPhi/dx of the six-DOF model at the closed-form pose, divided by its value at the
        home pose (dimensionless; changes sign across a type-2 singularity).
    B_rank_margin : ndarray [...]
        Smallest column norm of dPhi/dd (dimensionless; = sqrt(m_i)/l_i of bars 2, 3).
    mu : ndarray [...]
        The singularity measure (dimensionless).
    inverse, bar1_fold, direct : ndarray of bool [...]
        Type 1 (m_2 or m_3 <= tol l_i^2), bar 1 horizontal (m_1 <= tol l_1^2),
        type 2 (|det_A| <= tol).
    """

    margins: np.ndarray
    det_A: np.ndarray
    B_rank_margin: np.ndarray
    mu: np.ndarray
    inverse: np.ndarray
    bar1_fold: np.ndarray
    direct: np.ndarray

    @property
    def singular(self) -> np.ndarray:
        """True where any of the three kinds applies."""
        return self.inverse | self.bar1_fold | self.direct


def _det_A(geom: Geometry, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """det dPhi/dx and min column norm of dPhi/dd at the closed-form poses of chart points."""
    lcf = loop_closure.loop_closure_functions(geom)
    pose = Mechanism(geom).pose_chart(flat)
    x = loop_closure.pose_vector(pose.origin, pose.rotation)
    n = flat.shape[0]
    A = np.asarray(lcf.jac_x(x.T, pose.strokes.T)).reshape(6, n, 6).transpose(1, 0, 2)
    B = np.asarray(lcf.jac_d(x.T, pose.strokes.T)).reshape(6, n, 2).transpose(1, 0, 2)
    return np.linalg.det(A), np.min(np.linalg.norm(B, axis=1), axis=-1)


@functools.lru_cache(maxsize=16)
def _det_A_home(geom: Geometry) -> float:
    return float(_det_A(geom, np.zeros((1, 2)))[0][0])


def classify(mechanism, u, *, tol: float = 1e-9) -> Classification:
    """Gosselin-Angeles classification at reachable chart points u (see the module docstring).

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    u : array_like, shape (..., 2)
        Chart points u = (n_x, n_y) (dimensionless), |u| < 1.
    tol : float, optional
        Relative tolerance (default 1e-9): margins are compared with tol * l_i^2, det A with
        tol * det A(home).

    Returns
    -------
    Classification
        Margins, det A, B's rank margin, mu and the three flags, leading shape ``u.shape[:-1]``.

    Raises
    ------
    InputTypeError
        If ``mechanism`` has no geometry or ``u`` is not real numbers.
    ShapeError
        If the last dimension of ``u`` is not 2.
    WorkspaceError
        If ``u`` is not finite, |u| >= 1, or a bar cannot close at some point.
    """
    geom = _geometry_of(mechanism)
    fns = measure_functions(geom)
    flat, shape = chart_inputs(u)
    check_reachable(fns, flat)
    m = np.asarray(fns.margins(flat.T)).T
    detA, bmin = _det_A(geom, flat)
    detA = detA / _det_A_home(geom)
    mu = np.asarray(fns.measure(flat.T)).ravel()
    l2 = np.array([geom.l1, geom.l2, geom.l3]) ** 2
    rel = m / l2
    return Classification(
        margins=m.reshape(*shape, 3), det_A=detA.reshape(shape), B_rank_margin=bmin.reshape(shape),
        mu=mu.reshape(shape), inverse=(np.min(rel[:, 1:], axis=1) <= tol).reshape(shape),
        bar1_fold=(rel[:, 0] <= tol).reshape(shape), direct=(np.abs(detA) <= tol).reshape(shape))

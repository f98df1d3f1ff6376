"""Six-DOF loop-closure model Phi(x, d) = 0 of the RS+2PRS mechanism (SI units).

Unknowns and inputs
-------------------
x = (o, theta): platform origin o [m] in the bulkhead frame S and the rotation vector theta
[rad] of the platform rotation T = exp([theta]x) (angle |theta|, smooth through home, singular
only at |theta| = pi, far outside the workspace). d = (d2, d3) [m] are the strokes, the paper's
convention (0 at home, positive towards -z; :mod:`thrustvec_opt.model.symbolic`).

Six scalar constraints, each in metres (the distance ones divided by 2 l_i so that every row
is a length and a Newton residual has one unit). With S_i = o + T p_i,
p_i = r (cos t_i, sin t_i, 0), t_i = 0, 120, 240 deg, and c_i = (cos t_i, sin t_i, 0):

* ``Phi_1 = S_1 . e_y``: bar 1 is perpendicular to R1's axis (parallel to y), so S1 stays in
  the plane y = 0 that contains R1 = (R, 0, 0);
* ``Phi_2 = (|S_1 - R_1|^2 - l_1^2) / (2 l_1)``: bar 1 has length l_1;
* ``Phi_{3,4} = S_i . (e_z x c_i)`` for i = 2, 3: bar i is perpendicular to its revolute axis,
  which is tangential (the bar swings in the vertical plane through P_i and the z-axis);
* ``Phi_{5,6} = (|S_i - R_i(d_i)|^2 - l_i^2) / (2 l_i)`` with the slider joint
  R_i = (R c_i, z_home_i - d_i), z_home_i = sqrt(l_i^2 - (R - r)^2) - sqrt(l_1^2 - (R - r)^2).

These are polynomial in (o, T, d): every assembly mode of the mechanism solves them (S1 above
or below R1, a slider joint above or below its S_i, twisted platforms). The closed form of
:mod:`thrustvec_opt.model.symbolic` is one of them; :func:`solve` is an independent Newton solver
that finds the one nearest its start (default: the home pose).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, InputError, ShapeError, WorkspaceError
from .attitude import real_array
from .geometry import Geometry
from .geometry import geometry_of as _geometry_of

__all__ = [
    "rotation_from_vector", "loop_closure_expressions", "LoopClosureFunctions",
    "loop_closure_functions", "LoopClosureResult", "solve", "rotation_vector", "home_pose",
    "pose_vector",
]

_DIRS = ((1.0, 0.0), (-0.5, 3.0**0.5 / 2.0), (-0.5, -(3.0**0.5) / 2.0))
# Below this squared angle [rad^2] the series of sin(t)/t and (1-cos t)/t^2 are used: their
# truncation error (t^6/5040 and t^6/40320) is then below 1e-25, far under double precision.
_SERIES_T2 = 1e-6


def _skew(w):
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]),
        ca.horzcat(w[2], 0, -w[0]),
        ca.horzcat(-w[1], w[0], 0),
    )


def rotation_from_vector(theta) -> ca.SX:
    """Rotation matrix exp([theta]x) of a rotation vector theta, as a CasADi expression.

    Exact Rodrigues form away from 0 and its Taylor series near 0, so that value and
    derivatives are finite at the home pose (theta = 0).

    Parameters
    ----------
    theta : casadi.SX, shape (3, 1)
        Rotation vector [rad] (axis times angle).

    Returns
    -------
    casadi.SX, shape (3, 3)
        The rotation matrix.
    """
    t2 = ca.sumsqr(theta)
    t = ca.sqrt(t2)
    small = t2 < _SERIES_T2
    # if_else evaluates both branches; give the exact branch a harmless argument near 0.
    ts = ca.if_else(small, 1.0, t)
    a = ca.if_else(small, 1 - t2 / 6 + t2**2 / 120, ca.sin(ts) / ts)
    b = ca.if_else(small, 0.5 - t2 / 24 + t2**2 / 720, (1 - ca.cos(ts)) / ts**2)
    W = _skew(theta)
    return ca.SX.eye(3) + a * W + b * ca.mtimes(W, W)


def loop_closure_expressions(x, d, params) -> dict:
    """CasADi expressions of the loop-closure model.

    Parameters
    ----------
    x : casadi.SX (6x1)
        Platform pose: origin (3) [m] then rotation vector (3) [rad].
    d : casadi.SX (2x1)
        Strokes (d2, d3) [m].
    params : sequence
        (l1, l2, l3, r, R) [m], floats or SX.

    Returns
    -------
    dict of casadi.SX
        ``phi`` (6x1) [m], ``dphi_dx`` (6x6) [m per unit of x], ``dphi_dd`` (6x2) [1],
        ``rotation`` (3x3), ``origin`` (3x1) [m], ``S`` (3x3, column i = S_i) [m],
        ``Rj`` (3x3, column i = bulkhead-side joint of bar i) [m], ``axis`` (3x1) = T e_z.
    """
    l1, l2, l3, r, R = params
    lengths = (l1, l2, l3)
    o = x[0:3]
    T = rotation_from_vector(x[3:6])
    S = [o + ca.mtimes(T, ca.vertcat(r * c, r * s, 0)) for c, s in _DIRS]
    z_home_1 = ca.sqrt(l1**2 - (R - r) ** 2)
    Rj = [ca.vertcat(R, 0, 0)]
    for i in (1, 2):
        c, s = _DIRS[i]
        z_home = ca.sqrt(lengths[i] ** 2 - (R - r) ** 2) - z_home_1
        Rj.append(ca.vertcat(R * c, R * s, z_home - d[i - 1]))
    phi = [S[0][1], (ca.sumsqr(S[0] - Rj[0]) - l1**2) / (2 * l1)]
    for i in (1, 2):
        c, s = _DIRS[i]
        phi.append(-s * S[i][0] + c * S[i][1])
    for i in (1, 2):
        phi.append((ca.sumsqr(S[i] - Rj[i]) - lengths[i] ** 2) / (2 * lengths[i]))
    phi = ca.vertcat(*phi)
    return {
        "phi": phi,
        "dphi_dx": ca.jacobian(phi, x),
        "dphi_dd": ca.jacobian(phi, d),
        "rotation": T,
        "origin": o,
        "S": ca.horzcat(*S),
        "Rj": ca.horzcat(*Rj),
        "axis": T[:, 2],
    }


class LoopClosureFunctions:
    """Compiled loop-closure functions of one geometry (inputs may be stacked 6xN / 2xN).

    * ``phi(x, d) -> Phi`` (6x1) [m]
    * ``jac_x(x, d) -> dPhi/dx`` (6x6), ``jac_d(x, d) -> dPhi/dd`` (6x2)
    * ``pose(x) -> (rotation 3x3, origin 3x1, S 3x3, axis 3x1)``
    * ``axis_jac(x) -> d(n_x, n_y)/dx`` (2x6): projection of a pose change onto the chart

    Parameters
    ----------
    geometry : Geometry
        The geometry whose parameters are baked into the Functions.
    """

    def __init__(self, geometry: Geometry):
        x = ca.SX.sym("x", 6)
        d = ca.SX.sym("d", 2)
        ex = loop_closure_expressions(x, d, geometry.parameters)
        self.phi = ca.Function("phi", [x, d], [ex["phi"]], ["x", "d"], ["phi"])
        self.jac_x = ca.Function("dphi_dx", [x, d], [ex["dphi_dx"]], ["x", "d"], ["dphi_dx"])
        self.jac_d = ca.Function("dphi_dd", [x, d], [ex["dphi_dd"]], ["x", "d"], ["dphi_dd"])
        self.pose = ca.Function("lc_pose", [x], [ex["rotation"], ex["origin"], ex["S"], ex["axis"]],
                                ["x"], ["rotation", "origin", "S", "axis"])
        self.axis_jac = ca.Function("axis_jac", [x], [ca.jacobian(ex["axis"][0:2], x)], ["x"], ["du_dx"])


@functools.lru_cache(maxsize=16)
def loop_closure_functions(geometry: Geometry) -> LoopClosureFunctions:
    """The :class:`LoopClosureFunctions` of a geometry, cached on the frozen geometry.

    Parameters
    ----------
    geometry : Geometry
        The geometry (hashable, so the cache key).

    Returns
    -------
    LoopClosureFunctions
        Shared between calls with an equal geometry.
    """
    return LoopClosureFunctions(geometry)


def _stack(m, n, rows, cols):
    return np.asarray(m).reshape(rows, n, cols).transpose(1, 0, 2)


def home_pose(geometry) -> np.ndarray:
    """Pose vector x of the home pose: o = (0, 0, -sqrt(l1^2 - (R - r)^2)), theta = 0.

    Parameters
    ----------
    geometry : Geometry or Mechanism
        The device.

    Returns
    -------
    numpy.ndarray, shape (6,)
        Origin [m] then rotation vector [rad].
    """
    g = _geometry_of(geometry)
    return np.array([0.0, 0.0, -np.sqrt(g.l1**2 - (g.R - g.r) ** 2), 0.0, 0.0, 0.0])


def rotation_vector(rotation) -> np.ndarray:
    """Rotation vector (axis times angle) of rotation matrices with angle < pi.

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3)
        Rotation matrices (not checked for orthogonality).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Rotation vectors [rad].

    Raises
    ------
    InputError
        If some rotation angle is within 1e-6 rad of pi (the axis is ill-defined there).
    """
    T = np.asarray(rotation, dtype=float)
    v = 0.5 * np.stack([T[..., 2, 1] - T[..., 1, 2], T[..., 0, 2] - T[..., 2, 0],
                        T[..., 1, 0] - T[..., 0, 1]], axis=-1)
    s = np.linalg.norm(v, axis=-1)
    c = 0.5 * (np.trace(T, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(s, c)
    if np.any(np.pi - angle < 1e-6):
        raise InputError("rotation_vector: rotation angle too close to pi (axis ill-defined)")
    # angle / sin(angle) -> 1 as angle -> 0; evaluate safely
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 1.0 + angle**2 / 6.0)
    return v * scale[..., None]


def pose_vector(origin, rotation) -> np.ndarray:
    """Pose vector x = (origin, rotation vector) of an origin and a rotation.

    Parameters
    ----------
    origin : array_like, shape (..., 3)
        Platform origin [m].
    rotation : array_like, shape (..., 3, 3)
        Platform rotation matrices, angle < pi.

    Returns
    -------
    numpy.ndarray, shape (..., 6)
        Origin [m] then rotation vector [rad].

    Raises
    ------
    InputError
        If a rotation angle is too close to pi (see :func:`rotation_vector`).
    """
    return np.concatenate([np.asarray(origin, dtype=float), rotation_vector(rotation)], axis=-1)


@dataclass(frozen=True)
class LoopClosureResult:
    """Result of :func:`solve` (leading dimensions = the strokes' leading shape).

    Parameters
    ----------
    x : numpy.ndarray, shape (..., 6)
        Solved pose: origin [m] and rotation vector [rad].
    axis : numpy.ndarray, shape (..., 3)
        Propeller axis T e_z (unit vector).
    chart : numpy.ndarray, shape (..., 2)
        Chart point u = (n_x, n_y) of the axis.
    residual : float
        Largest |Phi| over all points [m].
    iterations : int
        Newton iterations taken (of the slowest point).
    converged : numpy.ndarray of bool, shape (...)
        Per-point flag (all True unless ``strict=False`` was passed).
    residuals : numpy.ndarray, shape (...)
        Per-point max |Phi| [m].
    """

    x: np.ndarray
    axis: np.ndarray
    chart: np.ndarray
    residual: float
    iterations: int
    converged: np.ndarray
    residuals: np.ndarray




def solve(mechanism, d, guess=None, *, tol: float = 1e-14, max_iter: int = 50,
          strict: bool = True) -> LoopClosureResult:
    """Solve Phi(x, d) = 0 for the pose x by Newton's method on the exact 6x6 Jacobian.

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or anything :func:`~thrustvec_opt.model.geometry.geometry_of` accepts.
    d : array_like, shape (..., 2)
        Strokes (d2, d3) [m].
    guess : array_like, shape (6,) or (..., 6), optional
        Starting pose(s) (origin [m], rotation vector [rad]); default the home pose. The
        solution is the assembly mode Newton reaches from there.
    tol : float, optional
        Convergence tolerance on max |Phi| [m] (default 1e-14).
    max_iter : int, optional
        Iteration budget (default 50).
    strict : bool, optional
        Raise on any non-converged point (default). With ``strict=False`` the result's
        ``converged`` flags say which points solved (used for multistart studies).

    Returns
    -------
    LoopClosureResult
        Pose, axis, chart point and residuals, leading shape ``d.shape[:-1]``.

    Raises
    ------
    InputTypeError
        If ``mechanism`` has no geometry, or ``d`` or ``guess`` is not real numbers.
    ShapeError
        If the last dimension of ``d`` is not 2, or ``guess`` does not broadcast to one pose per stroke pair.
    WorkspaceError
        Non-finite strokes or guess.
    ConvergenceError
        (strict only) No convergence within ``max_iter`` (for instance unreachable strokes);
        carries the largest residual [m].
    """
    geom = _geometry_of(mechanism)
    fns = loop_closure_functions(geom)
    d = real_array("strokes", d).astype(float, copy=False)
    if d.shape[-1:] != (2,):
        raise ShapeError(f"strokes must have a last dimension of 2, got shape {d.shape}")
    if not np.all(np.isfinite(d)):
        raise WorkspaceError(f"strokes must be finite, got {d.ravel()[~np.isfinite(d.ravel())][0]!r}")
    shape = d.shape[:-1]
    dd = np.ascontiguousarray(d).reshape(-1, 2)
    n = dd.shape[0]
    if guess is None:
        x = np.tile(home_pose(geom), (n, 1))
    else:
        g = real_array("guess", guess).astype(float, copy=False)
        if not np.all(np.isfinite(g)):
            raise WorkspaceError("the guess pose must be finite")
        try:
            x = np.array(np.broadcast_to(g, (*shape, 6)), dtype=float).reshape(-1, 6)
        except ValueError:
            raise ShapeError(f"guess must broadcast to {(*shape, 6)} (a pose vector [6] per stroke pair), "
                             f"got shape {g.shape}") from None

    def residual(xx, idx):
        return np.asarray(fns.phi(xx.T, dd[idx].T)).T

    all_idx = np.arange(n)
    phi = residual(x, all_idx)
    res = np.max(np.abs(phi), axis=1)
    active = res > tol
    iters = 0
    while np.any(active) and iters < max_iter:
        iters += 1
        idx = np.flatnonzero(active)
        A = _stack(fns.jac_x(x[idx].T, dd[idx].T), idx.size, 6, 6)
        try:
            step = np.linalg.solve(A, -phi[idx][..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = (np.linalg.pinv(A) @ -phi[idx][..., None])[..., 0]
        # Backtracking on the residual keeps Newton from jumping to another assembly mode.
        lam = np.ones(idx.size)
        accepted = np.zeros(idx.size, dtype=bool)
        for _ in range(30):
            trial = x[idx] + lam[:, None] * step
            tphi = residual(trial, idx)
            tres = np.max(np.abs(tphi), axis=1)
            good = ~accepted & (tres < res[idx])
            x[idx[good]] = trial[good]
            phi[idx[good]] = tphi[good]
            res[idx[good]] = tres[good]
            accepted |= good
            if np.all(accepted):
                break
            lam = np.where(accepted, lam, 0.5 * lam)
        stalled = idx[~accepted]
        active = res > tol
        active[stalled] = False
    # Rounding can leave |Phi| a few ulps above a tight tol while Newton has stalled.
    converged = res <= max(tol, 1e-12)
    if strict and not np.all(converged):
        i = int(np.argmax(~converged))
        raise ConvergenceError(
            f"loop-closure solve did not converge for strokes (d2={dd[i, 0]:.6g} m, "
            f"d3={dd[i, 1]:.6g} m) at index {i}: residual {res[i]:.3g} m after {iters} iterations",
            residual=float(res[i]), index=i)
    _, _, _, axis = fns.pose(x.T)
    axis = np.asarray(axis).T
    return LoopClosureResult(x=x.reshape(*shape, 6), axis=axis.reshape(*shape, 3),
                             chart=axis[:, :2].reshape(*shape, 2), residual=float(res.max(initial=0.0)),
                             iterations=iters, converged=converged.reshape(shape), residuals=res.reshape(shape))

"""The normalised singularity measure mu(u) in [0, 1] and the tangent-frame Jacobian (SI units, axis chart).

Input-output map
----------------
The mechanism's output is the propeller axis; its inputs are the strokes d = (d2, d3). The
closed form gives d(u) on the chart u = (n_x, n_y) (:mod:`thrustvec_opt.model.symbolic`) and its
Jacobian ``J = dd/du`` (``Mechanism.jacobian_chart``). The chart distorts the sphere away from
home, so the measure uses the Jacobian with respect to an orthonormal tangent frame of the
unit sphere, [m/rad]::

    J_t = J M,   M = I - u u^T / (1 + n_z)       (du/dtheta up to a rotation; det M = n_z)

Measure
-------
    mu = 2 |det J_t| / ||J_t||_F^2  =  2 k / (1 + k^2),   k = sigma_min / sigma_max (J_t)

mu is a monotone function of the inverse condition number k (same level sets: mu >= eps iff
k >= (1 - sqrt(1 - eps^2)) / eps), lies in [0, 1], is 1 at an isotropic attitude and 0 at every
singularity. Unlike k itself it is a rational function of J_t, hence smooth where J_t is
regular, including at isotropic points where sigma_min = sigma_max (k has a square-root kink
there) -- which matters when an optimiser uses it as a constraint.

Finite at the singular set
--------------------------
J contains 1/sqrt(m_i) (m_i the closure margins): with s_i = sqrt(m_i),

    d_i = c_i + s_1 + (T p_1 - T p_i)_z - s_i
    J_i = grad m_1 / (2 s_1) + g_i - grad m_i / (2 s_i),    g_i = grad (T p_1 - T p_i)_z

so with K_i = 2 s_1 s_i J_i = s_i grad m_1 + 2 s_1 s_i g_i - s_1 grad m_i (polynomial in s),

    mu = 2 |det(K M)| s_2 s_3 / (m_3 |K_1 M|^2 + m_2 |K_2 M|^2)

which is finite at m_i = 0 and equals 0 there. :func:`measure_expression` builds this form.
"""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from ..errors import ShapeError, WorkspaceError, fmt_attitude
from ..kinematics.arrays import chart_inputs
from ..model import attitude
from ..model.geometry import Geometry
from ..model.geometry import geometry_of as _geometry_of
from ..model.symbolic import axis_expressions, chart_axis

__all__ = ["measure_expression", "tangent_frame_expression", "MeasureFunctions", "measure_functions",
           "check_reachable", "singularity_measure", "tangent_jacobian", "inverse_condition_number"]

_DIRS = ((1.0, 0.0), (-0.5, 3.0**0.5 / 2.0), (-0.5, -(3.0**0.5) / 2.0))


def tangent_frame_expression(u) -> ca.SX:
    """M(u) = I - u u^T / (1 + n_z) (2x2, dimensionless): du per radian of axis rotation.

    Its columns, after a rotation by the precession angle, are the chart images of the unit
    radial and tangential tilt directions of the axis; det M = n_z > 0 in the hemisphere.

    Parameters
    ----------
    u : casadi.SX, shape (2, 1)
        Chart point (dimensionless).

    Returns
    -------
    casadi.SX, shape (2, 2)
        M(u), dimensionless (du per radian of axis rotation).
    """
    nz = chart_axis(u)[2]
    return ca.SX.eye(2) - ca.mtimes(u, u.T) / (1 + nz)


def measure_expression(u, params) -> ca.SX:
    """Normalised singularity measure mu(u) in [0, 1] as a CasADi SX scalar (dimensionless).

    Parameters
    ----------
    u : casadi.SX
        2-vector chart point u = (n_x, n_y) (the propeller axis' x, y components).
    params : sequence
        (l1, l2, l3, r, R) [m], floats or CasADi SX (for derivatives wrt the geometry).

    Returns
    -------
    casadi.SX
        mu = 2 |det J_t| / ||J_t||_F^2 of the tangent-frame input-output Jacobian, written in
        the finite form of the module docstring: 0 where a closure margin is 0 (type-1
        singularities and the bar-1 fold) and where det J_t = 0 (type-2), 1 at isotropy.
        Margins below 0 (unreachable attitudes) are clipped to 0, so mu = 0 there too; a
        constraint mu >= eps therefore also keeps the attitude reachable.

    Raises
    ------
    ShapeError
        If ``u`` is not 2x1.
    """
    if u.shape != (2, 1):
        raise ShapeError(f"u must be a 2x1 casadi.SX, got shape {u.shape}")
    l1, l2, l3, r, R = params
    nx, ny, nz = chart_axis(u)
    ex = axis_expressions(nx, ny, nz, params)
    T = ex["rotation"]
    m = ex["margins"]
    gm = ca.jacobian(m, u)  # 3x2, rows grad m_i
    # z components of T p_i with p_i = r (c_i, s_i, 0)
    tz = [r * (c * T[2, 0] + s * T[2, 1]) for c, s in _DIRS]
    mc = [ca.fmax(m[i], 0) for i in range(3)]
    s = [ca.sqrt(v) for v in mc]
    M = tangent_frame_expression(u)
    rows = []
    for i in (1, 2):
        g = ca.jacobian(tz[0] - tz[i], u)  # 1x2
        K = s[i] * gm[0, :] + 2 * s[0] * s[i] * g - s[0] * gm[i, :]
        rows.append(ca.mtimes(K, M))
    KM = ca.vertcat(*rows)
    det = KM[0, 0] * KM[1, 1] - KM[0, 1] * KM[1, 0]
    num = 2 * ca.fabs(det) * s[1] * s[2]
    den = mc[2] * ca.sumsqr(rows[0]) + mc[1] * ca.sumsqr(rows[1])
    return ca.if_else(den > 0, num / den, 0)


class MeasureFunctions:
    """Compiled functions of one geometry (built once, see :func:`measure_functions`).

    * ``measure(u) -> mu`` (1x1), ``grad(u) -> dmu/du`` (1x2)
    * ``tangent_jacobian(u) -> J M`` (2x2) [m/rad] (infinite at a zero margin)
    * ``margins(u) -> m`` (3x1) [m^2]

    Parameters
    ----------
    geometry : Geometry
        The geometry whose parameters are baked into the Functions.
    """

    def __init__(self, geometry: Geometry):
        u = ca.SX.sym("u", 2)
        params = geometry.parameters
        mu = measure_expression(u, params)
        ex = axis_expressions(*chart_axis(u), params)
        J = ca.jacobian(ex["strokes"], u)
        self.measure = ca.Function("sing_measure", [u], [mu], ["u"], ["mu"])
        self.grad = ca.Function("sing_measure_grad", [u], [ca.jacobian(mu, u)], ["u"], ["dmu_du"])
        self.tangent_jacobian = ca.Function("tangent_jacobian", [u],
                                            [ca.mtimes(J, tangent_frame_expression(u))], ["u"], ["Jt"])
        self.margins = ca.Function("chart_margins", [u], [ex["margins"]], ["u"], ["margins"])


@functools.lru_cache(maxsize=16)
def measure_functions(geometry: Geometry) -> MeasureFunctions:
    """The :class:`MeasureFunctions` of a geometry, cached on the (frozen, hashable) geometry.

    Parameters
    ----------
    geometry : Geometry
        The geometry.

    Returns
    -------
    MeasureFunctions
        Shared between calls with an equal geometry.
    """
    return MeasureFunctions(geometry)


def check_reachable(fns: MeasureFunctions, flat: np.ndarray) -> None:
    """Raise WorkspaceError at the first chart point where a bar cannot close.

    Parameters
    ----------
    fns : MeasureFunctions
        The geometry's functions (their ``margins``).
    flat : numpy.ndarray, shape (N, 2)
        Chart points (dimensionless), |u| < 1.

    Raises
    ------
    WorkspaceError
        Naming the attitude, the point and the bar (``branch``, ``index``, ``attitude``).
    """
    m = np.asarray(fns.margins(flat.T)).T
    bad = np.flatnonzero(np.any(m < 0.0, axis=1))
    if bad.size:
        i = int(bad[0])
        k = int(np.argmin(m[i]))
        al, be = (float(x) for x in attitude.chart_to_euler(flat[i]))
        raise WorkspaceError(
            f"attitude {fmt_attitude(al, be)} (chart point u={flat[i].tolist()}) is not reachable: bar "
            f"{k + 1} cannot close there (closure margin {m[i, k]:.6g} m^2 < 0)", branch=f"bar {k + 1}",
            index=i, attitude=(al, be))


def singularity_measure(mechanism, u, *, check: bool = True) -> np.ndarray:
    """Singularity measure mu in [0, 1] (dimensionless) at chart points u.

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    u : array_like, shape (..., 2)
        Chart points u = (n_x, n_y) (dimensionless), |u| < 1.
    check : bool, optional
        With ``check`` (default) an unreachable point raises :class:`WorkspaceError`; with
        ``check=False`` unreachable points give mu = 0 (the clipped-margin extension of
        :func:`measure_expression`).

    Returns
    -------
    numpy.ndarray, shape (...)
        mu: 0 at every singularity, 1 at an isotropic attitude.

    Raises
    ------
    InputTypeError
        If ``mechanism`` has no geometry or ``u`` is not real numbers.
    ShapeError
        If the last dimension of ``u`` is not 2.
    WorkspaceError
        If ``u`` is not finite, |u| >= 1, or (only with ``check``) a bar cannot close at some point.
    """
    fns = measure_functions(_geometry_of(mechanism))
    flat, shape = chart_inputs(u)
    if check:
        check_reachable(fns, flat)
    return np.asarray(fns.measure(flat.T)).reshape(shape)


def tangent_jacobian(mechanism, u) -> np.ndarray:
    """J_t = (dd/du) M: strokes per radian of axis tilt, in an orthonormal tangent frame.

    Entries are infinite where a closure margin is exactly 0.

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    u : array_like, shape (..., 2)
        Chart points u = (n_x, n_y) (dimensionless), |u| < 1.

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
        J_t [m/rad], row = stroke (d2, d3).

    Raises
    ------
    InputTypeError
        If ``mechanism`` has no geometry or ``u`` is not real numbers.
    ShapeError
        If the last dimension of ``u`` is not 2.
    WorkspaceError
        If ``u`` is not finite, |u| >= 1, or a bar cannot close at some point.
    """
    fns = measure_functions(_geometry_of(mechanism))
    flat, shape = chart_inputs(u)
    check_reachable(fns, flat)
    Jt = np.asarray(fns.tangent_jacobian(flat.T)).reshape(2, -1, 2).transpose(1, 0, 2)
    return Jt.reshape(*shape, 2, 2)


def inverse_condition_number(mechanism, u) -> np.ndarray:
    """Inverse condition number k = sigma_min / sigma_max of J_t at chart points u.

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    u : array_like, shape (..., 2)
        Chart points u = (n_x, n_y) (dimensionless), |u| < 1.

    Returns
    -------
    numpy.ndarray, shape (...)
        k in [0, 1] (dimensionless).

    Raises
    ------
    InputTypeError
        If ``mechanism`` has no geometry or ``u`` is not real numbers.
    ShapeError
        If the last dimension of ``u`` is not 2.
    WorkspaceError
        If ``u`` is not finite, |u| >= 1, or a bar cannot close at some point.
    """
    Jt = tangent_jacobian(mechanism, u)
    sv = np.linalg.svd(Jt, compute_uv=False)
    return sv[..., -1] / sv[..., 0]

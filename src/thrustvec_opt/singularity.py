"""Singularity classification and a normalised singularity measure (SI units, axis chart).

Input-output map
----------------
The mechanism's output is the propeller axis; its inputs are the strokes d = (d2, d3). The
closed form gives d(u) on the chart u = (n_x, n_y) (:mod:`thrustvec_opt.symbolic`) and its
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

Classification (Gosselin & Angeles 1990, on the six-DOF model of :mod:`.loop_closure`)
----------------------------------------------------------------------------------------
With Phi(x, d) = 0, A = dPhi/dx (6x6), B = dPhi/dd (6x2):

* ``inverse`` (type 1): B loses rank -- bar 2 or 3 perpendicular to its slider (m_2 or m_3 = 0);
  the actuator has no first-order effect and the axis cannot move in some direction.
* ``direct`` (type 2): det A = 0 -- with the sliders locked the platform can move; in the
  chart, det J = 0 at finite J.
* ``bar1_fold``: bar 1 horizontal (m_1 = 0). See ``docs/singularity.md``: A and B are regular
  there (the pose passes smoothly into the S1-above-R1 assembly mode), but the axis map d -> u
  folds, so du/dd loses rank and mu = 0: for the thrust direction it acts as a type-1 boundary.
"""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from . import attitude
from .errors import WorkspaceError
from .geometry import Geometry
from .symbolic import axis_expressions, chart_axis

__all__ = [
    "measure_expression", "tangent_frame_expression", "MeasureFunctions", "measure_functions",
    "singularity_measure", "tangent_jacobian", "inverse_condition_number",
]

_DIRS = ((1.0, 0.0), (-0.5, 3.0**0.5 / 2.0), (-0.5, -(3.0**0.5) / 2.0))


def tangent_frame_expression(u) -> ca.SX:
    """M(u) = I - u u^T / (1 + n_z) (2x2, dimensionless): du per radian of axis rotation.

    Its columns, after a rotation by the precession angle, are the chart images of the unit
    radial and tangential tilt directions of the axis; det M = n_z > 0 in the hemisphere.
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
    """
    if u.shape != (2, 1):
        raise ValueError(f"u must be a 2x1 casadi.SX, got shape {u.shape}")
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
    """The :class:`MeasureFunctions` of a geometry, cached on the (frozen, hashable) geometry."""
    return MeasureFunctions(geometry)


def _geometry_of(mechanism_or_geometry) -> Geometry:
    if isinstance(mechanism_or_geometry, Geometry):
        return mechanism_or_geometry
    geom = getattr(mechanism_or_geometry, "geometry", None)
    if not isinstance(geom, Geometry):
        raise TypeError(f"expected a Mechanism or Geometry, got {type(mechanism_or_geometry).__name__}")
    return geom


def _chart_points(u):
    u = np.asarray(u, dtype=float)
    if u.shape[-1:] != (2,):
        raise ValueError(f"chart points must have a last dimension of 2, got shape {u.shape}")
    attitude.chart_to_axis(u)  # rejects non-finite and |u| >= 1 with a WorkspaceError
    return np.ascontiguousarray(u).reshape(-1, 2), u.shape[:-1]


def _check_reachable(fns: MeasureFunctions, flat: np.ndarray) -> None:
    m = np.asarray(fns.margins(flat.T)).T
    bad = np.flatnonzero(np.any(m < 0.0, axis=1))
    if bad.size:
        i = int(bad[0])
        k = int(np.argmin(m[i]))
        raise WorkspaceError(
            f"chart point u={flat[i].tolist()} at index {i} is not reachable: closure margin of bar "
            f"{k + 1} is {m[i, k]:.6g} m^2 < 0", branch=f"bar {k + 1}", index=i)


def singularity_measure(mechanism, u, *, check: bool = True) -> np.ndarray:
    """Singularity measure mu in [0, 1] (dimensionless) at chart points u [..., 2] -> [...].

    ``mechanism`` is a :class:`~thrustvec_opt.Mechanism` or a :class:`~thrustvec_opt.Geometry`.
    With ``check`` (default) an unreachable point raises :class:`WorkspaceError`; with
    ``check=False`` unreachable points give mu = 0 (the clipped-margin extension of
    :func:`measure_expression`).
    """
    fns = measure_functions(_geometry_of(mechanism))
    flat, shape = _chart_points(u)
    if check:
        _check_reachable(fns, flat)
    return np.asarray(fns.measure(flat.T)).reshape(shape)


def tangent_jacobian(mechanism, u) -> np.ndarray:
    """J_t = (dd/du) M [m/rad], shape [..., 2, 2]: strokes per radian of axis tilt.

    Raises :class:`WorkspaceError` at unreachable points; entries are infinite where a
    closure margin is exactly 0.
    """
    fns = measure_functions(_geometry_of(mechanism))
    flat, shape = _chart_points(u)
    _check_reachable(fns, flat)
    Jt = np.asarray(fns.tangent_jacobian(flat.T)).reshape(2, -1, 2).transpose(1, 0, 2)
    return Jt.reshape(*shape, 2, 2)


def inverse_condition_number(mechanism, u) -> np.ndarray:
    """sigma_min / sigma_max of J_t (dimensionless) at chart points u [..., 2] -> [...]."""
    Jt = tangent_jacobian(mechanism, u)
    sv = np.linalg.svd(Jt, compute_uv=False)
    return sv[..., -1] / sv[..., 0]

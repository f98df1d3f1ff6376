"""Singularity classification and a normalised singularity measure (SI units, axis chart).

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
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from tqdm.auto import tqdm

from ..errors import InputError, ShapeError, WorkspaceError, fmt_attitude
from ..kinematics.mechanism import Mechanism
from ..model import attitude, loop_closure
from ..model.attitude import real_array
from ..model.geometry import Geometry
from ..model.geometry import geometry_of as _geometry_of
from ..model.symbolic import axis_expressions, chart_axis, euler_axis
from ..util.interrupt import call_solver
from ..util.resources import check_memory, check_samples, progress_enabled

__all__ = [
    "measure_expression", "tangent_frame_expression", "MeasureFunctions", "measure_functions",
    "singularity_measure", "tangent_jacobian", "inverse_condition_number", "Classification",
    "classify", "MeasureMap", "measure_map", "MinimumResult", "minimum_in_disc",
    "PAPER_BETA_MAX", "NearestSingularity", "nearest_singularity",
]

#: The paper's stated largest nutation (Section 6.1) [rad].
PAPER_BETA_MAX = math.radians(36.6)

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




def _chart_points(u):
    u = real_array("chart points u", u).astype(float, copy=False)
    if u.shape[-1:] != (2,):
        raise ShapeError(f"chart points must have a last dimension of 2, got shape {u.shape}")
    attitude.chart_to_axis(u)  # rejects non-finite and |u| >= 1 with a WorkspaceError
    return np.ascontiguousarray(u).reshape(-1, 2), u.shape[:-1]


def _check_reachable(fns: MeasureFunctions, flat: np.ndarray) -> None:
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
    flat, shape = _chart_points(u)
    if check:
        _check_reachable(fns, flat)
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
    flat, shape = _chart_points(u)
    _check_reachable(fns, flat)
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


# ---------------------------------------------------------------------------- classification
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
    flat, shape = _chart_points(u)
    _check_reachable(fns, flat)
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


# ---------------------------------------------------------------------------- maps
@dataclass(frozen=True)
class MeasureMap:
    """The measure sampled on a square grid of the tilt vector q = beta (cos a, sin a).

    The constructor's parameters are the attributes (filled by :func:`measure_map`).

    Parameters
    ----------
    q : ndarray [n]
        Grid coordinates of both q_x and q_y [rad] (q_x varies along axis 1).
    mu : numpy.ma.MaskedArray [n, n]
        Measure, masked where the attitude is not reachable (a bar cannot close) or beta >= 89.5 deg.
    det_sign : ndarray [n, n]
        Sign of det J_t relative to home (+1 on home's side of every type-2 curve), 0 where masked.
    strokes : numpy.ma.MaskedArray [n, n, 2]
        (d2, d3) [m], masked like ``mu``.
    geometry : Geometry
        The geometry sampled.
    """

    q: np.ndarray
    mu: np.ma.MaskedArray
    det_sign: np.ndarray
    strokes: np.ma.MaskedArray
    geometry: Geometry

    @property
    def beta(self) -> np.ndarray:
        """Nutation [rad] of every grid node [n, n]."""
        qx, qy = np.meshgrid(self.q, self.q)
        return np.hypot(qx, qy)


#: Grid nodes evaluated together (bounds the working memory, ~500 B per node in a batch).
_MAP_BLOCK_NODES = 65536
#: Memory per grid node that stays [bytes]: the map's arrays and its plot (`singularity --grid 2001`:
#: 933 MB peak for 4e6 nodes, ~230 B per node).
_MAP_BYTES_PER_NODE = 300
#: CPU time per grid node [s] (measured ~9.5 us), for the progress bar.
_MAP_SECONDS_PER_NODE = 9.5e-6


def check_map_grid(n: int) -> int:
    """The number of nodes of an n x n map, checked against the available memory before allocating.

    Parameters
    ----------
    n : int
        Grid nodes per side, >= 3.

    Returns
    -------
    int
        n**2.

    Raises
    ------
    InputError
        If n < 3.
    ResourceLimitError
        When the map would not fit in memory, naming the largest n that would.
    """
    if int(n) < 3:
        raise InputError(f"n must be >= 3 grid nodes, got {n!r}")
    nodes = float(n) ** 2
    working = _MAP_BLOCK_NODES * 500.0
    check_memory(nodes * _MAP_BYTES_PER_NODE + working, f"a {int(n)} x {int(n)} singularity map ({nodes:.3g} nodes)",
                 lambda budget: f"a grid n <= {int(math.sqrt(max(budget - working, 0.0) / _MAP_BYTES_PER_NODE))}")
    return int(nodes)


def measure_map(mechanism, *, extent: float = math.radians(85.0), n: int = 241,
                progress: bool | None = None) -> MeasureMap:
    """Sample the measure over tilt vectors |q_x|, |q_y| <= ``extent`` on an n x n grid.

    Vectorised in blocks of rows (bounded working memory).

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    extent : float, optional
        Half-width of the square in tilt-vector space [rad], in (0, pi/2); default 85 deg.
    n : int, optional
        Grid nodes per side (default 241), >= 3.
    progress : bool or None, optional
        Show a tqdm bar; None (default): when stderr is a terminal and the map takes more than
        ~2 s (n >~ 460).

    Returns
    -------
    MeasureMap
        mu, det J_t sign and strokes on the grid, masked where unreachable.

    Raises
    ------
    InputError
        If ``extent`` is outside (0, 90) deg or n < 3.
    ResourceLimitError
        Before any work, for a grid that would not fit in memory (~300 B per node with its plot).
    """
    geom = _geometry_of(mechanism)
    if not 0.0 < extent < math.pi / 2:
        raise InputError(f"extent must lie in (0, 90) deg, got {math.degrees(extent)!r} deg")
    nodes = check_map_grid(n)
    n = int(n)
    fns = measure_functions(geom)
    ik_chart = Mechanism(geom).functions.ik_chart
    q = np.linspace(-extent, extent, n)
    mu = np.empty((n, n))
    det = np.empty((n, n))
    d = np.empty((n, n, 2))
    ok = np.empty((n, n), dtype=bool)
    rows = max(1, _MAP_BLOCK_NODES // n)
    show = progress_enabled(progress, nodes * _MAP_SECONDS_PER_NODE)
    with tqdm(total=n, disable=not show, desc="singularity map", unit="row", leave=False) as bar:
        for r0 in range(0, n, rows):
            sl = slice(r0, min(r0 + rows, n))
            qx, qy = np.meshgrid(q, q[sl])
            alpha, beta = attitude.tilt_to_euler(np.stack([qx, qy], axis=-1))
            inside = beta < math.radians(89.5)
            u = attitude.euler_to_chart(alpha, np.where(inside, beta, 0.0)).reshape(-1, 2)
            m = np.asarray(fns.margins(u.T)).T.reshape(*qx.shape, 3)
            ok[sl] = inside & np.all(m >= 0.0, axis=-1)
            mu[sl] = np.asarray(fns.measure(u.T)).reshape(qx.shape)
            d[sl] = np.asarray(ik_chart(u.T)[0]).T.reshape(*qx.shape, 2)
            with np.errstate(invalid="ignore", divide="ignore"):
                Jt = np.asarray(fns.tangent_jacobian(u.T)).reshape(2, -1, 2).transpose(1, 0, 2)
                det[sl] = np.linalg.det(Jt).reshape(qx.shape)
            bar.update(sl.stop - sl.start)
    home = float(np.linalg.det(tangent_jacobian(geom, np.zeros(2))))
    sign = np.where(ok & np.isfinite(det), np.sign(det) * np.sign(home), 0.0)
    return MeasureMap(q=q, mu=np.ma.masked_where(~ok, mu), det_sign=sign,
                      strokes=np.ma.masked_where(np.repeat(~ok[..., None], 2, axis=-1), d), geometry=geom)


@dataclass(frozen=True)
class MinimumResult:
    """Smallest measure over the disc beta <= beta_max (the result of :func:`minimum_in_disc`).

    Parameters
    ----------
    mu : float
        The smallest measure found (dimensionless).
    alpha, beta : float
        Where: precession and nutation [rad].
    u : numpy.ndarray, shape (2,)
        Where, as a chart point.
    grid_mu : float
        Measure of the best grid sample that seeded the refinement.
    """

    mu: float
    alpha: float
    beta: float
    u: np.ndarray
    grid_mu: float


def minimum_in_disc(mechanism, beta_max: float = PAPER_BETA_MAX, *, n_alpha: int = 721,
                    n_beta: int = 121) -> MinimumResult:
    """Smallest mu over attitudes with beta <= ``beta_max`` (polar grid + Ipopt polish).

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    beta_max : float, optional
        Radius of the disc [rad], in (0, pi/2); default the paper's 36.6 deg.
    n_alpha, n_beta : int, optional
        Polar grid size (precession x nutation samples) of the seed search.

    Returns
    -------
    MinimumResult
        The minimum and where it is; if the polish does not improve on the grid, the grid
        sample.

    Raises
    ------
    InputError
        If ``beta_max`` is outside (0, 90) deg.
    ResourceLimitError
        If the grid would not fit in memory.
    WorkspaceError
        If part of the disc is not reachable (the measure of an unreachable attitude is
        meaningless), naming the first such attitude.
    """
    geom = _geometry_of(mechanism)
    if not 0.0 < beta_max < math.pi / 2:
        raise InputError(f"beta_max must lie in (0, 90) deg, got {math.degrees(beta_max)!r} deg")
    check_samples(float(n_alpha) * float(n_beta), f"a {int(n_alpha)} x {int(n_beta)} grid of minimum_in_disc")
    fns = measure_functions(geom)
    a = np.linspace(0.0, 2 * np.pi, int(n_alpha), endpoint=False)
    b = np.linspace(0.0, beta_max, int(n_beta))
    A, Bt = np.meshgrid(a, b)
    u = attitude.euler_to_chart(A, Bt).reshape(-1, 2)
    _check_reachable(fns, u)
    mu = np.asarray(fns.measure(u.T)).ravel()
    k = int(np.argmin(mu))
    # Polish in polar coordinates: the disc is then a simple bound on beta, which Ipopt honours
    # exactly with bound_relax_factor = 0 (the minimum usually sits on the rim).
    p = ca.SX.sym("p", 2)
    n_ax = euler_axis(p[0], p[1])
    solver = ca.nlpsol("mu_min", "ipopt", {"x": p, "f": fns.measure(ca.vertcat(n_ax[0], n_ax[1]))},
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                        "ipopt.tol": 1e-14, "ipopt.bound_relax_factor": 0.0})
    sol = call_solver(solver, x0=[A.ravel()[k], Bt.ravel()[k]], lbx=[-np.inf, 0.0], ubx=[np.inf, beta_max])
    pa, pb = np.asarray(sol["x"]).ravel()
    best = attitude.euler_to_chart(pa, min(max(pb, 0.0), beta_max))
    if not np.isfinite(best).all() or float(fns.measure(best)) > mu[k]:
        best = u[k]  # the polish failed; keep the grid sample rather than report a worse point
    _check_reachable(fns, best[None, :])
    al, be = attitude.chart_to_euler(best)
    return MinimumResult(mu=float(fns.measure(best)), alpha=float(al), beta=float(be), u=best,
                         grid_mu=float(mu[k]))


@dataclass(frozen=True)
class NearestSingularity:
    """First singular attitude met along rays from home, per precession angle.

    Parameters
    ----------
    alpha : numpy.ndarray, shape (n,)
        Precession of each ray [rad].
    beta : numpy.ndarray, shape (n,)
        Nutation of the first singularity on each ray [rad].
    kind : numpy.ndarray of str, shape (n,)
        ``"direct"`` (det J_t changes sign), ``"inverse"`` (bar 2 or 3 margin reaches 0) or
        ``"bar1_fold"`` (bar 1 margin reaches 0).
    """

    alpha: np.ndarray
    beta: np.ndarray
    kind: np.ndarray

    def closest(self) -> tuple[float, float, str]:
        """The singularity closest to home over all rays.

        Returns
        -------
        tuple of (float, float, str)
            (alpha [rad], beta [rad], kind).
        """
        i = int(np.argmin(self.beta))
        return float(self.alpha[i]), float(self.beta[i]), str(self.kind[i])


def nearest_singularity(mechanism, *, n_alpha: int = 720, n_beta: int = 400) -> NearestSingularity:
    """For each precession angle, the smallest beta where the ray from home meets the singular set.

    A grid of ``n_beta`` steps up to 89 deg, then 60 bisections on each ray.

    Parameters
    ----------
    mechanism : Mechanism or Geometry
        The mechanism, or its geometry.
    n_alpha : int, optional
        Number of rays, evenly spaced in [0, 2 pi) (default 720).
    n_beta : int, optional
        Grid steps along each ray (default 400).

    Returns
    -------
    NearestSingularity
        Per ray: alpha, beta [rad] and the kind of the first singularity.

    Raises
    ------
    InputError
        If some ray meets no singularity below 89 deg.
    """
    geom = _geometry_of(mechanism)
    fns = measure_functions(geom)
    a = np.linspace(0.0, 2 * np.pi, int(n_alpha), endpoint=False)
    home = float(np.sign(np.linalg.det(tangent_jacobian(geom, np.zeros(2)))))

    def state(al, be):
        """Per point: 0 regular, 1 direct, 2 inverse, 3 bar1 (the first failing test wins)."""
        u = attitude.euler_to_chart(al, be).reshape(-1, 2)
        m = np.asarray(fns.margins(u.T)).T
        with np.errstate(invalid="ignore", divide="ignore"):
            Jt = np.asarray(fns.tangent_jacobian(u.T)).reshape(2, -1, 2).transpose(1, 0, 2)
            det = np.linalg.det(Jt)
        code = np.zeros(u.shape[0], dtype=int)
        code[np.sign(det) * home <= 0] = 1
        code[np.min(m[:, 1:], axis=1) <= 0] = 2
        code[m[:, 0] <= 0] = 3
        return code.reshape(np.shape(al))

    b = np.linspace(0.0, math.radians(89.0), int(n_beta))
    A, Bt = np.meshgrid(a, b, indexing="ij")
    codes = state(A, Bt)
    hit = np.argmax(codes != 0, axis=1)
    if np.any(hit == 0):
        raise InputError("nearest_singularity: some ray meets no singularity below 89 deg")
    lo, hi = b[hit - 1].copy(), b[hit].copy()
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        bad = state(a, mid) != 0
        hi = np.where(bad, mid, hi)
        lo = np.where(bad, lo, mid)
    names = np.array(["regular", "direct", "inverse", "bar1_fold"])
    return NearestSingularity(alpha=a, beta=hi, kind=names[state(a, hi)])

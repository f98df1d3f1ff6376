"""The singularity measure over the workspace: maps, the smallest value in a disc, the nearest singularity.

:func:`measure_map` samples mu (:mod:`thrustvec_opt.analysis.singularity_measure`) on a grid of
tilt vectors (for :func:`thrustvec_opt.plotting.plot_measure_map`), :func:`minimum_in_disc` finds
its smallest value over beta <= beta_max (the paper's 36.6 deg by default) and
:func:`nearest_singularity` the first singular attitude along every ray from home, with its kind.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..model.geometry import Geometry
from ..model.geometry import geometry_of as _geometry_of
from ..model.symbolic import euler_axis
from ..util.interrupt import call_solver
from ..util.resources import check_memory, check_samples, progress_bar
from .singularity_measure import check_reachable, measure_functions, tangent_jacobian

__all__ = ["MeasureMap", "check_map_grid", "measure_map", "MinimumResult", "minimum_in_disc", "PAPER_BETA_MAX",
           "NearestSingularity", "nearest_singularity"]

#: The paper's stated largest nutation (Section 6.1) [rad].
PAPER_BETA_MAX = math.radians(36.6)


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
        Show progress; None (default): when the map is expected to take more than ~2 s (n >~ 460;
        :func:`~thrustvec_opt.util.resources.progress_bar`).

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
    with progress_bar(total=n, desc="singularity map", unit="row", expected_seconds=nodes * _MAP_SECONDS_PER_NODE,
                      progress=progress) as bar:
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
    check_reachable(fns, u)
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
    check_reachable(fns, best[None, :])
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

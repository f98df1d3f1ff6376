"""Workspace boundary beta_max(alpha) under the named constraints of :mod:`.constraints`.

For a precession alpha the thrust direction moves from home along the great-circle ray
u(beta) = sin(beta) (cos alpha, sin alpha) of the axis chart. beta_max(alpha) is the first
beta at which an enabled constraint g_k >= 0 becomes active, i.e. the largest beta reachable
from home along the ray, and the constraint that is active there.

Method (exact expressions, no grid answer):

1. bracket: the ray is sampled every ``bracket_step`` (default 1 deg), vectorised over all
   alphas, stopping per alpha at the first sample where some g_k < 0 (or is undefined);
2. root: for every constraint that is negative at the upper bracket end, a bracketed Newton
   iteration on the exact CasADi expression g_k(alpha, beta) and its AD derivative
   d g_k / d beta (bisection whenever a Newton step leaves the bracket), batched over all
   (alpha, k) pairs; the smallest root wins and names the active constraint. Constraints that
   are undefined at the bracket end (a bar beyond closure) are re-examined at that root.
3. the inscribed cone min_alpha beta_max is refined from the sampled minimum by Newton on
   {g_k = 0, d g_k / d alpha = 0} (a smooth minimum of one constraint's boundary arc) or on
   {g_k = 0, g_j = 0} (a corner where the active constraint switches).

Assumption (stated, and checked in the tests against a dense scan): no constraint is
violated and satisfied again within one bracket step along a ray; a violation narrower than
``bracket_step`` could be missed. Results are accurate to ~1e-12 rad otherwise.

The reachable solid angle of thrust directions is that of the star-shaped region
{beta <= beta_max(alpha)} on the unit sphere: Omega = int_0^{2 pi} (1 - cos beta_max) d alpha
[sr] (trapezoidal rule on the periodic grid).
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, InputError, InputTypeError, WorkspaceError
from ..model.attitude import real_array, real_scalar
from ..model.geometry import Geometry, geometry_of
from ..util.fileio import atomic_write_csv
from ..util.resources import check_memory, progress_bar, round_up
from .constraints import ConstraintSet, DeviceLimits, default_constraints

__all__ = ["WorkspaceBoundary", "RayFunctions", "ray_functions", "beta_max", "workspace_boundary",
           "check_resolution", "BETA_LIMIT_NAME"]

#: Name reported as "active" where no constraint binds below the chart's limit ``beta_limit``.
BETA_LIMIT_NAME = "beta_limit"
#: How far below a boundary root [rad] the constraints undefined beyond it are re-checked: well
#: above the roots' rounding (~1e-16 rad), well below their stated accuracy (~1e-12 rad).
_RECHECK_INSET = 1e-13


class RayFunctions:
    """Compiled functions of a :class:`ConstraintSet` along rays u = sin b (cos a, sin a).

    * ``g(alpha, beta) -> g`` (k x 1)
    * ``g_db(alpha, beta) -> (g, dg/dbeta)`` (k x 1 each) [unit / rad]
    * ``g_grad(alpha, beta) -> (g, dg/dalpha, dg/dbeta)``
    * ``g_hess(alpha, beta) -> (d2g/dalpha2, d2g/dalpha dbeta)`` (k x 1 each)

    All accept 1xN rows of alpha, beta [rad].

    Parameters
    ----------
    constraints : ConstraintSet
        The enabled constraints; its ``names`` are kept as ``names``.
    """

    def __init__(self, constraints: ConstraintSet):
        a = ca.SX.sym("alpha")
        b = ca.SX.sym("beta")
        u = ca.vertcat(ca.sin(b) * ca.cos(a), ca.sin(b) * ca.sin(a))
        g = constraints.expressions(u)
        ga = ca.jacobian(g, a)
        gb = ca.jacobian(g, b)
        self.names = constraints.names
        self.g = ca.Function("ray_g", [a, b], [g], ["alpha", "beta"], ["g"])
        self.g_db = ca.Function("ray_g_db", [a, b], [g, gb], ["alpha", "beta"], ["g", "dg_dbeta"])
        self.g_grad = ca.Function("ray_g_grad", [a, b], [g, ga, gb], ["alpha", "beta"], ["g", "dg_dalpha", "dg_dbeta"])
        self.g_hess = ca.Function("ray_g_hess", [a, b], [ca.jacobian(ga, a), ca.jacobian(ga, b)],
                                  ["alpha", "beta"], ["d2g_dalpha2", "d2g_dalpha_dbeta"])


@functools.lru_cache(maxsize=32)
def _ray_functions_cached(geometry: Geometry, limits: DeviceLimits) -> RayFunctions:
    return RayFunctions(default_constraints(geometry, limits, check_home=False))


def ray_functions(constraints: ConstraintSet) -> RayFunctions:
    """The :class:`RayFunctions` of a constraint set, cached per (geometry, limits).

    Parameters
    ----------
    constraints : ConstraintSet
        The constraint set.

    Returns
    -------
    RayFunctions
        Shared between sets of equal geometry and limits.
    """
    return _ray_functions_cached(constraints.geometry, constraints.limits)


def _rows(fn, *args):
    out = fn(*[np.asarray(x, dtype=float)[None, :] for x in args])
    if not isinstance(out, (tuple, list)):
        out = (out,)
    return [o.full() for o in out]  # DM.full() is much faster than np.asarray(DM)


def _bracket(rf: RayFunctions, alpha, step, beta_limit):
    """Per alpha: (lo, hi) with all g >= 0 at lo and some g < 0 or undefined at hi.

    hi = NaN where the ray stays feasible up to ``beta_limit``.
    """
    n = alpha.size
    lo = np.zeros(n)
    hi = np.full(n, np.nan)
    grid = np.arange(step, beta_limit, step)
    grid = np.append(grid, beta_limit) if grid.size == 0 or grid[-1] < beta_limit else grid
    todo = np.arange(n)
    # Evaluate a few samples per ray at a time so that most rays stop early.
    chunk = 4
    for j0 in range(0, grid.size, chunk):
        if todo.size == 0:
            break
        betas = grid[j0:j0 + chunk]
        A = np.repeat(alpha[todo], betas.size)
        B = np.tile(betas, todo.size)
        (g,) = _rows(rf.g, A, B)
        ok = np.all(g >= 0.0, axis=0).reshape(todo.size, betas.size)  # NaN counts as violated
        failed = ~np.all(ok, axis=1)
        first = np.argmin(ok, axis=1)
        idx = todo[failed]
        hi[idx] = betas[first[failed]]
        lo_j = j0 + first[failed] - 1
        lo[idx] = np.where(lo_j >= 0, grid[np.maximum(lo_j, 0)], 0.0)
        todo = todo[~failed]
    return lo, hi


def _newton_roots(rf: RayFunctions, alpha, k, lo, hi, tol=1e-13, max_iter=100):
    """Bracketed Newton for g_k(alpha, beta) = 0 on [lo, hi], g_k(lo) >= 0 > g_k(hi).

    Vectorised over the pairs (alpha[i], k[i]); returns the root [rad] (to ``tol``).
    """
    m = alpha.size
    cols = np.arange(m)
    glo = _rows(rf.g, alpha, lo)[0][k, cols]
    ghi = _rows(rf.g, alpha, hi)[0][k, cols]
    x = np.where(np.isfinite(ghi) & (glo - ghi > 0), lo + glo * (hi - lo) / np.where(glo - ghi > 0, glo - ghi, 1.0),
                 0.5 * (lo + hi))
    x = np.clip(x, lo, hi)
    active = np.ones(m, dtype=bool)
    for _ in range(max_iter):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        g, dg = _rows(rf.g_db, alpha[idx], x[idx])
        gi = g[k[idx], np.arange(idx.size)]
        di = dg[k[idx], np.arange(idx.size)]
        feasible = gi >= 0.0
        lo[idx] = np.where(feasible, x[idx], lo[idx])
        hi[idx] = np.where(feasible, hi[idx], x[idx])
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = x[idx] - gi / di
        # A converged Newton step is accepted as is: it may land on the bracket end just set.
        converged = np.isfinite(xn) & ((np.abs(xn - x[idx]) <= tol) | (gi == 0.0))
        bad = ~converged & (~np.isfinite(xn) | (xn <= lo[idx]) | (xn >= hi[idx]))
        xn = np.where(bad, 0.5 * (lo[idx] + hi[idx]), xn)
        done = converged | (hi[idx] - lo[idx] <= tol)
        x[idx] = xn
        active[idx[done]] = False
    if np.any(active):
        i = int(np.flatnonzero(active)[0])
        raise ConvergenceError(f"boundary root of constraint {rf.names[k[i]]!r} "
                               f"at alpha={math.degrees(alpha[i]):.6g} deg "
                               f"did not converge: bracket [{lo[i]:.6g}, {hi[i]:.6g}] rad",
                               residual=float(hi[i] - lo[i]), index=i)
    return x


def beta_max(constraints: ConstraintSet, alpha, *, bracket_step: float = math.radians(1.0),
             beta_limit: float = math.radians(89.0)) -> tuple[np.ndarray, np.ndarray]:
    """Largest nutation reachable from home along each ray alpha, and the active constraint.

    Parameters
    ----------
    constraints : ConstraintSet
        The enabled constraints (see :func:`~thrustvec_opt.analysis.constraints.default_constraints`).
    alpha : array_like
        Precession angles [rad], any shape.
    bracket_step : float, optional
        Sampling step of the bracketing phase along each ray [rad], in (0, 10 deg] (default
        1 deg; see the module docstring).
    beta_limit : float, optional
        Upper end of the search [rad], in (0, 90 deg) (the chart's edge; default 89 deg); where
        nothing binds below it, beta_max = beta_limit and the active name is
        :data:`BETA_LIMIT_NAME`.

    Returns
    -------
    beta_max : numpy.ndarray
        Largest reachable nutation [rad], shape of ``alpha``.
    active : numpy.ndarray of str (object dtype)
        Name of the active constraint there, shape of ``alpha``.

    Raises
    ------
    InputTypeError
        If ``constraints`` is not a ConstraintSet or ``alpha`` is not real numbers.
    WorkspaceError
        If ``alpha`` is not finite (or, never expected, no constraint is defined at a bracket end).
    InputError
        If ``bracket_step`` or ``beta_limit`` is out of its range.
    HomeInfeasibleError
        If the home pose violates an enabled constraint.
    ConvergenceError
        If the boundary search does not settle on an active constraint.
    """
    if not isinstance(constraints, ConstraintSet):
        raise InputTypeError(f"constraints must be a ConstraintSet, got {type(constraints).__name__}")
    a = real_array("alpha", alpha).astype(float, copy=False)
    if not np.all(np.isfinite(a)):
        raise WorkspaceError("alpha must be finite")
    bracket_step = real_scalar("bracket_step", bracket_step)
    beta_limit = real_scalar("beta_limit", beta_limit)
    if not 0.0 < bracket_step <= math.radians(10.0):
        raise InputError(f"bracket_step must be in (0, 10 deg], got {math.degrees(bracket_step):.6g} deg")
    if not 0.0 < beta_limit < math.pi / 2:
        raise InputError(f"beta_limit must be in (0, 90 deg), got {math.degrees(beta_limit):.6g} deg")
    constraints.check_home()
    rf = ray_functions(constraints)
    shape = a.shape
    a = a.ravel()
    n = a.size
    k_all = len(rf.names)
    lo, hi = _bracket(rf, a, bracket_step, beta_limit)
    result = np.full(n, beta_limit)
    active = np.full(n, BETA_LIMIT_NAME, dtype=object)
    todo = np.flatnonzero(np.isfinite(hi))
    lo_t, hi_t = lo[todo], hi[todo]
    for _ in range(k_all + 1):
        if todo.size == 0:
            break
        (g_hi,) = _rows(rf.g, a[todo], hi_t)
        crossing = np.isfinite(g_hi) & (g_hi < 0.0)  # k x m
        kk, cc = np.nonzero(crossing)
        if kk.size == 0:
            # Only undefined constraints at hi: impossible while assembly_* stay finite.
            i = int(todo[0])
            raise WorkspaceError(f"no constraint defined at the bracket end beta={math.degrees(hi_t[0]):.6g} deg "
                                 f"for alpha={math.degrees(a[i]):.6g} deg", branch="bracket", index=i)
        roots = _newton_roots(rf, a[todo][cc], kk, lo_t[cc].copy(), hi_t[cc].copy())
        best = np.full(todo.size, np.inf)
        best_k = np.zeros(todo.size, dtype=int)
        order = np.lexsort((roots, cc))  # per column, smallest root first
        first = order[np.r_[True, cc[order][1:] != cc[order][:-1]]]
        best[cc[first]] = roots[first]
        best_k[cc[first]] = kk[first]
        # Constraints undefined at hi (bar beyond closure) are defined below the new bound:
        # re-check them just inside it; any that is negative (or still undefined) there
        # crosses below it. Not at the root itself: a root of an assembly constraint may land
        # a rounding error outside closure (g = -2e-17), where the constraints built on that
        # bar's square root are NaN, and re-searching up to the same root would never end.
        undefined = ~np.isfinite(g_hi)
        inside = np.maximum(best - _RECHECK_INSET, lo_t)
        (g_new,) = _rows(rf.g, a[todo], inside)
        again = np.any(undefined & ~(g_new >= 0.0), axis=0)
        done = ~again
        result[todo[done]] = best[done]
        active[todo[done]] = np.asarray(rf.names, dtype=object)[best_k[done]]
        todo, lo_t, hi_t = todo[again], lo_t[again], inside[again]
    if todo.size:
        raise ConvergenceError("the boundary search did not settle on an active constraint", residual=float("nan"),
                               index=int(todo[0]))
    return result.reshape(shape), active.reshape(shape)


def _refine_minimum(rf: RayFunctions, alpha, beta, active, i, tol=1e-13):
    """Newton refinement of the inscribed cone at sample i; returns (alpha, beta, name) or None."""
    n = alpha.size
    names = list(rf.names)
    im, ip = (i - 1) % n, (i + 1) % n
    step_m = (alpha[i] - alpha[im]) % (2 * np.pi)
    step_p = (alpha[ip] - alpha[i]) % (2 * np.pi)
    if active[i] == BETA_LIMIT_NAME:
        return None
    k = names.index(active[i])
    other = {active[im], active[ip]} - {active[i], BETA_LIMIT_NAME}
    j = names.index(sorted(other)[0]) if other else None
    x = np.array([alpha[i], beta[i]])
    for _ in range(50):
        g, ga, gb = (v[:, 0] for v in _rows(rf.g_grad, x[:1], x[1:]))
        if j is None:
            gaa, gab = (v[:, 0] for v in _rows(rf.g_hess, x[:1], x[1:]))
            F = np.array([g[k], ga[k]])
            J = np.array([[ga[k], gb[k]], [gaa[k], gab[k]]])
        else:
            F = np.array([g[k], g[j]])
            J = np.array([[ga[k], gb[k]], [ga[j], gb[j]]])
        try:
            dx = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        x = x + dx
        if not np.all(np.isfinite(x)):
            return None
        if np.max(np.abs(dx)) <= tol:
            break
    else:
        return None
    # Accept only a point between the neighbouring samples where every constraint holds.
    da = (x[0] - alpha[i] + np.pi) % (2 * np.pi) - np.pi
    if not -step_m - 1e-12 <= da <= step_p + 1e-12 or x[1] > beta[i] + 1e-12:
        return None
    (g,) = _rows(rf.g, x[:1], x[1:])
    if np.min(g) < -1e-9:
        return None
    return float(x[0] % (2 * np.pi)), float(x[1]), names[k] if j is None else f"{names[k]}+{names[j]}"


@dataclass(frozen=True)
class WorkspaceBoundary:
    """The boundary beta_max(alpha) of the reachable thrust directions (SI: radians, sr).

    The result of :func:`workspace_boundary`; the constructor's parameters are the attributes.

    Parameters
    ----------
    alpha, beta_max : ndarray [N]
        Precession samples and the largest nutation reachable from home along each [rad].
    active : tuple[str, ...]
        Active constraint at each sample (``"beta_limit"`` where none binds).
    inscribed_cone : float
        min over alpha of beta_max [rad] (the paper's "maximum nutation angle"), refined
        between samples by Newton on the exact expressions.
    inscribed_alpha : float
        Precession where it occurs [rad].
    inscribed_active : str
        Constraint(s) active there (``"a+b"`` at a corner of two).
    solid_angle : float
        Reachable solid angle of thrust directions [sr] (2 pi sr = a hemisphere).
    constraint_names : tuple[str, ...]
        The enabled constraints.
    geometry : Geometry
        The geometry.
    limits : DeviceLimits
        The constraint parameters.
    """

    alpha: np.ndarray
    beta_max: np.ndarray
    active: tuple
    inscribed_cone: float
    inscribed_alpha: float
    inscribed_active: str
    solid_angle: float
    constraint_names: tuple
    geometry: Geometry = field(repr=False)
    limits: DeviceLimits = field(repr=False)

    def summary(self) -> dict:
        """Inscribed cone, solid angle and per-constraint share of the boundary (degrees, sr).

        Returns
        -------
        dict
            ``geometry`` (name), ``inscribed_cone_deg``, ``inscribed_alpha_deg`` [deg],
            ``inscribed_active``, ``beta_max_max_deg`` [deg], ``solid_angle_sr`` [sr],
            ``solid_angle_fraction_of_hemisphere``, ``active_share`` (name -> fraction of samples),
            ``constraints`` (list of names); JSON-serialisable.
        """
        counts = {}
        for name in self.active:
            counts[name] = counts.get(name, 0) + 1
        return {
            "geometry": self.geometry.name,
            "inscribed_cone_deg": math.degrees(self.inscribed_cone),
            "inscribed_alpha_deg": math.degrees(self.inscribed_alpha),
            "inscribed_active": self.inscribed_active,
            "beta_max_max_deg": float(np.degrees(np.max(self.beta_max))),
            "solid_angle_sr": self.solid_angle,
            "solid_angle_fraction_of_hemisphere": self.solid_angle / (2 * math.pi),
            "active_share": {k: v / len(self.active) for k, v in sorted(counts.items())},
            "constraints": list(self.constraint_names),
        }

    def to_dict(self) -> dict:
        """:meth:`summary` plus the boundary samples (degrees).

        Returns
        -------
        dict
            The summary and ``boundary``: ``alpha_deg``, ``beta_max_deg`` [deg] and ``active``
            lists.
        """
        out = self.summary()
        out["boundary"] = {"alpha_deg": np.degrees(self.alpha).tolist(),
                           "beta_max_deg": np.degrees(self.beta_max).tolist(),
                           "active": list(self.active)}
        return out

    def to_csv(self, path) -> None:
        """Write the boundary as CSV (atomically: temp file + rename).

        Columns: alpha_deg, beta_max_deg, alpha_rad, beta_max_rad, active. ``#`` comment
        lines at the top give the geometry, inscribed cone and solid angle.

        Parameters
        ----------
        path : str or pathlib.Path
            Target file.

        Raises
        ------
        OutputPathError
            If ``path`` is a folder or a read-only file.
        """
        s = self.summary()
        comments = [f"thrustvec workspace boundary; geometry {json.dumps(self.geometry.to_dict())}",
                    f"inscribed_cone_deg={s['inscribed_cone_deg']:.12g} at alpha_deg={s['inscribed_alpha_deg']:.12g} "
                    f"({s['inscribed_active']}); solid_angle_sr={self.solid_angle:.12g}"]
        atomic_write_csv(path, ["alpha_deg", "beta_max_deg", "alpha_rad", "beta_max_rad", "active"],
                         ([f"{math.degrees(a):.10f}", f"{math.degrees(b):.12f}", f"{a:.15g}", f"{b:.15g}", name]
                          for a, b, name in zip(self.alpha, self.beta_max, self.active)), comments=comments)


#: Precession samples solved together: bounds the solver's working memory (~7 kB per sample
#: in a batch, ~30 MB) and sets the progress bar's granularity (~2 s per block).
_BLOCK = 4096
#: Memory per precession sample that stays [bytes]: alpha, beta_max, the active name and the
#: figure/CSV built from them (`workspace --resolution 0.004`, 90000 samples: 126 MB peak against
#: 103 MB for 36 samples, so < 300 B each; with slack).
_BYTES_PER_SAMPLE = 400
#: CPU time per precession sample [s] (measured ~0.55 ms on the paper geometry), for progress.
_SECONDS_PER_SAMPLE = 5.5e-4


def check_resolution(resolution: float) -> int:
    """Number of precession samples of a boundary at ``resolution``, checked against the memory.

    Parameters
    ----------
    resolution : float
        Precession step [rad], in (0, 10 deg].

    Returns
    -------
    int
        round(2 pi / resolution).

    Raises
    ------
    InputTypeError
        If ``resolution`` is not one real number (a string, complex, an array ...).
    InputError
        If ``resolution`` is out of range.
    ResourceLimitError
        Before allocating, when the samples would not fit in memory, naming the finest
        resolution that would.
    """
    resolution = real_scalar("resolution", resolution)
    if not 0.0 < resolution <= math.radians(10.0):
        raise InputError(f"resolution must be in (0, 10 deg], got {math.degrees(resolution):.6g} deg")
    n = 2 * math.pi / resolution
    working = _BLOCK * 8e3
    check_memory(n * _BYTES_PER_SAMPLE + working,
                 f"a workspace boundary at resolution {math.degrees(resolution):.3g} deg ({n:.3g} precession samples)",
                 lambda budget: f"a resolution >= {round_up(360.0 * _BYTES_PER_SAMPLE / (budget - working)):g} deg")
    return int(round(n))


def workspace_boundary(geometry, limits: DeviceLimits | None = None, *,
                       resolution: float = math.radians(0.1), bracket_step: float = math.radians(1.0),
                       beta_limit: float = math.radians(89.0), progress: bool | None = None) -> WorkspaceBoundary:
    """The boundary over alpha in [0, 2 pi) every ``resolution``.

    The samples are solved in blocks of 4096 (bounded working memory).

    Parameters
    ----------
    geometry : Geometry or Mechanism
        The device (a Mechanism's geometry is used).
    limits : DeviceLimits, optional
        Constraint parameters; default :class:`DeviceLimits`.
    resolution : float, optional
        Precession step [rad], in (0, 10 deg] (default 0.1 deg).
    bracket_step : float, optional
        Bracketing step along each ray [rad] (default 1 deg; see :func:`beta_max`).
    beta_limit : float, optional
        Upper end of the search [rad] (default 89 deg).
    progress : bool or None, optional
        Show progress; None (default): when the work is expected to take more than ~2 s
        (:func:`~thrustvec_opt.util.resources.progress_bar`).

    Returns
    -------
    WorkspaceBoundary
        Samples, active constraints, inscribed cone and solid angle.

    Raises
    ------
    HomeInfeasibleError
        Naming the constraint, if the home pose violates an enabled constraint.
    ResourceLimitError
        Before any work, for a resolution whose samples would not fit in memory (~400 B per
        sample; 0.001 deg: 360000 samples, ~3 min).
    InputTypeError
        If ``resolution``, ``bracket_step`` or ``beta_limit`` is not one real number.
    InputError
        If one of them is out of range (checked before any work).
    """
    n = check_resolution(resolution)
    # checked before the first block of work, as the resolution is
    bracket_step = real_scalar("bracket_step", bracket_step)
    beta_limit = real_scalar("beta_limit", beta_limit)
    geometry = geometry_of(geometry)
    cs = default_constraints(geometry, limits)
    alpha = np.arange(n) * (2 * math.pi / n)
    beta = np.empty(n)
    active = np.empty(n, dtype=object)
    with progress_bar(total=n, desc="workspace boundary", unit="alpha", expected_seconds=n * _SECONDS_PER_SAMPLE,
                      progress=progress) as bar:
        for s in range(0, n, _BLOCK):
            beta[s:s + _BLOCK], active[s:s + _BLOCK] = beta_max(cs, alpha[s:s + _BLOCK], bracket_step=bracket_step,
                                                              beta_limit=beta_limit)
            bar.update(min(_BLOCK, n - s))
    i = int(np.argmin(beta))
    refined = _refine_minimum(ray_functions(cs), alpha, beta, active, i)
    if refined is None:
        a_min, b_min, name_min = float(alpha[i]), float(beta[i]), str(active[i])
    else:
        a_min, b_min, name_min = refined
    solid = float(np.mean(1.0 - np.cos(beta)) * 2 * math.pi)
    return WorkspaceBoundary(alpha=alpha, beta_max=beta, active=tuple(str(x) for x in active),
                             inscribed_cone=b_min, inscribed_alpha=a_min, inscribed_active=name_min,
                             solid_angle=solid, constraint_names=cs.names, geometry=geometry, limits=cs.limits)

"""Design optimisation: the geometry that maximises the inscribed cone (or the solid angle).

Formulation (SI; ``docs/design.md`` explains it with measured results). Decision variables
are the chosen free geometry parameters p (any of :data:`FREE_PARAMETERS`, each with bounds,
scaled to z in [0, 1]^m for IPOPT) and the objective's own variables:

* ``"cone"``: the half-angle c of a cone about the home axis in which every thrust direction
  is reachable from home::

      max_{p, c}  c   s.t.  g_k(u(alpha_j, f c); p) >= 0   for all enabled k, j and f in F,
                            g_k(0; p) >= 0                   (home),

  with u(alpha, beta) = sin(beta) (cos alpha, sin alpha) the axis chart and F = (1/3, 2/3, 1)
  (the rim plus two inner rings, so a design whose rays leave and re-enter the feasible set
  is not rewarded: the workspace solver measures the boundary as the *first* violation from
  home). The constraint "for every alpha" is semi-infinite; it is discretised on a set A of
  precession angles (every ``alpha_step``) and refined by an exchange (cutting-plane) loop:
  after each IPOPT solve the exact workspace solver
  (:func:`~thrustvec_opt.analysis.workspace.workspace_boundary`) measures the optimum's inscribed
  cone; if it is smaller than c, the precessions of the sampled boundary's local minima
  below c are added to A and the NLP is solved again, warm-started from the last optimum
  with c reset to the verified (hence feasible) cone. The loop stops when c exceeds the
  verified cone by at most ``tol``. The NLP on a finite A is a relaxation, so its c bounds
  the verified cone from above at the same p.

* ``"solid_angle"``: the reachable solid angle Omega = int (1 - cos beta_max(alpha)) d alpha
  [sr], with one variable b_j per ray of a uniform grid A (``alpha_step``)::

      max_{p, b}  (2 pi / N) sum_j (1 - cos b_j)   s.t.  g_k(u(alpha_j, f b_j); p) >= 0,
                                                         g_k(0; p) >= 0.

  The reported value is the workspace solver's Omega of the optimum (0.1 deg rays); the
  NLP's rectangle-rule estimate is kept beside it.

The constraints are :func:`~thrustvec_opt.analysis.constraints.parametric_expressions` with the
geometry as CasADi symbols, so IPOPT gets exact first and second derivatives (AD) with
respect to both the attitude and the design. Their units differ (m, rad, 1) but each is a
first-order distance to its limit; IPOPT's gradient-based scaling handles the rest.

One run finds one local optimum; :mod:`.multistart` runs it from many starts.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..analysis.constraints import (
    PARAMETER_KEYS,
    DeviceLimits,
    constraint_names,
    default_constraints,
    geometry_values,
    parametric_expressions,
)
from ..analysis.workspace import WorkspaceBoundary, beta_max, check_resolution, workspace_boundary
from ..errors import DesignSpaceError, GeometryError, InputError, InputTypeError
from ..model.geometry import Geometry
from ..util.interrupt import call_solver
from ..util.resources import progress_bar

__all__ = [
    "ALPHA_STEP_RANGE",
    "FREE_PARAMETERS",
    "OBJECTIVES",
    "RINGS",
    "ActiveConstraint",
    "DesignSpaceError",
    "OptimisationResult",
    "check_design_space",
    "optimise_design",
]

#: Geometry fields that may be free in an optimisation (metres).
FREE_PARAMETERS = PARAMETER_KEYS
#: Accepted spacing of the initial precession set [rad]: 0.5 to 60 deg (720 to 6 samples).
ALPHA_STEP_RANGE = (math.radians(0.5), math.radians(60.0))
#: Objectives selectable by name (see the module docstring).
OBJECTIVES = ("cone", "solid_angle")
#: Fractions of the rim nutation at which the constraints are imposed along every ray.
RINGS = (1.0 / 3.0, 2.0 / 3.0, 1.0)

_BETA_LIMIT = math.radians(89.0)  # the workspace solver's default search limit


@dataclass(frozen=True)
class ActiveConstraint:
    """A constraint that binds at the optimum.

    The constructor's parameters are the attributes.

    Parameters
    ----------
    name : str
        Constraint name (:mod:`.constraints`), or ``"bound:<param>=lower|upper"`` for a
        parameter bound.
    alpha, beta : float
        Precession and nutation where it binds [rad] (NaN for a bound; beta = 0 at home).
    value : float
        g there (in the constraint's unit; ~0).
    multiplier : float
        IPOPT's Lagrange multiplier (>= 0: the objective's gain per unit relaxation).
    """

    name: str
    alpha: float
    beta: float
    value: float
    multiplier: float


@dataclass(frozen=True)
class OptimisationResult:
    """The outcome of :func:`optimise_design` (SI: metres, radians, steradians).

    The constructor's parameters are the attributes.

    Parameters
    ----------
    geometry : Geometry
        The optimal geometry (free parameters changed, the rest as in ``start``).
    start : Geometry
        The starting geometry (free values clipped into their bounds).
    objective : str
        ``"cone"`` or ``"solid_angle"``.
    value : float
        The objective of ``geometry`` measured by the workspace solver (``verification``):
        its inscribed cone [rad] or reachable solid angle [sr].
    start_value : float
        The same for ``start``.
    nlp_value : float
        The last NLP's objective on its discretisation (cone c [rad] or rectangle-rule Omega [sr]).
    free : dict
        name -> (lower, upper) bounds [m].
    active : tuple of ActiveConstraint
        Constraints (and bounds) binding at the optimum, largest multiplier first.
    status : str
        IPOPT's return status of the last solve (``"Solve_Succeeded"`` when it converged).
    success : bool
        IPOPT succeeded and the verification agrees (``"cone"``: gap <= tol;
        ``"solid_angle"``: ray_gap <= 1e-6 rad).
    iterations : int
        IPOPT iterations of the last solve.
    total_iterations : int
        IPOPT iterations of all rounds.
    rounds : int
        NLP solves of the exchange loop.
    gap : float
        nlp_value - value (>= 0 up to IPOPT's tolerance for ``"cone"``; for
        ``"solid_angle"`` the difference of the N-ray rectangle rule and the 0.1-deg boundary).
    ray_gap : float
        ``"solid_angle"`` only (NaN otherwise): max_j |b_j - beta_max(alpha_j)| [rad] against
        the exact ray solver on the optimum (success requires <= 1e-6 rad).
    alphas : ndarray
        The final precession set A [rad].
    verification : WorkspaceBoundary
        The exact workspace boundary of ``geometry``.
    history : tuple of dict
        Per round: nlp_value, verified value, IPOPT status and iterations, alphas added.
    """

    geometry: Geometry
    start: Geometry
    objective: str
    value: float
    start_value: float
    nlp_value: float
    free: dict
    active: tuple
    status: str
    success: bool
    iterations: int
    total_iterations: int
    rounds: int
    gap: float
    ray_gap: float
    alphas: np.ndarray = field(repr=False)
    verification: WorkspaceBoundary = field(repr=False)
    history: tuple = field(repr=False)

    def summary(self) -> dict:
        """The result in mm and degrees (sr for solid angles).

        Returns
        -------
        dict
            JSON-serialisable summary (values, geometry, active constraints, IPOPT status).
        """
        angle = self.objective == "cone"
        conv = math.degrees if angle else float
        unit = "deg" if angle else "sr"
        return {
            "objective": self.objective,
            f"value_{unit}": conv(self.value),
            f"start_value_{unit}": conv(self.start_value),
            f"nlp_value_{unit}": conv(self.nlp_value),
            f"gap_{unit}": conv(self.gap),
            "inscribed_cone_deg": math.degrees(self.verification.inscribed_cone),
            "inscribed_alpha_deg": math.degrees(self.verification.inscribed_alpha),
            "inscribed_active": self.verification.inscribed_active,
            "solid_angle_sr": self.verification.solid_angle,
            "geometry_mm": {k: 1000.0 * v for k, v in geometry_values(self.geometry).items()},
            "start_mm": {k: 1000.0 * v for k, v in geometry_values(self.start).items()},
            "free_mm": {k: [1000.0 * lo, 1000.0 * hi] for k, (lo, hi) in self.free.items()},
            "active": [{"name": a.name, "alpha_deg": math.degrees(a.alpha), "beta_deg": math.degrees(a.beta),
                        "value": a.value, "multiplier": a.multiplier} for a in self.active],
            "ipopt_status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "total_iterations": self.total_iterations,
            "rounds": self.rounds,
            "ray_gap_deg": math.degrees(self.ray_gap),
            "n_alphas": int(self.alphas.size),
        }


# ---------------------------------------------------------------------- problem definition
def check_design_space(free: dict) -> dict:
    """The free parameters and their bounds, checked (the design space of an optimisation).

    Parameters
    ----------
    free : dict
        Free parameter name (from :data:`FREE_PARAMETERS`) -> (lower, upper) bounds [m].

    Returns
    -------
    dict
        name -> (lower, upper) as floats [m], in the order given.

    Raises
    ------
    DesignSpaceError
        Not a non-empty dict, an unknown name, bounds that are not a pair of finite numbers with
        lower < upper, an upper bound of ``stroke_min`` >= 0, a lower bound of ``stroke_max``
        <= 0, or a lower bound <= 0 of another parameter.
    """
    if not isinstance(free, dict) or not free:
        raise DesignSpaceError("free must be a non-empty dict name -> (lower, upper) [m]")
    out = {}
    for name, bounds in free.items():
        if name not in FREE_PARAMETERS:
            raise DesignSpaceError(f"unknown free parameter {name!r}; choose from {list(FREE_PARAMETERS)}",
                                   parameter=name)
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise DesignSpaceError(f"bounds of {name!r} must be a pair (lower, upper) of numbers [m], got {bounds!r}",
                                   parameter=name) from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise DesignSpaceError(f"bounds of {name!r} must be finite, got ({lo!r}, {hi!r})", parameter=name)
        if not lo < hi:
            raise DesignSpaceError(f"lower bound of {name!r} must be below its upper bound, got lower={lo!r} m "
                                   f">= upper={hi!r} m", parameter=name)
        if name in ("stroke_min",) and not hi < 0.0:
            raise DesignSpaceError(f"stroke_min must stay < 0 (home stroke 0 inside the range): upper bound "
                                   f"{hi!r} m must be < 0", parameter=name)
        elif name == "stroke_max" and not lo > 0.0:
            raise DesignSpaceError(f"stroke_max must stay > 0 (home stroke 0 inside the range): lower bound "
                                   f"{lo!r} m must be > 0", parameter=name)
        elif name not in ("stroke_min", "stroke_max") and not lo > 0.0:
            raise DesignSpaceError(f"lower bound of {name!r} must be > 0 m, got {lo!r} m", parameter=name)
        out[name] = (lo, hi)
    return out


def _start_geometry(geometry: Geometry, free: dict, limits: DeviceLimits) -> Geometry:
    changes = {k: min(max(getattr(geometry, k), lo), hi) for k, (lo, hi) in free.items()}
    try:
        start = geometry.replace(**changes)
    except GeometryError as exc:
        raise DesignSpaceError(f"starting geometry (free values clipped into their bounds: "
                               f"{ {k: v * 1000 for k, v in changes.items()} } mm) is infeasible: {exc}",
                               parameter=next(iter(free))) from exc
    try:
        default_constraints(start, limits)
    except GeometryError as exc:
        raise DesignSpaceError(f"starting geometry {start.name!r} is infeasible: {exc}",
                               parameter=getattr(exc, "constraint", None)) from exc
    return start


@functools.lru_cache(maxsize=8)
def _constraint_function(limits: DeviceLimits) -> ca.Function:
    """g(u, p): (2x1 chart point, 7x1 geometry [m] in PARAMETER_KEYS order) -> k x 1."""
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", len(PARAMETER_KEYS))
    g = parametric_expressions(u, {k: p[i] for i, k in enumerate(PARAMETER_KEYS)}, limits)
    return ca.Function("design_g", [u, p], [g], ["u", "p"], ["g"])


class _Problem:
    """The NLP of one (objective, free set, alpha set): compiled solver and bookkeeping."""

    def __init__(self, objective, geometry, free, limits, alphas, ipopt_options):
        self.objective = objective
        self.names = constraint_names(limits)
        self.free = free
        self.keys = list(free)
        self.alphas = np.asarray(alphas, dtype=float)
        k = len(self.names)
        m = len(self.keys)
        n = self.alphas.size
        G = _constraint_function(limits)
        lo = np.array([free[key][0] for key in self.keys])
        hi = np.array([free[key][1] for key in self.keys])
        self.lo, self.hi = lo, hi
        z = ca.MX.sym("z", m)
        p_free = lo + (hi - lo) * z
        base = geometry_values(geometry)
        p = ca.vertcat(*[p_free[self.keys.index(key)] if key in free else base[key] for key in PARAMETER_KEYS])
        cos_a, sin_a = np.cos(self.alphas)[None, :], np.sin(self.alphas)[None, :]
        if objective == "cone":
            c = ca.MX.sym("c")
            extra = c
            rim = [ca.repmat(f * c, 1, n) for f in RINGS]
            f_obj = -c
        else:
            b = ca.MX.sym("b", n)
            extra = b
            rim = [f * b.T for f in RINGS]
            f_obj = -(2 * math.pi / n) * ca.sum1(1 - ca.cos(b))
        U = [ca.vertcat(ca.sin(beta) * cos_a, ca.sin(beta) * sin_a) for beta in rim]
        U_all = ca.horzcat(ca.DM.zeros(2, 1), *U)
        npts = 1 + len(RINGS) * n
        g_all = G.map(npts)(U_all, ca.repmat(p, 1, npts))  # k x npts
        x = ca.vertcat(z, extra)
        nlp = {"x": x, "f": f_obj, "g": ca.reshape(g_all, k * npts, 1)}
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
                "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 500,
                # The start is feasible and close to optimal: the monotone default (mu_init 0.1)
                # first pushes far into the interior and then overshoots on the per-ray
                # solid-angle problem; the adaptive barrier update does not.
                "ipopt.mu_strategy": "adaptive"}
        opts.update({f"ipopt.{key}": v for key, v in (ipopt_options or {}).items()})
        self.solver = ca.nlpsol("design", "ipopt", nlp, opts)
        self.n_extra = 1 if objective == "cone" else n
        self.k, self.npts, self.m = k, npts, m
        # Point index -> (alpha, ring fraction): point 0 is home, then ring-major.
        self.point_alpha = np.concatenate([[np.nan], np.tile(self.alphas, len(RINGS))])
        self.point_ring = np.concatenate([[0.0], np.repeat(RINGS, n)])

    def solve(self, z0, extra0):
        lbx = np.concatenate([np.zeros(self.m), np.zeros(self.n_extra)])
        ubx = np.concatenate([np.ones(self.m), np.full(self.n_extra, _BETA_LIMIT)])
        sol = call_solver(self.solver, x0=np.concatenate([z0, np.atleast_1d(extra0)]),
                          lbx=lbx, ubx=ubx, lbg=0.0, ubg=np.inf)
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        return {"x": x, "z": x[:self.m], "extra": x[self.m:], "f": -float(sol["f"]),
                "g": np.asarray(sol["g"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel(),
                "lam_x": np.asarray(sol["lam_x"]).ravel(), "status": str(stats["return_status"]),
                "success": bool(stats["success"]), "iterations": int(stats["iter_count"])}

    def geometry_of(self, z, template: Geometry) -> Geometry:
        values = self.lo + (self.hi - self.lo) * np.clip(z, 0.0, 1.0)
        return template.replace(**{key: float(v) for key, v in zip(self.keys, values)},
                                name=f"{template.name}+optimised")

    def active(self, sol, tol=1e-8, rel=1e-6) -> tuple:
        """Constraints with g <= tol and a multiplier above ``rel`` times the largest one.

        IPOPT (tol 1e-10) leaves near-active neighbours of a binding sample at g ~ 1e-7 with
        small barrier multipliers; ``tol`` keeps those out.
        """
        lam = -sol["lam_g"]  # CasADi: negative multiplier on an active lower bound
        g = sol["g"]
        lam_x = sol["lam_x"][:self.m] / (self.hi - self.lo)  # per metre of the parameter
        scale = max(float(np.max(lam, initial=0.0)), float(np.max(np.abs(lam_x), initial=0.0)))
        if scale <= 0.0:
            return ()
        out = {}
        for idx in np.flatnonzero((lam > rel * scale) & (g <= tol)):
            kk, pt = idx % self.k, idx // self.k
            if pt == 0:
                alpha, beta = 0.0, 0.0
            else:
                alpha = float(self.point_alpha[pt])
                rim = sol["extra"][0] if self.objective == "cone" else sol["extra"][(pt - 1) % self.alphas.size]
                beta = float(self.point_ring[pt] * rim)
            key = (self.names[kk], round(alpha, 12), round(beta, 12))
            if key not in out or out[key].multiplier < lam[idx]:
                out[key] = ActiveConstraint(self.names[kk], alpha, beta, float(g[idx]), float(lam[idx]))
        for i, name in enumerate(self.keys):
            if abs(lam_x[i]) > rel * scale:
                side = "upper" if lam_x[i] > 0 else "lower"
                out[(name,)] = ActiveConstraint(f"bound:{name}={side}", float("nan"), float("nan"), 0.0,
                                                float(abs(lam_x[i])))
        return tuple(sorted(out.values(), key=lambda a: -a.multiplier))


def _angular_distance(alphas, a) -> float:
    """Smallest distance [rad] on the circle between ``a`` and the angles ``alphas``."""
    return float(np.min(np.abs((np.asarray(alphas) - a + math.pi) % (2 * math.pi) - math.pi)))


def _local_minima_below(wb: WorkspaceBoundary, level: float) -> list[float]:
    """Precessions [rad] of the sampled boundary's local minima with beta_max < level."""
    b = wb.beta_max
    is_min = (b <= np.roll(b, 1)) & (b <= np.roll(b, -1)) & (b < level)
    out = [float(a) for a in wb.alpha[is_min]]
    if wb.inscribed_cone < level:
        out.append(float(wb.inscribed_alpha))
    return out


def optimise_design(free: dict, *, objective: str = "cone", geometry: Geometry | None = None,
                    limits: DeviceLimits | None = None, alpha_step: float = math.radians(5.0),
                    resolution: float = math.radians(0.1), tol: float = 1e-7, max_rounds: int = 20,
                    ipopt_options: dict | None = None, progress: bool | None = None) -> OptimisationResult:
    """Optimise the free geometry parameters for ``objective`` (see the module docstring).

    Parameters
    ----------
    free : dict
        Free parameter name (from :data:`FREE_PARAMETERS`) -> (lower, upper) bounds [m].
        Bounds of ``stroke_min`` must be < 0, of ``stroke_max`` > 0, of the others > 0.
    objective : str
        ``"cone"`` (inscribed cone [rad]) or ``"solid_angle"`` (reachable solid angle [sr]).
    geometry : Geometry
        The base design (default ``Geometry.paper()``): fixed parameters are taken from it
        and the free ones start from its values clipped into their bounds.
    limits : DeviceLimits
        The enabled constraints and their parameters (default ``DeviceLimits()``).
    alpha_step : float
        Spacing of the initial precession set A [rad] (the rays of ``"solid_angle"``).
    resolution : float
        Precession step of the verifying workspace boundary [rad] (default 0.1 deg).
    tol : float
        Exchange-loop tolerance on nlp cone - verified cone [rad] (``"cone"`` only).
    max_rounds : int
        Maximum NLP solves of the exchange loop.
    ipopt_options : dict, optional
        Extra IPOPT options (without the ``ipopt.`` prefix).
    progress : bool, optional
        progress over the exchange rounds (each an IPOPT solve and a verification, seconds);
        None: shown (:func:`~thrustvec_opt.util.resources.progress_bar`).

    Returns
    -------
    OptimisationResult
        The verified optimum, its active constraints and the solver's record.

    Raises
    ------
    DesignSpaceError (a ValueError)
        Unknown free parameter, non-finite or inverted bounds, an unknown objective, or an
        infeasible starting geometry (names the parameter or the violated constraint).
    InputTypeError
        ``geometry`` or ``limits`` of the wrong type.
    InputError
        ``alpha_step``, ``tol`` or ``max_rounds`` out of range.
    """
    if objective not in OBJECTIVES:
        raise DesignSpaceError(f"unknown objective {objective!r}; choose from {list(OBJECTIVES)}")
    geometry = geometry if geometry is not None else Geometry.paper()
    if not isinstance(geometry, Geometry):
        raise InputTypeError(f"geometry must be a thrustvec_opt.Geometry, got {type(geometry).__name__}")
    limits = limits if limits is not None else DeviceLimits()
    if not isinstance(limits, DeviceLimits):
        raise InputTypeError(f"limits must be a DeviceLimits, got {type(limits).__name__}")
    lo, hi = ALPHA_STEP_RANGE
    if not lo <= alpha_step <= hi:
        raise InputError(f"alpha_step must be in [{math.degrees(lo):g}, {math.degrees(hi):g}] deg, got "
                         f"{math.degrees(alpha_step):.6g} deg")
    if not tol > 0.0:
        raise InputError(f"tol must be > 0 rad, got {tol!r}")
    if not isinstance(max_rounds, int) or max_rounds < 1:
        raise InputError(f"max_rounds must be an integer >= 1, got {max_rounds!r}")
    free = check_design_space(free)
    check_resolution(resolution)  # refuse a verification that cannot fit before any solve
    start = _start_geometry(geometry, free, limits)
    wb0 = workspace_boundary(start, limits, resolution=resolution)
    start_value = wb0.inscribed_cone if objective == "cone" else wb0.solid_angle

    n0 = max(3, round(2 * math.pi / alpha_step))
    alphas = list(np.arange(n0) * (2 * math.pi / n0))
    keys = list(free)
    lo = np.array([free[k][0] for k in keys])
    hi = np.array([free[k][1] for k in keys])
    z = (np.array([getattr(start, k) for k in keys]) - lo) / (hi - lo)
    if objective == "cone":
        if _angular_distance(alphas, wb0.inscribed_alpha) > 1e-9:
            alphas.append(wb0.inscribed_alpha)
        extra = np.array([wb0.inscribed_cone])
    else:
        extra, _ = beta_max(default_constraints(start, limits), np.asarray(alphas))
    history = []
    total = 0
    wb = wb0
    problem = sol = None
    with progress_bar(total=max_rounds, desc="optimise", unit="round", expected_seconds=5.0,
                      progress=progress) as bar:
        for _ in range(max_rounds):
            problem = _Problem(objective, start, free, limits, alphas, ipopt_options)
            sol = problem.solve(z, extra)
            total += sol["iterations"]
            geom = problem.geometry_of(sol["z"], start)
            wb = workspace_boundary(geom, limits, resolution=resolution)
            value = wb.inscribed_cone if objective == "cone" else wb.solid_angle
            bar.update(1)
            record = {"nlp_value": sol["f"], "value": value, "status": sol["status"],
                      "iterations": sol["iterations"], "alphas_added": []}
            history.append(record)
            z = sol["z"]
            if objective != "cone":
                # Each b_j should be the first boundary crossing of its ray: compare with the
                # exact ray solver (a b_j beyond a gap in the feasible set would show here).
                exact, _ = beta_max(default_constraints(geom, limits), np.asarray(alphas))
                ray_gap = float(np.max(np.abs(sol["extra"] - exact)))
                record["ray_gap"] = ray_gap
                break
            c = float(sol["extra"][0])
            if c - value <= tol:
                break
            added = []
            for a in _local_minima_below(wb, c - tol):
                if _angular_distance(alphas + added, a) > 1e-9:
                    added.append(a)
            if not added:
                break
            record["alphas_added"] = added
            alphas.extend(added)
            extra = np.array([value])  # feasible for every alpha at the current p
    geom = problem.geometry_of(sol["z"], start)
    value = wb.inscribed_cone if objective == "cone" else wb.solid_angle
    gap = sol["f"] - value
    ray_gap = history[-1].get("ray_gap", float("nan"))
    closed = gap <= tol if objective == "cone" else ray_gap <= 1e-6
    return OptimisationResult(
        geometry=geom, start=start, objective=objective, value=float(value), start_value=float(start_value),
        nlp_value=float(sol["f"]), free=free, active=problem.active(sol), status=sol["status"],
        success=bool(sol["success"] and closed), iterations=sol["iterations"], total_iterations=total,
        rounds=len(history), gap=float(gap), ray_gap=ray_gap, alphas=np.asarray(alphas), verification=wb,
        history=tuple(history))

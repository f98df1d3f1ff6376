"""Time-optimal path parameterisation (TOPP): the v/a solver and the formulation of both stages.

:func:`solve_topp` is the planner's velocity/acceleration stage: reachability analysis in O(N)
(:mod:`.reachability`). The two stages are written out below as NLPs; solved by IPOPT, they
are the tests' oracles (``tests/oracles/topp_nlp.py``: ``solve_topp_nlp`` of :func:`solve_topp`
on the same grid, ``solve_jerk_limited`` of the fast jerk stage :func:`.jerk.solve_jerk`).

Notation: the path is sampled at s_0 < ... < s_N (steps h_k), d'(s), d''(s), d'''(s) are the
exact stroke derivatives of :class:`~thrustvec_opt.planning.path.BoundPath`, and the unknowns
are b_k = s_dot^2 at the nodes (a = s_ddot = db/ds / 2).

Stage 1 - velocity and acceleration limits (convex; the discretisation of TOPP-RA, collocation):
    a_k = (b_{k+1} - b_k) / (2 h_k) constant on segment k, so b is linear in s and
    d_dot = d' sqrt(b),  d_ddot = d' a + d'' b;
    minimise  T = sum_k 2 h_k / (sqrt(b_k) + sqrt(b_{k+1}))      (exact for linear b; convex)
    s.t.      d'_k^2 b_k <= v_max^2                               (bounds on b_k)
              -a_max <= d'_k a_k + d''_k b_k <= a_max             (linear, at node k, k < N)
              b_0, b_N given (rest: 0).
    A convex program: IPOPT's optimum is the global one of the discretised problem, the one
    TOPP-RA's greedy sweeps find.

Stage 2 - adds jerk limits (non-convex; the oracle ``solve_jerk_limited``, warm-started from stage 1).
    An s-domain jerk constraint degenerates at rest (with s_ddot = 0 and b = 0 at s = 0, a
    profile with s_ddot linear in s never leaves rest; the true one has b ~ s^(4/3)), so stage 2
    is posed in time instead: N equal intervals of length tau = T / N, unknowns T and
    (s, s_dot, s_ddot) at the nodes with a constant path jerk sigma_k per interval, integrated
    exactly (triple integrator). At every node the stroke velocity d' s_dot, acceleration
    d' s_ddot + d'' s_dot^2 and jerk d' sigma + 3 d'' s_dot s_ddot + d''' s_dot^3 are bounded
    (the derivatives come from the path's CasADi function evaluated on the symbolic s), the
    jerk with the sigma of both adjacent intervals; minimise T.

Limits hold at the nodes; the planner verifies them on a denser re-sampling and the ruckig
pass enforces them on every emitted sample.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .jerk import TimeProfile
from .limits import ActuatorLimits, PlanningError
from .path import PathSamples
from .reachability import prepare_reachability

__all__ = ["ToppResult", "TimeProfile", "solve_topp", "topp_solver", "velocity_bound", "node_times",
           "sample_parameterisation"]

@dataclass(frozen=True)
class ToppResult:
    """A time parameterisation of a sampled path.

    The constructor's parameters are the attributes.

    Parameters
    ----------
    s : ndarray [N+1]
        Path nodes [rad].
    b : ndarray [N+1]
        s_dot^2 at the nodes [rad^2/s^2].
    a : ndarray [N]
        s_ddot per segment [rad/s^2].
    t : ndarray [N+1]
        Time at the nodes [s]; ``t[-1]`` is the duration.
    jerk_limited : bool
        Always False (stage 2 returns a :class:`TimeProfile`).
    solve_time : float
        Wall time of the solve [s] (the reachability passes, or the IPOPT solve(s)).
    status : str
        :func:`solve_topp`: ``"reachability (<scheme>)"``; the NLP oracles: IPOPT's return
        status.
    """

    s: np.ndarray
    b: np.ndarray
    a: np.ndarray
    t: np.ndarray
    jerk_limited: bool
    solve_time: float
    status: str

    @property
    def duration(self) -> float:
        """Traversal time [s]."""
        return float(self.t[-1])


def velocity_bound(dd: np.ndarray, limits: ActuatorLimits) -> np.ndarray:
    """Largest b = s_dot^2 allowed by the velocity limits at each node.

    Parameters
    ----------
    dd : numpy.ndarray, shape (N, 2)
        Stroke derivatives d' [m/rad].
    limits : ActuatorLimits
        v_max [m/s] is used.

    Returns
    -------
    numpy.ndarray, shape (N,)
        min over axes of v_max^2 / d'^2 [rad^2/s^2]; inf where d' = 0 on both axes.
    """
    v = np.asarray(limits.v_max)
    with np.errstate(divide="ignore"):
        return np.min(np.where(dd**2 > 0.0, v**2 / np.maximum(dd**2, 1e-300), np.inf), axis=1)


def node_times(s: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Node times of an s_dot^2 profile linear in s on every segment (exact).

    Parameters
    ----------
    s : ndarray [N+1]
        Path nodes [rad].
    b : ndarray [N+1]
        s_dot^2 at the nodes [rad^2/s^2] (negative values count as 0).

    Returns
    -------
    ndarray [N+1]
        Times [s] from 0, each segment lasting 2 h / (sqrt(b_k) + sqrt(b_k+1)).
    """
    h = np.diff(s)
    rb = np.sqrt(np.maximum(b, 0.0))
    return np.concatenate([[0.0], np.cumsum(2.0 * h / (rb[:-1] + rb[1:]))])


def solve_topp(samples: PathSamples, limits: ActuatorLimits, *, b_start: float = 0.0, b_end: float = 0.0,
               scheme: str = "collocation", describe=None, v_scale=None, a_scale=None) -> ToppResult:
    """Minimum-time s_dot^2 profile along ``samples`` under v/a ``limits`` by reachability, O(N).

    Parameters
    ----------
    samples : PathSamples
        Path nodes [rad] and exact stroke derivatives (``BoundPath.sample``).
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2] per axis (j_max is not used here).
    b_start, b_end : float
        s_dot^2 at the first and last node [rad^2/s^2] (0: at rest).
    scheme : ``"collocation"`` or ``"interpolation"``
        Where the acceleration rows of a segment apply (:mod:`.reachability`).
    describe : callable, optional
        ``describe(s) -> str`` naming a path point in error messages.
    v_scale, a_scale : array_like, optional
        Per-node factors on the limits (see :func:`.reachability.solve_reachability`).

    Returns
    -------
    ToppResult
        ``b`` at the nodes, ``a`` per segment, node times ``t`` [s]; ``status`` names the scheme.

    Raises
    ------
    PlanningError
        Unreachable path points, start/end speed over v_max, or no admissible profile (names
        the constraint and the path point).
    """
    return topp_solver(samples, scheme=scheme, describe=describe)(limits, b_start=b_start, b_end=b_end,
                                                                   v_scale=v_scale, a_scale=a_scale)


def topp_solver(samples: PathSamples, *, scheme: str = "collocation", describe=None):
    """:func:`solve_topp` of one sampled path, for several solves with other limits or scales.

    The checks of the samples and what the reachability passes need of the grid alone are done
    once (:func:`.reachability.prepare_reachability`); the between-node refinement of the v/a
    plan re-solves the same grid with lowered limits (:func:`~thrustvec_opt.planning.plan.va_plan`).

    Parameters
    ----------
    samples : PathSamples
        Path nodes [rad] and exact stroke derivatives (``BoundPath.sample``).
    scheme : ``"collocation"`` or ``"interpolation"``
        Where the acceleration rows of a segment apply (:mod:`.reachability`).
    describe : callable, optional
        ``describe(s) -> str`` naming a path point in error messages.

    Returns
    -------
    callable
        ``solve(limits, *, b_start=0.0, b_end=0.0, v_scale=None, a_scale=None) -> ToppResult``,
        the arguments and result of :func:`solve_topp` (``solve_time`` [s]: the solve alone).

    Raises
    ------
    PlanningError
        Fewer than 3 samples, unreachable path points (names the first), nodes not strictly
        increasing, or an unknown ``scheme``.
    """
    s = np.asarray(samples.s, dtype=float)
    if s.size < 3:
        raise PlanningError(f"a path needs at least 3 samples, got {s.size}", constraint="grid")
    _check_reachable(samples, describe)
    reach = prepare_reachability(s, samples.dd, samples.ddd, scheme)
    h = np.diff(s)

    def solve(limits: ActuatorLimits, *, b_start: float = 0.0, b_end: float = 0.0, v_scale=None,
              a_scale=None) -> ToppResult:
        t0 = time.perf_counter()
        x, _, _ = reach(limits, b_start=b_start, b_end=b_end, v_scale=v_scale, a_scale=a_scale, describe=describe)
        return ToppResult(s, x, (x[1:] - x[:-1]) / (2 * h), node_times(s, x), False, time.perf_counter() - t0,
                          f"reachability ({scheme})")

    return solve


def _check_reachable(samples, describe) -> None:
    if np.isfinite(samples.dd).all() and np.isfinite(samples.ddd).all() and np.isfinite(samples.dddd).all():
        return
    d = np.hstack([samples.dd, samples.ddd, samples.dddd])
    ok = np.all(np.isfinite(d), axis=1)
    if not np.all(ok):
        bad = int(np.flatnonzero(~ok)[0])
        sv = float(samples.s[bad])
        where = describe(sv) if describe else f"s={sv:.6g} rad"
        raise PlanningError(f"the path is not reachable at {where}", constraint="reachable", s=sv)


def sample_parameterisation(topp: ToppResult, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample a v/a profile exactly at given times.

    The profile has constant s_ddot per segment (b = s_dot^2 linear in s), so each segment is
    integrated exactly: s = s_k + s_dot_k tau + a_k tau^2 / 2.

    Parameters
    ----------
    topp : ToppResult
        The v/a profile.
    t : array_like
        Times [s]; clipped to [0, duration].

    Returns
    -------
    s, s_dot, s_ddot, s_dddot : ndarray
        Path parameter [rad], its rate [rad/s], acceleration [rad/s^2] and jerk [rad/s^3]
        (zero: piecewise-constant acceleration), each of the shape of ``t``.
    """
    t = np.clip(np.asarray(t, dtype=float), 0.0, topp.duration)
    nodes_t = topp.t
    k = np.clip(np.searchsorted(nodes_t, t, side="right") - 1, 0, nodes_t.size - 2)
    tau = t - nodes_t[k]
    sdot = np.sqrt(np.maximum(topp.b, 0.0))
    a = topp.a[k]
    s = topp.s[k] + sdot[k] * tau + 0.5 * a * tau**2
    return np.minimum(s, topp.s[-1]), sdot[k] + a * tau, a.copy(), np.zeros_like(t)

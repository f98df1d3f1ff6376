"""A structure-exploiting interior-point solver for the jerk stage's NLP.

It solves the problem of :func:`thrustvec_opt.planning.jerk.solve_jerk` with midpoint limits
(same variables, same scaling, same rows, same tolerances as its IPOPT instance; without that
instance's simple bounds 0 <= S <= 1, SD >= 0, TT >= 1e-6, which the limit rows and the
dynamics keep on the measured solves), but uses what IPOPT with a general sparse
factorisation cannot:

* **Banded Newton systems.** The unknowns are ordered node by node, (s, s_dot, s_ddot, sigma)
  of node k followed by the three multipliers of interval k's path dynamics, with T as a
  border; the inequality rows (limits at the nodes and at the interval middles) are
  condensed into the node blocks. Every Newton system is then banded with 7 sub- and
  super-diagonals, plus one dense row and column for T: one banded LU and two solves, O(N).
* **Derivatives per node.** The 14 limit rows of a node (v, a and the jerk after and before
  it, per axis; v, a, j at the middle of the interval after it) and their Jacobian and
  Hessian are one small CasADi function of 6 variables, mapped over the nodes; the path
  dynamics (polynomials in T / N) are differentiated in closed form.

The algorithm is a primal-dual barrier method in the manner of IPOPT's: slacks for the
limit rows, a monotone barrier parameter (Fiacco-McCormick), fraction-to-the-boundary step
rules, Waechter and Biegler's filter line search (without second-order corrections), and
Hessian regularisation chosen by the inertia-free curvature test of Chiang and Zavala (2016).
It has no restoration phase: when a solve does not converge it says so (``converged`` False,
``StructuredState.status`` why: :data:`thrustvec_opt.native.jerk.JERK_IPM_STATUS`) and the caller
falls back to IPOPT. The iteration runs in C (:func:`thrustvec_opt.native.jerk.jerk_ipm`); the same
algorithm in numpy with LAPACK's banded LU is the tests' oracle (``tests/oracles/structured_ipm.py``),
not part of the package. The planner's dense re-sampling and ruckig pass check every result
either way.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..native.jerk import jerk_ipm, jerk_nodes
from ..native.kernels import JERK_FORCE_ROWS as FORCE_ROWS
from ..native.kernels import JERK_NODE_ROWS as NODE_ROWS
from ..util.interrupt import checkpoint

__all__ = ["StructuredState", "solve_structured", "start_iterate", "active_rows", "NODE_ROWS", "FORCE_ROWS"]

#: First barrier parameter of a cold solve (from the v/a profile).
MU_COLD = 1e-3
#: Barrier update mu <- max(mu_min, min(MU_FACTOR mu, mu^MU_POWER)). IPOPT's monotone rule has
#: MU_POWER 1.5; its superlinear drops (3e-5 -> 2e-7) left the iterate badly centred and the
#: next barrier problem took ~100 short steps (fraction to the boundary). Measured 2026-12-15
#: on the solves of the six benchmark paths' plans: 1266 -> 618 iterations in all with a linear
#: decrease, a first barrier parameter of 1e-4 from a coarser solution and mu_min on warm re-solves.
MU_FACTOR = 0.2
MU_POWER = 1.0
#: A barrier problem whose error Newton does not halve in this many steps is given up (a flat
#: optimum drifts: measured on a 1 mm/s plan, the error constant from iteration 65 to the
#: budget of 200); the caller falls back to IPOPT. Must equal TVJ_STALL of csrc/tvn_jerk.c.
STALL = 25
#: The inertia-free curvature test accepts a step d with d'Md >= CURVATURE |d|^2 (Chiang and
#: Zavala's test; TVJ_CURV of csrc/tvn_jerk.c). With 1e-8 a cruise's flat directions were
#: regularised at every step and the iteration drifted; measured 2026-12-15 with 1e-12 and the
#: line-search retries: the six benchmark paths' fine solves 40-79 -> 28-40 iterations, and the
#: slews at 2.5-8 mm/s solved without IPOPT.
CURVATURE = 1e-12
#: Line-search failures answered by a larger regularisation before giving up (TVJ_LS_RETRIES).
LS_RETRIES = 4
#: Distance [-] by which a warm start's slacks are pushed inside their bounds.
WARM_PUSH = 1e-6


@dataclass
class StructuredState:
    """Primal-dual iterate of :func:`solve_structured`, for a warm re-solve with the same N.

    The constructor's parameters are the attributes (scaled variables, see
    :mod:`thrustvec_opt.planning.jerk`).

    Parameters
    ----------
    x : ndarray [4N+4]
        S, SD, SDD (N+1 each), SG (N), TT, in :func:`~.jerk.solve_jerk`'s order.
    lam : ndarray [N, 3]
        Multipliers of the path-dynamics rows of every interval.
    y : ndarray [N+1, 14] (or [N+1, 16] with the force rows)
        Multipliers of the limit rows.
    s : ndarray [N+1, 14]
        Slacks of the limit rows (in (-1, 1)).
    zl, zu : ndarray [N+1, 14]
        Multipliers of the slacks' lower and upper bounds.
    status : int
        How the solve ended: a key of :data:`thrustvec_opt.native.jerk.JERK_IPM_STATUS` (0 converged,
        1 iteration budget, 2 no usable Newton step, 3 line search failed, 6 stalled, 7 non-finite
        values; default 0).

    """

    x: np.ndarray
    lam: np.ndarray
    y: np.ndarray
    s: np.ndarray
    zl: np.ndarray
    zu: np.ndarray
    status: int = 0


@functools.lru_cache(maxsize=16)
def active_rows(n: int, rows: int = NODE_ROWS) -> np.ndarray:
    """Which of the limit rows of every node exist, for n intervals (cached per n).

    Node n has no interval after it (no midpoint rows; its "jerk after" row is its "jerk
    before" row, as in the IPOPT formulation, and is kept once); node 0 has no interval before.
    The force rows (14 and 15, with ``rows`` = :data:`FORCE_ROWS`) exist at every node.

    Parameters
    ----------
    n : int
        Number of time intervals N.
    rows : int
        Rows per node: :data:`NODE_ROWS` (14, default) or :data:`FORCE_ROWS` (16).

    Returns
    -------
    ndarray of bool [N+1, rows]
        True where the row is part of the NLP (read-only).
    """
    active = np.ones((n + 1, rows), dtype=bool)
    active[n, 8:NODE_ROWS] = False
    active[n, [2, 6]] = False
    active[0, [3, 7]] = False
    active.flags.writeable = False
    return active


def node_variables(x: np.ndarray, n: int) -> np.ndarray:
    """The six scaled variables of every node, the inputs of the node rows.

    Parameters
    ----------
    x : ndarray [4N+4]
        Scaled S, SD, SDD (N+1 each), SG (N), TT, in :func:`~.jerk.solve_jerk`'s order.
    n : int
        Number of time intervals N.

    Returns
    -------
    ndarray [N+1, 6]
        (S, SD, SDD, SG of the interval after, SG of the interval before, TT) per node (the
        first node's "before" and the last node's "after" repeat their neighbour).
    """
    k = np.arange(n + 1)
    sg = x[3 * n + 3:4 * n + 3]
    return np.stack([x[:n + 1], x[n + 1:2 * n + 2], x[2 * n + 2:3 * n + 3], sg[np.minimum(k, n - 1)],
                     sg[np.maximum(k - 1, 0)], np.full(n + 1, x[-1])], axis=1)


def start_iterate(n: int, q: np.ndarray, x0: np.ndarray, *, warm: StructuredState | None, tol: float,
                  mu_init: float | None):
    """The first primal-dual iterate and barrier parameter of a solve, cold or warm.

    Parameters
    ----------
    n : int
        Number of time intervals N.
    q : ndarray [16, N+1] or [26, N+1]
        Node parameters, as in :func:`solve_structured`.
    x0 : ndarray [4N+4]
        The primal start (scaled variables).
    warm : StructuredState or None
        An earlier iterate with the same N (its multipliers carry over), or None (cold).
    tol : float
        Tolerance of the solve (a warm start's barrier parameter is tol / 10).
    mu_init : float or None
        First barrier parameter (default :data:`MU_COLD` cold, tol / 10 warm).

    Returns
    -------
    x : ndarray [4N+4]
        A copy of x0.
    lam : ndarray [N, 3]
        Multipliers of the path dynamics (zero when cold).
    y, s, zl, zu : ndarray [N+1, 14]
        Multipliers of the limit rows, their slacks (in (-1, 1)) and the slacks' bound
        multipliers; zero on the rows that do not exist (:func:`active_rows`).
    mu : float
        The first barrier parameter.
    """
    active = active_rows(n, FORCE_ROWS if q.shape[0] == 26 else NODE_ROWS)
    x = np.array(x0, dtype=float)
    g = jerk_nodes(node_variables(x, n), np.ascontiguousarray(q.T))
    if warm is not None:
        # the primal start is the caller's (re-scaled to its time scale); the multipliers carry over
        lam = warm.lam.copy()
        y, zl, zu = warm.y.copy(), warm.zl.copy(), warm.zu.copy()
        s = np.clip(g, -1.0 + WARM_PUSH, 1.0 - WARM_PUSH)
        zl = np.maximum(zl, 1e-14)
        zu = np.maximum(zu, 1e-14)
        # the previous solution is centred at mu_min (its complementarity); a larger first
        # barrier parameter de-centres it and costs ~2x the iterations (measured)
        mu = tol / 10.0 if mu_init is None else mu_init
    else:
        lam = np.zeros((n, 3))
        mu = MU_COLD if mu_init is None else mu_init
        push = min(1e-2, 10.0 * mu)
        s = np.clip(g, -1.0 + push, 1.0 - push)
        zl = mu / (s + 1.0)
        zu = mu / (1.0 - s)
        y = zu - zl
    zl[~active] = zu[~active] = y[~active] = 0.0
    s[~active] = 0.0
    return x, lam, y, s, zl, zu, mu


def solve_structured(n: int, q: np.ndarray, x0: np.ndarray, *, warm: StructuredState | None = None,
                     tol: float = 1e-8, max_iter: int = 200, mu_init: float | None = None):
    """Minimum T of the jerk-stage NLP with midpoint limits (see the module doc).

    Parameters
    ----------
    n : int
        Number of time intervals N.
    q : ndarray [16, N+1] or [26, N+1]
        Node parameters: Taylor centre [rad], stroke jets d', d'', d''' per axis at the
        centre (m/rad, m/rad^2, m/rad^3), the per-node limits v_max [m/s], a_max [m/s^2],
        j_max [m/s^3] per axis, the length L [rad], the time scale T1 [s] and N; with 26 rows
        also the actuator-force coefficients A, B, C, D per axis at the centre (N s^2/rad,
        N s^2/rad^2, N s/rad, N) and the per-node f_max per axis [N]: the force rows
        |A s_ddot + B s_dot^2 + C s_dot + D| <= f_max (:data:`FORCE_ROWS` rows per node).
    x0 : ndarray [4N+4]
        Start (scaled S, SD, SDD, SG, TT); its fixed entries (the ends' S, SD, SDD) are the
        end conditions and stay as given.
    warm : StructuredState, optional
        An earlier iterate with the same N (multipliers and slacks reused).
    tol : float
        Tolerance of the scaled optimality error (IPOPT's ``tol``); the limit rows are met to
        tol / 10.
    max_iter : int
        Iteration budget.
    mu_init : float, optional
        First barrier parameter (default :data:`MU_COLD` cold, tol / 10 warm).

    Returns
    -------
    x : ndarray [4N+4]
        The last iterate (scaled).
    state : StructuredState
        The last primal-dual iterate (for a warm re-solve).
    converged : bool
        Whether the optimality error fell below ``tol``.
    iterations : int
        Newton iterations taken.

    Raises
    ------
    InputError
        Fewer than 3 intervals, or arrays or parameters out of range.
    BackendError
        Without a C compiler (the planner then solves the same NLP with IPOPT).
    KeyboardInterrupt
        On SIGINT after the C call returns (a solve takes milliseconds), or on a SIGTERM whose
        handler raises it (the CLI's ends the command with status 143; Python's default handler
        ends the process at once).
    """
    if int(n) < 3:
        # with T as the border, n = 2 leaves fewer free unknowns than dynamics rows (singular)
        raise InputError(f"the structured jerk solver needs at least 3 intervals, got {n}")
    x, lam, y, s, zl, zu, mu = start_iterate(n, q, x0, warm=warm, tol=tol, mu_init=mu_init)
    arr = [np.ascontiguousarray(a, dtype=float) for a in (q.T, x, lam, y, s, zl, zu)]
    code, it, mu, _ = jerk_ipm(n, *arr, mu=mu, tol=tol, max_iter=max_iter, mu_min=tol / 10.0,
                               mu_factor=MU_FACTOR, mu_power=MU_POWER)
    checkpoint()
    _, x, lam, y, s, zl, zu = arr
    return x, StructuredState(x=x, lam=lam, y=y, s=s, zl=zl, zu=zu, status=code), code == 0, it

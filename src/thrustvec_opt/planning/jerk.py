"""Jerk-limited time parameterisation: a structured time-domain NLP, built once per size.

Formulation (the same as the reference ``solve_jerk_limited`` of ``tests/oracles/topp_nlp.py``):
N equal time intervals of length tau = T / N, unknowns T and (s, s_dot, s_ddot) at the nodes
with a constant path jerk sigma_k per interval (exact triple-integrator steps); at every node

    |d' s_dot| <= v_max,  |d' s_ddot + d'' s_dot^2| <= a_max,
    |d' sigma + 3 d'' s_dot s_ddot + d''' s_dot^3| <= j_max      (sigma of both adjacent intervals)

minimise T. What makes it fast:

* **Built once per N.** The path enters only as *parameters*: at every node a third-order
  Taylor model of the stroke derivatives about a centre s_bar_k (d'(s) = d'_k + d''_k ds +
  d'''_k ds^2 / 2, d''(s) = d''_k + d'''_k ds, d'''(s) = d'''_k with ds = s - s_bar_k), taken
  from the compiled stroke jets. The NLP (a small polynomial per node, exact Hessian, banded)
  and its IPOPT instance are cached per N and per-process; a new path costs no symbolic work.
* **Re-centred.** After a solve the centres move to the solution's nodes and IPOPT restarts
  warm; at convergence ds = 0, so the constraints are the exact ones at the nodes (the models
  are exact at their centres).
* **Limits between the nodes.** With ``midpoints`` (the planner's choice on every path) the
  limits are also imposed at the middle of every interval, which keeps the solution from
  chattering; the caller samples
  the profile densely and, where it exceeds a limit between two nodes, lowers that limit at those
  nodes by twice the measured excess (per-node scale parameters) and re-solves warm
  (:func:`solve_jerk`).

The v/a optimum is a relaxation of this problem, up to the discretisation of both; the
benchmark prints the gap.
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..native.kernels import native_available
from ..util.interrupt import call_solver
from .limits import ActuatorLimits, PlanningError
from .structured import StructuredState, solve_structured

__all__ = ["TimeProfile", "solve_jerk", "sample_time_profile"]


@dataclass(frozen=True)
class TimeProfile:
    """A jerk-limited time parameterisation: piecewise-cubic s(t) on equal intervals.

    s is the path parameter (the thrust direction's travel [rad], see :mod:`.path`). The
    constructor's parameters are the attributes.

    Parameters
    ----------
    t : ndarray [N+1]
        Time at the nodes [s], equally spaced from 0; ``t[-1]`` is the duration.
    s : ndarray [N+1]
        Path parameter at the nodes [rad], from 0 to the path length.
    sd : ndarray [N+1]
        Path speed s_dot at the nodes [rad/s] (0 at the end: every plan ends at rest).
    sdd : ndarray [N+1]
        Path acceleration s_ddot at the nodes [rad/s^2].
    sigma : ndarray [N]
        Constant path jerk of each interval [rad/s^3].
    solve_time : float
        Wall time of all (re-)solves of this profile [s].
    status : str
        How the last solve ended: ``"structured: converged"`` (the structured solver,
        :mod:`.structured`) or IPOPT's return status (the fallback).
    iterations : int
        Solver iterations over all (re-)solves of this call (default 0).
    jerk_limited : bool
        Always True (the v/a stage returns a :class:`~.topp.ToppResult`, whose flag is False).
    lam_x, lam_g : ndarray or None
        IPOPT's multipliers of the variables and constraints of the last solve (scaled NLP),
        for a warm re-solve with the same N; not part of the result's value (excluded from
        ``repr`` and ``==``).
    structured : StructuredState or None
        The structured solver's last primal-dual iterate, for its warm re-solve with the same
        N (not part of the value either); None after an IPOPT solve.
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    sigma: np.ndarray
    solve_time: float
    status: str
    iterations: int = 0
    jerk_limited: bool = True
    # IPOPT's multipliers, for a warm re-solve with the same N (not part of the result's value)
    lam_x: np.ndarray | None = field(default=None, repr=False, compare=False)
    lam_g: np.ndarray | None = field(default=None, repr=False, compare=False)
    # the structured solver's last iterate, for its warm re-solve (not part of the value)
    structured: StructuredState | None = field(default=None, repr=False, compare=False)

    @property
    def duration(self) -> float:
        """Traversal time [s]."""
        return float(self.t[-1])


def sample_time_profile(profile: TimeProfile, t):
    """(s, s_dot, s_ddot, s_dddot) at times t [s] of a :class:`TimeProfile` (exact cubics).

    Parameters
    ----------
    profile : TimeProfile
        The profile to sample.
    t : float or array_like [M]
        Times [s]; clipped to [0, ``profile.duration``] (before 0 the start state, after the end
        the final rest state).

    Returns
    -------
    s : ndarray [M]
        Path parameter [rad], clipped to [``profile.s[0]``, ``profile.s[-1]``].
    s_dot : ndarray [M]
        Path speed [rad/s].
    s_ddot : ndarray [M]
        Path acceleration [rad/s^2].
    s_dddot : ndarray [M]
        Path jerk [rad/s^3]: the constant ``sigma`` of the interval that holds each time (at a
        node, the interval that starts there; at the end, the last one).
    """
    t = np.clip(np.asarray(t, dtype=float), 0.0, profile.duration)
    k = np.clip(np.searchsorted(profile.t, t, side="right") - 1, 0, profile.t.size - 2)
    tau = t - profile.t[k]
    sg = profile.sigma[k]
    s = profile.s[k] + profile.sd[k] * tau + profile.sdd[k] * tau**2 / 2 + sg * tau**3 / 6
    sd = profile.sd[k] + profile.sdd[k] * tau + sg * tau**2 / 2
    sdd = profile.sdd[k] + sg * tau
    return np.clip(s, profile.s[0], profile.s[-1]), sd, sdd, sg.copy()


# MUMPS orders the KKT matrix by AMD (pivot order 0) rather than its automatic choice: its
# analysis phase runs on every solve, and a one-iteration re-solve at N = 800 (1 mm/s) spent
# 0.26 of 0.33 s in it; measured, same durations: follow() -25 % at 1 mm/s, -10 % median
# MUMPS's own row/column scaling (its default, automatic choice) is recomputed at every
# factorisation and does not pay on these well-scaled rows: measured 2026-12-15, the 800-interval
# solve of the 1 mm/s benchmark 2.9-3.0 s -> 1.2-1.6 s, the same iterations and durations
_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-8,
          "ipopt.mumps_pivot_order": 0, "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0,
          "ipopt.acceptable_tol": 1e-6, "ipopt.max_iter": 400, "ipopt.mu_strategy": "adaptive",
          "ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
          "ipopt.warm_start_mult_bound_push": 1e-9}


_WARM = {**_IPOPT, "ipopt.mu_init": 1e-7, "ipopt.warm_start_slack_bound_push": 1e-9,
         "ipopt.warm_start_slack_bound_frac": 1e-9, "ipopt.warm_start_bound_frac": 1e-9}


class _Deadline(ca.Callback):
    """IPOPT's iteration callback: stops the solve (``User_Requested_Stop``) once
    ``time.monotonic()`` has passed ``deadline`` (set before each solve; default never)."""

    def __init__(self, name: str, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self.sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": np_, "f": 1}
        self.deadline = math.inf
        self.construct(name, {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.sizes.get(ca.nlpsol_out(i), 0), 1)

    def eval(self, arg):
        return [1 if time.monotonic() > self.deadline else 0]


#: IPOPT's status of a solve stopped by its time budget (:class:`_Deadline`).
OUT_OF_TIME = "User_Requested_Stop"


@functools.lru_cache(maxsize=16)
def _nlp(n: int, warm: bool = False, midpoints: bool = False, forces: bool = False):
    """The parametric NLP and its solver for n intervals (see the module doc), cached.

    ``forces`` adds the actuator-force rows |A s_ddot + B s_dot^2 + C s_dot + D| <= f_max at the
    nodes, with the coefficients at the centres as parameters (exact at convergence, like the
    other rows) and f_max times its node scales as parameters."""
    S, SD, SDD = (ca.SX.sym(nm, n + 1) for nm in ("S", "SD", "SDD"))
    SG = ca.SX.sym("SG", n)
    TT = ca.SX.sym("TT")
    # parameters: centres, jets (2 axes), limit scales, scalings, limits
    SB = ca.SX.sym("SB", n + 1)
    J1 = ca.SX.sym("J1", n + 1, 2)
    J2 = ca.SX.sym("J2", n + 1, 2)
    J3 = ca.SX.sym("J3", n + 1, 2)
    KV = ca.SX.sym("KV", n + 1, 2)
    KA = ca.SX.sym("KA", n + 1, 2)
    KJ = ca.SX.sym("KJ", n + 1, 2)
    SC = ca.SX.sym("SC", 4)  # L, T1 (scalings), unused, unused
    L, T1 = SC[0], SC[1]
    s_, sd_, sdd_, sg_, T = S * L, SD * (L / T1), SDD * (L / T1**2), SG * (L / T1**3), TT * T1
    tau = T / n
    g = [(s_[1:] - (s_[:-1] + sd_[:-1] * tau + sdd_[:-1] * tau**2 / 2 + sg_ * tau**3 / 6)) / L,
         (sd_[1:] - (sd_[:-1] + sdd_[:-1] * tau + sg_ * tau**2 / 2)) / (L / T1),
         (sdd_[1:] - (sdd_[:-1] + sg_ * tau)) / (L / T1**2)]
    sg_after = ca.vertcat(sg_, sg_[-1])
    sg_before = ca.vertcat(sg_[0], sg_)
    ds = s_ - SB
    for j in range(2):
        d3 = J3[:, j]
        d2 = J2[:, j] + d3 * ds
        d1 = J1[:, j] + J2[:, j] * ds + d3 * ds**2 / 2
        common = 3 * d2 * sd_ * sdd_ + d3 * sd_**3
        g += [d1 * sd_ / KV[:, j], (d1 * sdd_ + d2 * sd_**2) / KA[:, j],
              (d1 * sg_after + common) / KJ[:, j], (d1 * sg_before + common) / KJ[:, j]]
    # the same limits at the middle of every interval (node k's model): with node-only limits a
    # long interval lets the solution chatter (s_ddot alternating sign from node to node) and
    # exceed v_max between the nodes by tens of per cent (measured at 2.5 mm/s: 29 %)
    h = tau / 2
    if midpoints:
        s_m = s_[:-1] + sd_[:-1] * h + sdd_[:-1] * h**2 / 2 + sg_ * h**3 / 6
        sd_m = sd_[:-1] + sdd_[:-1] * h + sg_ * h**2 / 2
        sdd_m = sdd_[:-1] + sg_ * h
        dm = s_m - SB[:-1]
        for j in range(2):
            d3 = J3[:-1, j]
            d2 = J2[:-1, j] + d3 * dm
            d1 = J1[:-1, j] + J2[:-1, j] * dm + d3 * dm**2 / 2
            g += [d1 * sd_m / KV[:-1, j], (d1 * sdd_m + d2 * sd_m**2) / KA[:-1, j],
                  (d1 * sg_ + 3 * d2 * sd_m * sdd_m + d3 * sd_m**3) / KJ[:-1, j]]
    extra_p = []
    if forces:
        FA, FB, FC, FD, KF = (ca.SX.sym(nm, n + 1, 2) for nm in ("FA", "FB", "FC", "FD", "KF"))
        for j in range(2):
            g.append((FA[:, j] * sdd_ + FB[:, j] * sd_**2 + FC[:, j] * sd_ + FD[:, j]) / KF[:, j])
        extra_p = [ca.vec(FA), ca.vec(FB), ca.vec(FC), ca.vec(FD), ca.vec(KF)]
    x = ca.vertcat(S, SD, SDD, SG, TT)
    p = ca.vertcat(SB, ca.vec(J1), ca.vec(J2), ca.vec(J3), ca.vec(KV), ca.vec(KA), ca.vec(KJ), SC, *extra_p)
    G = ca.vertcat(*g)
    # the time budget of the planner's solves (Planner(solve_budget=...)): checked once per
    # IPOPT iteration, whose cost varies 40x between paths of one size (measured 36-185 ms at
    # N = 400), so that no iteration count bounds the time
    deadline = _Deadline(f"jerk_{n}_deadline", x.numel(), G.numel(), p.numel())
    solver = ca.nlpsol(f"jerk_{n}", "ipopt", {"x": x, "p": p, "f": TT, "g": G},
                       {**(_WARM if warm else _IPOPT), "iteration_callback": deadline})
    solver.deadline = deadline
    ng = G.numel()
    lbg = np.concatenate([np.zeros(3 * n), -np.ones(ng - 3 * n)])
    ubg = np.concatenate([np.zeros(3 * n), np.ones(ng - 3 * n)])
    # (kind, node) of every constraint row, for error messages
    names = ([("path dynamics", k) for _ in range(3) for k in range(n)]
             + [(kind, k) for _ in range(2) for kind in ("v_max", "a_max", "j_max", "j_max") for k in range(n + 1)]
             + [(kind, k) for _ in range(2 if midpoints else 0) for kind in ("v_max", "a_max", "j_max")
                for k in range(n)]
             + [("f_max", k) for _ in range(2 if forces else 0) for k in range(n + 1)])
    return solver, lbg, ubg, names


#: How the message of the PlanningError of a solve that found no feasible profile begins.
INFEASIBLE = "no feasible jerk-limited profile"
#: Use the structured interior-point solver (:mod:`.structured`) for the rows with midpoints
#: (and the force rows, in its variant with them); IPOPT when it does not converge.
STRUCTURED = True
#: First barrier parameter of the structured solver from a coarser jerk-limited solution.
NEAR_MU = 1e-4
#: ``TimeProfile.status`` of a structured solve that stalled (status 6, typically on a flat
#: cruise optimum); such a profile is never returned: it is IPOPT's start instead of the solve's
#: own start. Measured 2026-12-15: a 134.6 s coning manoeuvre at 10 mm/s, 19 s -> 4.6 s per
#: follow() (the same duration); a 27.5 s spline through five waypoints at 8 mm/s, 13.3 -> 11.5 s.
STALLED = "structured: stalled"


def _start_point(warm, previous, n: int, L: float, T1: float) -> np.ndarray:
    """The NLP's scaled start (S, SD, SDD, SG, TT = 1) for n intervals on the time scale T1 [s]
    of a path of length L [rad]: ``warm`` sampled at the nodes, or ``previous``'s nodes."""
    if previous is None:
        s0, sd0, sdd0 = warm(np.linspace(0.0, T1, n + 1))
        sg0 = np.diff(sdd0) / (T1 / n)
    else:
        s0, sd0, sdd0, sg0 = previous.s, previous.sd, previous.sdd, previous.sigma
    return np.concatenate([s0 / L, sd0 / (L / T1), sdd0 / (L / T1**2), sg0 / (L / T1**3), [1.0]])


def _end_conditions(n: int, L: float, T1: float, sd_start: float, sdd_start: float):
    """(index, scaled value) of the NLP's fixed entries: s = 0, s_dot = ``sd_start`` [rad/s],
    s_ddot = ``sdd_start`` [rad/s^2] at the start; s = L, at rest at the end."""
    return ((0, 0.0), (n, 1.0), (n + 1, sd_start / (L / T1)), (2 * n + 1, 0.0),
            (2 * n + 2, sdd_start / (L / T1**2)), (3 * n + 2, 0.0))


def _physical(x, n: int | None = None) -> bool:
    """Whether a scaled iterate is a profile at all: finite, and a positive duration (TT > 0);
    with ``n``, also its nodes within the path (0 <= S <= 1) and not moving backwards (SD >= 0),
    the bounds the structured solver does not have (IPOPT's instance does): a "converged"
    iterate outside them ran past the path's end and back (measured from a moving start)."""
    if not (np.all(np.isfinite(x)) and x[-1] > 0.0):
        return False
    if n is None:
        return True
    S, SD = x[:n + 1], x[n + 1:2 * n + 2]
    tol = 1e-9
    return bool(S.min() >= -tol and S.max() <= 1.0 + tol and SD.min() >= -tol * max(float(SD.max()), 1.0))


def _profile(x, n: int, L: float, T1: float, solve_time: float, status: str, iterations: int,
             **extra) -> TimeProfile:
    """The :class:`TimeProfile` of a scaled iterate x (see :func:`_start_point`), re-expressed
    in SI so that the next solve with the same N takes its duration as the time scale."""
    return TimeProfile(np.linspace(0.0, float(x[-1] * T1), n + 1), x[:n + 1] * L, x[n + 1:2 * n + 2] * (L / T1),
                       x[2 * n + 2:3 * n + 3] * (L / T1**2), x[3 * n + 3:4 * n + 3] * (L / T1**3),
                       solve_time, status, iterations, **extra)


def _solve_jerk_structured(jets, limits, warm, *, length, n, sd_start, sdd_start, scales, previous, recentre,
                           near=False, force_model=None):
    """:func:`solve_jerk` by :func:`.structured.solve_structured` (with ``force_model`` its
    variant with the force rows); None when it does not converge, or a profile with status
    :data:`STALLED` (IPOPT's start) when it stalled."""
    L = float(length)
    T1 = float(warm.duration if previous is None else previous.duration)
    ones = np.ones((n + 1, 2))
    kv, ka, kj = scales[:3] if scales is not None else (ones, ones, ones)
    kf = scales[3] if scales is not None and len(scales) > 3 else ones
    vmax, amax, jmax = (np.asarray(limits.field(f))[None, :] for f in ("v_max", "a_max", "j_max"))
    forces = force_model is not None
    rows = 26 if forces else 16
    x0 = _start_point(warm, previous, n, L, T1)
    for idx, val in _end_conditions(n, L, T1, sd_start, sdd_start):
        x0[idx] = val
    state = previous.structured if previous is not None else None
    if state is not None and (state.x.size != x0.size or state.y.shape[1] != (16 if forces else 14)):
        state = None
    if previous is not None and state is None:
        return None
    t_start = time.perf_counter()
    centres = np.clip(x0[:n + 1] * L, 0.0, L)
    total = 0
    x = x0
    for _ in range(max(1, recentre if state is None else 1)):
        d1, d2, d3 = jets(centres)
        q = np.empty((rows, n + 1))
        q[0] = centres
        q[1:3], q[3:5], q[5:7] = d1.T, d2.T, d3.T
        q[7:9], q[9:11], q[11:13] = (vmax * kv).T, (amax * ka).T, (jmax * kj).T
        q[13], q[14], q[15] = L, T1, n
        if forces:
            fa, fb, fc, fd = force_model(centres)
            q[16:18], q[18:20], q[20:22], q[22:24] = fa.T, fb.T, fc.T, fd.T
            q[24:26] = (np.asarray(limits.f_max)[None, :] * kf).T
        x_in = x
        x, new_state, ok, its = solve_structured(n, q, x_in, warm=state,
                                                 mu_init=NEAR_MU if (near and state is None) else None)
        total += its
        if not ok and state is not None:
            # a warm re-solve after the refinement lowered some limits can fail in a few steps (the
            # old slacks pushed against the new bounds, measured on slews at 1-8 mm/s): once more
            # from the same point without the old multipliers, as from a coarser solution
            x, new_state, ok, its = solve_structured(n, q, x_in, mu_init=NEAR_MU)
            total += its
        if ok and not _physical(x, n):
            ok = False  # "converged" to a point without a time axis or off the path: a failure
        if not ok:
            if new_state.status == 6 and _physical(x):
                # stalled (see STALLED): IPOPT starts from this iterate (the structured solver has
                # no bound T > 0: on a 1e-5 deg cone it stalled at T < 0, and IPOPT, scaled by that
                # T, then "converged" to a negative duration)
                return _profile(x, n, L, T1, time.perf_counter() - t_start, STALLED, total)
            return None
        state = new_state
        new_c = np.clip(x[:n + 1] * L, 0.0, L)
        moved = float(np.max(np.abs(new_c - centres)))
        centres = new_c
        if moved <= 1e-9 * L:
            break
    return _profile(x, n, L, T1, time.perf_counter() - t_start, "structured: converged", total, structured=state)


def intervals_for(duration: float, limits: ActuatorLimits, lo: int = 60, hi: int = 400) -> int:
    """Default number of time intervals: one per quarter of the shortest jerk phase a_max / j_max
    over ``duration`` [s], in [lo, hi], rounded up to a multiple of 20 (fewer distinct cached
    NLPs). Halving them lengthened the benchmark plans by 0.2-1.8 % against the reference NLP.
    The cap binds on slow manoeuvres (a v/a duration above ~10 s at the benchmark's limits),
    where the plan is mostly a cruise: measured on 2026-12-15, 400 instead of 800 intervals
    lengthened slews at 1, 2.5, 5 and 8 mm/s by 0.25, 0.28, 0.07 and 0.06 % and halved the
    solve time (``Planner(intervals=...)`` sets any count).

    Parameters
    ----------
    duration : float
        Expected duration of the manoeuvre [s] (the planner passes the v/a optimum's).
    limits : ActuatorLimits
        Per-axis a_max [m/s^2] and j_max [m/s^3]; the shortest a_max / j_max [s] of the two
        axes is the jerk phase.
    lo, hi : int
        Bounds of the count before the rounding (defaults 60 and 400).

    Returns
    -------
    int
        The number of intervals N: ceil(duration / (phase / 4)) clipped to [lo, hi], then
        rounded up to a multiple of 20 (so above ``hi`` when ``hi`` is not one).
    """
    phase = min(a / j for a, j in zip(limits.a_max, limits.j_max))
    n = int(np.clip(math.ceil(duration / (0.25 * phase)), lo, hi))
    return int(math.ceil(n / 20) * 20)


def solve_jerk(jets, limits: ActuatorLimits, warm, *, length: float, intervals: int, sd_start: float = 0.0,
               sdd_start: float = 0.0, scales=None, previous=None, recentre: int = 3,
               describe=None, near: bool = False, midpoints: bool = False, force_model=None,
               deadline: float = math.inf) -> TimeProfile:
    """Minimum-time jerk-limited s(t) along a path (see the module doc).

    Parameters
    ----------
    jets : callable
        ``jets(s [M]) -> (d', d'', d''')`` each [M, 2] (m/rad, m/rad^2, m/rad^3): the bound
        path's exact stroke derivatives at path parameters s [rad].
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2], j_max [m/s^3] per axis (and f_max [N] with ``force_model``).
    warm : callable
        ``warm(t [M]) -> (s, s_dot, s_ddot)`` of a feasible-ish profile over [0, T0] with
        ``warm.duration`` = T0 [s] (the v/a optimum, stretched by the caller).
    length : float
        Path length [rad].
    intervals : int
        N, the number of equal time intervals (the cached NLP is built once per N).
    sd_start, sdd_start : float
        Path speed [rad/s] and acceleration [rad/s^2] at the start (0, 0: from rest); the end is
        at rest.
    scales : (kv, ka, kj) or (kv, ka, kj, kf), optional
        Per-node limit scales [N+1, 2] each, dimensionless factors on v_max, a_max, j_max (and
        f_max) at every node (default all 1).
    previous : TimeProfile, optional
        Warm start from an earlier solution with the same N (re-solve after tightening).
    describe : callable, optional
        ``describe(s [rad]) -> str``: names a path point in the error message (default
        ``"s=... rad"``).
    near : bool
        ``warm`` is close to the solution (a coarser jerk-limited one): the structured solver
        starts with a small barrier parameter (:data:`NEAR_MU`; ignored with ``previous``).
    midpoints : bool
        Also impose the limits at the middle of every interval (node-only limits let the
        solution chatter on velocity-limited arcs; the planner always sets it).
    recentre : int
        Maximum number of solves with re-centred Taylor models (default 3; at least one solve;
        1 when ``previous`` carries multipliers).
    force_model : callable, optional
        ``force_model(s [M]) -> (A, B, C, D)`` each [M, 2]: actuator forces along the path,
        f = A s_ddot + B s_dot^2 + C s_dot + D [N]; with it ``limits.f_max`` is imposed at the
        nodes and ``scales`` may carry a fourth per-node scale for it.
    deadline : float
        ``time.monotonic()`` [s] after which an IPOPT solve stops (default never): a solve that
        runs out of it raises ``PlanningError`` with ``constraint="time budget"``.

    Returns
    -------
    TimeProfile
        The minimum-time profile on N intervals from (0, ``sd_start``, ``sdd_start``) to rest at
        ``length``, with IPOPT's multipliers for a warm re-solve.

    Raises
    ------
    PlanningError
        ``force_model`` without ``limits.f_max``, IPOPT finds no feasible profile (names the
        constraint kind and the path point), or it reports success on a point without a time axis
        (non-finite, or a duration <= 0; ``constraint="solver"``).
    KeyboardInterrupt
        On SIGINT during the work (within about a second). SIGTERM goes to
        the handler in place: the CLI's ends the command with status 143, Python's default
        ends the process.
    """
    n = int(intervals)
    forces = force_model is not None
    if forces and limits.f_max is None:
        raise PlanningError("a force model needs ActuatorLimits.f_max", constraint="f_max")
    if STRUCTURED and midpoints and native_available():
        prof = _solve_jerk_structured(jets, limits, warm, length=length, n=n, sd_start=sd_start,
                                      sdd_start=sdd_start, scales=scales, previous=previous, recentre=recentre,
                                      near=near, force_model=force_model)
        if prof is not None and prof.status != STALLED:
            return prof
        if prof is not None:
            # IPOPT from the stalled iterate, with its own cold barrier (no multipliers to reuse)
            previous = prof
    # IPOPT from a coarser solution (``near``) keeps its default barrier: measured fewer
    # iterations than its small warm-start barrier without multipliers
    solver, lbg, ubg, names = _nlp(n, False, midpoints, forces)
    if previous is not None and previous.lam_x is not None:
        # a re-solve next to a known solution: small barrier parameter, its multipliers, one centring
        solver, lbg, ubg, names = _nlp(n, True, midpoints, forces)
        recentre = 1
    L = float(length)
    T1 = float(warm.duration if previous is None else previous.duration)
    ones = np.ones((n + 1, 2))
    kv, ka, kj = scales[:3] if scales is not None else (ones, ones, ones)
    kf = scales[3] if scales is not None and len(scales) > 3 else ones
    vmax, amax, jmax = (np.asarray(limits.field(f))[None, :] for f in ("v_max", "a_max", "j_max"))
    x0 = _start_point(warm, previous, n, L, T1)
    inf = np.inf
    lbx = np.concatenate([np.zeros(n + 1), np.zeros(n + 1), -inf * np.ones(2 * n + 1), [1e-6]])
    ubx = np.concatenate([np.ones(n + 1), inf * np.ones(n + 1), inf * np.ones(2 * n + 1), [inf]])
    for idx, val in _end_conditions(n, L, T1, sd_start, sdd_start):
        lbx[idx] = ubx[idx] = val
    x0 = np.clip(x0, lbx, ubx)
    lam_x = lam_g = None
    if previous is not None and previous.lam_x is not None and previous.lam_x.size == x0.size:
        lam_x, lam_g = previous.lam_x, previous.lam_g
    total_iter = 0
    t_start = time.perf_counter()
    status = ""
    centres = np.clip(x0[:n + 1] * L, 0.0, L)
    for _ in range(max(1, recentre)):
        d1, d2, d3 = jets(centres)
        p = np.concatenate([centres, d1.ravel(order="F"), d2.ravel(order="F"), d3.ravel(order="F"),
                            (vmax * kv).ravel(order="F"), (amax * ka).ravel(order="F"),
                            (jmax * kj).ravel(order="F"), [L, T1, 0.0, 0.0]])
        if forces:
            fa, fb, fc, fd = force_model(centres)
            fmax = np.asarray(limits.f_max)[None, :] * kf
            p = np.concatenate([p, *(m.ravel(order="F") for m in (fa, fb, fc, fd, fmax))])
        kw = {"x0": x0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if lam_x is not None:
            kw.update(lam_x0=lam_x, lam_g0=lam_g)
        solver.deadline.deadline = deadline
        try:
            sol = call_solver(solver, **kw)
        finally:
            solver.deadline.deadline = math.inf
        stats = solver.stats()
        status = stats["return_status"]
        if status == OUT_OF_TIME and time.monotonic() > deadline:
            where = describe(0.0) if describe else "s=0 rad"
            raise PlanningError(f"the jerk stage's solves spent their time budget on {where} (IPOPT stopped after "
                                f"{int(stats.get('iter_count', 0))} iterations at N = {n}): no plan yet, which is no "
                                "proof of infeasibility", constraint="time budget", s=0.0)
        total_iter += int(stats.get("iter_count", 0))
        if stats["success"] and not (T1 > 0.0 and _physical(np.asarray(sol["x"]).ravel())):
            # IPOPT's success on non-finite values or a duration <= 0 is not a profile (never a
            # negative-time plan reaching the dense check), and no proof of infeasibility either
            where = describe(0.0) if describe else "s=0 rad"
            raise PlanningError(f"the jerk stage's solver failed on {where}: IPOPT reported {status} with a "
                                f"non-finite or non-positive duration "
                                f"({float(np.asarray(sol['x']).ravel()[-1]) * T1:.3g} s)", constraint="solver", s=0.0)
        if not stats["success"]:
            g = np.asarray(sol["g"]).ravel()
            viol = np.maximum(lbg - g, g - ubg)
            kind, node = names[int(np.argmax(viol))]
            sv = float(np.clip(np.asarray(sol["x"]).ravel()[node] * L, 0.0, L))
            where = describe(sv) if describe else f"s={sv:.6g} rad"
            raise PlanningError(f"{INFEASIBLE} ({status}): {kind} cannot be met near {where}",
                                constraint=kind, s=sv)
        x0 = np.asarray(sol["x"]).ravel()
        lam_x = np.asarray(sol["lam_x"]).ravel()
        lam_g = np.asarray(sol["lam_g"]).ravel()
        new_c = np.clip(x0[:n + 1] * L, 0.0, L)
        moved = float(np.max(np.abs(new_c - centres)))
        centres = new_c
        if moved <= 1e-9 * L:
            break
    return _profile(x0, n, L, T1, time.perf_counter() - t_start, status, total_iter, lam_x=lam_x, lam_g=lam_g)

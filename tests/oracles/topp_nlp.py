"""Oracles of the v/a and jerk stages: the same problems as NLPs, solved by IPOPT (slow).

:func:`solve_topp_nlp` (convex) is the oracle of the planner's reachability solve
(:func:`thrustvec_opt.planning.topp.solve_topp`) on the same grid; :func:`solve_jerk_limited`
(time domain, the path function mapped symbolically) is the first generation's jerk NLP and the
slow reference of the fast jerk stage (:func:`thrustvec_opt.planning.jerk.solve_jerk`). Both
formulations are written out in :mod:`thrustvec_opt.planning.topp`'s docstring. They live in
``tests/`` (issue 25: one algorithm per problem in the package); the benchmarks import them
from here too.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from thrustvec_opt.planning.jerk import TimeProfile
from thrustvec_opt.planning.limits import AXES, ActuatorLimits, PlanningError
from thrustvec_opt.planning.path import PathSamples
from thrustvec_opt.planning.topp import ToppResult, node_times, velocity_bound
from thrustvec_opt.util.interrupt import call_solver

__all__ = ["solve_topp_nlp", "solve_jerk_limited"]

_IPOPT_QUIET = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}


def _solve(nlp, x0, lbx, ubx, lbg, ubg, tol, max_iter, extra=None):
    solver = ca.nlpsol("topp", "ipopt", nlp, {**_IPOPT_QUIET, "ipopt.tol": tol, "ipopt.max_iter": max_iter,
                                              "ipopt.acceptable_tol": tol * 100, **(extra or {})})
    t0 = time.perf_counter()
    sol = call_solver(solver, x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    return sol, elapsed, stats["return_status"], bool(stats["success"])


def _infeasible(samples, limits, g, lbg, ubg, names, status, describe):
    g = np.asarray(g).ravel()
    viol = np.maximum(lbg - g, g - ubg) / np.maximum(1.0, np.abs(ubg - lbg))
    k = int(np.argmax(viol))
    node, cname = names[k]
    where = describe(float(samples.s[node])) if describe else f"s={samples.s[node]:.6g} rad"
    raise PlanningError(f"no feasible time parameterisation ({status}): {cname} cannot be met at {where}",
                        constraint=cname, s=float(samples.s[node]))


def solve_topp_nlp(samples: PathSamples, limits: ActuatorLimits, *, b_start: float = 0.0, b_end: float = 0.0,
                   tol: float = 1e-10, max_iter: int = 3000, describe=None, scheme: str = "collocation") -> ToppResult:
    """Reference: the same v/a problem as :func:`solve_topp`, as a convex NLP solved by IPOPT (slow).

    Parameters
    ----------
    samples : PathSamples
        Path nodes and exact stroke derivatives (from ``BoundPath.sample``).
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2] per axis.
    b_start, b_end : float, optional
        s_dot^2 at the first and last node [rad^2/s^2] (0: at rest).
    tol : float, optional
        IPOPT tolerance (default 1e-10).
    max_iter : int, optional
        IPOPT iteration budget (default 3000).
    describe : callable, optional
        ``describe(s) -> str`` naming a path point in error messages.
    scheme : {"collocation", "interpolation"}, optional
        ``"interpolation"`` adds each segment's acceleration rows at its end node.

    Returns
    -------
    ToppResult
        The optimum on the same grid; ``status`` is IPOPT's.

    Raises
    ------
    PlanningError
        When the path has fewer than 3 samples or an unreachable one, the start or end speed
        exceeds the velocity limit, or IPOPT finds no feasible profile (names the constraint and
        path point with the largest violation).
    """
    s = np.asarray(samples.s, dtype=float)
    n = s.size - 1
    if n < 2:
        raise PlanningError("a path needs at least 3 samples", constraint="grid")
    h = np.diff(s)
    d1, d2, d3 = samples.dd, samples.ddd, samples.dddd
    if not (np.all(np.isfinite(d1)) and np.all(np.isfinite(d2)) and np.all(np.isfinite(d3))):
        bad = int(np.flatnonzero(~np.all(np.isfinite(np.hstack([d1, d2, d3])), axis=1))[0])
        where = describe(float(s[bad])) if describe else f"s={s[bad]:.6g} rad"
        raise PlanningError(f"the path is not reachable at {where}", constraint="reachable", s=float(s[bad]))
    vb = velocity_bound(d1, limits)
    for which, bval, node in (("start", b_start, 0), ("end", b_end, n)):
        if bval < 0.0 or bval > vb[node] * (1 + 1e-9):
            k = int(np.argmax(np.abs(d1[node]) * np.sqrt(max(bval, 0.0)) / np.asarray(limits.v_max)))
            where = describe(float(s[node])) if describe else f"s={s[node]:.6g} rad"
            raise PlanningError(
                f"the {which} speed along the path gives "
                f"|v[d{k + 2}]| = {abs(d1[node, k]) * np.sqrt(max(bval, 0)):.6g} m/s "
                f"> v_max[d{k + 2}] = {limits.v_max[k]:.6g} m/s at {where}", constraint=f"v_max[d{k + 2}]",
                s=float(s[node]))
    finite_vb = np.isfinite(vb)
    scale = float(np.max(vb[finite_vb])) if np.any(finite_vb) else 1.0
    ub = np.where(finite_vb, vb, 1e6 * scale) / scale
    amax = np.asarray(limits.a_max)
    eps = 1e-14

    # ----------------------------------------------------------- stage 1
    x = ca.SX.sym("x", n - 1)
    b = ca.vertcat(b_start / scale, x, b_end / scale) * scale
    rb = ca.sqrt(b + eps * scale)
    T = ca.sum1(2.0 * ca.DM(h) / (rb[:-1] + rb[1:]))
    a_seg = (b[1:] - b[:-1]) / (2.0 * ca.DM(h))
    g, lbg, ubg, names = [], [], [], []
    for j in range(2):
        acc = ca.DM(d1[:n, j]) * a_seg + ca.DM(d2[:n, j]) * b[:n]
        g.append(acc / amax[j])
        lbg.append(-np.ones(n))
        ubg.append(np.ones(n))
        names += [(k, f"a_max[d{j + 2}]") for k in range(n)]
        if scheme == "interpolation":
            g.append((ca.DM(d1[1:, j]) * a_seg + ca.DM(d2[1:, j]) * b[1:]) / amax[j])
            lbg.append(-np.ones(n))
            ubg.append(np.ones(n))
            names += [(k + 1, f"a_max[d{j + 2}]") for k in range(n)]
    G = ca.vertcat(*g)
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)
    x0 = 0.5 * np.minimum(ub[1:n], np.min(ub[np.isfinite(ub)]))
    sol, el, status, ok = _solve({"x": x, "f": T, "g": G}, x0, np.zeros(n - 1), ub[1:n], lbg, ubg, tol, max_iter)
    if not ok:
        _infeasible(samples, limits, sol["g"], lbg, ubg, names, status, describe)
    bv = np.concatenate([[b_start], np.maximum(np.asarray(sol["x"]).ravel() * scale, 0.0), [b_end]])
    return ToppResult(s, bv, (bv[1:] - bv[:-1]) / (2 * h), node_times(s, bv), False, el, status)


def _stage1_in_time(stage1: ToppResult, t):
    """(s, s_dot, s_ddot) of a stage-1 result at times t (piecewise-constant s_ddot, exact)."""
    t = np.clip(t, 0.0, stage1.duration)
    k = np.clip(np.searchsorted(stage1.t, t, side="right") - 1, 0, stage1.t.size - 2)
    tau = t - stage1.t[k]
    sd0 = np.sqrt(np.maximum(stage1.b[k], 0.0))
    a = stage1.a[k]
    return np.minimum(stage1.s[k] + sd0 * tau + 0.5 * a * tau**2, stage1.s[-1]), np.maximum(sd0 + a * tau, 0.0), a


def solve_jerk_limited(bound, limits: ActuatorLimits, stage1: ToppResult, *, intervals: int = 200,
                       sd_start: float = 0.0, tol: float = 1e-8, max_iter: int = 3000, describe=None,
                       symbolic: str = "MX") -> TimeProfile:
    """Minimum-time jerk-limited parameterisation of a bound path (stage 2, see the module docstring).

    Parameters
    ----------
    bound : BoundPath
        The path with its mechanism (its CasADi function gives d', d'', d''' symbolically).
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2], j_max [m/s^3] per axis.
    stage1 : ToppResult
        The v/a-limited optimum; its duration is a lower bound and its profile the warm start.
    intervals : int, optional
        Number N of equal time intervals (default 200).
    sd_start : float, optional
        s_dot at the start [rad/s]; the start acceleration is 0 and the end is at rest.
    tol : float, optional
        IPOPT tolerance (default 1e-8).
    max_iter : int, optional
        IPOPT iteration budget (default 3000).
    describe : callable, optional
        ``describe(s) -> str`` naming a path point in error messages.
    symbolic : str, optional
        ``"MX"`` (default; the path function is mapped, not inlined: fast to build) or ``"SX"``.

    Returns
    -------
    TimeProfile
        Node times [s], s [rad], s_dot [rad/s], s_ddot [rad/s^2], the path jerk per interval
        [rad/s^3]; ``solve_time`` includes stage 1's.

    Raises
    ------
    PlanningError
        If IPOPT finds no feasible profile (names the constraint and the path point).
    """
    n = int(intervals)
    L = float(stage1.s[-1])
    T1 = stage1.duration
    fn = bound.function.map(n + 1)
    Sym = ca.MX if symbolic == "MX" else ca.SX
    S = Sym.sym("S", n + 1)
    SD = Sym.sym("SD", n + 1)
    SDD = Sym.sym("SDD", n + 1)
    SG = Sym.sym("SG", n)
    TT = Sym.sym("TT")
    ss, sds, sdds, sgs = L, L / T1, L / T1**2, L / T1**3
    s_, sd_, sdd_, sg_, T = S * ss, SD * sds, SDD * sdds, SG * sgs, TT * T1
    tau = T / n
    outs = fn(s_.T)
    D1, D2, D3 = outs[4].T, outs[5].T, outs[6].T
    g, lbg, ubg, names = [], [], [], []
    # exact triple-integrator steps
    g.append((s_[1:] - (s_[:-1] + sd_[:-1] * tau + sdd_[:-1] * tau**2 / 2 + sg_ * tau**3 / 6)) / ss)
    g.append((sd_[1:] - (sd_[:-1] + sdd_[:-1] * tau + sg_ * tau**2 / 2)) / sds)
    g.append((sdd_[1:] - (sdd_[:-1] + sg_ * tau)) / sdds)
    for _ in range(3):
        lbg.append(np.zeros(n))
        ubg.append(np.zeros(n))
        names += [(k, "path dynamics") for k in range(n)]
    sg_after = ca.vertcat(sg_, sg_[-1])
    sg_before = ca.vertcat(sg_[0], sg_)
    for j, ax in enumerate(AXES):
        d1, d2, d3 = D1[:, j], D2[:, j], D3[:, j]
        vel = d1 * sd_
        acc = d1 * sdd_ + d2 * sd_**2
        common = 3 * d2 * sd_ * sdd_ + d3 * sd_**3
        for q, lim, nm in ((vel, limits.v_max[j], "v_max"), (acc, limits.a_max[j], "a_max"),
                           (d1 * sg_after + common, limits.j_max[j], "j_max"),
                           (d1 * sg_before + common, limits.j_max[j], "j_max")):
            g.append(q / lim)
            lbg.append(-np.ones(n + 1))
            ubg.append(np.ones(n + 1))
            names += [(k, f"{nm}[{ax}]") for k in range(n + 1)]
    G = ca.vertcat(*g)
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)
    x = ca.vertcat(S, SD, SDD, SG, TT)
    inf = np.inf
    lbx = np.concatenate([np.zeros(n + 1), np.zeros(n + 1), -inf * np.ones(n + 1), -inf * np.ones(n), [1.0 - 1e-9]])
    ubx = np.concatenate([np.ones(n + 1), inf * np.ones(n + 1), inf * np.ones(n + 1), inf * np.ones(n), [inf]])
    # boundary conditions: start at s=0 with s_dot = sd_start and s_ddot = 0; end at rest at s = L
    for idx, val in ((0, 0.0), (n, 1.0), (n + 1, sd_start / sds), (2 * n + 1, 0.0), (2 * n + 2, 0.0),
                     (3 * n + 2, 0.0)):
        lbx[idx] = ubx[idx] = val
    # warm start: stage 1 stretched to a slightly longer duration
    T0 = 1.05 * T1
    tw = np.linspace(0.0, T1, n + 1)
    s0, sd0, sdd0 = _stage1_in_time(stage1, tw)
    sd0, sdd0 = sd0 * T1 / T0, sdd0 * (T1 / T0) ** 2
    sg0 = np.diff(sdd0) / (T0 / n)
    x0 = np.concatenate([s0 / ss, sd0 / sds, sdd0 / sdds, sg0 / sgs, [T0 / T1]])
    x0 = np.clip(x0, lbx, ubx)
    # a quasi-Newton Hessian: the exact one of the mapped path function costs more than it saves
    sol, el, status, ok = _solve({"x": x, "f": TT, "g": G}, x0, lbx, ubx, lbg, ubg, tol, max_iter,
                                 {"ipopt.hessian_approximation": "limited-memory"})
    if not ok:
        gv = np.asarray(sol["g"]).ravel()
        viol = np.maximum(lbg - gv, gv - ubg)
        k = int(np.argmax(viol))
        node, cname = names[k]
        sv = float(np.clip(np.asarray(sol["x"]).ravel()[node] * ss, 0.0, L))
        where = describe(sv) if describe else f"s={sv:.6g} rad"
        raise PlanningError(f"no feasible jerk-limited profile ({status}): {cname} cannot be met near {where}",
                            constraint=cname, s=sv)
    xs = np.asarray(sol["x"]).ravel()
    Tn = float(xs[-1] * T1)
    return TimeProfile(np.linspace(0.0, Tn, n + 1), xs[:n + 1] * ss, xs[n + 1:2 * n + 2] * sds,
                       xs[2 * n + 2:3 * n + 3] * sdds, xs[3 * n + 3:4 * n + 3] * sgs, el + stage1.solve_time, status)

#!/usr/bin/env python3
"""FATROP on the jerk stage's NLP, posed stage-wise, against the structured C solver and IPOPT, end to end.

Issue 25, item 5: is CasADi's FATROP interface (``nlpsol(..., "fatrop", {"structure_detection": "auto"})``)
fast and robust enough on the jerk stage to replace the home-made banded interior point
(``planning/structured.py`` + ``native/csrc/tvn_jerk.c``)? The criterion: within 1.5x of the structured
solver in ``Planner.follow()`` end to end, and as robust; read here as: the median over the paths
of the per-path follow() time ratio at most 1.5, and no more follow() failures and no more jerk
solves ending in the IPOPT fallback than with the structured solver. FATROP is the version CasADi
bundles (3.8.2: libfatrop 1.1.8).

Formulation (the NLP of :func:`thrustvec_opt.planning.jerk._solve_jerk_structured`, reordered by stage)
    Scaled variables as in ``jerk.py`` (S = s / L, SD = s_dot T1 / L, SDD = s_ddot T1^2 / L,
    SG = sigma T1^3 / L, TT = T / T1). Stage k = 0..N carries the state
    x_k = (S_k, SD_k, SDD_k, TT_k, SGP_k), SGP_k being the path jerk of the interval before node k,
    and the control u_k = SG_k (k < N); stage 0 has no SGP (the "jerk before" rows of node 0 do not
    exist), so FATROP's detection takes its 5 variables (S_0, SD_0, SDD_0, TT_0, SG_0) as the first
    state (nx [5, 5, ...], nu [0, 1, ..., 1, 0]). The rows, in stage order: the gap-closing rows
    x_{k+1} - F(x_k, u_k) = 0 of interval k (the exact triple-integrator step with h = TT_k / N,
    TT_{k+1} = TT_k and SGP_{k+1} = SG_k: the same path dynamics as ``jerk.py``, written in the
    scaled variables so that the coefficient of x_{k+1} is exactly 1, which FATROP's interface
    requires), then node k's limit rows, those of :func:`thrustvec_opt.native.jerk_node_functions`
    (the same CasADi function the structured solver evaluates, restricted to
    :func:`~thrustvec_opt.planning.structured.active_rows`), bounded by [-1, 1]; node N's rows last.
    The end conditions are fixed variables (lbx = ubx), the objective is TT_0; like the structured
    solver there are no other simple bounds. The per-node parameters are the structured solver's
    q [16, N+1] (Taylor centres, stroke jets, per-node limits, L, T1, N), the start point is
    ``jerk._start_point`` / ``jerk._end_conditions``, and the Taylor models are re-centred between
    solves exactly as in ``_solve_jerk_structured``. FATROP's ``tol`` is 1e-8 (the structured solver's
    and IPOPT's).

What ``structure_detection: auto`` needs (found by reading ``fatrop_interface.cpp`` and trying)
    the ``equality`` option (one bool per row, True on the gap-closing rows); variables ordered
    x_0, u_0, x_1, u_1, ..., x_N; every gap-closing row of x_{k+1}[i] with its right-most Jacobian
    entry on x_{k+1}[i], coefficient exactly 1.0 (checked at every Jacobian evaluation) and no other
    entry in stage k+1; a stage's other rows after its gap-closing rows, depending on that stage
    only. The interface takes only a primal start: it creates and destroys the FATROP solver in
    every call and passes no initial multipliers, so warm re-solves (the planner's refinement
    rounds) are primal warm starts with a small first barrier parameter (:data:`MU_WARM`).

Tried, and left at their defaults (the knobs below, measured 2026-12-18 on the fine solve of the
"coning circle 36.6 deg" benchmark path, N = 360 from the coarse solution, where FATROP runs into
its restoration phase and fails while the structured solver takes 33 iterations; the coarse N = 100
solve before it takes FATROP 123 iterations)
    ``convexify_strategy`` regularize / eigen-clip / eigen-reflect (:data:`CONVEXIFY`): no
    convergence in 200 iterations on either solve; the IPOPT instance's simple bounds
    (:data:`BOUNDS`): both fail; ``mu_superlinear_decrease_power`` 1.0 (the structured solver's
    linear barrier decrease, :data:`EXTRA`): both fail; ``max_soc`` 0: the coarse solve in 80
    iterations, the fine one fails; ``linsol_it_ref``: no change. FATROP accepts only its own option
    names (``acceptable_tol``, ``warm_start_init_point``, ``mu_min`` and the like are refused with
    "Fatrop option not supported").

How it is plugged in
    In this script only, ``jerk._solve_jerk_structured`` is replaced by :func:`solve_jerk_fatrop`
    (same arguments, same contract: a converged :class:`~thrustvec_opt.planning.jerk.TimeProfile`,
    or None, after which ``solve_jerk`` falls back to IPOPT on the same NLP), so that
    ``Planner.follow()`` runs unchanged around it: coarse-to-fine solves, refinement rounds, ruckig
    emission and the planner's checks (it raises when a trajectory fails them). The IPOPT variant is
    ``jerk.STRUCTURED = False``.

Run (from the repository root; the package from ``src``)::

    PYTHONPATH=src:tests .venv/bin/python benchmarks/bench_fatrop_jerk.py [--paths N] [--seed S] [--repeat R]

It runs the six paths of ``bench_planner`` and N (default 50) seeded random paths (splines, great
circles and coning arcs, drawn as in ``tests/test_planning_planner_exact.py``; a path the default
planner refuses is discarded and counted, and another is drawn) with the three solvers, times every
``follow()`` as the best of R (default 2) calls after a warm-up call (which also builds the NLPs of
each size), prints a Markdown table and writes it to ``benchmarks/fatrop_jerk.md``. Ctrl-C stops it
(nothing is written). ``benchmarks/run.py`` also discovers this module: :func:`run` gives the
benchmark rows (the six paths, or one at the tiny size).
"""
from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import functools
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

HERE = Path(__file__).resolve().parent
for _folder in (HERE, HERE.parent / "tests"):
    if str(_folder) not in sys.path:
        sys.path.insert(0, str(_folder))

from bench_planner import _follow_paths  # noqa: E402
from common import Row, atomic_write, machine_info  # noqa: E402

from thrustvec_opt import Geometry, Mechanism, native  # noqa: E402
from thrustvec_opt.planning import (  # noqa: E402
    ActuatorLimits,
    ConingPath,
    GreatCirclePath,
    Planner,
    PlanningError,
    WaypointPath,
    jerk,  # noqa: E402
)
from thrustvec_opt.planning import plan as planner_module  # noqa: E402 - the module that calls solve_jerk
from thrustvec_opt.planning.structured import active_rows  # noqa: E402
from thrustvec_opt.util.interrupt import call_solver  # noqa: E402

NAME = "fatrop_jerk"
DESCRIPTION = "jerk stage by FATROP (stage-wise NLP) and by IPOPT vs the structured C solver, follow() end to end"

OUT = HERE / "fatrop_jerk.md"
SOLVERS = ("structured", "fatrop", "ipopt")
#: FATROP's tolerance on the scaled problem (the structured solver's and IPOPT's ``tol``)
TOL = 1e-8
#: iteration budget of one FATROP solve (the structured solver's)
MAX_ITER = 200
#: first barrier parameter of a cold FATROP solve (the structured solver's MU_COLD), of one from a
#: coarser jerk-limited solution (its NEAR_MU) and of a primal warm start (a re-centred solve or a
#: re-solve after a refinement; no multipliers can be passed), with FATROP's bound_push and
#: bound_frac (default 1e-2) of a warm start: its start is the old solution, whose slacks sit on their
#: bounds. Measured 2026-12-18 on the six benchmark paths' FATROP solves (warm / push; cold 1e-3;
#: re-centred solves still cold then):
#: 1e-6 / 1e-8 1098 iterations, 1e-8 / 1e-9 1107, 1e-5 / 1e-6 1128, 1e-4 / 1e-4 1236, 1e-3 / default
#: 1661; FATROP's defaults throughout 1711 (and two more failed solves)
MU_COLD = 1e-3
MU_NEAR = jerk.NEAR_MU
MU_WARM = 1e-6
WARM_PUSH = 1e-8
#: FATROP's print_level (0: silent)
PRINT_LEVEL = 0
#: CasADi's convexification of the Lagrangian Hessian blocks before FATROP sees them (None: exact)
CONVEXIFY = None
#: also the IPOPT instance's simple bounds 0 <= S <= 1, SD >= 0, TT >= 1e-6 (the structured solver has none)
BOUNDS = False
#: further FATROP options (IPOPT's names), e.g. the barrier update
EXTRA: dict = {}
STATUS = "fatrop: converged"
r = math.radians


# ----------------------------------------------------------------------------- the stage-wise NLP
@dataclass(frozen=True)
class FatropNLP:
    """The FATROP solver of the stage-wise jerk NLP for n intervals and one first barrier parameter."""

    n: int
    solver: ca.Function
    lbg: np.ndarray
    ubg: np.ndarray
    # positions in the stage-wise vector w of S, SD, SDD (n+1), SG (n), TT of every stage (n+1) and
    # SGP of stages 1..n (n)
    i_s: np.ndarray
    i_sd: np.ndarray
    i_sdd: np.ndarray
    i_sg: np.ndarray
    i_tt: np.ndarray
    i_sgp: np.ndarray
    structure: dict = field(default_factory=dict)
    build_time: float = 0.0

    def to_stages(self, x: np.ndarray) -> np.ndarray:
        """The stage-wise vector of a scaled iterate x = (S, SD, SDD, SG, TT) of ``jerk.py``."""
        n = self.n
        w = np.empty(6 * n + 4)
        w[self.i_s], w[self.i_sd], w[self.i_sdd] = x[:n + 1], x[n + 1:2 * n + 2], x[2 * n + 2:3 * n + 3]
        w[self.i_sg] = x[3 * n + 3:4 * n + 3]
        w[self.i_tt] = x[-1]
        w[self.i_sgp] = x[3 * n + 3:4 * n + 3]
        return w

    def from_stages(self, w: np.ndarray) -> np.ndarray:
        """The scaled iterate x = (S, SD, SDD, SG, TT) of a stage-wise vector (TT of stage 0)."""
        return np.concatenate([w[self.i_s], w[self.i_sd], w[self.i_sdd], w[self.i_sg], w[self.i_tt[:1]]])


def _layout(n: int):
    """Offsets of every stage in w: stage 0 (S, SD, SDD, TT, SG_0), stages 1..n-1 (S, SD, SDD, TT,
    SGP, SG), stage n (S, SD, SDD, TT, SGP)."""
    off = np.array([0] + [5 + 6 * (k - 1) for k in range(1, n + 1)])
    i_sg = np.array([4] + [off[k] + 5 for k in range(1, n)])
    return off, i_sg, off[1:] + 4


#: time spent building FATROP solvers [s] (excluded from the solve times)
BUILD_TIME = [0.0]


@functools.lru_cache(maxsize=32)
def fatrop_nlp(n: int, mu_init: float | None, push: float | None = None) -> FatropNLP:
    """Build (once per process and arguments) FATROP's solver of the stage-wise NLP (module doc)."""
    t0 = time.perf_counter()
    rows_of = native.jerk_node_functions()["tvn_jnodeg"]
    active = active_rows(n)
    off, i_sg, i_sgp = _layout(n)
    Q = ca.SX.sym("q", 16, n + 1)
    xs = [ca.SX.sym(f"x{k}", 4 if k == 0 else 5) for k in range(n + 1)]
    us = [ca.SX.sym(f"u{k}") for k in range(n)]
    w = []
    for k in range(n + 1):
        w.append(xs[k])
        if k < n:
            w.append(us[k])

    def node_rows(k):
        x = xs[k]
        after = us[k] if k < n else x[4]
        before = x[4] if k > 0 else us[0]
        g = rows_of(ca.vertcat(x[0], x[1], x[2], after, before, x[3]), Q[:, k])
        return [g[i] for i in range(active.shape[1]) if active[k, i]]

    g, equality = [], []
    for k in range(n):
        x, u = xs[k], us[k]
        h = x[3] / n
        step = ca.vertcat(x[0] + x[1] * h + x[2] * h**2 / 2 + u * h**3 / 6, x[1] + x[2] * h + u * h**2 / 2,
                          x[2] + u * h, x[3], u)
        g.append(xs[k + 1] - step)
        equality += [True] * 5
        rows = node_rows(k)
        g += rows
        equality += [False] * len(rows)
    rows = node_rows(n)
    g += rows
    equality += [False] * len(rows)
    G = ca.vertcat(*g)
    fopts = {"tol": TOL, "max_iter": MAX_ITER, "print_level": PRINT_LEVEL}
    if mu_init is not None:
        fopts["mu_init"] = mu_init
    fopts.update(EXTRA)
    if push is not None:
        fopts.update(bound_push=push, bound_frac=push)
    opts = {"structure_detection": "auto", "equality": equality, "expand": True, "print_time": False,
            "fatrop": fopts}
    if CONVEXIFY is not None:
        opts["convexify_strategy"] = CONVEXIFY
    solver = ca.nlpsol(f"jerk_fatrop_{n}", "fatrop", {"x": ca.vertcat(*w), "p": ca.vec(Q), "f": xs[0][3], "g": G},
                       opts)
    eq = np.array(equality)
    BUILD_TIME[0] += time.perf_counter() - t0
    return FatropNLP(n, solver, np.where(eq, 0.0, -1.0), np.where(eq, 0.0, 1.0), off, off + 1, off + 2, i_sg,
                     off + 3, i_sgp, build_time=time.perf_counter() - t0)


#: the stage structure FATROP's detection found (N, nx, nu, ng of the solver's stats), per N
STRUCTURE: dict[int, dict] = {}


# ----------------------------------------------------------------------------- the solve
@dataclass
class FatropState:
    """Marks a profile as FATROP's (the planner's warm re-solves then go to FATROP again)."""

    w: np.ndarray
    iterations: int


#: what every FATROP solve of the current follow() did: (iterations, success, solve time [s],
#: time in CasADi's function evaluations [s])
SOLVES: list[tuple[int, bool, float, float]] = []


def _fatrop_once(nlp: FatropNLP, q, x0, n, L, T1, sd_start, sdd_start):
    """One FATROP solve from the scaled start x0; (x, success, iterations)."""
    w0 = nlp.to_stages(x0)
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    if BOUNDS:
        lbx[nlp.i_s], ubx[nlp.i_s], lbx[nlp.i_sd], lbx[nlp.i_tt] = 0.0, 1.0, 0.0, 1e-6
        w0 = np.clip(w0, lbx, ubx)
    for idx, val in jerk._end_conditions(n, L, T1, sd_start, sdd_start):
        # (index, value) in x's order: S, SD, SDD of nodes 0 and n
        which, node = divmod(idx, n + 1)
        pos = (nlp.i_s, nlp.i_sd, nlp.i_sdd)[which][node]
        lbx[pos] = ubx[pos] = w0[pos] = val
    t0 = time.perf_counter()
    sol = call_solver(nlp.solver, x0=w0, p=q.ravel(order="F"), lbx=lbx, ubx=ubx, lbg=nlp.lbg, ubg=nlp.ubg)
    elapsed = time.perf_counter() - t0
    st = nlp.solver.stats()
    evals = sum(v for k, v in st.items() if k.startswith("t_wall_nlp_"))
    its = int(st.get("iter_count", 0))
    STRUCTURE.setdefault(n, {key: st[key] for key in ("N", "nx", "nu", "ng")})
    ok = bool(st["success"])
    SOLVES.append((its, ok, elapsed, evals))
    return np.asarray(sol["x"]).ravel(), ok, its


def solve_fatrop_core(jets, limits, warm, *, length, n, sd_start, sdd_start, scales, previous, recentre,
                      near=False):
    """``_solve_jerk_structured`` by FATROP: the same start, parameters and re-centring; a converged
    TimeProfile (status :data:`STATUS`), or None. ``previous`` gives a primal warm start (any
    profile with the same n)."""
    L = float(length)
    T1 = float(warm.duration if previous is None else previous.duration)
    ones = np.ones((n + 1, 2))
    kv, ka, kj = scales[:3] if scales is not None else (ones, ones, ones)
    vmax, amax, jmax = (np.asarray(limits.field(f))[None, :] for f in ("v_max", "a_max", "j_max"))
    x0 = jerk._start_point(warm, previous, n, L, T1)
    for idx, val in jerk._end_conditions(n, L, T1, sd_start, sdd_start):
        x0[idx] = val
    if previous is not None:
        nlp = fatrop_nlp(n, MU_WARM, WARM_PUSH)
    else:
        nlp = fatrop_nlp(n, MU_NEAR if near else MU_COLD)
    t_start = time.perf_counter()
    built = BUILD_TIME[0]
    centres = np.clip(x0[:n + 1] * L, 0.0, L)
    total = 0
    x = x0
    for i in range(max(1, recentre if previous is None else 1)):
        if i:
            # a re-centred solve starts at the last solution (the structured solver keeps its multipliers)
            nlp = fatrop_nlp(n, MU_WARM, WARM_PUSH)
        d1, d2, d3 = jets(centres)
        q = np.empty((16, n + 1))
        q[0] = centres
        q[1:3], q[3:5], q[5:7] = d1.T, d2.T, d3.T
        q[7:9], q[9:11], q[11:13] = (vmax * kv).T, (amax * ka).T, (jmax * kj).T
        q[13], q[14], q[15] = L, T1, n
        x_in = x
        w, ok, its = _fatrop_once(nlp, q, x_in, n, L, T1, sd_start, sdd_start)
        total += its
        if not ok and (previous is not None or i):
            # as the structured solver after a warm start: once more from the same point, barrier of a near start
            w, ok, its = _fatrop_once(fatrop_nlp(n, MU_NEAR), q, x_in, n, L, T1, sd_start, sdd_start)
            total += its
        if not ok:
            return None
        x = nlp.from_stages(w)
        new_c = np.clip(x[:n + 1] * L, 0.0, L)
        moved = float(np.max(np.abs(new_c - centres)))
        centres = new_c
        if moved <= 1e-9 * L:
            break
    return jerk._profile(x, n, L, T1, time.perf_counter() - t_start - (BUILD_TIME[0] - built), STATUS, total,
                         structured=FatropState(nlp.to_stages(x), total))


def solve_jerk_fatrop(jets, limits, warm, *, length, n, sd_start, sdd_start, scales, previous, recentre,
                      near=False, force_model=None):
    """Drop-in for ``jerk._solve_jerk_structured``: a warm re-solve only from a FATROP profile (from an
    IPOPT fallback's profile IPOPT re-solves warm, as with the structured solver). This NLP has no
    force rows: with ``force_model`` it declines (None: IPOPT solves)."""
    if force_model is not None or (previous is not None and not isinstance(previous.structured, FatropState)):
        return None
    return solve_fatrop_core(jets, limits, warm, length=length, n=n, sd_start=sd_start, sdd_start=sdd_start,
                             scales=scales, previous=previous, recentre=recentre, near=near)


# ----------------------------------------------------------------------------- plugging it in
@dataclass
class Counts:
    """What the jerk solves of one follow() did."""

    expected: str = ""  # the status of a solve by the jerk solver in use ("" for IPOPT)
    solves: int = 0
    iterations: int = 0
    fallbacks: int = 0  # solves that ended with IPOPT (the jerk solver in use gave up)
    solve_time: float = 0.0
    statuses: list = field(default_factory=list)
    intervals: int = 0  # N of the last (finest) solve


_COUNTS = Counts()
#: status of a converged solve by each jerk solver (IPOPT's vary; "" = no fallback to count)
_EXPECTED = {"structured": "structured: converged", "fatrop": STATUS, "ipopt": ""}


def _counting(solve):
    @functools.wraps(solve)
    def wrapper(*args, **kwargs):
        prof = solve(*args, **kwargs)
        _COUNTS.solves += 1
        _COUNTS.iterations += prof.iterations
        _COUNTS.solve_time += prof.solve_time
        _COUNTS.statuses.append(prof.status)
        _COUNTS.fallbacks += bool(_COUNTS.expected) and prof.status != _COUNTS.expected
        _COUNTS.intervals = max(_COUNTS.intervals, prof.t.size - 1)
        return prof
    return wrapper


@contextlib.contextmanager
def use_solver(name: str):
    """Run the planner's jerk stage with ``name`` (one of :data:`SOLVERS`) and count its solves."""
    saved = (jerk._solve_jerk_structured, jerk.STRUCTURED, planner_module.solve_jerk)
    planner_module.solve_jerk = _counting(jerk.solve_jerk)
    if name == "fatrop":
        jerk._solve_jerk_structured = solve_jerk_fatrop
    elif name == "ipopt":
        jerk.STRUCTURED = False
    try:
        yield
    finally:
        jerk._solve_jerk_structured, jerk.STRUCTURED, planner_module.solve_jerk = saved


def _fresh_counts(name: str) -> Counts:
    global _COUNTS
    _COUNTS = Counts(_EXPECTED[name])
    SOLVES.clear()
    return _COUNTS


# ----------------------------------------------------------------------------- the measurement
@dataclass
class Result:
    """One solver on one path."""

    ok: bool
    time: float = float("nan")  # best follow() [s]
    duration: float = float("nan")  # planned duration [s]
    intervals: int = 0
    counts: Counts | None = None
    fatrop: list = field(default_factory=list)  # SOLVES of the warm-up call
    jerk_time: float = float("nan")  # the jerk stage's solve time in the best follow() call [s]
    error: str = ""


def measure(planner: Planner, path, name: str, repeat: int) -> Result:
    """Warm-up follow() (outcome, duration, counts), then the best of ``repeat`` timed calls."""
    with use_solver(name):
        counts = _fresh_counts(name)
        try:
            traj = planner.follow(path)
        except PlanningError as exc:
            return Result(False, counts=counts, error=str(exc).splitlines()[0][:160])
        fat = list(SOLVES)
        counts = Counts(**{k: v for k, v in vars(counts).items() if k != "statuses"}, statuses=list(counts.statuses))
        best, jerk_time = float("inf"), float("nan")
        for _ in range(max(1, repeat)):
            timed = _fresh_counts(name)
            t0 = time.perf_counter()
            planner.follow(path)
            elapsed = time.perf_counter() - t0
            if elapsed < best:
                best, jerk_time = elapsed, timed.solve_time
    return Result(True, best, float(traj.planned_duration), counts.intervals, counts, fat, jerk_time)


def random_path(kind: str, rng):
    """A random path as in tests/test_planning_planner_exact.py (named for the table)."""
    if kind == "spline":
        k = int(rng.integers(3, 6))
        a = np.cumsum(rng.uniform(r(20), r(70), k)) + rng.uniform(0, 2 * np.pi)
        b = rng.uniform(r(3), r(30), k)
        return WaypointPath(list(zip(a, b)), name=f"spline {k} waypoints")
    if kind == "great circle":
        a0, a1 = rng.uniform(0, 2 * np.pi, 2)
        b0, b1 = rng.uniform(r(2), r(32), 2)
        return GreatCirclePath((a0, b0), (a1, b1), name=f"great circle {math.degrees(b0):.0f}-{math.degrees(b1):.0f}"
                                                         " deg")
    sweep = rng.uniform(r(30), r(300)) * rng.choice([-1.0, 1.0])
    beta = rng.uniform(r(5), r(32))
    return ConingPath(beta, alpha0=rng.uniform(0, 2 * np.pi), sweep=sweep,
                      name=f"coning {math.degrees(beta):.0f} deg, {math.degrees(sweep):+.0f} deg sweep")


def _pct(values, p):
    return float(np.percentile(values, p)) if len(values) else float("nan")


def _fmt_ratio(x):
    return "-" if not math.isfinite(x) else f"{x:.2f}"


def report(records, refused, args, elapsed) -> str:
    """The Markdown report: summary, per-path table, failures, machine."""
    kept = [rec for rec in records if rec["structured"].ok]
    both = [rec for rec in kept if all(rec[s].ok for s in SOLVERS)]
    ratios = {s: [rec[s].time / rec["structured"].time for rec in kept if rec[s].ok] for s in ("fatrop", "ipopt")}
    fails = {s: sum(not rec[s].ok for rec in kept) for s in SOLVERS}
    falls = {s: sum(rec[s].counts.fallbacks for rec in kept if rec[s].ok) for s in SOLVERS}
    nsolves = {s: sum(rec[s].counts.solves for rec in kept if rec[s].ok) for s in SOLVERS}
    its = {s: sum(rec[s].counts.iterations for rec in kept if rec[s].ok) for s in SOLVERS}
    jt = {s: sum(rec[s].jerk_time for rec in both) for s in SOLVERS}
    jr = {s: [rec[s].jerk_time / rec["structured"].jerk_time for rec in kept if rec[s].ok] for s in ("fatrop", "ipopt")}
    tt = {s: sum(rec[s].time for rec in both) for s in SOLVERS}
    dd = {s: [abs(rec[s].duration / rec["structured"].duration - 1) for rec in kept if rec[s].ok]
          for s in ("fatrop", "ipopt")}

    def ratio_row(label, p):
        return f"| follow() time ratio, {label} | {_fmt_ratio(_pct(ratios['fatrop'], p))} | " \
               f"{_fmt_ratio(_pct(ratios['ipopt'], p))} |"

    summary = ["| | FATROP / structured | IPOPT / structured |", "|---|---|---|",
               ratio_row("median", 50), ratio_row("p90", 90), ratio_row("max", 100),
               f"| follow() failures, of {len(kept)} paths (structured: {fails['structured']}) | {fails['fatrop']} | "
               f"{fails['ipopt']} |",
               f"| jerk solves that ended in the IPOPT fallback (structured: {falls['structured']} of "
               f"{nsolves['structured']}) | {falls['fatrop']} of {nsolves['fatrop']} | (all {nsolves['ipopt']}) |",
               "| max relative plan-duration difference to structured | "
               f"{max(dd['fatrop'], default=float('nan')):.1e} | {max(dd['ipopt'], default=float('nan')):.1e} |",
               f"| jerk-stage iterations, all paths (structured: {its['structured']}) | {its['fatrop']} | "
               f"{its['ipopt']} |",
               "| jerk-stage solve time ratio (in the best follow() calls), median / p90 / max | "
               + " | ".join(" / ".join(_fmt_ratio(_pct(jr[s], p)) for p in (50, 90, 100)) for s in ("fatrop", "ipopt"))
               + " |",
               f"| sum of jerk-stage solve times, best follow() calls (structured: {jt['structured']:.2f} s) | "
               f"{jt['fatrop']:.2f} s | {jt['ipopt']:.2f} s |",
               f"| sum of best follow() times over the {len(both)} paths all three planned (structured: "
               f"{tt['structured']:.2f} s) | {tt['fatrop']:.2f} s | {tt['ipopt']:.2f} s |"]
    fat_solves = [s for rec in kept for s in rec["fatrop"].fatrop]
    if fat_solves:
        share = sum(s[3] for s in fat_solves) / max(sum(s[2] for s in fat_solves), 1e-12)
        failed = sum(not s[1] for s in fat_solves)
        # what FATROP would need if CasADi's function evaluations (the SX virtual machine) cost nothing,
        # e.g. after compiling them: its follow() time less the evaluation time of its calls
        free = [max(rec["fatrop"].time - sum(s[3] for s in rec["fatrop"].fatrop), 0.0) / rec["structured"].time
                for rec in kept if rec["fatrop"].ok]
        summary += [f"| FATROP calls (a jerk solve may take several) that did not converge | "
                    f"{failed} of {len(fat_solves)} | |",
                    f"| share of FATROP's solve time in CasADi's function evaluations (SX VM) | {share:.0%} | |",
                    "| FATROP / structured with free function evaluations (follow() time less their time), "
                    f"median / p90 / max | {_fmt_ratio(_pct(free, 50))} / {_fmt_ratio(_pct(free, 90))} / "
                    f"{_fmt_ratio(_pct(free, 100))} | |"]
    verdict = bool(ratios["fatrop"]) and _pct(ratios["fatrop"], 50) <= 1.5 and fails["fatrop"] <= fails["structured"] \
        and falls["fatrop"] <= falls["structured"]
    when = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    cmd = "PYTHONPATH=src:tests .venv/bin/python benchmarks/bench_fatrop_jerk.py " + " ".join(
        f"--{k} {v}" for k, v in (("paths", args.paths), ("seed", args.seed), ("repeat", args.repeat)))
    n_min = min(STRUCTURE, default=None)
    st = STRUCTURE.get(n_min, {})
    structure = (f"FATROP's detected structure (N = {n_min}): N {st.get('N')}, nx {_short(st.get('nx', []))}, "
                 f"nu {_short(st.get('nu', []))}, ng {_short(st.get('ng', []))}." if st else "")
    lines = ["# Jerk stage: FATROP (stage-wise NLP) and IPOPT vs the structured C solver, follow() end to end", "",
             f"Command: `{cmd}` ({when}, {elapsed:.0f} s). Generated by `benchmarks/bench_fatrop_jerk.py` "
             "(its docstring has the formulation); do not edit by hand.", "",
             f"Paths: the six of `bench_planner` and {args.paths} seeded random ones (seed {args.seed}); "
             f"{refused} random path(s) the default planner refused were discarded and redrawn. "
             f"Times: best of {args.repeat} `Planner.follow()` calls after a warm-up call (which builds the NLPs), "
             "the three solvers interleaved per path, in one process; ratios per path, then their median / "
             "p90 / max. A failure is a `PlanningError` from follow() (the planner's own checks). "
             "Iterations, solves and fallbacks are those of the warm-up call.", "",
             structure, "",
             "## Summary", "", *summary, "",
             "Criterion of issue 25 item 5 (median follow() ratio <= 1.5, no more failures and no more IPOPT "
             f"fallbacks than the structured solver): **{'met' if verdict else 'not met'}**.", "",
             "## Per path", "",
             "| path | N | duration [s] | structured follow() | FATROP / str. | IPOPT / str. "
             "| jerk stage FATROP / str. | dT FATROP | dT IPOPT | jerk solves (str./FATROP/IPOPT) "
             "| iterations (str./FATROP/IPOPT) | fallbacks (str./FATROP) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for rec in kept:
        base = rec["structured"]

        def ratio(res, base=base):
            return _fmt_ratio(res.time / base.time) if res.ok else "**failed**"

        def jratio(res, base=base):
            return _fmt_ratio(res.jerk_time / base.jerk_time) if res.ok else "-"

        def ddur(res, base=base):
            return f"{res.duration / base.duration - 1:+.1e}" if res.ok else "-"

        def cnt(attr, rec=rec):
            return "/".join(str(getattr(rec[s].counts, attr)) if rec[s].ok else "-" for s in SOLVERS)

        lines.append(f"| {rec['path']} | {base.intervals} | {base.duration:.4f} | {base.time * 1e3:.0f} ms | "
                     f"{ratio(rec['fatrop'])} | {ratio(rec['ipopt'])} | {jratio(rec['fatrop'])} | "
                     f"{ddur(rec['fatrop'])} | {ddur(rec['ipopt'])} | {cnt('solves')} | {cnt('iterations')} | "
                     f"{base.counts.fallbacks}/{rec['fatrop'].counts.fallbacks if rec['fatrop'].ok else '-'} |")
    errors = [(rec["path"], s, rec[s].error) for rec in kept for s in SOLVERS if not rec[s].ok]
    refusals = [(rec["path"], rec["structured"].error) for rec in records if not rec["structured"].ok]
    if errors:
        lines += ["", "## Failures", "", *[f"- {p} ({s}): {e}" for p, s, e in errors]]
    if refusals:
        lines += ["", "## Refused by the default planner (discarded)", "", *[f"- {p}: {e}" for p, e in refusals]]
    lines += ["", "## Machine", "", *[f"- {k}: {v}" for k, v in machine_info().items()], ""]
    return "\n".join(lines)


def _short(v) -> str:
    v = list(v)
    return str(v) if len(v) <= 8 else f"[{', '.join(map(str, v[:3]))}, ..., {', '.join(map(str, v[-2:]))}]"


def _planner() -> Planner:
    return Planner(Mechanism(Geometry.table1()), ActuatorLimits.from_mm(50, 200, 2000))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--paths", type=int, default=50, help="random paths the default planner accepts (default 50)")
    parser.add_argument("--seed", type=int, default=25, help="seed of the random paths (default 25)")
    parser.add_argument("--repeat", type=int, default=2, help="timed follow() calls per path and solver (default 2)")
    parser.add_argument("--out", type=Path, default=OUT, help=f"report file (default {OUT.relative_to(HERE.parent)})")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    if not ca.has_nlpsol("fatrop"):
        print("this CasADi has no fatrop nlpsol plugin", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        planner = _planner()
        rng = np.random.default_rng(args.seed)
        kinds = ("spline", "great circle", "coning")
        todo = [(p.name, p) for p in _follow_paths("full")]
        records, refused, drawn = [], 0, 0

        def run_one(label, path):
            rec = {"path": label}
            for s in SOLVERS:
                rec[s] = measure(planner, path, s, args.repeat)
                if s == "structured" and not rec[s].ok:
                    return rec
            return rec

        for label, path in todo:
            rec = run_one(label, path)
            records.append(rec)
            _progress(rec, len(records))
        accepted = 0
        while accepted < args.paths:
            if drawn >= 4 * args.paths + 10:
                print(f"gave up drawing after {drawn} random paths", file=sys.stderr)
                break
            kind = kinds[drawn % 3]
            path = random_path(kind, rng)
            drawn += 1
            rec = run_one(f"random {drawn}: {path.name}", path)
            if not rec["structured"].ok:
                refused += 1
                records.append(rec)
                print(f"  refused by the default planner (discarded): {rec['path']}: {rec['structured'].error}")
                continue
            accepted += 1
            records.append(rec)
            _progress(rec, len(records))
        text = report(records, refused, args, time.perf_counter() - t0)
    except KeyboardInterrupt:
        print("\ninterrupted: nothing written", file=sys.stderr)
        return 130
    print(text)
    if not args.no_write:
        atomic_write(args.out, text)
        print(f"written to {args.out}")
    return 0


def _progress(rec, i) -> None:
    st = rec["structured"]
    parts = [f"[{i}] {rec['path']}: structured {st.time * 1e3:.0f} ms"]
    for s in ("fatrop", "ipopt"):
        res = rec[s]
        parts.append(f"{s} {res.time / st.time:.2f}x" if res.ok else f"{s} FAILED ({res.error[:60]})")
    if rec["fatrop"].counts:
        parts.append(f"fatrop fallbacks {rec['fatrop'].counts.fallbacks}")
    print(", ".join(parts), flush=True)


# ----------------------------------------------------------------------------- benchmark runner rows
def run(size: str) -> list[Row]:
    """Rows for ``benchmarks/run.py``: follow() with the structured solver (project) vs FATROP (baseline)
    on the benchmark paths (the first one at the tiny size)."""
    if not ca.has_nlpsol("fatrop"):
        return [Row(NAME, "skipped", 0, "structured C solver", float("nan"),
                    "this CasADi has no fatrop nlpsol plugin", float("nan"))]
    planner = _planner()
    rows = []
    for path in _follow_paths(size)[:1 if size == "tiny" else None]:
        st = measure(planner, path, "structured", 1 if size == "tiny" else 2)
        fa = measure(planner, path, "fatrop", 1 if size == "tiny" else 2)
        if not (st.ok and fa.ok):
            rows.append(Row(NAME, f"{path.name}: follow(), jerk stage structured vs FATROP", 1,
                            "Planner.follow (structured C solver)", st.time if st.ok else float("nan"),
                            "Planner.follow (FATROP)", fa.time if fa.ok else float("nan"),
                            note=f"failed: {(st.error or fa.error)[:100]}"))
            continue
        rows.append(Row(NAME, f"{path.name}: follow(), jerk stage structured vs FATROP", 1,
                        "Planner.follow (structured C solver)", st.time, "Planner.follow (FATROP, stage-wise NLP)",
                        fa.time, note=(f"durations {st.duration:.4f} s vs {fa.duration:.4f} s; jerk iterations "
                                       f"{st.counts.iterations} vs {fa.counts.iterations}; FATROP fallbacks to "
                                       f"IPOPT {fa.counts.fallbacks}")))
    return rows


if __name__ == "__main__":
    sys.exit(main())

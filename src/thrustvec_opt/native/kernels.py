"""Geometry-independent compiled kernels of the planner, built once per machine.

Two kernels sit on the planner's hot path:

* **stroke jets** - the strokes d and their first three derivatives d', d'', d''' along a chart
  curve, from the curve's jet (u, u', u'', u''') at each point, by CasADi forward-mode AD of the
  closed-form inverse kinematics (:mod:`thrustvec_opt.model.symbolic`). The geometry (l1, l2, l3, r, R)
  is an *input* of the generated code, so one library serves every geometry and a design sweep
  never waits for a compiler.
* **reachability passes** of the discretised TOPP (:mod:`thrustvec_opt.planning.reachability`):
  the backward controllable sets and the greedy forward pass, each step a two-variable LP solved
  in closed form.

Both are compiled with the system C compiler into one shared library, cached on disk by
:func:`thrustvec_opt.native.toolchain.load_library` (keyed by its sources, the compiler and its version,
the flags, the platform and the CasADi and package versions: a change of any rebuilds it) and
called through ctypes. Without a compiler the same algorithms
run in Python (the CasADi VM for the jets, a Python loop for the passes): same results to
rounding, slower; ``THRUSTVEC_CC=none`` forces that path, and the tests compare the two.
"""
from __future__ import annotations

import ctypes
import functools
import importlib.resources
import math
import threading

import casadi as ca
import numpy as np

from ..errors import BackendError, InputError
from ..model.symbolic import axis_expressions, chart_axis, euler_axis
from .codegen import casadi_c_source  # the generator shared with thrustvec codegen
from .toolchain import open_library

__all__ = ["jet_function", "point_functions", "stroke_jets", "reach", "native_available", "PointKernels",
           "JET_ORDER", "jerk_node_functions", "jerk_nodes", "JERK_NODE_ROWS", "jerk_ipm",
           "JERK_IPM_STATUS"]

#: Highest stroke derivative delivered by :func:`stroke_jets`.
JET_ORDER = 3


@functools.lru_cache(maxsize=1)
def jet_function() -> ca.Function:
    """The CasADi Function of the stroke jets along a chart curve (built once, cached).

    ``jets(u, u1, u2, u3, p) -> (d, d1, d2, d3, margins)``: strokes [m] and their derivatives
    along a chart curve with jet (u, u', u'', u''') per unit of the curve parameter, for the
    geometry p = (l1, l2, l3, r, R) [m]; margins as in :mod:`thrustvec_opt.model.symbolic` [m^2].

    Returns
    -------
    casadi.Function
        Named ``tvn_jets``; inputs u, u1, u2, u3 (2x1, dimensionless per parameter unit^k) and
        p (5x1) [m]; outputs d, d1, d2, d3 (2x1) [m per parameter unit^k], margins (3x1) [m^2].
    """
    u = ca.SX.sym("u", 2)
    u1 = ca.SX.sym("u1", 2)
    u2 = ca.SX.sym("u2", 2)
    u3 = ca.SX.sym("u3", 2)
    p = ca.SX.sym("p", 5)
    t = ca.SX.sym("t")
    # the Taylor curve through u with the given derivatives: d^k/dt^k at t = 0 are the jets
    curve = u + u1 * t + u2 * (t**2 / 2) + u3 * (t**3 / 6)
    e = axis_expressions(*chart_axis(curve), [p[i] for i in range(5)])
    d0 = e["strokes"]
    d1 = ca.jacobian(d0, t)
    d2 = ca.jacobian(d1, t)
    d3 = ca.jacobian(d2, t)
    outs = [ca.substitute(x, t, 0) for x in (d0, d1, d2, d3, e["margins"])]
    return ca.Function("tvn_jets", [u, u1, u2, u3, p], outs, ["u", "u1", "u2", "u3", "p"],
                       ["d", "d1", "d2", "d3", "margins"], {"cse": True})


@functools.lru_cache(maxsize=1)
def point_functions() -> dict[str, ca.Function]:
    """Single-point kernels with the geometry p = (l1, l2, l3, r, R) [m] as an input (cached).

    Returns
    -------
    dict of str to casadi.Function
        ``tvn_ike(alpha, beta, p) -> (d, margins)`` (angles [rad]), ``tvn_ikc(u, p) -> (d,
        margins)``, ``tvn_jacc(u, p) -> dd/du`` (2x2) [m]; strokes d [m], margins [m^2].
    """
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", 5)
    pl = [p[i] for i in range(5)]
    ee = axis_expressions(*euler_axis(a, b), pl)
    ec = axis_expressions(*chart_axis(u), pl)
    opts = {"cse": True}
    return {"tvn_ike": ca.Function("tvn_ike", [a, b, p], [ee["strokes"], ee["margins"]], opts),
            "tvn_ikc": ca.Function("tvn_ikc", [u, p], [ec["strokes"], ec["margins"]], opts),
            "tvn_jacc": ca.Function("tvn_jacc", [u, p], [ca.jacobian(ec["strokes"], u)], opts)}


#: Limit rows of one node of the jerk stage (see :func:`jerk_node_functions`).
JERK_NODE_ROWS = 14


@functools.lru_cache(maxsize=1)
def jerk_node_functions() -> dict[str, ca.Function]:
    """The limit rows of one node of the jerk stage's NLP and their derivatives (cached).

    The rows of :mod:`thrustvec_opt.planning.jerk` with midpoint limits, for one node k, in the
    NLP's scaled variables z = (S, SD, SDD, SG after, SG before, TT) (s / L, s_dot T1 / L,
    s_ddot T1^2 / L, the path jerk of the intervals after and before the node times T1^3 / L,
    T / T1) and the node's parameters q = (centre s_bar [rad], first, second and third stroke
    derivatives at the centre (2 each) [m/rad, m/rad^2, m/rad^3], v_max (2) [m/s], a_max (2)
    [m/s^2], j_max (2) [m/s^3], L [rad], T1 [s], N): per axis v, a, the jerk after and before
    the node, each over its limit; then per axis v, a, j at the middle of the interval after
    the node (with node k's Taylor model of the stroke derivatives about s_bar).

    Returns
    -------
    dict of str to casadi.Function
        ``tvn_jnode(z, q, y) -> (g, dg/dz, d2(y.g)/dz2)`` with g the 14 rows (dimensionless),
        the 14 x 6 Jacobian and the 6 x 6 Hessian of y.g (dense, column-major);
        ``tvn_jnodeg(z, q) -> g``.
    """
    z = ca.SX.sym("z", 6)
    q = ca.SX.sym("q", 16)
    y = ca.SX.sym("y", JERK_NODE_ROWS)
    S, SD, SDD, SGa, SGb, TT = (z[i] for i in range(6))
    SB = q[0]
    J1, J2, J3, KV, KA, KJ = ((q[1 + 2 * i], q[2 + 2 * i]) for i in range(6))
    L, T1, N = q[13], q[14], q[15]
    s_, sd_, sdd_ = S * L, SD * (L / T1), SDD * (L / T1**2)
    sga, sgb = SGa * (L / T1**3), SGb * (L / T1**3)
    h = TT * T1 / N / 2
    ds = s_ - SB
    s_m = s_ + sd_ * h + sdd_ * h**2 / 2 + sga * h**3 / 6
    sd_m = sd_ + sdd_ * h + sga * h**2 / 2
    sdd_m = sdd_ + sga * h
    dm = s_m - SB
    node, mid = [], []
    for j in range(2):
        d3 = J3[j]
        d2 = J2[j] + d3 * ds
        d1 = J1[j] + J2[j] * ds + d3 * ds**2 / 2
        common = 3 * d2 * sd_ * sdd_ + d3 * sd_**3
        node += [d1 * sd_ / KV[j], (d1 * sdd_ + d2 * sd_**2) / KA[j],
                 (d1 * sga + common) / KJ[j], (d1 * sgb + common) / KJ[j]]
        d2m = J2[j] + d3 * dm
        d1m = J1[j] + J2[j] * dm + d3 * dm**2 / 2
        mid += [d1m * sd_m / KV[j], (d1m * sdd_m + d2m * sd_m**2) / KA[j],
                (d1m * sga + 3 * d2m * sd_m * sdd_m + d3 * sd_m**3) / KJ[j]]
    g = ca.vertcat(*node, *mid)
    opts = {"cse": True}
    full = ca.Function("tvn_jnode", [z, q, y],
                       [g, ca.densify(ca.jacobian(g, z)), ca.densify(ca.hessian(ca.dot(y, g), z)[0])], opts)
    return {"tvn_jnode": full, "tvn_jnodeg": ca.Function("tvn_jnodeg", [z, q], [g], opts)}


@functools.lru_cache(maxsize=16)
def _jerk_node_maps(n: int):
    f = jerk_node_functions()
    return f["tvn_jnode"].map(n), f["tvn_jnodeg"].map(n)


def jerk_nodes(z, q, y=None, *, native: bool | None = None):
    """The jerk stage's node rows at n nodes, with derivatives when ``y`` is given.

    Parameters
    ----------
    z : array_like [n, 6]
        Scaled variables of every node (see :func:`jerk_node_functions`).
    q : array_like [n, 16]
        Parameters of every node (see :func:`jerk_node_functions`).
    y : array_like [n, 14], optional
        Multipliers of the rows, for the Hessian of y.g; without it only g is computed.
    native : bool, optional
        True: the compiled library (error without a compiler); False: the CasADi VM; None
        (default): the library when available.

    Returns
    -------
    g : ndarray [n, 14]
        The rows (dimensionless, within [-1, 1] where the limits hold).
    jac : ndarray [n, 14, 6]
        dg/dz (only with ``y``).
    hess : ndarray [n, 6, 6]
        d2(y.g)/dz2 (only with ``y``).

    Raises
    ------
    BackendError
        ``native=True`` and no compiler.
    InputError
        Shapes that do not match.
    """
    z = _c(z)
    q = _c(q)
    n = z.shape[0]
    if z.shape != (n, 6) or q.shape != (n, 16) or (y is not None and np.shape(y) != (n, JERK_NODE_ROWS)):
        raise InputError(f"jerk_nodes needs z [n, 6], q [n, 16] and y [n, {JERK_NODE_ROWS}], got "
                         f"{z.shape}, {q.shape}" + ("" if y is None else f", {np.shape(y)}"))
    lib = _library() if native is not False else False
    if native and not lib:
        raise BackendError("native=True needs a C compiler (see thrustvec_opt.native.toolchain)")
    if lib:
        g = np.empty((n, JERK_NODE_ROWS))
        if y is None:
            lib.tvn_batch_jnode_g(z.ctypes.data, q.ctypes.data, n, g.ctypes.data)
            return g
        y = _c(y)
        jac = np.empty((n, 6, JERK_NODE_ROWS))
        hess = np.empty((n, 6, 6))
        lib.tvn_batch_jnode(z.ctypes.data, q.ctypes.data, y.ctypes.data, n, g.ctypes.data, jac.ctypes.data,
                            hess.ctypes.data)
        return g, jac.transpose(0, 2, 1), hess
    full, value = _jerk_node_maps(n)
    if y is None:
        return np.asarray(value(z.T, q.T)).T
    gg, jj, hh = full(z.T, q.T, np.asarray(y, dtype=float).T)
    return (np.asarray(gg).T, np.asarray(jj).reshape(JERK_NODE_ROWS, n, 6).transpose(1, 0, 2),
            np.asarray(hh).reshape(6, n, 6).transpose(1, 0, 2))


#: Largest iteration budget of :func:`jerk_ipm` (its filter is allocated per iteration).
MAX_JERK_IPM_ITER = 100_000
#: Return codes of :func:`jerk_ipm`.
JERK_IPM_STATUS = {0: "converged", 1: "iteration budget spent", 2: "no usable Newton step",
                   3: "line search failed", 4: "out of memory", 6: "stalled (one barrier parameter, no progress)",
                   7: "non-finite values"}


def jerk_ipm(n: int, q, x, lam, y, s, zl, zu, *, mu: float, tol: float, max_iter: int, mu_min: float,
             mu_factor: float, mu_power: float, trace: bool = False):
    """Run the structured interior point of :mod:`thrustvec_opt.planning.structured` in C.

    The iterate (x, lam, y, s, zl, zu) is updated in place; see that module for the algorithm
    and the meaning of every array (all float64, C-contiguous, shapes below).

    Parameters
    ----------
    n : int
        Number of time intervals N.
    q : ndarray [N+1, 16]
        Node parameters (see :func:`jerk_node_functions`).
    x : ndarray [4N+4]
        Scaled variables (S, SD, SDD, SG, TT), in and out.
    lam : ndarray [N, 3]
        Multipliers of the path dynamics, in and out.
    y, s, zl, zu : ndarray [N+1, 14]
        Multipliers, slacks and bound multipliers of the limit rows, in and out.
    mu : float
        First barrier parameter (dimensionless).
    tol : float
        Tolerance of the scaled optimality error.
    max_iter : int
        Iteration budget.
    mu_min : float
        Smallest barrier parameter.
    mu_factor, mu_power : float
        The barrier update mu <- max(mu_min, min(mu_factor mu, mu^mu_power)).
    trace : bool
        Print one line per iteration to stderr (default False).

    Returns
    -------
    status : int
        0 converged; else a key of :data:`JERK_IPM_STATUS`.
    iterations : int
        Newton iterations taken.
    mu : float
        The last barrier parameter.
    error : float
        The last scaled optimality error.

    Raises
    ------
    BackendError
        No compiled library (no C compiler).
    InputError
        Arrays whose shapes do not match ``n`` (or read-only ones), n < 3, max_iter outside
        [1, :data:`MAX_JERK_IPM_ITER`], or barrier parameters outside their ranges.
    """
    lib = _library()
    if not lib:
        raise BackendError("the structured jerk solver needs a C compiler (see thrustvec_opt.native.toolchain)")
    n = int(n)
    # n = 2 leaves the band with fewer free unknowns than dynamics rows (singular, measured)
    if n < 3 or not 1 <= int(max_iter) <= MAX_JERK_IPM_ITER:
        raise InputError(f"jerk_ipm needs at least 3 intervals and 1 to {MAX_JERK_IPM_ITER} iterations, got n={n}, "
                         f"max_iter={max_iter}")
    checks = {"tol": (tol, tol > 0.0), "mu_min": (mu_min, 0.0 < mu_min <= mu), "mu": (mu, mu > 0.0),
              "mu_factor": (mu_factor, 0.0 < mu_factor < 1.0), "mu_power": (mu_power, mu_power >= 1.0)}
    for name, (val, ok) in checks.items():
        if not (math.isfinite(val) and ok):
            # a barrier that cannot fall would loop inside C, where Ctrl-C cannot stop it
            raise InputError(f"jerk_ipm: {name}={val!r} is outside its range (tol > 0, 0 < mu_min <= mu, "
                             "0 < mu_factor < 1, mu_power >= 1)")
    shapes = {"q": (n + 1, 16), "x": (4 * n + 4,), "lam": (n, 3), "y": (n + 1, JERK_NODE_ROWS),
              "s": (n + 1, JERK_NODE_ROWS), "zl": (n + 1, JERK_NODE_ROWS), "zu": (n + 1, JERK_NODE_ROWS)}
    arrays = {"q": q, "x": x, "lam": lam, "y": y, "s": s, "zl": zl, "zu": zu}
    for name, a in arrays.items():
        if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
                and a.flags.writeable and a.shape == shapes[name]):
            raise InputError(f"jerk_ipm: {name} must be a writeable C-contiguous float64 array of shape "
                             f"{shapes[name]}, got {getattr(a, 'shape', type(a))}")
    opt = np.array([mu, tol, max_iter, mu_min, mu_factor, mu_power, float(trace)], dtype=float)
    info = np.zeros(4)
    code = lib.tvn_jerk_ipm(n, *(arrays[k].ctypes.data for k in ("q", "x", "lam", "y", "s", "zl", "zu")),
                            opt.ctypes.data, info.ctypes.data)
    return int(code), int(info[0]), float(info[1]), float(info[2])


_GLUE_C = r"""/* Batch loops for thrustvec_opt.native.kernels (ctypes). */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "tvn_kin.h"

#define TVN_CALL(F, ARGS, RESS) do { \
    const double *arg_[F##_SZ_ARG + 1]; double *res_[F##_SZ_RES + 1]; \
    int iw_[F##_SZ_IW + 1]; double w_[F##_SZ_W + 1]; \
    ARGS; RESS; F(arg_, res_, iw_, w_, 0); } while (0)

/* Strokes and margins of one attitude; returns 0 when every bar closes. */
int tvn_ik_euler(double a, double b, const double *p, double *d, double *m)
{
    TVN_CALL(tvn_ike, (arg_[0] = &a, arg_[1] = &b, arg_[2] = p), (res_[0] = d, res_[1] = m));
    return !(m[0] >= 0.0 && m[1] >= 0.0 && m[2] >= 0.0);
}

static double tvn_eval(const double *u, const double *p, const double *target, double *d)
{
    double m[3];
    if (!(u[0] * u[0] + u[1] * u[1] < 1.0)) return INFINITY;
    TVN_CALL(tvn_ikc, (arg_[0] = u, arg_[1] = p), (res_[0] = d, res_[1] = m));
    if (!(m[0] > 0.0 && m[1] > 0.0 && m[2] > 0.0)) return INFINITY;
    return fmax(fabs(d[0] - target[0]), fabs(d[1] - target[1]));
}

/* Damped Newton in the chart for one stroke pair, the loop of Mechanism._newton: the step is
 * halved until the trial point stays reachable and the residual decreases. Writes u (in/out),
 * the residual, the iteration count and det(J) at the solution. Returns 0 converged, 1 stalled,
 * 2 budget exhausted, 3 unreachable start. */
int tvn_fk(const double *target, const double *p, double tol, int max_iter, double *u, double *resid,
           int *iters, double *det_out)
{
    double d[2], td[2], J[4], trial[2], step[2], r, tr, det;
    int it = 0, k;
    r = tvn_eval(u, p, target, d);
    if (!isfinite(r)) return 3;
    while (r > tol && it < max_iter) {
        double lam = 1.0;
        int ok = 0;
        ++it;
        TVN_CALL(tvn_jacc, (arg_[0] = u, arg_[1] = p), (res_[0] = J));
        /* CasADi stores the 2x2 Jacobian column-major */
        det = J[0] * J[3] - J[2] * J[1];
        if (fabs(det) < 1e-300) { *resid = r; *iters = it; return 1; }
        step[0] = ( J[3] * (target[0] - d[0]) - J[2] * (target[1] - d[1])) / det;
        step[1] = (-J[1] * (target[0] - d[0]) + J[0] * (target[1] - d[1])) / det;
        for (k = 0; k < 40; ++k) {
            trial[0] = u[0] + lam * step[0];
            trial[1] = u[1] + lam * step[1];
            tr = tvn_eval(trial, p, target, td);
            if (tr < r) { ok = 1; break; }
            lam *= 0.5;
        }
        if (!ok) { *resid = r; *iters = it; return 1; }
        u[0] = trial[0]; u[1] = trial[1]; d[0] = td[0]; d[1] = td[1]; r = tr;
    }
    TVN_CALL(tvn_jacc, (arg_[0] = u, arg_[1] = p), (res_[0] = J));
    *det_out = J[0] * J[3] - J[2] * J[1];
    *resid = r; *iters = it;
    return r <= tol ? 0 : 2;
}

/* jets of n points: u, u1, u2, u3 are n x 2 (row-major), p the 5 geometry parameters;
 * out is n x 11: d(2) d1(2) d2(2) d3(2) margins(3). */
void tvn_batch_jets(const double *u, const double *u1, const double *u2, const double *u3,
                    const double *p, int64_t n, double *out)
{
    const double *arg[tvn_jets_SZ_ARG + 1];
    double *res[tvn_jets_SZ_RES + 1];
    int iw[tvn_jets_SZ_IW + 1];
    double w[tvn_jets_SZ_W + 1];
    int64_t i;
    arg[4] = p;
    for (i = 0; i < n; ++i) {
        double *o = out + 11 * i;
        arg[0] = u + 2 * i; arg[1] = u1 + 2 * i; arg[2] = u2 + 2 * i; arg[3] = u3 + 2 * i;
        res[0] = o; res[1] = o + 2; res[2] = o + 4; res[3] = o + 6; res[4] = o + 8;
        tvn_jets(arg, res, iw, w, 0);
    }
}

/* Interval of x allowed by rows a u + b x <= c (nr of them) and the next-state rows
 * lo <= x + 2 h u <= hi, intersected with [0, vmax]. Returns 0 when empty. */
static int tvn_interval(const double *a, const double *b, const double *c, int nr, double h,
                        double lo, double hi, double vmax, double tol, double *xl, double *xu)
{
    double UB[20], UC[20], LB[20], LC[20];
    int nu = 0, nl = 0, r, p, q;
    double l = 0.0, u = vmax;
    for (r = 0; r < nr; ++r) {
        if (a[r] > 0.0) { UB[nu] = b[r] / a[r]; UC[nu] = c[r] / a[r]; ++nu; }
        else if (a[r] < 0.0) { LB[nl] = b[r] / a[r]; LC[nl] = c[r] / a[r]; ++nl; }
        else if (b[r] > 0.0) { double v = c[r] / b[r]; if (v < u) u = v; }
        else if (b[r] < 0.0) { double v = c[r] / b[r]; if (v > l) l = v; }
        else if (c[r] < -tol) return 0;
    }
    UB[nu] = 0.5 / h; UC[nu] = hi * 0.5 / h; ++nu;
    LB[nl] = 0.5 / h; LC[nl] = lo * 0.5 / h; ++nl;
    for (p = 0; p < nl; ++p) {
        for (q = 0; q < nu; ++q) {
            double al = UB[q] - LB[p], be = UC[q] - LC[p];
            if (al > 0.0) { double v = be / al; if (v < u) u = v; }
            else if (al < 0.0) { double v = be / al; if (v > l) l = v; }
            else if (be < -tol) return 0;
        }
    }
    *xl = l; *xu = u;
    return l <= u + tol;
}

/* Largest u at state x allowed by the rows and x + 2 h u <= hi. */
static double tvn_umax(const double *a, const double *b, const double *c, int nr, double h,
                       double x, double hi)
{
    double um = (hi - x) * 0.5 / h;
    int r;
    for (r = 0; r < nr; ++r)
        if (a[r] > 0.0) { double v = (c[r] - b[r] * x) / a[r]; if (v < um) um = v; }
    return um;
}

/* the jerk stage's node rows (thrustvec_opt.planning.structured): z n x 6, q n x 16, y n x 14
 * row-major; g n x 14, J n x 84 (14 x 6 column-major per node), H n x 36 */
void tvn_batch_jnode(const double *z, const double *q, const double *y, int64_t n, double *g, double *J,
                     double *H)
{
    int64_t k;
    for (k = 0; k < n; ++k)
        TVN_CALL(tvn_jnode, (arg_[0] = z + 6 * k, arg_[1] = q + 16 * k, arg_[2] = y + 14 * k),
                 (res_[0] = g + 14 * k, res_[1] = J + 84 * k, res_[2] = H + 36 * k));
}

void tvn_batch_jnode_g(const double *z, const double *q, int64_t n, double *g)
{
    int64_t k;
    for (k = 0; k < n; ++k)
        TVN_CALL(tvn_jnodeg, (arg_[0] = z + 6 * k, arg_[1] = q + 16 * k), (res_[0] = g + 14 * k));
}

/* Backward controllable sets [lo, hi] and greedy forward pass of the discretised TOPP.
 * Returns -1 on success, k >= 0 when the controllable set of node k is empty, -2 when the
 * start value is outside the controllable set of node 0. */
int64_t tvn_reach(int64_t n, int nr, const double *a, const double *b, const double *c,
                  const double *vmax, const double *h, double x0, double xn, double tol,
                  double *lo, double *hi, double *x)
{
    int64_t k;
    double xl, xu;
    if (xn > vmax[n] + tol) return n;
    lo[n] = hi[n] = xn;
    for (k = n - 1; k >= 0; --k) {
        if (!tvn_interval(a + k * nr, b + k * nr, c + k * nr, nr, h[k], lo[k + 1], hi[k + 1],
                          vmax[k], tol, &xl, &xu))
            return k;
        if (xl > xu) xl = xu;
        lo[k] = xl; hi[k] = xu;
    }
    if (x0 < lo[0] - tol || x0 > hi[0] + tol) return -2;
    x[0] = x0;
    for (k = 0; k < n; ++k) {
        double xk = x[k], nx;
        if (xk > hi[k]) xk = hi[k];
        if (xk < lo[k]) xk = lo[k];
        nx = xk + 2.0 * h[k] * tvn_umax(a + k * nr, b + k * nr, c + k * nr, nr, h[k], xk, hi[k + 1]);
        if (nx < lo[k + 1]) nx = lo[k + 1];
        if (nx > hi[k + 1]) nx = hi[k + 1];
        x[k + 1] = nx;
    }
    x[n] = xn;
    return -1;
}
"""


def _sources() -> dict[str, str]:
    src, hdr = casadi_c_source({"tvn_jets": jet_function(), **point_functions(), **jerk_node_functions()},
                               "tvn_kin")
    jerk = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvn_jerk.c").read_text()
    return {"tvn_kin.c": src, "tvn_kin.h": hdr, "tvn_glue.c": _GLUE_C, "tvn_jerk.c": jerk}


def _declare(lib: ctypes.CDLL) -> None:
    vp, i64, dbl = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.tvn_batch_jets.argtypes = [vp, vp, vp, vp, vp, i64, vp]
    lib.tvn_batch_jets.restype = None
    lib.tvn_reach.argtypes = [i64, ctypes.c_int, vp, vp, vp, vp, vp, dbl, dbl, dbl, vp, vp, vp]
    lib.tvn_reach.restype = i64
    lib.tvn_ik_euler.argtypes = [dbl, dbl, vp, vp, vp]
    lib.tvn_ik_euler.restype = ctypes.c_int
    lib.tvn_fk.argtypes = [vp, vp, dbl, ctypes.c_int, vp, vp, vp, vp]
    lib.tvn_fk.restype = ctypes.c_int
    lib.tvn_batch_jnode.argtypes = [vp, vp, vp, i64, vp, vp, vp]
    lib.tvn_batch_jnode.restype = None
    lib.tvn_batch_jnode_g.argtypes = [vp, vp, i64, vp]
    lib.tvn_batch_jnode_g.restype = None
    lib.tvn_jerk_ipm.argtypes = [i64, vp, vp, vp, vp, vp, vp, vp, vp, vp]
    lib.tvn_jerk_ipm.restype = ctypes.c_int


_lib = None
_lib_lock = threading.Lock()


def _library():
    """The loaded native library, or False without one (no compiler, or it failed: the
    process's one fallback warning says which)."""
    global _lib
    if _lib is not None:
        return _lib
    with _lib_lock:
        if _lib is None:
            opened = open_library("thrustvec_native", _sources, _declare, what="the planner kernels")
            _lib = False if opened is None else opened[0]
        return _lib


def native_available() -> bool:
    """True when the compiled kernels are in use (else the Python fallbacks run).

    Returns
    -------
    bool
        Whether the shared library is built (or found in the cache) and loaded; the first call
        may compile it.
    """
    return bool(_library())


def _c(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


def stroke_jets(params, u, u1, u2, u3, *, native: bool | None = None):
    """Strokes and derivatives along a chart curve, vectorised.

    Parameters
    ----------
    params : sequence of 5 float
        Geometry (l1, l2, l3, r, R) [m].
    u, u1, u2, u3 : array_like, shape (N, 2)
        Chart points and their first three derivatives with respect to the curve parameter.
    native : bool, optional
        Force (True) or avoid (False) the compiled kernel; default: compiled when available.

    Returns
    -------
    d, d1, d2, d3 : ndarray, shape (N, 2)
        Strokes [m] and their derivatives [m per parameter unit^k].
    margins : ndarray, shape (N, 3)
        Closure margins [m^2]; a negative one means the strokes there are NaN (unreachable).

    Raises
    ------
    BackendError
        If ``native=True`` and the compiled kernels are unavailable (no C compiler).
    """
    u, u1, u2, u3 = (_c(np.reshape(x, (-1, 2))) for x in (u, u1, u2, u3))
    n = u.shape[0]
    p = _c(np.asarray(params, dtype=float).reshape(5))
    lib = _library() if native is not False else False
    if native and not lib:
        raise BackendError("the native kernels need a C compiler (see thrustvec_opt.kinematics.compiled)")
    if lib:
        out = np.empty((n, 11))
        if n:
            lib.tvn_batch_jets(u.ctypes.data, u1.ctypes.data, u2.ctypes.data, u3.ctypes.data, p.ctypes.data,
                               n, out.ctypes.data)
        return out[:, 0:2], out[:, 2:4], out[:, 4:6], out[:, 6:8], out[:, 8:11]
    if n == 0:
        z = np.empty((0, 2))
        return z, z, z, z, np.empty((0, 3))
    res = jet_function()(u.T, u1.T, u2.T, u3.T, np.repeat(p[:, None], n, axis=1))
    return tuple(np.asarray(r).T for r in res)


def _tighten(coef: float, rhs: float, lo: float, hi: float, tol: float):
    """The interval [lo, hi] cut by coef * x <= rhs, or None when that is empty."""
    if coef > 0.0:
        return lo, min(hi, rhs / coef)
    if coef < 0.0:
        return max(lo, rhs / coef), hi
    return (lo, hi) if rhs >= -tol else None


def _interval_py(a, b, c, h, lo, hi, vmax, tol):
    """Python twin of tvn_interval: the x of a step's controllable set (see the C source)."""
    ub, uc, lb, lc = [0.5 / h], [hi * 0.5 / h], [0.5 / h], [lo * 0.5 / h]
    iv = (0.0, vmax)
    for ar, br, cr in zip(a, b, c):
        if ar > 0.0:
            ub.append(br / ar)
            uc.append(cr / ar)
        elif ar < 0.0:
            lb.append(br / ar)
            lc.append(cr / ar)
        else:
            iv = _tighten(br, cr, *iv, tol)
            if iv is None:
                return None
    for bp, cp in zip(lb, lc):
        for bq, cq in zip(ub, uc):
            iv = _tighten(bq - bp, cq - cp, *iv, tol)
            if iv is None:
                return None
    lo_x, hi_x = iv
    if lo_x > hi_x + tol:
        return None
    return min(lo_x, hi_x), hi_x


def reach(a, b, c, vmax, h, x0: float, xn: float, tol: float, *, native: bool | None = None):
    """Controllable sets and greedy forward pass of a discretised TOPP (see
    :mod:`thrustvec_opt.planning.reachability` for the rows).

    Parameters
    ----------
    a, b, c : ndarray, shape (N, R)
        Row k, r of the step from node k to k+1: ``a u_k + b x_k <= c`` with x = s_dot^2
        [rad^2/s^2] and u = s_ddot [rad/s^2] constant on the segment.
    vmax : ndarray, shape (N+1,)
        Upper bound of x at each node.
    h : ndarray, shape (N,)
        Segment lengths [rad]; x_{k+1} = x_k + 2 h_k u_k.
    x0, xn : float
        Fixed x at the first and the last node.
    tol : float
        Absolute feasibility tolerance on x.
    native : bool, optional
        Use the compiled kernel (default, when available) or, with False, the Python loop.

    Returns
    -------
    status : int
        -1 success; k >= 0: the controllable set of node k is empty; -2: x0 is outside the
        controllable set of node 0.
    x, lo, hi : ndarray, shape (N+1,)
        The greedy profile and the controllable sets [lo, hi].

    Raises
    ------
    InputError
        If there are more than 19 rows per step (R > 19, the C kernel's fixed buffers).
    BackendError
        If ``native=True`` and there is no C compiler (as :func:`stroke_jets`).
    """
    a, b, c, vmax, h = (_c(x) for x in (a, b, c, vmax, h))
    n, nr = a.shape
    if nr > 19:
        raise InputError(f"at most 19 rows per step, got {nr}")
    lo = np.zeros(n + 1)
    hi = np.zeros(n + 1)
    x = np.zeros(n + 1)
    lib = _library() if native is not False else False
    if native and not lib:
        raise BackendError("the native kernels need a C compiler (see thrustvec_opt.kinematics.compiled)")
    if lib:
        status = lib.tvn_reach(n, nr, a.ctypes.data, b.ctypes.data, c.ctypes.data, vmax.ctypes.data,
                               h.ctypes.data, float(x0), float(xn), float(tol), lo.ctypes.data, hi.ctypes.data,
                               x.ctypes.data)
        return int(status), x, lo, hi
    A, B, C, V, H = a.tolist(), b.tolist(), c.tolist(), vmax.tolist(), h.tolist()
    LO, HI = [0.0] * (n + 1), [0.0] * (n + 1)
    if xn > V[n] + tol:
        return n, x, lo, hi
    LO[n] = HI[n] = float(xn)
    for k in range(n - 1, -1, -1):
        iv = _interval_py(A[k], B[k], C[k], H[k], LO[k + 1], HI[k + 1], V[k], tol)
        if iv is None:
            lo[:] = LO
            hi[:] = HI
            return k, x, lo, hi
        LO[k], HI[k] = iv
    lo[:] = LO
    hi[:] = HI
    if x0 < LO[0] - tol or x0 > HI[0] + tol:
        return -2, x, lo, hi
    X = [0.0] * (n + 1)
    X[0] = float(x0)
    for k in range(n):
        xk = min(max(X[k], LO[k]), HI[k])
        hk = H[k]
        um = (HI[k + 1] - xk) * 0.5 / hk
        for ar, br, cr in zip(A[k], B[k], C[k]):
            if ar > 0.0:
                um = min(um, (cr - br * xk) / ar)
        X[k + 1] = min(max(xk + 2.0 * hk * um, LO[k + 1]), HI[k + 1])
    X[n] = float(xn)
    x[:] = X
    return -1, x, lo, hi



class PointKernels:
    """Single-point inverse and forward kinematics of one geometry through the native library.

    With the least Python around them (for a control loop that calls once per tick). Callers
    (``Mechanism``) keep every check and every error message: any result that is not a clean
    success goes to the reference path. Check :attr:`available` first: without the library,
    ``inverse`` and ``forward`` cannot be called.

    Parameters
    ----------
    params : sequence of 5 float
        Geometry (l1, l2, l3, r, R) [m].
    """

    def __init__(self, params):
        self._lib = _library() or None
        self._p = (ctypes.c_double * 5)(*[float(x) for x in params])
        self._d = (ctypes.c_double * 2)()
        self._m = (ctypes.c_double * 3)()
        self._u = (ctypes.c_double * 2)()
        self._t = (ctypes.c_double * 2)()
        self._r = ctypes.c_double()
        self._det = ctypes.c_double()
        self._it = ctypes.c_int()

    @property
    def available(self) -> bool:
        """True when the compiled library is loaded."""
        return self._lib is not None

    def inverse(self, alpha: float, beta: float):
        """Inverse kinematics of one attitude by the native kernel.

        Parameters
        ----------
        alpha, beta : float
            Precession and nutation [rad].

        Returns
        -------
        tuple
            ``(code, d2, d3, m1, m2, m3)``: code 0 when every bar closes, strokes [m], closure
            margins [m^2].
        """
        code = self._lib.tvn_ik_euler(alpha, beta, self._p, self._d, self._m)
        return code, self._d[0], self._d[1], self._m[0], self._m[1], self._m[2]

    def forward(self, d2: float, d3: float, u0, tol: float, max_iter: int):
        """Forward kinematics of one stroke pair by the native Newton kernel (``tvn_fk`` of the C source).

        Parameters
        ----------
        d2, d3 : float
            Target strokes [m].
        u0 : sequence of 2 float
            Start chart point (dimensionless).
        tol : float
            Convergence tolerance on the stroke residual [m].
        max_iter : int
            Iteration budget.

        Returns
        -------
        tuple
            ``(code, u_x, u_y, residual, iterations, det_J)``: code 0 on a clean solve, the final
            chart point, the stroke residual [m], the iteration count and det of the chart Jacobian
            [m^2] at the solution (its sign tells the side of the singularity).
        """
        self._t[0], self._t[1] = d2, d3
        self._u[0], self._u[1] = u0
        code = self._lib.tvn_fk(self._t, self._p, tol, max_iter, self._u, ctypes.byref(self._r),
                                ctypes.byref(self._it), ctypes.byref(self._det))
        return code, self._u[0], self._u[1], self._r.value, self._it.value, self._det.value

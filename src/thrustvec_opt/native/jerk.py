"""The jerk stage's compiled parts: the limit rows of every node and the structured interior point.

:func:`jerk_nodes` evaluates the rows of :func:`thrustvec_opt.native.kernels.jerk_node_functions`
(with their Jacobian and the Hessian of a weighted sum) at every node, in C
(``tvn_batch_jnode`` of ``csrc/tvn_glue.c``) or the CasADi VM; :func:`jerk_ipm` runs the
iteration of :mod:`thrustvec_opt.planning.structured` (``csrc/tvn_jerk.c``), which needs the
compiled library.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from ..errors import BackendError, InputError
from .kernels import JERK_FORCE_ROWS, JERK_NODE_ROWS, jerk_node_functions, planner_library

__all__ = ["jerk_nodes", "jerk_ipm", "JERK_IPM_STATUS", "MAX_JERK_IPM_ITER"]

#: Largest iteration budget of :func:`jerk_ipm` (its filter is allocated per iteration).
MAX_JERK_IPM_ITER = 100_000
#: Return codes of :func:`jerk_ipm`.
JERK_IPM_STATUS = {0: "converged", 1: "iteration budget spent", 2: "no usable Newton step",
                   3: "line search failed", 4: "out of memory", 6: "stalled (one barrier parameter, no progress)",
                   7: "non-finite values"}


@functools.lru_cache(maxsize=16)
def _jerk_node_maps(n: int, forces: bool = False):
    f = jerk_node_functions(forces)
    suffix = "f" if forces else ""
    return f[f"tvn_jnode{suffix}"].map(n), f[f"tvn_jnode{suffix}g"].map(n)


def jerk_nodes(z, q, y=None, *, native: bool | None = None):
    """The jerk stage's node rows at n nodes, with derivatives when ``y`` is given.

    Parameters
    ----------
    z : array_like [n, 6]
        Scaled variables of every node (see :func:`~thrustvec_opt.native.kernels.jerk_node_functions`).
    q : array_like [n, 16] or [n, 26]
        Parameters of every node (see :func:`~thrustvec_opt.native.kernels.jerk_node_functions`);
        26 with the force rows (then always evaluated in the CasADi VM, 16 rows).
    y : array_like [n, 14] or [n, 16], optional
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
    z = np.ascontiguousarray(z, dtype=np.float64)
    q = np.ascontiguousarray(q, dtype=np.float64)
    n = z.shape[0]
    forces = q.ndim == 2 and q.shape[1] == 26
    rows = JERK_FORCE_ROWS if forces else JERK_NODE_ROWS
    if z.shape != (n, 6) or q.shape != (n, 26 if forces else 16) or (y is not None and np.shape(y) != (n, rows)):
        raise InputError(f"jerk_nodes needs z [n, 6], q [n, 16] (or [n, 26] with the force rows) and y "
                         f"[n, {JERK_NODE_ROWS}] (or [n, {JERK_FORCE_ROWS}]), got "
                         f"{z.shape}, {q.shape}" + ("" if y is None else f", {np.shape(y)}"))
    if forces:
        # the force variant is evaluated in the CasADi VM (once per solve, at its start)
        full, value = _jerk_node_maps(n, True)
        if y is None:
            return np.asarray(value(z.T, q.T)).T
        gg, jj, hh = full(z.T, q.T, np.asarray(y, dtype=float).T)
        return (np.asarray(gg).T, np.asarray(jj).reshape(rows, n, 6).transpose(1, 0, 2),
                np.asarray(hh).reshape(6, n, 6).transpose(1, 0, 2))
    lib = planner_library() if native is not False else None
    if native and not lib:
        raise BackendError("native=True needs a C compiler (see thrustvec_opt.native.toolchain)")
    if lib:
        g = np.empty((n, JERK_NODE_ROWS))
        if y is None:
            lib.tvn_batch_jnode_g(z.ctypes.data, q.ctypes.data, n, g.ctypes.data)
            return g
        y = np.ascontiguousarray(y, dtype=np.float64)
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


def jerk_ipm(n: int, q, x, lam, y, s, zl, zu, *, mu: float, tol: float, max_iter: int, mu_min: float,
             mu_factor: float, mu_power: float, trace: bool = False):
    """Run the structured interior point of :mod:`thrustvec_opt.planning.structured` in C.

    The iterate (x, lam, y, s, zl, zu) is updated in place; see that module for the algorithm
    and the meaning of every array (all float64, C-contiguous, shapes below).

    Parameters
    ----------
    n : int
        Number of time intervals N.
    q : ndarray [N+1, 16] or [N+1, 26]
        Node parameters (see :func:`~thrustvec_opt.native.kernels.jerk_node_functions`); 26 with
        the actuator-force rows (the C variant ``tvn_jerk_ipm_f``).
    x : ndarray [4N+4]
        Scaled variables (S, SD, SDD, SG, TT), in and out.
    lam : ndarray [N, 3]
        Multipliers of the path dynamics, in and out.
    y, s, zl, zu : ndarray [N+1, 14] (or [N+1, 16] with the force rows)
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
    lib = planner_library()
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
    forces = isinstance(q, np.ndarray) and q.ndim == 2 and q.shape[1] == 26
    rows = JERK_FORCE_ROWS if forces else JERK_NODE_ROWS
    shapes = {"q": (n + 1, 26 if forces else 16), "x": (4 * n + 4,), "lam": (n, 3), "y": (n + 1, rows),
              "s": (n + 1, rows), "zl": (n + 1, rows), "zu": (n + 1, rows)}
    arrays = {"q": q, "x": x, "lam": lam, "y": y, "s": s, "zl": zl, "zu": zu}
    for name, a in arrays.items():
        if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
                and a.flags.writeable and a.shape == shapes[name]):
            raise InputError(f"jerk_ipm: {name} must be a writeable C-contiguous float64 array of shape "
                             f"{shapes[name]}, got {getattr(a, 'shape', type(a))}")
    opt = np.array([mu, tol, max_iter, mu_min, mu_factor, mu_power, float(trace)], dtype=float)
    info = np.zeros(4)
    entry = lib.tvn_jerk_ipm_f if forces else lib.tvn_jerk_ipm
    code = entry(n, *(arrays[k].ctypes.data for k in ("q", "x", "lam", "y", "s", "zl", "zu")),
                 opt.ctypes.data, info.ctypes.data)
    return int(code), int(info[0]), float(info[1]), float(info[2])

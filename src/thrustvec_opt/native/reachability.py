"""The reachability passes of the discretised TOPP, in C with a Python twin.

The backward controllable sets and the greedy forward pass of
:mod:`thrustvec_opt.planning.reachability`, each step a two-variable LP solved in closed form:
``tvn_reach`` of ``csrc/tvn_glue.c`` in the planner library
(:func:`thrustvec_opt.native.kernels.planner_library`), and without a compiler the same
algorithm as a Python loop (same results to rounding; the tests compare the two).
"""
from __future__ import annotations

import numpy as np

from ..errors import BackendError, InputError
from .kernels import REACH_MAX_ROWS, planner_library

__all__ = ["reach"]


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
        If there are more than :data:`~thrustvec_opt.native.kernels.REACH_MAX_ROWS` (19) rows per
        step (the C kernel's fixed buffers).
    BackendError
        If ``native=True`` and there is no C compiler (as
        :func:`~thrustvec_opt.native.jets.stroke_jets`).
    """
    a, b, c, vmax, h = (np.ascontiguousarray(x, dtype=np.float64) for x in (a, b, c, vmax, h))
    n, nr = a.shape
    if nr > REACH_MAX_ROWS:
        raise InputError(f"at most {REACH_MAX_ROWS} rows per step, got {nr}")
    lo = np.zeros(n + 1)
    hi = np.zeros(n + 1)
    x = np.zeros(n + 1)
    lib = planner_library() if native is not False else None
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

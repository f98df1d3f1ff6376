"""The stroke jets on the planner's hot path: strokes and their first three path derivatives.

The strokes d and d', d'', d''' along a chart curve, from the curve's jet (u, u', u'', u''') at
each point, by CasADi forward-mode AD of the closed-form inverse kinematics
(:func:`thrustvec_opt.native.kernels.jet_function`), looped in C over the points
(``tvn_batch_jets`` of ``csrc/tvn_glue.c``); without a compiler the same Function runs in the
CasADi VM. The geometry is an input, so one compiled library serves every geometry.
"""
from __future__ import annotations

import numpy as np

from ..errors import BackendError
from .kernels import jet_function, planner_library

__all__ = ["stroke_jets"]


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
    u, u1, u2, u3 = (np.ascontiguousarray(np.reshape(x, (-1, 2)), dtype=np.float64) for x in (u, u1, u2, u3))
    n = u.shape[0]
    p = np.ascontiguousarray(np.asarray(params, dtype=float).reshape(5), dtype=np.float64)
    lib = planner_library() if native is not False else None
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

"""The tick witness of the ruckig pass in C (``tvn_witness`` of ``csrc/tvn_glue.c``).

:func:`thrustvec_opt.planning.enforce.witness_ratios` proves most tick transitions with an
explicit three-phase jerk profile; in numpy a chunk of ticks made ~80 temporaries (~0.5 us per
tick). The C loop is the same operations in the same order (the tests compare the two bit for
bit); without a compiler the numpy code runs.
"""
from __future__ import annotations

import numpy as np

from .kernels import planner_library

__all__ = ["witness"]


def witness(position, velocity, acceleration, inverse, limits, dt: float):
    """Per transition the largest |v|, |a|, |j| / limit of the witness (rounding bound included).

    Parameters
    ----------
    position, velocity, acceleration : array_like [N, 2]
        Tick states: strokes [m], velocities [m/s], accelerations [m/s^2].
    inverse : array_like [3, 3]
        The inverse of the phase moments (``enforce._WITNESS_INV``).
    limits : array_like [6]
        v_max (d2, d3) [m/s], a_max [m/s^2], j_max [m/s^3].
    dt : float
        Control tick [s].

    Returns
    -------
    ndarray [N - 1] or None
        The ratios (dimensionless; NaN where a state is not finite), or None without the
        compiled library.
    """
    lib = planner_library()
    if lib is None:
        return None
    P, V, A = (np.ascontiguousarray(np.reshape(x, (-1, 2)), dtype=np.float64)
               for x in (position, velocity, acceleration))
    n = P.shape[0]
    out = np.empty(max(n - 1, 0))
    if n > 1:
        W = np.ascontiguousarray(inverse, dtype=np.float64).reshape(9)
        lim = np.ascontiguousarray(limits, dtype=np.float64).reshape(6)
        lib.tvn_witness(P.ctypes.data, V.ctypes.data, A.ctypes.data, n, W.ctypes.data, lim.ctypes.data, float(dt),
                        out.ctypes.data)
    return out

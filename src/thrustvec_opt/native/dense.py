"""The dense re-sampling of a jerk-stage plan in C: the profile's cubics and the limit ratios.

:func:`thrustvec_opt.planning.acceptance.dense_ratios` samples a plan ``dense`` times per
control tick (3.4e6 samples for a 336 s plan at 1 kHz); in numpy each block made a dozen
temporaries per quantity and per axis. Here a block is two C loops of the planner library
(``tvn_profile_sample`` and ``tvn_dense_ratios`` of ``csrc/tvn_glue.c``) with the path's own jet
(any :class:`~thrustvec_opt.planning.path.ChartPath`, in numpy) evaluated between them; the
stroke jets are the same CasADi kernel as :func:`~thrustvec_opt.native.jets.stroke_jets`. Without
a compiler the callers keep their numpy code (the same formulas; the tests compare the two).
"""
from __future__ import annotations

import numpy as np

from ..errors import ShapeError
from .kernels import planner_library

__all__ = ["profile_sample", "dense_ratios_block", "dense_available"]


def dense_available() -> bool:
    """Whether the compiled dense re-sampling is available (the planner library is loaded).

    Returns
    -------
    bool
        True when :func:`profile_sample` and :func:`dense_ratios_block` can run.
    """
    return planner_library() is not None


def _c(x, dtype=np.float64):
    return np.ascontiguousarray(x, dtype=dtype)


def profile_sample(t_nodes, s, sd, sdd, sigma, i0: int, m: int, step: float, duration: float, last: bool):
    """Samples i0 .. i0 + m - 1 of a jerk-stage profile at t_i = i ``step`` [s], in C.

    The exact cubics of :func:`thrustvec_opt.planning.jerk.sample_time_profile` (same operations),
    at the times of ``np.arange(i0, i0 + m) * step``, the last one replaced by ``duration`` when
    ``last``.

    Parameters
    ----------
    t_nodes : ndarray [K]
        Node times [s] (increasing).
    s, sd, sdd : ndarray [K]
        Path parameter [rad], speed [rad/s] and acceleration [rad/s^2] at the nodes.
    sigma : ndarray [K - 1]
        Path jerk of each interval [rad/s^3].
    i0, m : int
        First sample index and number of samples.
    step : float
        Sample spacing [s].
    duration : float
        The profile's duration [s] (times are clipped to [0, duration]).
    last : bool
        Whether the block's last sample is the re-sampling's last (placed at ``duration``).

    Returns
    -------
    s, s_dot, s_ddot, s_dddot : ndarray [m]
        Path parameter [rad] (clipped to the profile's range), speed [rad/s], acceleration
        [rad/s^2], jerk [rad/s^3].
    k : ndarray [m] of int64
        The interval of each sample (``searchsorted(t_nodes, t, "right") - 1`` clipped to [0, K - 2]).
    """
    lib = planner_library()
    tn, s_, sd_, sdd_, sg = (_c(x) for x in (t_nodes, s, sd, sdd, sigma))
    out = [np.empty(m) for _ in range(4)]
    k = np.empty(m, dtype=np.int64)
    if m:
        lib.tvn_profile_sample(tn.ctypes.data, s_.ctypes.data, sd_.ctypes.data, sdd_.ctypes.data, sg.ctypes.data,
                               tn.size, int(i0), int(m), float(step), float(duration), int(bool(last)),
                               *(x.ctypes.data for x in out), k.ctypes.data)
    return (*out, k)


def dense_ratios_block(params, u, u1, u2, u3, sd, sdd, sddd, k, prev: int, limits, out) -> None:
    """Accumulate one block's largest |v|, |a|, |j| / limit per interval and axis into ``out``, in C.

    Parameters
    ----------
    params : sequence of 5 float
        Geometry (l1, l2, l3, r, R) [m].
    u, u1, u2, u3 : ndarray [m, 2]
        The path's jet at the samples (chart point and its s-derivatives, per rad^k).
    sd, sdd, sddd : ndarray [m]
        Path speed [rad/s], acceleration [rad/s^2] and jerk [rad/s^3] at the samples.
    k : ndarray [m] of int64
        The interval of each sample (non-decreasing).
    prev : int
        The interval of the sample before the block (-1 for none): a sample whose interval
        differs from the one before it is counted in the interval before it too.
    limits : array_like [6]
        v_max (d2, d3) [m/s], a_max [m/s^2], j_max [m/s^3].
    out : ndarray [n, 6], C-contiguous float64
        Running maxima (updated in place): v d2, v d3, a d2, a d3, j d2, j d3 (dimensionless);
        a NaN, once there, stays.

    Raises
    ------
    ShapeError
        ``out`` is not a C-contiguous float64 array of shape (n, 6), or an interval index is
        outside [0, n) (the C loop would write outside it).
    """
    lib = planner_library()
    if not (out.flags.c_contiguous and out.dtype == np.float64 and out.ndim == 2 and out.shape[1] == 6):
        raise ShapeError("out must be a C-contiguous float64 array of shape (n, 6): the C loop writes it in place")
    k = np.asarray(k)
    if k.size and (int(np.max(k)) >= out.shape[0] or int(np.min(k)) < 0):
        raise ShapeError(f"interval indices must lie in [0, {out.shape[0]}), got [{int(np.min(k))}, {int(np.max(k))}]")
    m = int(np.asarray(sd).size)
    if not m:
        return
    arrs = [_c(np.reshape(x, (-1, 2))) for x in (u, u1, u2, u3)]
    p = _c(np.asarray(params, float).reshape(5))
    rates = [_c(x) for x in (sd, sdd, sddd)]
    kk = _c(k, np.int64)
    lim = _c(np.asarray(limits, float).reshape(6))
    lib.tvn_dense_ratios(*(a.ctypes.data for a in arrs), p.ctypes.data, *(x.ctypes.data for x in rates),
                         kk.ctypes.data, m, int(prev), lim.ctypes.data, out.ctypes.data)

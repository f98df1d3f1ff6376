"""The v/a plan's dense check, compiled: stroke derivatives at the check points and the
profile's ratios per segment.

:func:`thrustvec_opt.planning.plan.va_plan` checks a v/a profile at ``sub + 1`` points of every
segment, again after every re-solve. The check points do not change between the rounds, so
their stroke derivatives d', d'' are computed once (:func:`jets2`: the closed-form inverse
kinematics differentiated twice along the path's chart jet by CasADi's forward-mode AD, as
:func:`~thrustvec_opt.native.kernels.jet_function` does to third order, at half its cost; the
geometry an input, one library per machine) and every round's ratios are one C loop
(:func:`ratios`). Both run in the library ``thrustvec_va`` (``csrc/tva_check.c``), built and
cached by :func:`thrustvec_opt.native.toolchain.open_library`; without a compiler the same
Function runs in the CasADi VM and the ratios in numpy (the tests compare the two, and the
jets with finite differences).
"""
from __future__ import annotations

import ctypes
import functools
import importlib.resources
import threading

import casadi as ca
import numpy as np

from ..errors import BackendError, ShapeError
from ..model.symbolic import axis_expressions, chart_axis
from .codegen import casadi_c_source
from .toolchain import open_library

__all__ = ["jets2_function", "jets2", "ratios", "va_library"]


@functools.lru_cache(maxsize=1)
def jets2_function() -> ca.Function:
    """The CasADi Function of the first two stroke derivatives along a chart curve (cached).

    Returns
    -------
    casadi.Function
        ``tva_j2(u, u1, u2, p) -> (d1, d2)``: for the curve with jet (u, u', u'') per unit of
        its parameter (dimensionless per unit^k) and the geometry p = (l1, l2, l3, r, R) [m],
        the strokes' first and second derivatives [m per unit^k].
    """
    u, u1, u2 = (ca.SX.sym(n, 2) for n in ("u", "u1", "u2"))
    p = ca.SX.sym("p", 5)
    t = ca.SX.sym("t")
    # the Taylor curve through u with the given derivatives: d^k/dt^k at t = 0 are the jets
    curve = u + u1 * t + u2 * (t**2 / 2)
    d0 = axis_expressions(*chart_axis(curve), [p[i] for i in range(5)])["strokes"]
    d1 = ca.jacobian(d0, t)
    d2 = ca.jacobian(d1, t)
    return ca.Function("tva_j2", [u, u1, u2, p], [ca.substitute(x, t, 0) for x in (d1, d2)],
                       ["u", "u1", "u2", "p"], ["d1", "d2"], {"cse": True})


def _sources() -> dict[str, str]:
    src, hdr = casadi_c_source({"tva_j2": jets2_function()}, "tva_kin")
    glue = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tva_check.c").read_text()
    return {"tva_kin.c": src, "tva_kin.h": hdr, "tva_check.c": glue}


def _declare(lib: ctypes.CDLL) -> None:
    vp, i64 = ctypes.c_void_p, ctypes.c_int64
    lib.tva_jets2.argtypes = [vp, vp, vp, vp, i64, vp]
    lib.tva_jets2.restype = None
    lib.tva_ratios.argtypes = [i64, i64, vp, vp, vp, vp, vp, vp, vp, vp, vp]
    lib.tva_ratios.restype = None


_lib = None
_lock = threading.Lock()


def va_library() -> ctypes.CDLL | None:
    """The loaded ``thrustvec_va`` library (built or found in the cache on the first call), or None.

    Returns
    -------
    ctypes.CDLL or None
        None without a C compiler or when the build fails (the process's one
        :class:`~thrustvec_opt.errors.CompiledFallbackWarning` says which); the answer is kept
        for the process.
    """
    global _lib
    if _lib is None:
        with _lock:
            if _lib is None:
                opened = open_library("thrustvec_va", _sources, _declare, what="the v/a check kernels")
                _lib = False if opened is None else opened[0]
    return _lib or None


def _f64(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


def _library(native):
    lib = va_library() if native is not False else None
    if native and lib is None:
        raise BackendError("the compiled v/a check needs a C compiler (see thrustvec_opt.native.toolchain)")
    return lib


def jets2(params, u, u1, u2, *, native: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """First and second stroke derivatives along a chart curve, vectorised.

    Parameters
    ----------
    params : sequence of 5 float
        Geometry (l1, l2, l3, r, R) [m].
    u, u1, u2 : array_like, shape (N, 2)
        Chart points and their first two derivatives with respect to the curve parameter.
    native : bool, optional
        Force (True) or avoid (False) the compiled kernel; default: compiled when available.

    Returns
    -------
    d1, d2 : ndarray, shape (N, 2)
        d' [m per unit] and d'' [m per unit^2]; NaN where a bar cannot close.

    Raises
    ------
    BackendError
        ``native=True`` without a C compiler.
    """
    u, u1, u2 = (_f64(np.reshape(x, (-1, 2))) for x in (u, u1, u2))
    n = u.shape[0]
    p = _f64(np.asarray(params, dtype=float).reshape(5))
    lib = _library(native)
    if lib is not None:
        out = np.empty((n, 4))
        if n:
            lib.tva_jets2(u.ctypes.data, u1.ctypes.data, u2.ctypes.data, p.ctypes.data, n, out.ctypes.data)
        return out[:, 0:2], out[:, 2:4]
    if n == 0:
        return np.empty((0, 2)), np.empty((0, 2))
    d1, d2 = jets2_function()(u.T, u1.T, u2.T, np.repeat(p[:, None], n, axis=1))
    return np.asarray(d1).T, np.asarray(d2).T


def ratios(b, a, ds, dd, ddd, v_max, a_max, *, native: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Largest speed and acceleration ratios of a v/a profile on each segment, at given check points.

    Parameters
    ----------
    b : ndarray, shape (n+1,) or more
        s_dot^2 at the segments' first nodes [rad^2/s^2] (the first n are used).
    a : ndarray, shape (n,)
        s_ddot on each segment [rad/s^2]; b is b_k + 2 a_k (s - s_k) on segment k.
    ds : ndarray, shape (n, m)
        The check points' offsets s - s_k from their segment's first node [rad].
    dd, ddd : ndarray, shape (n, m, 2)
        d' [m/rad] and d'' [m/rad^2] at the check points.
    v_max, a_max : array_like, shape (2,)
        Limits per axis [m/s], [m/s^2].
    native : bool, optional
        Force (True) or avoid (False) the compiled loop; default: compiled when available.

    Returns
    -------
    rv, ra : ndarray, shape (n,)
        Per segment, the largest |d'| sqrt(b) / v_max and |d' a + d'' b| / a_max over its check
        points and both axes (dimensionless; b clipped at 0; NaN where a derivative is NaN).

    Raises
    ------
    BackendError
        ``native=True`` without a C compiler.
    ShapeError
        The compiled loop got fewer than n entries of ``b`` or ``a``, or ``dd``, ``ddd`` not n x m x 2.
    """
    n, m = ds.shape
    v = _f64(np.asarray(v_max, dtype=float).reshape(2))
    acc = _f64(np.asarray(a_max, dtype=float).reshape(2))
    lib = _library(native)
    if lib is not None:
        b, a, ds = _f64(b), _f64(a), _f64(ds)
        dd, ddd = _f64(dd), _f64(ddd)
        if b.size < n or a.size < n or dd.size != 2 * n * m or ddd.size != 2 * n * m:
            raise ShapeError(f"ratios: b, a need n = {n} entries and dd, ddd n x {m} x 2")
        rv, ra = np.empty(n), np.empty(n)
        lib.tva_ratios(n, m, b.ctypes.data, a.ctypes.data, ds.ctypes.data, dd.ctypes.data, ddd.ctypes.data,
                       v.ctypes.data, acc.ctypes.data, rv.ctypes.data, ra.ctypes.data)
        return rv, ra
    dd, ddd = np.reshape(dd, (n, m, 2)), np.reshape(ddd, (n, m, 2))
    bb = np.maximum(b[:n, None] + 2.0 * a[:n, None] * ds, 0.0)[..., None]
    vel = np.abs(dd) * np.sqrt(bb) / v
    accr = np.abs(dd * a[:n, None, None] + ddd * bb) / acc
    return np.max(vel, axis=(1, 2)), np.max(accr, axis=(1, 2))

"""The compiled batch library of the inverse dynamics, one per geometry, and its VM fallback.

The functions of :func:`~thrustvec_opt.dynamics.model.dynamics_functions` go through CasADi's C
generator (``tvd_dyn.c``); the loops over samples are ``native/csrc/tvd_batch.c``, whose work
sizes come from ``tvd_batch_sizes.h``, written next to it at build time. The library is built,
cached and loaded by :func:`thrustvec_opt.native.toolchain.open_library` (one cache key, one
warning when there is no compiler); without it :func:`run_batch` evaluates the same functions
in the CasADi virtual machine (~50x slower, the same numbers).
"""
from __future__ import annotations

import ctypes
import importlib.resources
import threading

import numpy as np

from ..model.geometry import Geometry
from ..native.batch import geometry_key
from ..native.codegen import casadi_c_source
from ..native.toolchain import open_library
from .model import dynamics_functions

__all__ = ["batch_sources", "batch_library", "run_batch"]

_SIZES = (("SZ_ARG", "sz_arg"), ("SZ_RES", "sz_res"), ("SZ_IW", "sz_iw"), ("SZ_W", "sz_w"))

_lock = threading.Lock()
_libraries: dict = {}


def batch_sources(geometry: Geometry) -> dict[str, str]:
    """The C sources of the batch library of ``geometry``.

    Parameters
    ----------
    geometry : Geometry
        The mechanism's parameters, baked into the generated code.

    Returns
    -------
    dict of str to str
        File name -> text: ``tvd_dyn.c`` and ``tvd_dyn.h`` (CasADi's code of the four kernels
        ``tvd_<kind>``), ``tvd_batch_sizes.h`` (their largest work sizes) and ``tvd_batch.c``
        (the loops, the packaged ``native/csrc/tvd_batch.c``).
    """
    kernels = {f"tvd_{k}": fn for k, fn in dynamics_functions(geometry).items()}
    src, hdr = casadi_c_source(kernels, "tvd_dyn")
    sizes = "".join(f"#define {macro} {max(max(getattr(f, m)() for f in kernels.values()), 1)}\n"
                    for macro, m in _SIZES)
    loops = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvd_batch.c").read_text()
    return {"tvd_dyn.c": src, "tvd_dyn.h": hdr,
            "tvd_batch_sizes.h": f"/* Work sizes of the kernels of tvd_dyn.c, for tvd_batch.c. */\n{sizes}",
            "tvd_batch.c": loops}


def _declare_for(geometry: Geometry):
    def declare(lib: ctypes.CDLL) -> None:
        vp, i64 = ctypes.c_void_p, ctypes.c_int64
        for name in (f"tvd_batch_{k}" for k in dynamics_functions(geometry)):
            fn = getattr(lib, name)
            fn.argtypes = [vp, vp, vp, i64, vp, vp, vp, vp]
            fn.restype = i64
    return declare


def batch_library(geometry: Geometry) -> ctypes.CDLL | None:
    """The compiled batch library of ``geometry``, cached on disk and in the process.

    Parameters
    ----------
    geometry : Geometry
        The mechanism's parameters.

    Returns
    -------
    ctypes.CDLL or None
        The library with ``tvd_batch_<kind>`` declared, or None without one (no compiler, or
        it failed: the process's one fallback warning says which).
    """
    if geometry in _libraries:  # without the lock: a dict read is atomic, and the common case
        return _libraries[geometry]
    with _lock:
        if geometry not in _libraries:
            opened = open_library("thrustvec_dyn", lambda: batch_sources(geometry), _declare_for(geometry),
                                  what="the dynamics library", parts=geometry_key(geometry))
            _libraries[geometry] = None if opened is None else opened[0]
        return _libraries[geometry]


def _unstack(m, n, r, c):
    return np.asarray(m).reshape(r, n, c).transpose(1, 0, 2)


def run_batch(kind: str, geometry: Geometry, u, a, b, p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One kernel of :func:`~thrustvec_opt.dynamics.model.dynamics_functions` over N samples.

    By the compiled loop of :func:`batch_library`, else by the CasADi VM (the same numbers).
    Nothing is checked here: the callers have.

    Parameters
    ----------
    kind : str
        ``"chart"``, ``"strokes"``, ``"chart_w"`` or ``"strokes_w"``.
    geometry : Geometry
        The mechanism's parameters.
    u : ndarray [N, 2]
        Chart points [1].
    a, b : ndarray [N, 2]
        Rates and accelerations: u_dot [1/s], u_ddot [1/s^2] for the chart kernels, d_dot
        [m/s], d_ddot [m/s^2] for the stroke kernels.
    p : ndarray [25]
        :func:`~thrustvec_opt.dynamics.model.parameter_vector`.

    Returns
    -------
    f : ndarray [N, 2]
        Actuator forces [N].
    wrench : ndarray [N, 6]
        Bulkhead force [N] and moment [N m] (zero for ``chart`` and ``strokes``).
    Jt : ndarray [N, 2, 2]
        The stroke Jacobian [m], transposed per sample: ``Jt[k, col, row]``.
    """
    n = u.shape[0]
    lib = batch_library(geometry)
    if lib is None:
        out = dynamics_functions(geometry)[kind](u.T, a.T, b.T, p)
        return np.asarray(out[0]).T, np.asarray(out[1]).T, _unstack(out[2], n, 2, 2).transpose(0, 2, 1)
    args = [np.ascontiguousarray(x, dtype=np.float64) for x in (u, a, b, p)]
    f, w, J = np.empty((n, 2)), np.empty((n, 6)), np.empty((n, 2, 2))
    getattr(lib, f"tvd_batch_{kind}")(
        *(x.ctypes.data for x in args[:3]),
        n,
        args[3].ctypes.data,
        f.ctypes.data,
        w.ctypes.data,
        J.ctypes.data,
    )
    return f, w, J  # J is stored column-major per sample: J[k, col, row]

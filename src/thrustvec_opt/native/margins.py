"""The compiled workspace margins: a loop in C over a CasADi-generated constraint kernel.

The caller (:class:`thrustvec_opt.planning.workspace.WorkspaceModel`) passes the kernel, a
CasADi Function ``(u, q) -> (m, d, g)`` of one chart point u and a parameter vector q (the
constraints of :func:`thrustvec_opt.analysis.constraints.margins_function`, with the geometry
and every device limit an input, so that one library serves every geometry); this module
generates its C, compiles it with ``csrc/tvw_glue.c`` into one shared library (cached on disk by
:func:`thrustvec_opt.native.toolchain.open_library`, keyed by its sources) and calls it on numpy
buffers. The CasADi VM evaluates the same constraints at ~13 us per point; the compiled loop at
well under one. Without a compiler :func:`open_margins` is None and the caller keeps the VM.
"""
from __future__ import annotations

import ctypes
import importlib.resources
import threading

import casadi as ca
import numpy as np

from .codegen import casadi_c_source
from .toolchain import open_library

__all__ = ["MarginsKernel", "open_margins"]

_STEM = "thrustvec_margins"
_opened: dict[str, object] = {}
_lock = threading.Lock()


def _declare(lib: ctypes.CDLL) -> None:
    vp, i64 = ctypes.c_void_p, ctypes.c_int64
    lib.tvw_margins.argtypes = [vp, i64, vp, vp, i64, vp]
    lib.tvw_margins.restype = None
    lib.tvw_scan.argtypes = [vp, i64, vp, vp, i64, vp, vp, vp, vp, vp]
    lib.tvw_scan.restype = None


class MarginsKernel:
    """A loaded margins library: :meth:`evaluate` fills the rows of ``WorkspaceModel.evaluate``.

    Parameters
    ----------
    lib : ctypes.CDLL
        The library (``tvw_margins`` declared).
    """

    def __init__(self, lib: ctypes.CDLL):
        self._lib = lib

    def evaluate(self, u, q: np.ndarray, sel: np.ndarray) -> np.ndarray:
        """Margins at chart points.

        Parameters
        ----------
        u : array_like, shape (N, 2)
            Chart points (dimensionless).
        q : ndarray, shape (nq,)
            The kernel's parameters (float64, C-contiguous); q[5], q[6] the stroke range [m].
        sel : ndarray of int64, shape (k,)
            Which of the kernel's constraints g to return, in order.

        Returns
        -------
        ndarray, shape (N, 7 + k)
            Per point: the three closure margins [m^2], the four stroke-range margins [m], the
            selected constraints (their own units); -inf where undefined or outside the
            hemisphere, as :meth:`~thrustvec_opt.planning.workspace.WorkspaceModel.evaluate`.
        """
        u = np.ascontiguousarray(np.reshape(u, (-1, 2)), dtype=np.float64)
        n = u.shape[0]
        out = np.empty((n, 7 + sel.size))
        if n:
            self._lib.tvw_margins(u.ctypes.data, n, q.ctypes.data, sel.ctypes.data, sel.size, out.ctypes.data)
        return out


    def scan(self, u, q: np.ndarray, sel: np.ndarray):
        """The first pass of :meth:`~thrustvec_opt.planning.workspace.WorkspaceModel.scan_points`.

        Parameters
        ----------
        u : array_like, shape (N, 2)
            The pass's chart points (dimensionless), N >= 1.
        q, sel : ndarray
            As :meth:`evaluate`.

        Returns
        -------
        G : ndarray, shape (N, 7 + k)
            The margins of :meth:`evaluate` with NaN as -inf (their units).
        best : float
            The smallest margin.
        col, row : int
            The first column and the first row whose minimum it is.
        close : ndarray of bool, shape (N - 1,)
            The stretches between neighbours that the second pass evaluates: all of them when
            N = 1 or a margin is not finite, else where some margin's smaller end is below twice
            its largest change between neighbours.
        """
        u = np.ascontiguousarray(np.reshape(u, (-1, 2)), dtype=np.float64)
        n = u.shape[0]
        G = np.empty((n, 7 + sel.size))
        best = np.empty(1)
        at = np.zeros(2, dtype=np.int64)
        close = np.zeros(max(n - 1, 0), dtype=np.uint8)
        self._lib.tvw_scan(u.ctypes.data, n, q.ctypes.data, sel.ctypes.data, sel.size, G.ctypes.data,
                           best.ctypes.data, at.ctypes.data, at[1:].ctypes.data, close.ctypes.data)
        return G, float(best[0]), int(at[0]), int(at[1]), close.view(bool)


def _sources(function: ca.Function) -> dict[str, str]:
    src, hdr = casadi_c_source({"tvw_g": function}, "tvw_kin")
    ng = int(function.size1_out(2)) * int(function.size2_out(2))
    glue = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvw_glue.c").read_text()
    # the size of the kernel's constraint vector, for the glue's buffer
    config = f"#ifndef TVW_CONFIG_H\n#define TVW_CONFIG_H\n#define TVW_NG {ng}\n#endif\n"
    return {"tvw_kin.c": src, "tvw_kin.h": hdr, "tvw_config.h": config, "tvw_glue.c": glue}


def open_margins(key: str, function) -> MarginsKernel | None:
    """The compiled margins kernel of ``function`` (built and cached on first use), or None.

    Parameters
    ----------
    key : str
        Names ``function`` for the process (the same key must always mean the same function,
        e.g. ``"bodies=3"``); generating the C is done once per key and process.
    function : callable
        ``function() -> casadi.Function`` ``(u, q) -> (m (3), d (2), g)``; called only when a
        library has to be found or built.

    Returns
    -------
    MarginsKernel or None
        None without a C compiler, or when the build or the cache fails (the process's one
        :class:`~thrustvec_opt.errors.CompiledFallbackWarning` says which).
    """
    with _lock:
        if key not in _opened:
            opened = open_library(_STEM, lambda: _sources(function()), _declare, what="the workspace margins kernel",
                                  parts=(key,))
            _opened[key] = MarginsKernel(opened[0]) if opened is not None else None
        return _opened[key]

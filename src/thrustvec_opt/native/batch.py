"""The compiled batch kinematics of one geometry: a shared library and its raw loops, no more.

The CasADi virtual machine costs about 2 us per attitude in :meth:`Mechanism.inverse`; the
same closed form as generated C (:mod:`thrustvec_opt.native.codegen`) looped over N points in C costs
tens of nanoseconds. :class:`BatchLibrary` builds that loop (``csrc/tvc_batch.c``, around the
firmware code of :func:`~thrustvec_opt.native.codegen.c_sources` for the geometry) into a shared
library with the system C compiler (:mod:`thrustvec_opt.native.toolchain`), caches it and calls it through ctypes on
numpy buffers (no copies for contiguous float64 input; the output is written in place).

A library is built, keyed and loaded by :func:`thrustvec_opt.native.toolchain.load_library` (the key:
its C source, which embeds the geometry, the compiler and its version, the flags, the CasADi
and package versions and the platform).

This module knows nothing about :class:`~thrustvec_opt.kinematics.mechanism.Mechanism`: the caller passes
the reference implementation's calls (``whole``, ``single``) with which a batch the C loop
stopped on is re-raised with the reference's error. :class:`~thrustvec_opt.kinematics.mechanism.Mechanism`
uses it for its large batches, :class:`~thrustvec_opt.kinematics.compiled.CompiledKinematics` for its
array API.
"""
from __future__ import annotations

import ctypes
import importlib.resources
from pathlib import Path

import numpy as np

from ..errors import InputError, WorkspaceError
from ..model.geometry import Geometry
from ..model.symbolic import KinematicFunctions
from .codegen import c_sources
from .toolchain import load_library
from .toolchain import open_library as _open_cached

__all__ = ["BatchLibrary", "open_library", "geometry_key"]

_PREFIX = "tvc"
_STEM = "thrustvec_batch"
_FK_CODES = {0: "ok", 1: "input", 2: "unreachable", 3: "stroke range", 4: "not converged", 5: "guess",
             6: "other branch"}


def geometry_key(geometry: Geometry) -> tuple[str, str]:
    """The parts of a library's cache key that a geometry baked into its code adds.

    Parameters
    ----------
    geometry : Geometry
        The geometry.

    Returns
    -------
    tuple of str
        Its parameters and its stroke range, as ``repr`` text (exact floats).
    """
    return repr(geometry.parameters), repr((geometry.stroke_min, geometry.stroke_max))


def _sources(geometry: Geometry, functions: KinematicFunctions) -> dict[str, str]:
    sources = c_sources(geometry, prefix=_PREFIX, functions=functions)
    # the loops over the generated code, which includes them as tvc.h and tvc_kin.h (_PREFIX)
    sources["tvc_batch.c"] = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvc_batch.c").read_text()
    return sources


def _declare(lib: ctypes.CDLL) -> None:
    vp, i64 = ctypes.c_void_p, ctypes.c_int64
    for name in ("tvc_batch_ik_euler", "tvc_batch_ik_chart"):
        fn = getattr(lib, name)
        fn.argtypes = [vp, vp, i64, vp, vp, vp, ctypes.c_int]
        fn.restype = i64
    lib.tvc_batch_fk.argtypes = [vp, vp, i64, ctypes.c_double, ctypes.c_int, vp, vp, vp, vp]
    lib.tvc_batch_fk.restype = i64
    lib.tvc_fk.argtypes = [ctypes.c_double, ctypes.c_double, vp, ctypes.c_double, ctypes.c_int, vp]
    lib.tvc_fk.restype = ctypes.c_int


def _f64(x) -> np.ndarray:
    """C-contiguous float64 view of x (no copy when it already is one)."""
    return np.ascontiguousarray(x, dtype=np.float64)


class BatchLibrary:
    """The loaded batch library of one geometry (built and cached on first use).

    Parameters
    ----------
    geometry : Geometry
        The geometry baked into the compiled code.
    functions : KinematicFunctions
        Its CasADi functions (for example ``Mechanism.functions``), from which the C is generated.
    compiler : str
        C compiler command.
    cache_dir : path
        Where the compiled libraries live.

    Raises
    ------
    OSError
        If the library can be neither loaded nor built (the compiler failed, or the cache
        directory cannot be written); :func:`open_library` turns that into a warning.

    Attributes
    ----------
    lib : ctypes.CDLL
        The loaded library.
    library_path : Path
        The cached shared library.

    Notes
    -----
    A loaded library is process-local and does not pickle: its owners (``Mechanism``,
    ``CompiledKinematics``) drop it when pickled and open it again in the new process.
    """

    def __init__(self, geometry: Geometry, functions: KinematicFunctions, *, compiler: str, cache_dir):
        self.geometry = geometry
        self.lib, self.library_path = load_library(_STEM, _sources(geometry, functions), _declare, compiler=compiler,
                                                   cache_dir=cache_dir, parts=geometry_key(geometry))

    @classmethod
    def _of(cls, geometry: Geometry, lib: ctypes.CDLL, path: Path) -> BatchLibrary:
        self = cls.__new__(cls)
        self.geometry, self.lib, self.library_path = geometry, lib, path
        return self

    def __repr__(self) -> str:
        return f"BatchLibrary({self.geometry!r}, {str(self.library_path)!r})"

    @staticmethod
    def _raise_like_reference(kind: int, i: int, whole, single, inputs_valid):
        """Raise the reference implementation's error for a batch the C loop stopped on.

        The reference checks every input before any closure, so an invalid input anywhere
        wins over an open bar at ``i``; its input checks raise before it evaluates anything,
        so delegating the whole batch costs nothing then. An open bar (or a stroke out of range)
        is re-raised from the single sample with the batch index attached.
        """
        if kind == 1 or not inputs_valid():
            whole()
        else:
            try:
                single()
            except WorkspaceError as exc:
                raise WorkspaceError(str(exc), attitude=exc.attitude, branch=exc.branch, index=i,
                                     strokes=exc.strokes) from None
        raise AssertionError(f"compiled and reference kinematics disagree on sample {i}")  # pragma: no cover

    def _settle(self, call, bad: int, kind, whole, single, inputs_valid) -> None:
        """Raise the reference's error when the loop ``call(check_range)`` stopped at ``bad``."""
        if bad >= 0 and kind.value == 3:
            # the reference checks every closure before any stroke range: finish without it
            first = bad
            bad = call(0)
            if bad < 0:
                self._raise_like_reference(3, first, whole, lambda: single(first, True), inputs_valid)
        if bad >= 0:
            self._raise_like_reference(kind.value, bad, whole, lambda: single(bad, False), inputs_valid)

    def inverse_euler(self, a: np.ndarray, b: np.ndarray, d: np.ndarray, *, check_range: bool,
                      whole, single, inputs_valid) -> np.ndarray:
        """Strokes [m] of attitudes (a[i], b[i]) [rad] into ``d`` (C-contiguous float64, shape (N, 2)
        or any shape of 2 N elements); returns ``d``.

        Parameters
        ----------
        a, b : ndarray, shape (N,)
            C-contiguous float64 precession and nutation [rad].
        d : ndarray
            Output, filled in place.
        check_range : bool
            Also refuse strokes outside the geometry's stroke range.
        whole : callable
            ``whole()`` runs the reference on the caller's original input and raises its error
            (called when an input is invalid).
        single : callable
            ``single(i, check_range)`` runs the reference on sample ``i`` alone and raises.
        inputs_valid : callable
            ``inputs_valid()`` is True when every input passes the reference's input checks.

        Returns
        -------
        ndarray
            ``d``, filled with the strokes [m].

        Raises
        ------
        WorkspaceError, InputError
            The reference's error for the first sample that fails, with its batch index.
        """
        mbad = np.empty(3)
        kind = ctypes.c_int(0)

        def call(rng):
            return self.lib.tvc_batch_ik_euler(a.ctypes.data, b.ctypes.data, a.size, d.ctypes.data,
                                               mbad.ctypes.data, ctypes.byref(kind), rng)

        self._settle(call, int(call(int(check_range))), kind, whole, single, inputs_valid)
        return d

    def inverse_chart(self, u: np.ndarray, d: np.ndarray, *, check_range: bool, whole, single,
                      inputs_valid) -> np.ndarray:
        """Strokes [m] of chart points into ``d``, as :meth:`inverse_euler` does for attitudes.

        Parameters
        ----------
        u : ndarray, shape (N, 2)
            C-contiguous float64 chart points (n_x, n_y), |u| < 1.
        d : ndarray
            Output, filled in place.
        check_range : bool
            Also refuse strokes outside the geometry's stroke range.
        whole, single, inputs_valid : callable
            The reference calls, as in :meth:`inverse_euler`.

        Returns
        -------
        ndarray
            ``d``, filled with the strokes [m].

        Raises
        ------
        WorkspaceError, InputError
            The reference's error for the first sample that fails, with its batch index.
        """
        mbad = np.empty(3)
        kind = ctypes.c_int(0)

        def call(rng):
            return self.lib.tvc_batch_ik_chart(u.ctypes.data, None, u.shape[0], d.ctypes.data,
                                               mbad.ctypes.data, ctypes.byref(kind), rng)

        self._settle(call, int(call(int(check_range))), kind, whole, single, inputs_valid)
        return d

    def newton_chart(self, u0, target, tol: float = 1e-13, max_iter: int = 60):
        """Damped Newton in the chart for every row (the C twin of Mechanism.forward's loop).

        Parameters
        ----------
        u0 : array_like, shape (n, 2)
            Starting chart points.
        target : array_like, shape (n, 2)
            Stroke pairs to reach [m].
        tol : float, optional
            Convergence tolerance on the max-norm stroke residual [m] (default 1e-13).
        max_iter : int, optional
            Newton iterations per point (default 60).

        Returns
        -------
        u : ndarray, shape (n, 2)
            Final chart points.
        iterations : int
            Largest iteration count.
        residual : ndarray, shape (n,)
            Max-norm stroke residuals [m].
        converged : ndarray of bool, shape (n,)
            Converged points (including solutions on another branch, which the caller's
            home-side check rejects).
        unreachable : ndarray of bool, shape (n,)
            Points where Newton stalled with a residual above ``FK_UNREACHABLE_RESIDUAL``.

        Raises
        ------
        InputError
            If the C code rejects an input (non-finite, or a stroke outside the range).
        WorkspaceError
            If a start point cannot close a bar (branch ``"guess"``).
        """
        u0 = _f64(u0).reshape(-1, 2)
        target = _f64(target).reshape(-1, 2)
        n = target.shape[0]
        u = np.empty((n, 2))
        resid = np.empty(n)
        iters = np.empty(n, dtype=np.intc)
        codes = np.empty(n, dtype=np.intc)
        self.lib.tvc_batch_fk(target.ctypes.data, u0.ctypes.data, n, float(tol), int(max_iter),
                              u.ctypes.data, resid.ctypes.data, iters.ctypes.data, codes.ctypes.data)
        if np.any(codes == 1) or np.any(codes == 3):
            i = int(np.flatnonzero((codes == 1) | (codes == 3))[0])
            raise InputError(f"compiled forward kinematics rejected input {i}: {_FK_CODES[int(codes[i])]}")
        guess_bad = np.flatnonzero(codes == 5)
        if guess_bad.size:
            i = int(guess_bad[0])
            raise WorkspaceError(f"the guess u={u0[i].tolist()} at index {i} is not reachable", index=i,
                                 branch="guess")
        # code 6 solves the equations on another branch: report it converged, as the VM Newton
        # does, and let Mechanism.forward's home-side check reject it
        return u, int(iters.max(initial=0)), resid, (codes == 0) | (codes == 6), codes == 2

    def forward_one(self, d2: float, d3: float, guess, tol: float, max_iter: int):
        """The C forward kinematics of one stroke pair.

        Parameters
        ----------
        d2, d3 : float
            Strokes [m].
        guess : array_like, shape (2,), or None
            Starting chart point (None: home).
        tol : float
            Convergence tolerance on the stroke residual [m].
        max_iter : int
            Newton iterations.

        Returns
        -------
        code : int
            0 for a clean solution; anything else is for the reference to explain.
        result : ctypes.Structure
            Fields ``u`` (chart point), ``alpha``, ``beta`` [rad], ``residual`` [m], ``iterations``.
        """
        res = _FkResult()
        g = None if guess is None else (ctypes.c_double * 2)(*np.asarray(guess, dtype=float))
        code = self.lib.tvc_fk(float(d2), float(d3), g, float(tol), int(max_iter), ctypes.byref(res))
        return code, res


class _FkResult(ctypes.Structure):
    _fields_ = [("u", ctypes.c_double * 2), ("alpha", ctypes.c_double), ("beta", ctypes.c_double),
                ("residual", ctypes.c_double), ("iterations", ctypes.c_int), ("converged", ctypes.c_int)]


def open_library(geometry: Geometry, functions: KinematicFunctions, *, cache_dir=None,
                 compiler: str | None = None) -> BatchLibrary | None:
    """The :class:`BatchLibrary` of ``geometry``, or None (with one
    :class:`~thrustvec_opt.native.toolchain.CompiledFallbackWarning` per process) when it cannot be had.

    Parameters
    ----------
    geometry : Geometry
        The geometry.
    functions : KinematicFunctions
        Its CasADi functions.
    cache_dir : path, optional
        Default :func:`~thrustvec_opt.native.toolchain.cache_directory`.
    compiler : str, optional
        Default :func:`~thrustvec_opt.native.toolchain.find_compiler`.

    Returns
    -------
    BatchLibrary or None
        None when there is no compiler, the compiler fails or the cache directory is unusable;
        the warning says which.
    """
    opened = _open_cached(_STEM, lambda: _sources(geometry, functions), _declare, what="the batch kinematics library",
                          compiler=compiler, cache_dir=cache_dir, parts=geometry_key(geometry))
    return None if opened is None else BatchLibrary._of(geometry, *opened)

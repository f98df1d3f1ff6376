"""Fast batch kinematics: the CasADi-generated C, compiled once per geometry and cached on disk.

The CasADi virtual machine costs about 2 us per attitude in :meth:`Mechanism.inverse`; the
same closed form as generated C (:mod:`thrustvec_opt.native.codegen`) looped over N points in C costs
tens of nanoseconds. :class:`CompiledKinematics` is the array API of that loop: the shared
library of :mod:`thrustvec_opt.native.batch`, built with the system C compiler, cached in a per-user
directory and called through ctypes on numpy buffers (no copies for contiguous float64 input;
the output is written in place). It shares the library with its
:class:`~thrustvec_opt.kinematics.mechanism.Mechanism`, which uses it for its own large batches.

* Cache directory: ``$THRUSTVEC_CACHE_DIR``, else ``$XDG_CACHE_HOME/thrustvec_opt``, else
  ``~/.cache/thrustvec_opt``. A library is keyed by a SHA-256 of its C source (which embeds the
  geometry), the compiler and its version, the flags, the CasADi and package versions and the
  platform, and is published with an atomic rename, so concurrent processes never see a
  half-written file (at worst both compile, and one rename wins) (:mod:`thrustvec_opt.native.toolchain`).
* Compiler: ``$THRUSTVEC_CC`` (set it to ``none`` to disable compilation), else ``$CC``, else
  ``cc``, ``gcc`` or ``clang`` on the PATH.
* Fallback: without a working compiler every call goes to the CasADi VM through
  :class:`~thrustvec_opt.kinematics.mechanism.Mechanism`, with the same results, after one
  :class:`CompiledFallbackWarning` per process.

Unreachable attitudes raise :class:`~thrustvec_opt.errors.WorkspaceError` with the same text,
``attitude``, ``branch`` and ``index`` as :meth:`Mechanism.inverse`.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ..errors import BackendError, InputError, InputTypeError, ShapeError
from ..model.attitude import real_array
from ..model.geometry import Geometry

# re-exported: the toolchain's public names were defined here before it had a module of its own
from ..native.toolchain import CFLAGS, CompiledFallbackWarning, cache_directory, find_compiler, warn_fallback
from .arrays import BETA_LIMIT, broadcast_pair
from .forward import ForwardResult
from .mechanism import Mechanism

__all__ = ["CompiledKinematics", "compiled_inverse", "CompiledFallbackWarning", "find_compiler",
           "cache_directory", "CFLAGS"]


class CompiledKinematics:
    """Inverse and forward kinematics of one geometry through the cached compiled library.

    Parameters
    ----------
    geometry : Geometry, optional
        The geometry (baked into the compiled code); default :meth:`Geometry.paper`.
    cache_dir : path, optional
        Where compiled libraries live; default :func:`cache_directory`.
    compiler : str or None, optional
        C compiler command; default :func:`find_compiler`. ``None`` forces the VM fallback.
    mechanism : Mechanism, optional
        The reference implementation to pair with (its large batches then reuse this library);
        built from ``geometry`` by default.

    Attributes
    ----------
    backend : str
        ``"c"`` when the compiled library is in use, ``"casadi"`` for the VM fallback.
    library_path : Path or None
        The cached shared library.
    mechanism : Mechanism
        The reference implementation (used for the fallback and for error messages).

    Raises
    ------
    InputTypeError
        If ``geometry`` is not a Geometry.
    InputError
        If ``mechanism`` has another geometry.

    Warns
    -----
    CompiledFallbackWarning
        Once per process, when there is no compiler, it fails, or the cache is unusable.
    """

    _AUTO = object()

    def __init__(self, geometry: Geometry | None = None, *, cache_dir=None, compiler=_AUTO,
                 mechanism: Mechanism | None = None):
        self.geometry = geometry if geometry is not None else Geometry.paper()
        if not isinstance(self.geometry, Geometry):
            raise InputTypeError(f"geometry must be a thrustvec_opt.Geometry, got {type(geometry).__name__}")
        self.mechanism = mechanism if mechanism is not None else Mechanism(self.geometry)
        if self.mechanism.geometry != self.geometry:
            raise InputError("mechanism and geometry disagree")
        self.cache_dir = Path(cache_dir) if cache_dir is not None else cache_directory()
        self.compiler = find_compiler() if compiler is CompiledKinematics._AUTO else compiler
        self.library_path: Path | None = None
        self._lib = None
        self.backend = "casadi"
        if self.compiler is None:
            warn_fallback("no C compiler found")
            return
        # the mechanism's library: its large batches and this object share one
        self._lib = self.mechanism.compiled(cache_dir=self.cache_dir, compiler=self.compiler)
        if self._lib is not None:
            self.backend = "c"
            self.library_path = self._lib.library_path

    def __repr__(self) -> str:
        return f"CompiledKinematics({self.geometry!r}, backend={self.backend!r})"

    # ------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict:
        # A ctypes library handle does not pickle (nor survive a process): it is re-attached
        # from the cache on first use after unpickling or deepcopy (see __getattr__).
        state = dict(self.__dict__)
        state.pop("_lib", None)
        return state

    def __getattr__(self, name):
        # Only reached for attributes missing from the instance: ``_lib`` after unpickling.
        if name != "_lib" or "backend" not in self.__dict__:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        self._lib = self._attach()
        return self._lib

    def _attach(self):
        """The compiled library of an unpickled instance: from the cache (rebuilt if it is gone);
        None, with the fallback warning, where this process cannot build it."""
        if self.backend != "c":
            return None
        lib = self.mechanism.compiled(cache_dir=self.cache_dir, compiler=self.compiler)
        if lib is None:  # the warning has said why
            self.backend = "casadi"
            return None
        self.library_path = lib.library_path
        return lib

    def inverse(self, alpha, beta, *, out: np.ndarray | None = None, check_range: bool = True) -> np.ndarray:
        """Strokes (d2, d3) of attitudes (alpha, beta), as :meth:`Mechanism.inverse`.

        Parameters
        ----------
        alpha, beta : array_like
            Precession and nutation [rad], broadcastable; |beta| < pi/2.
        out : numpy.ndarray, optional
            A writeable C-contiguous float64 array of the result's shape, filled in place and
            returned.
        check_range : bool, optional
            Also refuse strokes outside [stroke_min, stroke_max] (default True).

        Returns
        -------
        numpy.ndarray, shape broadcast(alpha, beta).shape + (2,)
            Strokes [m] (``out`` when given).

        Raises
        ------
        WorkspaceError
            On non-finite input, |beta| >= 90 deg, a bar that cannot close, or, with
            ``check_range``, a stroke outside the stroke range (same text, attitude, branch and
            index as :meth:`Mechanism.inverse`).
        InputTypeError, InputError, ShapeError
            As :meth:`Mechanism.inverse`; ShapeError also for an ``out`` of the wrong shape,
            dtype or layout.
        """
        a = np.asarray(real_array("alpha", alpha), dtype=np.float64)
        b = np.asarray(real_array("beta", beta), dtype=np.float64)
        if self._lib is None:
            return self._copy_out(self.mechanism.inverse(a, b, check_range=check_range), out)
        if a.shape != b.shape:
            a, b = broadcast_pair("alpha", a, "beta", b)
        shape = a.shape
        af = np.ascontiguousarray(a, dtype=np.float64).reshape(-1)
        bf = np.ascontiguousarray(b, dtype=np.float64).reshape(-1)
        mech = self.mechanism
        return self._lib.inverse_euler(
            af, bf, self._out(out, (*shape, 2)), check_range=check_range,
            whole=lambda: mech.inverse(alpha, beta, check_range=False),
            single=lambda i, rng: mech.inverse(af[i], bf[i], check_range=rng),
            inputs_valid=lambda: (np.isfinite(af).all() and np.isfinite(bf).all()
                                  and (np.abs(bf) < BETA_LIMIT).all()))

    def inverse_chart(self, u, *, out: np.ndarray | None = None, check_range: bool = True) -> np.ndarray:
        """Strokes (d2, d3) of chart points u = (n_x, n_y), as :meth:`Mechanism.inverse_chart`.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (dimensionless), |u| < 1.
        out : numpy.ndarray, optional
            A writeable C-contiguous float64 array of the result's shape, filled in place and
            returned.
        check_range : bool, optional
            Also refuse strokes outside [stroke_min, stroke_max] (default True).

        Returns
        -------
        numpy.ndarray, shape (..., 2)
            Strokes [m] (``out`` when given).

        Raises
        ------
        ShapeError
            If the last dimension of ``u`` is not 2, or ``out`` does not fit.
        WorkspaceError
            As :meth:`Mechanism.inverse_chart`.
        """
        u = np.asarray(real_array("chart point u", u), dtype=np.float64)
        if self._lib is None:
            return self._copy_out(self.mechanism.inverse_chart(u, check_range=check_range), out)
        if u.shape[-1:] != (2,):
            raise ShapeError(f"chart points must have a last dimension of 2, got shape {u.shape}")
        flat = np.ascontiguousarray(u, dtype=np.float64).reshape(-1, 2)
        mech = self.mechanism
        return self._lib.inverse_chart(
            flat, self._out(out, (*u.shape[:-1], 2)), check_range=check_range,
            whole=lambda: mech.inverse_chart(u, check_range=False),
            single=lambda i, rng: mech.inverse_chart(flat[i], check_range=rng),
            inputs_valid=lambda: (np.isfinite(flat).all()
                                  and (np.einsum("ij,ij->i", flat, flat) < 1.0).all()))

    __call__ = inverse

    @staticmethod
    def _out(out, shape):
        if out is None:
            return np.empty(shape)
        if out.shape != shape or out.dtype != np.float64 or not out.flags.c_contiguous or not out.flags.writeable:
            raise ShapeError(f"out must be a writeable C-contiguous float64 array of shape {shape}, "
                             f"got {out.dtype} {out.shape}")
        return out

    @classmethod
    def _copy_out(cls, d, out):
        if out is None:
            return d
        cls._out(out, d.shape)[...] = d
        return out

    # ------------------------------------------------------------------ forward kinematics
    def newton_chart(self, u0, target, tol: float = 1e-13, max_iter: int = 60):
        """Damped Newton in the chart for every row, in C.

        The drop-in equivalent of the private Newton loop of :meth:`Mechanism.forward`.

        Parameters
        ----------
        u0 : array_like, shape (n, 2)
            Start chart points (dimensionless).
        target : array_like, shape (n, 2)
            Target strokes (d2, d3) [m].
        tol : float, optional
            Convergence tolerance on the max-norm stroke residual [m] (default 1e-13).
        max_iter : int, optional
            Iteration budget per point (default 60).

        Returns
        -------
        u : numpy.ndarray, shape (n, 2)
            Final chart points.
        iterations : int
            The largest iteration count.
        residual : numpy.ndarray, shape (n,)
            Per-point max-norm stroke residuals [m].
        converged : numpy.ndarray of bool, shape (n,)
            Per-point convergence flags (also set where the equations are solved on another
            branch: :meth:`Mechanism.forward`'s home-side check rejects those).
        unreachable : numpy.ndarray of bool, shape (n,)
            Points where Newton stalled with a residual above ``FK_UNREACHABLE_RESIDUAL``.

        Raises
        ------
        BackendError
            If the compiled library is not in use (``backend == "casadi"``).
        InputError
            If the C loop rejects an input (non-finite, or a stroke outside the stroke range).
        WorkspaceError
            If a bar cannot close at a start point (branch ``"guess"``).
        """
        if self._lib is None:
            raise BackendError("newton_chart needs the compiled backend; use Mechanism.forward")
        return self._lib.newton_chart(u0, target, tol, max_iter)

    def forward(self, d2, d3=None, guess=None, *, tol: float = 1e-13, max_iter: int = 60) -> ForwardResult:
        """Attitudes of stroke pairs, as :meth:`Mechanism.forward` (without ``pose``).

        Parameters
        ----------
        d2, d3 : array_like
            Strokes [m], broadcastable; or one array of shape (..., 2) as ``d2`` and ``d3=None``.
        guess : array_like, shape (2,) or (..., 2), optional
            Warm start chart points u = (n_x, n_y); default the home pose.
        tol : float, optional
            Convergence tolerance on the stroke residual [m] (default 1e-13).
        max_iter : int, optional
            Newton iteration budget (default 60).

        Returns
        -------
        ForwardResult
            As :meth:`Mechanism.forward`.

        Raises
        ------
        WorkspaceError
            For strokes outside the stroke range or not reachable.
        ConvergenceError
            When the budget runs out.
        """
        return self.mechanism.forward(d2, d3, guess, tol=tol, max_iter=max_iter,
                                      backend="c" if self._lib is not None else "casadi")

    def forward_one(self, d2: float, d3: float, guess=None, *, tol: float = 1e-13,
                    max_iter: int = 60) -> ForwardResult:
        """One stroke pair -> attitude, with minimal Python overhead (streaming use).

        Inputs other than two plain floats, and a guess, are type-checked as :meth:`forward` checks
        them (arrays go to :meth:`forward`); a sample the C kernel does not solve cleanly is redone
        by :meth:`forward`, which raises its error.

        Parameters
        ----------
        d2, d3 : array_like
            Strokes [m], broadcastable; or one array of shape (..., 2) as ``d2`` and ``d3=None``.
        guess : array_like, shape (2,) or (..., 2), optional
            Warm start chart points u = (n_x, n_y); default the home pose.
        tol : float, optional
            Convergence tolerance on the stroke residual [m] (default 1e-13).
        max_iter : int, optional
            Newton iteration budget (default 60).

        Returns
        -------
        ForwardResult
            As :meth:`forward`; its fields are 0-d arrays.
        """
        if self._lib is None:
            return self.mechanism.forward(d2, d3, guess, tol=tol, max_iter=max_iter)
        if type(d2) is not float or type(d3) is not float or guess is not None:
            # anything but two plain floats goes through the reference checks once (strings,
            # bools and a guess of the wrong shape are refused there, as in forward())
            if np.ndim(real_array("d2", d2)) or np.ndim(real_array("d3", d3)) or (
                    guess is not None and np.shape(real_array("guess", guess)) != (2,)):
                return self.forward(d2, d3, guess, tol=tol, max_iter=max_iter)
        code, res = self._lib.forward_one(d2, d3, guess, tol, max_iter)
        if code != 0:
            return self.forward(d2, d3, guess, tol=tol, max_iter=max_iter)  # raises the reference error
        return ForwardResult(alpha=np.array(res.alpha), beta=np.array(res.beta), chart=np.array(res.u[:]),
                             iterations=res.iterations, residual=res.residual, pose=None)


@functools.lru_cache(maxsize=16)
def _cached(geometry: Geometry) -> CompiledKinematics:
    return CompiledKinematics(geometry)


def compiled_inverse(geometry: Geometry | None = None):
    """A callable ``(alpha, beta) -> strokes`` on the compiled path.

    The instance is cached per geometry within the process (and its library on disk).

    Parameters
    ----------
    geometry : Geometry, optional
        Default :meth:`Geometry.paper`.

    Returns
    -------
    callable
        :meth:`CompiledKinematics.inverse` of the cached instance: angles [rad] in, strokes
        of shape (..., 2) [m] out.
    """
    return _cached(geometry if geometry is not None else Geometry.paper()).inverse

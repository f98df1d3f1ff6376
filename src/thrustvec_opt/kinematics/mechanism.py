"""The mechanism computed: inverse and forward kinematics of the RS+2PRS mechanism (SI units:
metres, radians).

:class:`Mechanism` wraps the CasADi functions of :mod:`thrustvec_opt.model.symbolic` for one
:class:`~thrustvec_opt.model.geometry.Geometry`: numpy in, numpy out, vectorised with broadcasting,
and every unreachable input rejected with :class:`~thrustvec_opt.errors.WorkspaceError`. Its parts
live beside it: the input rules and messages (:mod:`.arrays`), the pose record (:mod:`.pose`) and
the forward kinematics' Newton, home-side check and multistart (:mod:`.forward`); large batches
and single points go to compiled C when a compiler is available (:mod:`thrustvec_opt.native`).
"""
from __future__ import annotations

import functools

import numpy as np

from ..errors import BackendError, InputError, InputTypeError, ShapeError, WorkspaceError
from ..model import attitude
from ..model.geometry import Geometry
from ..model.symbolic import POSE_OUTPUTS, build_functions
from ..native.batch import BatchLibrary, open_library
from ..native.points import PointKernels
from .arrays import (
    ALPHA_LIMIT,
    BETA_LIMIT,
    broadcast_pair,
    chart_inputs,
    check_margins,
    check_option,
    check_stroke_range,
    describe_chart,
    describe_euler,
    euler_inputs,
    eval_columns,
    finite_array,
    guess_inputs,
    unstack,
)
from .forward import ForwardResult, ForwardSolver
from .pose import Pose, pose_from_outputs

__all__ = ["Mechanism", "mechanism_of"]

#: Batch sizes from which the compiled C path is used (its one-off load cost is ~7 ms per
#: process, plus ~0.4 s per machine and geometry to compile; below these the CasADi VM wins).
COMPILED_IK_MIN = 10_000
COMPILED_FK_MIN = 1_000


class Mechanism:
    """Kinematics of one geometry. Build once, call many times (the Functions are cached).

    Parameters
    ----------
    geometry : Geometry, optional
        The constant geometry; defaults to :meth:`Geometry.paper`.

    Raises
    ------
    InputTypeError
        If ``geometry`` is not a :class:`~thrustvec_opt.model.geometry.Geometry`.
    """

    def __init__(self, geometry: Geometry | None = None):
        self.geometry = geometry if geometry is not None else Geometry.paper()
        if not isinstance(self.geometry, Geometry):
            raise InputTypeError(f"geometry must be a thrustvec_opt.Geometry, got {type(geometry).__name__}")
        self.functions = build_functions(self.geometry.parameters)
        self._ck = None  # compiled backend, built on first large batch (None: not tried yet)
        self._pk = None  # single-point native kernels (None: not tried yet, False: unavailable)
        self._solver = ForwardSolver(self.geometry, self.functions)

    def __repr__(self) -> str:
        return f"Mechanism({self.geometry!r})"

    def __getstate__(self) -> dict:
        # The compiled backend holds a ctypes library (not picklable, process-local): drop it
        # and let compiled() attach it again on the next large batch.
        state = dict(self.__dict__)
        state["_ck"] = None  # also "no compiler here" (False): the next process may have one
        state["_pk"] = None  # the single-point kernels hold ctypes buffers too
        return state

    def _points(self):
        """The single-point native kernels (geometry-independent library), or False."""
        if self._pk is None:
            pk = PointKernels(self.geometry.parameters)
            self._pk = pk if pk.available else False
        return self._pk

    def _inverse_one(self, alpha, beta, check_range):
        """Strokes [2] of one attitude by the native kernel, or None: then the reference path
        runs and raises its own errors (non-numeric, non-finite, unreachable, out of range)."""
        if type(alpha) not in (float, int) or type(beta) not in (float, int):
            return None
        if not (abs(beta) < BETA_LIMIT and abs(alpha) <= ALPHA_LIMIT):
            return None
        pk = self._points()
        if not pk:
            return None
        code, d2, d3, *_ = pk.inverse(alpha, beta)
        if code:
            return None
        g = self.geometry
        if check_range and not (g.stroke_min <= d2 <= g.stroke_max and g.stroke_min <= d3 <= g.stroke_max):
            return None
        return np.array((d2, d3))

    def compiled(self, *, cache_dir=None, compiler: str | None = None) -> BatchLibrary | None:
        """The compiled batch library this mechanism uses for large batches, or None.

        Built (or loaded from the cache) on the first call; later calls return the same one,
        whatever their arguments. For the array API of the compiled path (``out=``,
        ``forward_one``) use :class:`~thrustvec_opt.kinematics.compiled.CompiledKinematics`, which shares
        this library.

        Parameters
        ----------
        cache_dir : path, optional
            Where compiled libraries live; default
            :func:`~thrustvec_opt.native.toolchain.cache_directory`.
        compiler : str, optional
            C compiler command; default :func:`~thrustvec_opt.native.toolchain.find_compiler`.

        Returns
        -------
        BatchLibrary or None
            None when no C compiler is available or the build fails (a
            :class:`~thrustvec_opt.native.toolchain.CompiledFallbackWarning` says so once).
        """
        if self._ck is None:
            lib = open_library(self.geometry, self.functions, cache_dir=cache_dir, compiler=compiler)
            self._ck = lib if lib is not None else False
        return self._ck or None

    # ------------------------------------------------------------------ inverse kinematics
    def inverse(self, alpha, beta, *, check_range: bool = True) -> np.ndarray:
        """Inverse kinematics: strokes (d2, d3) of attitudes (alpha, beta).

        Parameters
        ----------
        alpha : array_like
            Precession [rad], broadcastable with ``beta``; |alpha| <= ``ALPHA_LIMIT``.
        beta : array_like
            Nutation [rad], |beta| < pi/2.
        check_range : bool, optional
            Also refuse strokes outside the geometry's [stroke_min, stroke_max] (default True).

        Returns
        -------
        numpy.ndarray, shape broadcast(alpha, beta).shape + (2,)
            Strokes (d2, d3) [m], zero at home, positive towards -z.

        Raises
        ------
        InputTypeError
            If an angle is not real numbers.
        InputError
            If some |alpha| exceeds ``ALPHA_LIMIT`` (1e4 rad: reduce it modulo 2 pi).
        ShapeError
            If ``alpha`` and ``beta`` do not broadcast.
        WorkspaceError
            If an angle is not finite, |beta| >= 90 deg (outside the hemisphere), a bar cannot
            close at some attitude, or a stroke falls outside [stroke_min, stroke_max] (unless
            ``check_range=False``); the message names the first such attitude and the branch or
            limit.
        """
        one = self._inverse_one(alpha, beta, check_range)
        if one is not None:
            return one  # a control loop's single point: the native kernel, same numbers
        a, b, shape = euler_inputs(alpha, beta)
        if a.size == 0:
            return np.zeros((*shape, 2))
        if a.size >= COMPILED_IK_MIN and (ck := self.compiled()) is not None:
            # same checks, in C; the inputs are valid, so ``whole`` is never needed
            d = ck.inverse_euler(a, b, np.empty((a.size, 2)), check_range=check_range, whole=lambda: None,
                                 single=lambda i, rng: self.inverse(a[i], b[i], check_range=rng),
                                 inputs_valid=lambda: True)
            return d.reshape(*shape, 2)
        d, m = self.functions.ik_euler(a[None, :], b[None, :])
        check_margins(np.asarray(m), describe_euler(a, b))
        d = np.asarray(d).T
        if check_range:
            check_stroke_range(self.geometry, d, describe_euler(a, b))
        return d.reshape(*shape, 2)

    def jacobian(self, alpha, beta) -> np.ndarray:
        """Exact d(d2, d3)/d(alpha, beta), row = stroke.

        The column d/d alpha vanishes at beta = 0: the Euler description is singular there,
        not the mechanism; use :meth:`jacobian_chart` near the home pose.

        Parameters
        ----------
        alpha : array_like
            Precession [rad], broadcastable with ``beta``; |alpha| <= ``ALPHA_LIMIT``.
        beta : array_like
            Nutation [rad], |beta| < pi/2.

        Returns
        -------
        numpy.ndarray, shape (..., 2, 2)
            Jacobian [m/rad]; ``J[..., i, j]`` = d(stroke i)/d(angle j).

        Raises
        ------
        InputTypeError
            If an angle is not real numbers.
        InputError
            If some |alpha| exceeds ``ALPHA_LIMIT`` (1e4 rad: reduce it modulo 2 pi).
        ShapeError
            If ``alpha`` and ``beta`` do not broadcast.
        WorkspaceError
            If an angle is not finite, |beta| >= 90 deg (outside the hemisphere), or a bar cannot
            close at some attitude (strokes are not range-checked).
        """
        a, b, shape = euler_inputs(alpha, beta)
        _, m = eval_columns(self.functions.ik_euler, a[None, :], b[None, :])
        check_margins(np.asarray(m), describe_euler(a, b))
        J = eval_columns(self.functions.jac_euler, a[None, :], b[None, :])
        return unstack(J, a.size, 2, 2).reshape(*shape, 2, 2)

    def inverse_chart(self, u, *, check_range: bool = True) -> np.ndarray:
        """Inverse kinematics in the non-singular axis chart: strokes (d2, d3) of chart points u.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points u = (n_x, n_y) (dimensionless), |u| < 1.
        check_range : bool, optional
            Also refuse strokes outside the geometry's [stroke_min, stroke_max] (default True).

        Returns
        -------
        numpy.ndarray, shape (..., 2)
            Strokes (d2, d3) [m].

        Raises
        ------
        InputTypeError
            If ``u`` is not real numbers.
        ShapeError
            If the last dimension of ``u`` is not 2.
        WorkspaceError
            If ``u`` is not finite, some |u| >= 1, a bar cannot close, or a stroke is outside the
            stroke range (as :meth:`inverse`).
        """
        flat, shape = chart_inputs(u)
        if flat.shape[0] == 0:
            return np.zeros((*shape, 2))
        if flat.shape[0] >= COMPILED_IK_MIN and (ck := self.compiled()) is not None:
            # same checks, in C; the inputs are valid, so ``whole`` is never needed
            d = ck.inverse_chart(flat, np.empty((flat.shape[0], 2)), check_range=check_range,
                                 whole=lambda: None, inputs_valid=lambda: True,
                                 single=lambda i, rng: self.inverse_chart(flat[i], check_range=rng))
            return d.reshape(*shape, 2)
        d, m = self.functions.ik_chart(flat.T)
        check_margins(np.asarray(m), describe_chart(flat))
        d = np.asarray(d).T
        if check_range:
            check_stroke_range(self.geometry, d, describe_chart(flat))
        return d.reshape(*shape, 2)

    def jacobian_chart(self, u) -> np.ndarray:
        """Exact d(d2, d3)/d(n_x, n_y), row = stroke.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points u = (n_x, n_y) (dimensionless), |u| < 1.

        Returns
        -------
        numpy.ndarray, shape (..., 2, 2)
            Jacobian [m per unit of chart coordinate; u is dimensionless].

        Raises
        ------
        InputTypeError
            If ``u`` is not real numbers.
        ShapeError
            If the last dimension of ``u`` is not 2.
        WorkspaceError
            If ``u`` is not finite or some |u| >= 1, or when a bar cannot close.
        """
        flat, shape = chart_inputs(u)
        _, m = eval_columns(self.functions.ik_chart, flat.T)
        check_margins(np.asarray(m), describe_chart(flat))
        J = eval_columns(self.functions.jac_chart, flat.T)
        return unstack(J, flat.shape[0], 2, 2).reshape(*shape, 2, 2)

    def margins(self, alpha, beta) -> np.ndarray:
        """Closure margins l_i^2 - offset_i^2 of the three bars; never raises on reach.

        Parameters
        ----------
        alpha : array_like
            Precession [rad], broadcastable with ``beta``; |alpha| <= ``ALPHA_LIMIT``.
        beta : array_like
            Nutation [rad], |beta| < pi/2.

        Returns
        -------
        numpy.ndarray, shape (..., 3)
            Margins [m^2]; negative where bar i cannot close.

        Raises
        ------
        InputTypeError
            If an angle is not real numbers.
        InputError
            If some |alpha| exceeds ``ALPHA_LIMIT`` (1e4 rad: reduce it modulo 2 pi).
        ShapeError
            If ``alpha`` and ``beta`` do not broadcast.
        WorkspaceError
            If an angle is not finite, or |beta| >= 90 deg (outside the hemisphere).
        """
        a, b, shape = euler_inputs(alpha, beta)
        _, m = eval_columns(self.functions.ik_euler, a[None, :], b[None, :])
        return np.asarray(m).T.reshape(*shape, 3)

    def is_reachable(self, alpha, beta) -> np.ndarray:
        """Whether every bar can close at (alpha, beta) (the stroke range is not considered).

        Parameters
        ----------
        alpha : array_like
            Precession [rad], broadcastable with ``beta``; |alpha| <= ``ALPHA_LIMIT``.
        beta : array_like
            Nutation [rad], |beta| < pi/2.

        Returns
        -------
        numpy.ndarray of bool, shape broadcast(alpha, beta).shape
            True where all three closure margins are >= 0.

        Raises
        ------
        InputTypeError
            If an angle is not real numbers.
        InputError
            If some |alpha| exceeds ``ALPHA_LIMIT`` (1e4 rad: reduce it modulo 2 pi).
        ShapeError
            If ``alpha`` and ``beta`` do not broadcast.
        WorkspaceError
            If an angle is not finite, or |beta| >= 90 deg (outside the hemisphere).
        """
        return np.all(self.margins(alpha, beta) >= 0.0, axis=-1)

    # ------------------------------------------------------------------ pose
    def pose(self, alpha, beta) -> Pose:
        """Full :class:`Pose` at attitudes (alpha, beta).

        Parameters
        ----------
        alpha : array_like
            Precession [rad], broadcastable with ``beta``; |alpha| <= ``ALPHA_LIMIT``.
        beta : array_like
            Nutation [rad], |beta| < pi/2.

        Returns
        -------
        Pose
            Rotation, origin, joint positions, strokes and margins, leading shape
            broadcast(alpha, beta).shape (SI units, see :class:`Pose`).

        Raises
        ------
        InputTypeError
            If an angle is not real numbers.
        InputError
            If some |alpha| exceeds ``ALPHA_LIMIT`` (1e4 rad: reduce it modulo 2 pi).
        ShapeError
            If ``alpha`` and ``beta`` do not broadcast.
        WorkspaceError
            If an angle is not finite, |beta| >= 90 deg (outside the hemisphere), or a bar cannot
            close (strokes are not range-checked).
        """
        a, b, shape = euler_inputs(alpha, beta)
        outs = eval_columns(self.functions.pose_euler, a[None, :], b[None, :])
        check_margins(np.asarray(outs[POSE_OUTPUTS.index("margins")]), describe_euler(a, b))
        return pose_from_outputs(outs, a.size, shape, a, b)

    def pose_chart(self, u) -> Pose:
        """Full :class:`Pose` at chart points u = (n_x, n_y).

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points u = (n_x, n_y) (dimensionless), |u| < 1.

        Returns
        -------
        Pose
            Leading shape ``u.shape[:-1]``; alpha, beta from :func:`~thrustvec_opt.model.attitude.chart_to_euler`.

        Raises
        ------
        InputTypeError
            If ``u`` is not real numbers.
        ShapeError
            If the last dimension of ``u`` is not 2.
        WorkspaceError
            If ``u`` is not finite or some |u| >= 1, or when a bar cannot close (strokes are not
            range-checked).
        """
        flat, shape = chart_inputs(u)
        outs = eval_columns(self.functions.pose_chart, flat.T)
        check_margins(np.asarray(outs[POSE_OUTPUTS.index("margins")]), describe_chart(flat))
        al, be = attitude.chart_to_euler(flat)
        return pose_from_outputs(outs, flat.shape[0], shape, al, be)

    # ------------------------------------------------------------------ forward kinematics
    def forward(self, d2, d3=None, guess=None, *, pose: bool = False, tol: float = 1e-13,
                max_iter: int = 60, backend: str = "auto") -> ForwardResult:
        """Attitude of given strokes by Newton's method on the exact Jacobian in the axis chart.

        Parameters
        ----------
        d2, d3 : array_like
            Strokes [m]. Either two broadcastable arrays, or one array ``[..., 2]`` as ``d2``.
        guess : array_like, optional
            Warm start, chart points u = (n_x, n_y) ``[..., 2]`` (for example the previous
            solution when streaming encoder readings); default: the home pose.
        pose : bool
            Also compute the full :class:`Pose` of the solution.
        tol : float
            Convergence tolerance on the stroke residual [m].
        max_iter : int
            Iteration budget.
        backend : ``"auto"``, ``"c"`` or ``"casadi"``
            Where the Newton loop runs: the compiled C library (same algorithm, see
            :mod:`thrustvec_opt.kinematics.compiled`) or the CasADi VM; ``"auto"`` takes C for batches of
            at least ``COMPILED_FK_MIN`` points when a compiler is available (building the
            library if needed), and for any batch once the library is open.

        Returns
        -------
        ForwardResult
            The solution in the working assembly mode (S1 below R1, each slider joint on the
            bulkhead side of its S_i, zero twist) on the home side of every direct-kinematic
            singularity: a stroke pair has up to 8 solutions (``docs/singularity.md``) and 2-4
            in the working mode, of which exactly this one is joined to home without crossing
            a singularity. Newton from the start usually finds it; when it lands on another
            one (det of the Jacobian of the wrong sign) or stalls on the closure boundary,
            a multistart from a polar grid of starts recovers it.

        Raises
        ------
        InputTypeError
            If a stroke or the guess is not real numbers.
        ShapeError
            If ``d2`` alone does not end in a dimension of 2, ``d2`` and ``d3`` do not
            broadcast, or ``guess`` does not broadcast to the strokes' shape + (2,).
        InputError
            If ``tol`` is negative or not finite, ``max_iter`` < 1 or not an integer, or
            ``backend`` is not one of the three names.
        BackendError
            If ``backend="c"`` and no C compiler is available.
        WorkspaceError
            If strokes are non-finite, outside [stroke_min, stroke_max], or not reachable
            (the damped Newton stalls -- no step of at least 2**-FK_HALVINGS of the Newton step
            lowers the residual -- with a residual above ``FK_UNREACHABLE_RESIDUAL``, and the
            multistart finds no solution either). The same rule in both backends.
        ConvergenceError
            If the iteration budget is exhausted first; carries the residual [m].
        """
        if not pose and backend == "auto":
            one = self._solver.one(d2, d3, guess, tol, max_iter, self._points)
            if one is not None:
                return one
        g = self.geometry
        if d3 is None:
            d = finite_array("strokes", d2)
            if d.shape[-1:] != (2,):
                raise ShapeError(f"strokes must have a last dimension of 2, got shape {d.shape}")
        else:
            s2, s3 = broadcast_pair("d2", finite_array("d2", d2), "d3", finite_array("d3", d3))
            d = np.stack([s2, s3], axis=-1)
        shape = d.shape[:-1]
        target = np.ascontiguousarray(d).reshape(-1, 2)
        n = target.shape[0]
        for k, lo, hi in ((0, g.stroke_min, g.stroke_max), (1, g.stroke_min, g.stroke_max)):
            bad = np.flatnonzero((target[:, k] < lo) | (target[:, k] > hi))
            if bad.size:
                i = int(bad[0])
                raise WorkspaceError(
                    f"stroke d{k + 2}={target[i, k]:.6g} m at index {i} is outside the stroke range "
                    f"[{lo:.6g}, {hi:.6g}] m", branch=f"stroke range d{k + 2}", index=i, strokes=tuple(target[i]))
        u = guess_inputs(guess, shape)
        check_option("tol [m]", tol)
        check_option("max_iter", max_iter, integer=True, minimum=1)
        if n == 0:
            empty = np.zeros(shape)
            return ForwardResult(alpha=empty, beta=empty.copy(), chart=np.zeros((*shape, 2)), iterations=0,
                                 residual=0.0, pose=self.pose_chart(np.zeros((*shape, 2))) if pose else None)
        if backend not in ("auto", "c", "casadi"):
            raise InputError(f"backend must be 'auto', 'c' or 'casadi', got {backend!r}")
        ck = None
        # a batch too small to pay for a build still takes the library once it is open: the
        # CasADi VM's Newton costs ~12 us a point against ~2 us (975 ticks of a re-target: 12 -> 2 ms)
        if backend == "c" or (backend == "auto" and (n >= COMPILED_FK_MIN or self._ck)):
            ck = self.compiled()
            if ck is None and backend == "c":
                raise BackendError("backend='c' needs a C compiler (see thrustvec_opt.kinematics.compiled)")
        newton = ck.newton_chart if ck is not None else self._solver.newton
        u, iters, resid, converged, unreachable = newton(u, target, tol, max_iter)
        self._solver.settle(target, u, resid, converged, unreachable, tol, max_iter)
        al, be = attitude.chart_to_euler(u)
        result_pose = self.pose_chart(u.reshape(*shape, 2)) if pose else None
        return ForwardResult(alpha=al.reshape(shape), beta=be.reshape(shape), chart=u.reshape(*shape, 2),
                             iterations=iters, residual=float(resid.max(initial=0.0)), pose=result_pose)


@functools.lru_cache(maxsize=32)
def _mechanism_of_geometry(geometry: Geometry, name: str) -> Mechanism:
    # keyed on the name too: Geometry's equality ignores it (a label), but the mechanism's
    # messages name its geometry, and must name the caller's
    return Mechanism(geometry)


def mechanism_of(obj) -> Mechanism:
    """The :class:`Mechanism` of ``obj``: a Mechanism itself, or the (cached) one of a Geometry.

    The device argument of every analysis goes through this (or
    :func:`~thrustvec_opt.model.geometry.geometry_of`), so either a Mechanism or a Geometry is accepted
    wherever one of them is (docs/architecture.md, "The device argument").

    Parameters
    ----------
    obj : Mechanism or Geometry
        The device.

    Returns
    -------
    Mechanism
        ``obj`` itself, or the cached Mechanism of the geometry.

    Raises
    ------
    InputTypeError
        If ``obj`` is neither.
    """
    if isinstance(obj, Mechanism):
        return obj
    if isinstance(obj, Geometry):
        return _mechanism_of_geometry(obj, obj.name)
    raise InputTypeError(f"expected a Mechanism or Geometry, got {type(obj).__name__}")

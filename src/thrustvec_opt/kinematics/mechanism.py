"""Inverse and forward kinematics of the RS+2PRS mechanism (SI units: metres, radians).

:class:`Mechanism` wraps the CasADi functions of :mod:`thrustvec_opt.model.symbolic` for one
:class:`~thrustvec_opt.model.geometry.Geometry`: numpy in, numpy out, vectorised with broadcasting,
and every unreachable input rejected with :class:`~thrustvec_opt.errors.WorkspaceError`.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import (
    BackendError,
    ConvergenceError,
    InputError,
    InputTypeError,
    ShapeError,
    WorkspaceError,
    fmt_attitude,
)
from ..model import attitude
from ..model.attitude import real_array
from ..model.geometry import Geometry

# the Newton constants shared with the generated C, re-exported here where they were defined first
from ..model.symbolic import BRANCHES, FK_HALVINGS, FK_UNREACHABLE_RESIDUAL, POSE_OUTPUTS, build_functions
from ..native.batch import BatchLibrary, open_library
from ..native.kernels import PointKernels

__all__ = ["Mechanism", "Pose", "ForwardResult", "mechanism_of", "broadcast_pair"]

#: Largest nutation accepted by the Euler-angle entry points [rad]; the axis chart ends at 90 deg.
BETA_LIMIT = np.pi / 2
#: Batch sizes from which the compiled C path is used (its one-off load cost is ~7 ms per
#: process, plus ~0.4 s per machine and geometry to compile; below these the CasADi VM wins).
COMPILED_IK_MIN = 10_000
COMPILED_FK_MIN = 1_000


@dataclass(frozen=True)
class Pose:
    """Pose of the platform at a batch of attitudes (leading dimensions = the input's shape).

    The constructor's parameters are the attributes (a frozen record, filled by
    :meth:`Mechanism.pose`).

    Parameters
    ----------
    alpha, beta, gamma : ndarray
        Precession, nutation and spin [rad]; gamma = -alpha (zero twist). At beta = 0,
        alpha = gamma = 0 by convention.
    axis : ndarray [..., 3]
        Propeller (thrust) axis n = T e_z.
    rotation : ndarray [..., 3, 3]
        Rotation T from platform frame M to bulkhead frame S.
    origin : ndarray [..., 3]
        Platform origin (x_o, y_o, z_o) [m].
    spherical_joints : ndarray [..., 3, 3]
        Row i is S_{i+1} in frame S [m].
    bulkhead_joints : ndarray [..., 3, 3]
        Row 0 is R1 (fixed), rows 1, 2 the slider revolute joints R2, R3 [m].
    strokes : ndarray [..., 2]
        (d2, d3) [m], zero at home, positive towards -z (the paper's sign).
    margins : ndarray [..., 3]
        Closure margins l_i^2 - offset_i^2 [m^2] of the three bars (> 0 when reachable).
    """

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    axis: np.ndarray
    rotation: np.ndarray
    origin: np.ndarray
    spherical_joints: np.ndarray
    bulkhead_joints: np.ndarray
    strokes: np.ndarray
    margins: np.ndarray


@dataclass(frozen=True)
class ForwardResult:
    """Result of :meth:`Mechanism.forward`.

    Parameters
    ----------
    alpha, beta : numpy.ndarray
        Precession and nutation of the solution [rad], the stroke input's leading shape.
    chart : numpy.ndarray, shape (..., 2)
        The solution's chart point u = (n_x, n_y) (dimensionless).
    iterations : int
        Newton iteration count of the slowest point.
    residual : float
        Largest final stroke residual [m].
    pose : Pose or None, optional
        The full pose of the solution, when requested (``forward(..., pose=True)``).
    """

    alpha: np.ndarray
    beta: np.ndarray
    chart: np.ndarray
    iterations: int
    residual: float
    pose: Pose | None = None


#: Largest |alpha| accepted [rad] (about 1600 turns): beyond it a double keeps fewer than ~12
#: digits of the angle modulo 2 pi, below the accuracy the kinematics promise.
ALPHA_LIMIT = 1e4


def _as_float(name: str, x) -> np.ndarray:
    """``x`` as a float array; one rule for every numeric input of the kinematics.

    Real numbers and arrays of them pass; strings, bytes, bools, None, complex and other
    objects raise InputTypeError (a ValueError and a TypeError), as Geometry does; non-finite
    values raise WorkspaceError naming the first one.
    """
    arr = real_array(name, x).astype(float, copy=False)
    if not np.all(np.isfinite(arr)):
        idx = int(np.flatnonzero(~np.isfinite(arr))[0])
        where = f" at index {idx}" if arr.ndim else ""
        raise WorkspaceError(f"{name} must be a finite number, got {float(arr.flat[idx])!r}{where}", index=idx)
    return arr


def broadcast_pair(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray):
    """``np.broadcast_arrays(a, b)``, with a :class:`ShapeError` naming both inputs when they do not fit.

    Parameters
    ----------
    name_a, name_b : str
        The inputs' names in the error message (e.g. ``"alpha"``, ``"beta"``).
    a, b : numpy.ndarray
        The arrays (any units; they are not changed).

    Returns
    -------
    list of numpy.ndarray
        The two arrays broadcast to their common shape (read-only views).

    Raises
    ------
    ShapeError
        If the shapes do not broadcast together (both shapes in the message).
    """
    try:
        return np.broadcast_arrays(a, b)
    except ValueError:
        raise ShapeError(f"{name_a} of shape {a.shape} and {name_b} of shape {b.shape} do not broadcast "
                         f"together") from None


def _check_option(name: str, value, *, integer: bool = False, minimum: float = 0.0) -> None:
    """A scalar option (tol, max_iter): a real (or integer) number >= minimum, not a bool."""
    ok_type = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, ok_type):
        raise InputTypeError(f"{name} must be {'an integer' if integer else 'a real number'}, got {value!r}")
    if not (np.isfinite(value) and value >= minimum):
        raise InputError(f"{name} must be finite and >= {minimum:g}, got {value!r}")


def _eval(fn, *cols):
    """``fn(*cols)`` for column batches, also for zero columns (CasADi would return one)."""
    if cols[0].shape[1]:
        return fn(*cols)
    outs = fn(*[np.zeros((c.shape[0], 1)) for c in cols])
    if isinstance(outs, (tuple, list)):
        return [np.asarray(o)[:, :0] for o in outs]
    return np.asarray(outs)[:, :0]


def _unstack(m: np.ndarray, n: int, rows: int, cols: int) -> np.ndarray:
    """CasADi returns N stacked (rows x cols) outputs as rows x (cols*N); give N x rows x cols."""
    return np.asarray(m).reshape(rows, n, cols).transpose(1, 0, 2)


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
        self._home_det_sign = None
        self._seeds = None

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

    # ------------------------------------------------------------------ input checks
    def _euler_inputs(self, alpha, beta):
        a = _as_float("alpha", alpha)
        b = _as_float("beta", beta)
        a, b = broadcast_pair("alpha", a, "beta", b)
        shape = a.shape
        a = np.ascontiguousarray(a).ravel()
        b = np.ascontiguousarray(b).ravel()
        big = np.flatnonzero(np.abs(a) > ALPHA_LIMIT)
        if big.size:
            i = int(big[0])
            raise InputError(f"alpha = {a[i]:.6g} rad is too large: |alpha| must be <= {ALPHA_LIMIT:g} rad "
                             f"(reduce it modulo 2 pi)")
        bad = np.flatnonzero(np.abs(b) >= BETA_LIMIT)
        if bad.size:
            i = int(bad[0])
            raise WorkspaceError(
                f"attitude {fmt_attitude(a[i], b[i])} is outside the mechanism's hemisphere: "
                f"|beta| must be < 90 deg", attitude=(float(a[i]), float(b[i])), branch="hemisphere", index=i)
        return a, b, shape

    def _chart_inputs(self, u):
        u = _as_float("chart point u", u)
        if u.shape[-1:] != (2,):
            raise ShapeError(f"chart points must have a last dimension of 2, got shape {u.shape}")
        shape = u.shape[:-1]
        flat = np.ascontiguousarray(u).reshape(-1, 2)
        rho = np.hypot(flat[:, 0], flat[:, 1])
        bad = np.flatnonzero(rho >= 1.0)
        if bad.size:
            i = int(bad[0])
            raise WorkspaceError(f"chart point u={flat[i].tolist()} has |u| >= 1 (beta >= 90 deg)",
                                 branch="hemisphere", index=i)
        return flat, shape

    def _guess_inputs(self, guess, shape) -> np.ndarray:
        """Start chart points [n, 2] of forward(): home, or ``guess`` broadcast to the strokes."""
        if guess is None:
            return np.zeros((int(np.prod(shape)), 2))
        g = _as_float("guess", guess)
        try:
            u = np.array(np.broadcast_to(g, (*shape, 2)), dtype=float).reshape(-1, 2)
        except ValueError:
            raise ShapeError(f"guess must be chart points u = (n_x, n_y) of shape (2,) or {(*shape, 2)} "
                             f"(the strokes' shape + (2,)), got shape {g.shape}") from None
        self._chart_inputs(u)
        return u

    @staticmethod
    def _check_margins(margins: np.ndarray, describe) -> None:
        """Raise WorkspaceError at the first sample with a negative closure margin."""
        neg = margins < 0.0
        if np.any(neg):
            i = int(np.flatnonzero(np.any(neg, axis=0))[0])
            k = int(np.flatnonzero(neg[:, i])[0])
            where, att = describe(i)
            raise WorkspaceError(
                f"{where} is not reachable: {BRANCHES[k]} cannot close "
                f"(l^2 - offset^2 = {margins[k, i]:.6g} m^2 < 0)", attitude=att, branch=BRANCHES[k], index=i)

    def _describe_euler(self, a, b):
        return lambda i: (f"attitude {fmt_attitude(a[i], b[i])}", (float(a[i]), float(b[i])))

    def _describe_chart(self, flat):
        def describe(i):
            al, be = attitude.chart_to_euler(flat[i])
            return f"chart point u={flat[i].tolist()} {fmt_attitude(float(al), float(be))}", (float(al), float(be))
        return describe

    # ------------------------------------------------------------------ inverse kinematics
    def _check_range(self, d: np.ndarray, describe) -> np.ndarray:
        """Raise WorkspaceError at the first stroke [N, 2] outside [stroke_min, stroke_max]."""
        g = self.geometry
        bad = (d < g.stroke_min) | (d > g.stroke_max)
        if np.any(bad):
            i, k = (int(x) for x in np.argwhere(bad)[0])
            where, att = describe(i)
            limit = "stroke_min" if d[i, k] < g.stroke_min else "stroke_max"
            raise WorkspaceError(
                f"{where} needs stroke d{k + 2} = {d[i, k]:.6g} m, outside the actuator range "
                f"[{g.stroke_min:.6g}, {g.stroke_max:.6g}] m ({limit}); pass check_range=False for "
                f"the kinematics alone", attitude=att, branch=f"{limit} d{k + 2}", index=i, strokes=tuple(d[i]))
        return d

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
        a, b, shape = self._euler_inputs(alpha, beta)
        if a.size == 0:
            return np.zeros((*shape, 2))
        if a.size >= COMPILED_IK_MIN and (ck := self.compiled()) is not None:
            # same checks, in C; the inputs are valid, so ``whole`` is never needed
            d = ck.inverse_euler(a, b, np.empty((a.size, 2)), check_range=check_range, whole=lambda: None,
                                 single=lambda i, rng: self.inverse(a[i], b[i], check_range=rng),
                                 inputs_valid=lambda: True)
            return d.reshape(*shape, 2)
        d, m = self.functions.ik_euler(a[None, :], b[None, :])
        self._check_margins(np.asarray(m), self._describe_euler(a, b))
        d = np.asarray(d).T
        if check_range:
            self._check_range(d, self._describe_euler(a, b))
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
        a, b, shape = self._euler_inputs(alpha, beta)
        _, m = _eval(self.functions.ik_euler, a[None, :], b[None, :])
        self._check_margins(np.asarray(m), self._describe_euler(a, b))
        J = _eval(self.functions.jac_euler, a[None, :], b[None, :])
        return _unstack(J, a.size, 2, 2).reshape(*shape, 2, 2)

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
        flat, shape = self._chart_inputs(u)
        if flat.shape[0] == 0:
            return np.zeros((*shape, 2))
        if flat.shape[0] >= COMPILED_IK_MIN and (ck := self.compiled()) is not None:
            # same checks, in C; the inputs are valid, so ``whole`` is never needed
            d = ck.inverse_chart(flat, np.empty((flat.shape[0], 2)), check_range=check_range,
                                 whole=lambda: None, inputs_valid=lambda: True,
                                 single=lambda i, rng: self.inverse_chart(flat[i], check_range=rng))
            return d.reshape(*shape, 2)
        d, m = self.functions.ik_chart(flat.T)
        self._check_margins(np.asarray(m), self._describe_chart(flat))
        d = np.asarray(d).T
        if check_range:
            self._check_range(d, self._describe_chart(flat))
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
        flat, shape = self._chart_inputs(u)
        _, m = _eval(self.functions.ik_chart, flat.T)
        self._check_margins(np.asarray(m), self._describe_chart(flat))
        J = _eval(self.functions.jac_chart, flat.T)
        return _unstack(J, flat.shape[0], 2, 2).reshape(*shape, 2, 2)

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
        a, b, shape = self._euler_inputs(alpha, beta)
        _, m = _eval(self.functions.ik_euler, a[None, :], b[None, :])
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
    def _pose_from(self, outs, n, shape, alpha, beta) -> Pose:
        vals = dict(zip(POSE_OUTPUTS, outs))
        rot = _unstack(vals["rotation"], n, 3, 3)
        S = _unstack(vals["S"], n, 3, 3).transpose(0, 2, 1)
        Rj = _unstack(vals["Rj"], n, 3, 3).transpose(0, 2, 1)

        def vec(key, k):
            return np.asarray(vals[key]).T.reshape(*shape, k)

        alpha = np.asarray(alpha).reshape(shape)
        beta = np.asarray(beta).reshape(shape)
        return Pose(
            alpha=alpha, beta=beta, gamma=-alpha, axis=vec("axis", 3),
            rotation=rot.reshape(*shape, 3, 3), origin=vec("origin", 3),
            spherical_joints=S.reshape(*shape, 3, 3), bulkhead_joints=Rj.reshape(*shape, 3, 3),
            strokes=vec("strokes", 2), margins=vec("margins", 3),
        )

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
        a, b, shape = self._euler_inputs(alpha, beta)
        outs = _eval(self.functions.pose_euler, a[None, :], b[None, :])
        self._check_margins(np.asarray(outs[POSE_OUTPUTS.index("margins")]), self._describe_euler(a, b))
        return self._pose_from(outs, a.size, shape, a, b)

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
        flat, shape = self._chart_inputs(u)
        outs = _eval(self.functions.pose_chart, flat.T)
        self._check_margins(np.asarray(outs[POSE_OUTPUTS.index("margins")]), self._describe_chart(flat))
        al, be = attitude.chart_to_euler(flat)
        return self._pose_from(outs, flat.shape[0], shape, al, be)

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
            one = self._forward_one(d2, d3, guess, tol, max_iter)
            if one is not None:
                return one
        g = self.geometry
        if d3 is None:
            d = _as_float("strokes", d2)
            if d.shape[-1:] != (2,):
                raise ShapeError(f"strokes must have a last dimension of 2, got shape {d.shape}")
        else:
            s2, s3 = broadcast_pair("d2", _as_float("d2", d2), "d3", _as_float("d3", d3))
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
        u = self._guess_inputs(guess, shape)
        _check_option("tol [m]", tol)
        _check_option("max_iter", max_iter, integer=True, minimum=1)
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
        newton = ck.newton_chart if ck is not None else self._newton
        u, iters, resid, converged, unreachable = newton(u, target, tol, max_iter)
        # Newton may land on another assembly of the same strokes beyond a direct-kinematic
        # singularity, or stall on the closure boundary; both are retried from many starts.
        wrong = converged & ~self._home_side(u)
        retry = np.flatnonzero(wrong | unreachable)
        for i in retry:
            found = self._multistart(target[i], tol, max_iter)
            if found is not None:
                u[i], resid[i], converged[i], unreachable[i] = found, 0.0, True, False
            elif wrong[i]:
                converged[i], unreachable[i] = False, True
                resid[i] = np.inf
        if not np.all(converged):
            i = int(np.flatnonzero(~converged)[0])
            if unreachable[i]:
                why = (f"Newton stalls {resid[i]:.3g} m from them, and so from every start of a "
                       f"grid of starts" if np.isfinite(resid[i])
                       else "they are reached only beyond a direct-kinematic singularity, in another "
                            "assembly mode")
                raise WorkspaceError(
                    f"strokes (d2={target[i, 0]:.6g} m, d3={target[i, 1]:.6g} m) at index {i} are not "
                    f"reachable in the working assembly mode: {why}",
                    strokes=tuple(target[i]), index=i, branch="reachable set")
            raise ConvergenceError(
                f"forward kinematics did not converge within {max_iter} iterations for strokes "
                f"(d2={target[i, 0]:.6g} m, d3={target[i, 1]:.6g} m) at index {i}: residual {resid[i]:.3g} m",
                residual=float(resid[i]), index=i)
        al, be = attitude.chart_to_euler(u)
        result_pose = self.pose_chart(u.reshape(*shape, 2)) if pose else None
        return ForwardResult(alpha=al.reshape(shape), beta=be.reshape(shape), chart=u.reshape(*shape, 2),
                             iterations=iters, residual=float(resid.max(initial=0.0)), pose=result_pose)

    def _forward_one(self, d2, d3, guess, tol, max_iter):
        """One stroke pair by the native Newton kernel (the loop of :meth:`_newton`), or None:
        anything but a clean converged solution on the home side goes to the reference path
        (which raises, or recovers by multistart, exactly as for a batch)."""
        if d3 is None:
            if type(d2) is np.ndarray and d2.shape == (2,) and d2.dtype == np.float64:
                a, b = float(d2[0]), float(d2[1])
            elif type(d2) in (tuple, list) and len(d2) == 2 and all(type(x) is float for x in d2):
                a, b = d2
            else:
                return None
        elif type(d2) is float and type(d3) is float:
            a, b = d2, d3
        else:
            return None
        if guess is None:
            u0 = (0.0, 0.0)
        elif type(guess) is np.ndarray and guess.shape == (2,):
            u0 = (float(guess[0]), float(guess[1]))
        else:
            return None
        g = self.geometry
        if not (g.stroke_min <= a <= g.stroke_max and g.stroke_min <= b <= g.stroke_max):
            return None
        if type(tol) is not float or not (0.0 <= tol < math.inf) or type(max_iter) is not int or max_iter < 1:
            return None
        pk = self._points()
        if not pk:
            return None
        code, x, y, resid, iters, det = pk.forward(a, b, u0, tol, max_iter)
        if code != 0:
            return None
        if self._home_det_sign is None:
            self._home_side(np.zeros((1, 2)))
        if math.copysign(1.0, det) != self._home_det_sign:
            return None
        # attitude.chart_to_euler on one point, in scalar arithmetic (numpy costs ~50 us here)
        rho = math.hypot(x, y)
        beta = math.atan2(rho, math.sqrt(max(1.0 - rho * rho, 0.0)))
        alpha = math.atan2(y, x) % (2 * math.pi) if rho > 0.0 else 0.0
        if alpha >= 2 * math.pi:
            alpha = 0.0
        return ForwardResult(alpha=np.array(alpha), beta=np.array(beta), chart=np.array((x, y)), iterations=iters,
                             residual=resid, pose=None)

    def _home_side(self, u: np.ndarray) -> np.ndarray:
        """True where det(d strokes / d u) has its home-pose sign: the point lies on the home
        side of every direct-kinematic (type-2) singularity curve, where det changes sign."""
        if self._home_det_sign is None:
            J0 = np.asarray(self.functions.jac_chart(np.zeros((2, 1))))
            self._home_det_sign = float(np.sign(np.linalg.det(J0)))
        J = _unstack(self.functions.jac_chart(u.T), u.shape[0], 2, 2)
        return np.sign(J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]) == self._home_det_sign

    def _segment_in_region(self, u: np.ndarray, samples: int = 64) -> bool:
        """Does the chart segment from home to ``u`` stay reachable and on the home side?"""
        t = np.linspace(0.0, 1.0, samples)[1:, None]
        pts = t * u[None, :]
        _, m = self.functions.ik_chart(pts.T)
        return bool(np.all(np.asarray(m) > 0.0) and np.all(self._home_side(pts)))

    def _multistart(self, target: np.ndarray, tol: float, max_iter: int):
        """The working-mode solution of one stroke pair from a polar grid of starts, or None.

        Of the converged solutions, those joined to home by a chart segment that stays in the
        singularity-free, reachable region qualify (the region is star-shaped from home in
        every geometry we examined, docs/singularity.md); the smallest nutation wins.
        """
        if self._seeds is None:
            a = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
            b = np.radians(np.arange(5.0, 86.0, 5.0))
            A, B = np.meshgrid(a, b)
            seeds = attitude.euler_to_chart(A.ravel(), B.ravel())
            _, m = self.functions.ik_chart(seeds.T)
            seeds = seeds[np.all(np.asarray(m) > 0.0, axis=0)]
            self._seeds = seeds[self._home_side(seeds)]
        seeds = self._seeds.copy()
        u, _, resid, conv, _ = self._newton(seeds, np.broadcast_to(target, seeds.shape).copy(), tol, max_iter)
        cand = u[conv & self._home_side(u)]
        if cand.size == 0:
            return None
        order = np.argsort(np.hypot(cand[:, 0], cand[:, 1]))
        for k in order:
            if self._segment_in_region(cand[k]):
                return cand[k]
        return None

    def _newton(self, u, target, tol, max_iter):
        """Damped Newton on d(u) = target, all points at once; the step is halved (at most
        ``FK_HALVINGS`` times) until the trial point stays reachable and the residual decreases
        (the set is not convex); a point where no such step exists has stalled.

        Returns (u, iterations, residual [m], converged, unreachable) — ``unreachable`` marks
        points where no step lowers a residual above ``FK_UNREACHABLE_RESIDUAL``."""
        fn = self.functions
        n = u.shape[0]

        def evaluate(pts, tgt):
            d, m = fn.ik_chart(pts.T)
            d = np.asarray(d).T
            m = np.asarray(m).T
            ok = np.all(m > 0.0, axis=1) & (np.hypot(pts[:, 0], pts[:, 1]) < 1.0)
            r = np.where(ok, np.max(np.abs(d - tgt), axis=1), np.inf)
            return d, r

        d, resid = evaluate(u, target)
        if np.any(~np.isfinite(resid)):
            i = int(np.flatnonzero(~np.isfinite(resid))[0])
            raise WorkspaceError(f"the guess u={u[i].tolist()} at index {i} is not reachable", index=i,
                                 branch="guess")
        converged = resid <= tol
        stalled = np.zeros(n, dtype=bool)
        iters = 0
        active = ~converged
        while np.any(active) and iters < max_iter:
            iters += 1
            idx = np.flatnonzero(active)
            J = _unstack(fn.jac_chart(u[idx].T), idx.size, 2, 2)
            rhs = (target[idx] - d[idx])[..., None]
            det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
            singular = np.abs(det) < 1e-300
            Jsafe = np.where(singular[:, None, None], np.eye(2), J)
            step = np.linalg.solve(Jsafe, rhs)[..., 0]
            step[singular] = 0.0
            lam = np.ones(idx.size)
            accepted = np.zeros(idx.size, dtype=bool)
            for _ in range(FK_HALVINGS + 1):
                trial = u[idx] + lam[:, None] * step
                td, tr = evaluate(trial, target[idx])
                good = (tr < resid[idx]) & ~accepted
                u[idx[good]] = trial[good]
                d[idx[good]] = td[good]
                resid[idx[good]] = tr[good]
                accepted |= good
                if np.all(accepted):
                    break
                lam = np.where(accepted, lam, lam * 0.5)
            stalled[idx[~accepted]] = True
            converged = resid <= tol
            active = ~converged & ~stalled
        return u, iters, resid, converged, stalled & ~converged & (resid > FK_UNREACHABLE_RESIDUAL)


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

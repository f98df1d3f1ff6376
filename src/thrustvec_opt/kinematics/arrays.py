"""Arrays in and out of the kinematics: one rule for every input, one message for every refusal.

Every numeric input of :class:`~thrustvec_opt.kinematics.mechanism.Mechanism` goes through
:func:`finite_array` (real numbers only, finite), attitudes through :func:`euler_inputs`
(|alpha| <= :data:`ALPHA_LIMIT`, |beta| < :data:`BETA_LIMIT`) and chart points through
:func:`chart_inputs` (|u| < 1); results are refused by :func:`check_margins` (a bar cannot close)
and :func:`check_stroke_range` (a stroke beyond the actuators) with the first offending sample,
its attitude and its branch in the :class:`~thrustvec_opt.errors.WorkspaceError`. The CasADi
Functions take points as columns and return N stacked outputs side by side:
:func:`eval_columns` and :func:`unstack` translate.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError, InputTypeError, ShapeError, WorkspaceError, fmt_attitude
from ..model import attitude
from ..model.attitude import real_array
from ..model.geometry import Geometry
from ..model.symbolic import BRANCHES

__all__ = ["BETA_LIMIT", "ALPHA_LIMIT", "finite_array", "broadcast_pair", "check_option", "euler_inputs",
           "chart_inputs", "guess_inputs", "check_margins", "describe_euler", "describe_chart", "check_stroke_range",
           "eval_columns", "unstack"]

#: Largest nutation accepted by the Euler-angle entry points [rad]; the axis chart ends at 90 deg.
BETA_LIMIT = np.pi / 2
#: Largest |alpha| accepted [rad] (about 1600 turns): beyond it a double keeps fewer than ~12
#: digits of the angle modulo 2 pi, below the accuracy the kinematics promise.
ALPHA_LIMIT = 1e4


def finite_array(name: str, x) -> np.ndarray:
    """``x`` as a float array; one rule for every numeric input of the kinematics.

    Real numbers and arrays of them pass; strings, bytes, bools, None, complex and other
    objects are refused, as Geometry refuses them.

    Parameters
    ----------
    name : str
        How the messages name the argument.
    x : array_like
        Real numbers, any shape and unit (kept).

    Returns
    -------
    numpy.ndarray
        ``x`` as float64, its shape.

    Raises
    ------
    InputTypeError
        If ``x`` is not real numbers (a ValueError and a TypeError).
    WorkspaceError
        If a value is not finite, naming the first one.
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


def check_option(name: str, value, *, integer: bool = False, minimum: float = 0.0) -> None:
    """Check a scalar option (a tolerance, an iteration budget): a real or integer number >= ``minimum``.

    Parameters
    ----------
    name : str
        The option's name with its unit, for the message (e.g. ``"tol [m]"``).
    value : object
        The value given; a bool is not a number here.
    integer : bool, optional
        Require an integer (default False: any real number).
    minimum : float, optional
        Smallest value allowed, in the option's unit (default 0).

    Raises
    ------
    InputTypeError
        If ``value`` is not a (real or integer) number, or is a bool.
    InputError
        If it is not finite or below ``minimum``.
    """
    ok_type = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, ok_type):
        raise InputTypeError(f"{name} must be {'an integer' if integer else 'a real number'}, got {value!r}")
    if not (np.isfinite(value) and value >= minimum):
        raise InputError(f"{name} must be finite and >= {minimum:g}, got {value!r}")


def euler_inputs(alpha, beta):
    """Attitudes as flat float arrays, checked: real, finite, |alpha| <= ALPHA_LIMIT, |beta| < BETA_LIMIT.

    Parameters
    ----------
    alpha, beta : array_like
        Precession and nutation [rad], broadcastable.

    Returns
    -------
    a, b : numpy.ndarray, shape (N,)
        The broadcast angles, flattened (C-contiguous float64) [rad].
    shape : tuple of int
        The broadcast shape.

    Raises
    ------
    InputTypeError
        If an angle is not real numbers.
    ShapeError
        If ``alpha`` and ``beta`` do not broadcast.
    InputError
        If some |alpha| exceeds :data:`ALPHA_LIMIT`.
    WorkspaceError
        If an angle is not finite or |beta| >= 90 deg (outside the hemisphere).
    """
    a = finite_array("alpha", alpha)
    b = finite_array("beta", beta)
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


def chart_inputs(u):
    """Chart points as a flat [N, 2] float array, checked: real, finite, |u| < 1.

    Parameters
    ----------
    u : array_like, shape (..., 2)
        Chart points u = (n_x, n_y) (dimensionless).

    Returns
    -------
    flat : numpy.ndarray, shape (N, 2)
        The points (C-contiguous float64).
    shape : tuple of int
        The leading shape ``u.shape[:-1]``.

    Raises
    ------
    InputTypeError
        If ``u`` is not real numbers.
    ShapeError
        If the last dimension of ``u`` is not 2.
    WorkspaceError
        If ``u`` is not finite or some |u| >= 1 (beta >= 90 deg).
    """
    u = finite_array("chart point u", u)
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


def guess_inputs(guess, shape) -> np.ndarray:
    """Start chart points of the forward kinematics: home, or ``guess`` broadcast to the strokes.

    Parameters
    ----------
    guess : array_like or None
        Chart points u = (n_x, n_y) (dimensionless), of shape (2,) or ``shape + (2,)``; None: home.
    shape : tuple of int
        The leading shape of the strokes.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        One start point per stroke pair (a new array), N = prod(shape).

    Raises
    ------
    InputTypeError
        If ``guess`` is not real numbers.
    ShapeError
        If ``guess`` does not broadcast to ``shape + (2,)``.
    WorkspaceError
        If a start point is not finite or has |u| >= 1.
    """
    if guess is None:
        return np.zeros((int(np.prod(shape)), 2))
    g = finite_array("guess", guess)
    try:
        u = np.array(np.broadcast_to(g, (*shape, 2)), dtype=float).reshape(-1, 2)
    except ValueError:
        raise ShapeError(f"guess must be chart points u = (n_x, n_y) of shape (2,) or {(*shape, 2)} "
                         f"(the strokes' shape + (2,)), got shape {g.shape}") from None
    chart_inputs(u)
    return u


def check_margins(margins: np.ndarray, describe) -> None:
    """Raise WorkspaceError at the first sample with a negative closure margin.

    Parameters
    ----------
    margins : numpy.ndarray, shape (3, N)
        Closure margins of the three bars [m^2], one column per sample (CasADi's layout).
    describe : callable
        ``describe(i) -> (text, (alpha, beta))`` of sample i, for the message
        (:func:`describe_euler`, :func:`describe_chart`).

    Raises
    ------
    WorkspaceError
        Naming the sample, its attitude and the bar that cannot close (``branch``, ``index``).
    """
    neg = margins < 0.0
    if np.any(neg):
        i = int(np.flatnonzero(np.any(neg, axis=0))[0])
        k = int(np.flatnonzero(neg[:, i])[0])
        where, att = describe(i)
        raise WorkspaceError(
            f"{where} is not reachable: {BRANCHES[k]} cannot close "
            f"(l^2 - offset^2 = {margins[k, i]:.6g} m^2 < 0)", attitude=att, branch=BRANCHES[k], index=i)


def describe_euler(a: np.ndarray, b: np.ndarray):
    """How messages name sample i of attitudes (a, b).

    Parameters
    ----------
    a, b : numpy.ndarray, shape (N,)
        Precession and nutation [rad].

    Returns
    -------
    callable
        ``describe(i) -> (text, (alpha, beta))``, the attitude in the text in degrees, in the tuple in rad.
    """
    return lambda i: (f"attitude {fmt_attitude(a[i], b[i])}", (float(a[i]), float(b[i])))


def describe_chart(flat: np.ndarray):
    """How messages name sample i of chart points.

    Parameters
    ----------
    flat : numpy.ndarray, shape (N, 2)
        Chart points (dimensionless).

    Returns
    -------
    callable
        ``describe(i) -> (text, (alpha, beta))``: the point and its attitude (degrees in the text,
        rad in the tuple).
    """
    def describe(i):
        al, be = attitude.chart_to_euler(flat[i])
        return f"chart point u={flat[i].tolist()} {fmt_attitude(float(al), float(be))}", (float(al), float(be))
    return describe


def check_stroke_range(geometry: Geometry, d: np.ndarray, describe) -> np.ndarray:
    """Raise WorkspaceError at the first stroke outside [stroke_min, stroke_max] of ``geometry``.

    Parameters
    ----------
    geometry : Geometry
        Supplies the stroke range [m].
    d : numpy.ndarray, shape (N, 2)
        Strokes (d2, d3) [m].
    describe : callable
        ``describe(i) -> (text, (alpha, beta))`` of sample i (:func:`describe_euler`, :func:`describe_chart`).

    Returns
    -------
    numpy.ndarray
        ``d``, when every stroke is in range.

    Raises
    ------
    WorkspaceError
        Naming the sample, the stroke, the limit (``branch``) and the strokes.
    """
    g = geometry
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


def eval_columns(fn, *cols):
    """``fn(*cols)`` for column batches, also for zero columns (CasADi would return one).

    Parameters
    ----------
    fn : casadi.Function
        A Function of column inputs (one column per point).
    *cols : numpy.ndarray, shape (k, N)
        Its inputs, N columns each (units of ``fn``).

    Returns
    -------
    numpy.ndarray or list of numpy.ndarray
        ``fn``'s output(s), N columns each (N = 0 gives empty arrays of the right height).
    """
    if cols[0].shape[1]:
        return fn(*cols)
    outs = fn(*[np.zeros((c.shape[0], 1)) for c in cols])
    if isinstance(outs, (tuple, list)):
        return [np.asarray(o)[:, :0] for o in outs]
    return np.asarray(outs)[:, :0]


def unstack(m, n: int, rows: int, cols: int) -> np.ndarray:
    """N matrices from CasADi's side-by-side layout: rows x (cols N) -> N x rows x cols.

    Parameters
    ----------
    m : array_like, shape (rows, cols * n)
        N stacked outputs of a Function evaluated on N columns (any unit).
    n : int
        Number of points N.
    rows, cols : int
        Shape of one output.

    Returns
    -------
    numpy.ndarray, shape (n, rows, cols)
        The outputs, one per point.
    """
    return np.asarray(m).reshape(rows, n, cols).transpose(1, 0, 2)

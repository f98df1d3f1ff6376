"""Conversions between attitude descriptions of the propeller axis (radians, unit vectors).

* Euler (alpha, beta): precession and nutation of the paper; alpha is undefined at beta = 0.
* Axis n = (cos a sin b, sin a sin b, cos b): the thrust direction, a unit 3-vector.
* Axis chart u = (n_x, n_y): the non-singular 2-vector chart used by the solvers; valid on the
  open hemisphere n_z > 0 (beta < 90 deg), which contains the whole workspace.
* Tilt vector q = beta (cos a, sin a): the equal-angle chart, convenient for plotting and
  for straight lines through the home pose (great-circle slews through home are straight
  lines in both charts).

All functions broadcast over leading dimensions; the last axis holds the vector components.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputTypeError, WorkspaceError

__all__ = [
    "real_scalar", "euler_to_axis", "axis_to_euler", "axis_to_chart", "chart_to_axis",
    "euler_to_chart", "chart_to_euler", "euler_to_tilt", "tilt_to_euler", "angle_between",
]


def real_scalar(name: str, x) -> float:
    """``float(x)`` if ``x`` is one real number (a Python or numpy int or float, or a 0-d array
    of one); else InputTypeError.

    Parameters
    ----------
    name : str
        How the message names the argument.
    x : object
        The value to check.

    Returns
    -------
    float
        The number (not checked for range or finiteness: the caller's range check does that).

    Raises
    ------
    InputTypeError
        If ``x`` is a string, bytes, bool, None, complex, an array of more than one value, or not
        a number at all.
    """
    arr = real_array(name, x)
    if arr.ndim != 0 or isinstance(x, (bool, np.bool_)):
        what = f"an array of shape {arr.shape}" if arr.ndim else type(x).__name__
        raise InputTypeError(f"{name} must be one real number, got {what} {x!r:.60}")
    return float(arr)


def real_array(name: str, x) -> np.ndarray:
    """``np.asarray(x)`` if it holds real numbers (ints or floats); else InputTypeError.

    Strings, bytes, bools, None, complex numbers, objects and ragged nestings are refused by
    name, as :class:`Geometry` refuses them (numpy would turn "0.1" and True into numbers).

    Parameters
    ----------
    name : str
        How the message names the argument.
    x : array_like
        The value to check, any shape.

    Returns
    -------
    numpy.ndarray
        ``np.asarray(x)``, integer or floating dtype (not converted to float), shape of ``x``.

    Raises
    ------
    InputTypeError
        If ``x`` is None, a string or bytes, or converts to an array of another dtype kind.
    """
    arr = None
    if x is not None and not isinstance(x, (str, bytes)):
        try:
            arr = np.asarray(x)
        except (TypeError, ValueError):
            raise InputTypeError(f"{name} must be a real number or a regular array of real numbers, "
                                 f"got {x!r:.60}") from None
    if arr is None or arr.dtype.kind not in "iuf":
        kind = type(x).__name__ if arr is None or arr.ndim == 0 else f"an array of {arr.dtype}"
        raise InputTypeError(f"{name} must be a real number or an array of real numbers, got {kind} {x!r:.60}")
    return arr


def _finite(name: str, x) -> np.ndarray:
    arr = real_array(name, x).astype(float, copy=False)
    if not np.all(np.isfinite(arr)):
        bad = arr.flat[int(np.flatnonzero(~np.isfinite(arr))[0])]
        raise WorkspaceError(f"{name} must be finite, got {bad!r}")
    return arr


def euler_to_axis(alpha, beta) -> np.ndarray:
    """Unit propeller axis of precession ``alpha`` and nutation ``beta``.

    Parameters
    ----------
    alpha : array_like
        Precession angle [rad], any shape broadcastable with ``beta``.
    beta : array_like
        Nutation angle (tilt from the bulkhead normal z) [rad].

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        n = (cos a sin b, sin a sin b, cos b), unit length (dimensionless).

    Raises
    ------
    InputTypeError
        If an angle is not real numbers.
    WorkspaceError
        If an angle is not finite.
    """
    a, b = np.broadcast_arrays(_finite("alpha", alpha), _finite("beta", beta))
    sb = np.sin(b)
    return np.stack([np.cos(a) * sb, np.sin(a) * sb, np.cos(b)], axis=-1)


def axis_to_euler(n) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles of a propeller axis (normalised here).

    At beta = 0 the precession is undefined; alpha = 0 is returned there by convention.

    Parameters
    ----------
    n : array_like, shape (..., 3)
        Axis direction; any non-zero length.

    Returns
    -------
    alpha : numpy.ndarray, shape (...)
        Precession in [0, 2 pi) [rad].
    beta : numpy.ndarray, shape (...)
        Nutation in [0, pi] [rad].

    Raises
    ------
    InputTypeError
        If ``n`` is not real numbers.
    WorkspaceError
        If ``n`` is not finite or a zero vector.
    """
    n = _finite("axis", n)
    norm = np.linalg.norm(n, axis=-1)
    if np.any(norm == 0.0):
        raise WorkspaceError("the propeller axis must be a non-zero vector")
    n = n / norm[..., None]
    rho = np.hypot(n[..., 0], n[..., 1])
    beta = np.arctan2(rho, n[..., 2])
    alpha = np.mod(np.arctan2(n[..., 1], n[..., 0]), 2 * np.pi)
    alpha = np.where(rho == 0.0, 0.0, alpha)
    # mod can return exactly 2 pi for tiny negative angles
    alpha = np.where(alpha >= 2 * np.pi, 0.0, alpha)
    return alpha, beta


def axis_to_chart(n) -> np.ndarray:
    """Chart point u = (n_x, n_y) of an axis with n_z > 0 (normalised here).

    Parameters
    ----------
    n : array_like, shape (..., 3)
        Axis direction with a positive z component; any non-zero length.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        u = (n_x, n_y) of the normalised axis (dimensionless, |u| < 1).

    Raises
    ------
    InputTypeError
        If ``n`` is not real numbers.
    WorkspaceError
        If ``n`` is not finite, or n_z <= 0 (beta >= 90 deg: outside the chart).
    """
    n = _finite("axis", n)
    if np.any(n[..., 2] <= 0.0):
        raise WorkspaceError("the axis chart covers n_z > 0 only (beta < 90 deg)")
    n = n / np.linalg.norm(n, axis=-1)[..., None]
    return n[..., :2].copy()


def chart_to_axis(u) -> np.ndarray:
    """Unit axis of chart point u = (n_x, n_y), |u| < 1.

    Parameters
    ----------
    u : array_like, shape (..., 2)
        Chart point (dimensionless), |u| < 1.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        n = (u_x, u_y, sqrt(1 - |u|^2)), unit length.

    Raises
    ------
    InputTypeError
        If ``u`` is not real numbers.
    WorkspaceError
        If ``u`` is not finite or some |u| >= 1 (beta >= 90 deg; the message gives |u|).
    """
    u = _finite("chart point u", u)
    rho2 = np.sum(u * u, axis=-1)
    if np.any(rho2 >= 1.0):
        bad = float(np.sqrt(rho2.flat[int(np.argmax(rho2))]))
        raise WorkspaceError(f"chart point |u| = {bad:.6g} must be < 1 (beta < 90 deg)")
    return np.concatenate([u, np.sqrt(1.0 - rho2)[..., None]], axis=-1)


def euler_to_chart(alpha, beta) -> np.ndarray:
    """Chart point u = sin(beta) (cos alpha, sin alpha); requires |beta| < 90 deg.

    Parameters
    ----------
    alpha : array_like
        Precession [rad], broadcastable with ``beta``.
    beta : array_like
        Nutation [rad], |beta| < pi/2.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        Chart point u (dimensionless).

    Raises
    ------
    InputTypeError
        If an angle is not real numbers.
    WorkspaceError
        If an angle is not finite, or cos(beta) <= 0 (outside the chart).
    """
    n = euler_to_axis(alpha, beta)
    # the nutation itself, not n_z: cos(pi/2) rounds to 6e-17 > 0, and beta = 90 deg would
    # give a chart point on the chart's boundary |u| = 1
    if np.any(n[..., 2] <= 0.0) or np.any(np.abs(np.mod(np.asarray(beta, float) + np.pi,
                                                        2 * np.pi) - np.pi) >= np.pi / 2):
        raise WorkspaceError("the axis chart covers |beta| < 90 deg only")
    return n[..., :2].copy()


def chart_to_euler(u) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles of chart point u; alpha = 0 at the home pose by convention.

    Parameters
    ----------
    u : array_like, shape (..., 2)
        Chart point (dimensionless), |u| < 1.

    Returns
    -------
    alpha : numpy.ndarray, shape (...)
        Precession in [0, 2 pi) [rad].
    beta : numpy.ndarray, shape (...)
        Nutation in [0, pi/2) [rad].

    Raises
    ------
    InputTypeError
        If ``u`` is not real numbers.
    WorkspaceError
        If ``u`` is not finite or some |u| >= 1.
    """
    return axis_to_euler(chart_to_axis(u))


def euler_to_tilt(alpha, beta) -> np.ndarray:
    """Tilt vector q = beta (cos alpha, sin alpha).

    Parameters
    ----------
    alpha : array_like
        Precession [rad], broadcastable with ``beta``.
    beta : array_like
        Nutation [rad].

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        Tilt vector q [rad].

    Raises
    ------
    InputTypeError
        If an angle is not real numbers.
    WorkspaceError
        If an angle is not finite.
    """
    a, b = np.broadcast_arrays(_finite("alpha", alpha), _finite("beta", beta))
    return np.stack([b * np.cos(a), b * np.sin(a)], axis=-1)


def tilt_to_euler(q) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles of a tilt vector q = beta (cos alpha, sin alpha).

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Tilt vector [rad].

    Returns
    -------
    alpha : numpy.ndarray, shape (...)
        Precession in [0, 2 pi) [rad]; 0 where q = 0.
    beta : numpy.ndarray, shape (...)
        Nutation |q| >= 0 [rad].

    Raises
    ------
    InputTypeError
        If ``q`` is not real numbers.
    WorkspaceError
        If ``q`` is not finite.
    """
    q = _finite("tilt vector q", q)
    beta = np.hypot(q[..., 0], q[..., 1])
    alpha = np.where(beta == 0.0, 0.0, np.mod(np.arctan2(q[..., 1], q[..., 0]), 2 * np.pi))
    return alpha, beta


def angle_between(n1, n2) -> np.ndarray:
    """Angle between unit axes n1 and n2, accurate for tiny angles (atan2 of |n1 x n2| and n1 . n2).

    Inputs are not validated or normalised: pass unit vectors.

    Parameters
    ----------
    n1, n2 : array_like, shape (..., 3)
        Unit axes, broadcastable against each other.

    Returns
    -------
    numpy.ndarray, shape (...)
        Angle in [0, pi] [rad].
    """
    n1 = np.asarray(n1, dtype=float)
    n2 = np.asarray(n2, dtype=float)
    cross = np.linalg.norm(np.cross(n1, n2), axis=-1)
    dot = np.sum(n1 * n2, axis=-1)
    return np.arctan2(cross, dot)

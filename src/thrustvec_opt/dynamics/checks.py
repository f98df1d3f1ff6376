"""Checks of the dynamics API's arguments and of its results, shared by its modules.

Each check raises the package's error with the name of the argument and, for arrays, the first
bad sample: the loads' numbers (:func:`check_number`), the device argument
(:func:`resolve_device`), rows of chart samples (:func:`sample_rows`), chart points in the
workspace (:func:`check_chart`) and a regular stroke Jacobian (:func:`check_singular`).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError, InputTypeError, ShapeError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from ..model.geometry import Geometry

__all__ = ["check_number", "resolve_device", "sample_rows", "check_chart", "check_singular"]


def check_number(owner: str, name: str, value, *, minimum: float | None = None, positive: bool = False) -> float:
    """A finite real number, or an error naming ``owner.name``.

    Parameters
    ----------
    owner : str
        The class or function the value belongs to (``"Payload"``), for the message.
    name : str
        The field or parameter (``"mass"``), for the message.
    value : object
        The value to check; a bool is not a number here.
    minimum : float, optional
        Smallest allowed value, in the value's own unit (default: none).
    positive : bool, optional
        Require a value > 0 (default False).

    Returns
    -------
    float
        ``value`` as a float, in the unit it was given in.

    Raises
    ------
    InputTypeError
        If ``value`` is not a real number (an :class:`InputError` too).
    InputError
        If it is not finite, or out of range.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"{owner}.{name} must be a real number, got {value!r:.60}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{owner}.{name} must be finite, got {value!r}")
    if positive and not v > 0.0:
        raise InputError(f"{owner}.{name} must be > 0, got {value!r}")
    if minimum is not None and v < minimum:
        raise InputError(f"{owner}.{name} must be >= {minimum:g}, got {value!r}")
    return v


def resolve_device(mechanism) -> tuple[Geometry, Mechanism]:
    """The geometry and the mechanism of the device argument of the dynamics API.

    Parameters
    ----------
    mechanism : Mechanism or Geometry or None
        The device; None: :meth:`Geometry.paper`.

    Returns
    -------
    geometry : Geometry
        Its geometry (SI parameters).
    mechanism : Mechanism
        ``mechanism`` itself, or a new Mechanism of the geometry.

    Raises
    ------
    InputError
        If ``mechanism`` is none of these.
    """
    if isinstance(mechanism, Mechanism):
        return mechanism.geometry, mechanism
    if isinstance(mechanism, Geometry):
        geometry = mechanism
    elif mechanism is None:
        geometry = Geometry.paper()
    else:
        raise InputError(f"mechanism must be a Mechanism or a Geometry, got {type(mechanism).__name__}")
    return geometry, Mechanism(geometry)


def sample_rows(name: str, x, n: int | None = None) -> np.ndarray:
    """Samples of a pair as rows: array_like [N, 2] (or one pair [2]) -> ndarray [N, 2].

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    x : array_like [N, 2] or [2]
        The samples, in their own unit (chart [1], rates [1/s], strokes [m], forces [N], ...).
    n : int, optional
        The number of rows required (default: any).

    Returns
    -------
    ndarray [N, 2]
        ``x`` as floats, one row per sample (a pair becomes one row).

    Raises
    ------
    ShapeError
        If ``x`` is not [N, 2] (or [n, 2] when ``n`` is given).
    InputError
        If a value is not finite (names the first such sample).
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 2 or (n is not None and a.shape[0] != n):
        want = f"[{n}, 2]" if n is not None else "[N, 2]"
        raise ShapeError(f"{name} must have shape {want}, got {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        i = int(np.flatnonzero(~np.all(np.isfinite(a), axis=1))[0])
        raise InputError(f"{name} must be finite, got {a[i].tolist()} at sample {i}")
    return a


def check_chart(mechanism: Mechanism, u: np.ndarray) -> None:
    """Refuse chart points outside the hemisphere or outside the workspace of ``mechanism``.

    Parameters
    ----------
    mechanism : Mechanism
        The device.
    u : ndarray [N, 2]
        Chart points (n_x, n_y) [1].

    Raises
    ------
    WorkspaceError
        At the first point with |u| >= 1, or one the mechanism cannot reach (the message names
        the bar or the stroke limit, ``index`` the sample).
    """
    r2 = np.sum(u * u, axis=1)
    if np.any(r2 >= 1.0):
        i = int(np.argmax(r2 >= 1.0))
        raise WorkspaceError(
            f"chart point {u[i].tolist()} at sample {i} is outside the hemisphere |u| < 1", index=i
        )
    mechanism.inverse_chart(u)  # raises WorkspaceError (named bar or stroke limit) when unreachable


def check_singular(Ju: np.ndarray, u: np.ndarray) -> None:
    """Refuse samples where the stroke Jacobian is singular (the actuators cannot hold a load).

    Parameters
    ----------
    Ju : ndarray [N, 2, 2]
        Stroke Jacobians dd/du [m] (or their transposes: the test is on the determinant).
    u : ndarray [N, 2]
        The chart points [1], for the message.

    Raises
    ------
    WorkspaceError
        At the first sample with |det J_u| <= 1e-12 max|J_u|^2 (``branch="singular"``).
    """
    a, b, c, d = (np.abs(Ju[:, i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    # explicit 2x2 forms: np.linalg.det and reductions over the 2x2 axes cost ~1 us per sample
    det = Ju[:, 0, 0] * Ju[:, 1, 1] - Ju[:, 0, 1] * Ju[:, 1, 0]
    scale = np.maximum(np.maximum(a, b), np.maximum(c, d)) ** 2
    bad = np.abs(det) <= 1e-12 * scale
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise WorkspaceError(
            f"the stroke Jacobian is singular at chart point {u[i].tolist()} (sample {i}): "
            "the actuators cannot hold a general load there",
            index=i,
            branch="singular",
        )

"""Checks of the vehicle API's arguments, shared by its modules.

Each check raises the package's error naming the owner, the field and the offending value:
numbers (:func:`number`), fixed-length vectors (:func:`vector`) and square matrices
(:func:`matrix`), all converted to plain tuples of floats so that the frozen dataclasses stay
hashable (their compiled CasADi functions are cached per instance).
"""
from __future__ import annotations

import numpy as np

from ..dynamics.checks import check_number
from ..errors import InputError, InputTypeError, ShapeError

__all__ = ["number", "vector", "matrix"]


def number(owner: str, name: str, value, *, minimum: float | None = None, positive: bool = False,
           maximum: float | None = None) -> float:
    """A finite real number in range, or an :class:`InputError` naming ``owner.name``.

    Parameters
    ----------
    owner, name : str
        The class and the field, for the message.
    value : object
        The value (in the field's SI unit).
    minimum, maximum : float, optional
        Inclusive bounds in the value's unit (default: none).
    positive : bool, optional
        Require a value > 0.

    Returns
    -------
    float
        The value.

    Raises
    ------
    InputError
        Not a real number, not finite or out of range.
    """
    v = check_number(owner, name, value, minimum=minimum, positive=positive)
    if maximum is not None and v > maximum:
        raise InputError(f"{owner}.{name} must be <= {maximum:g}, got {value!r}")
    return v


def _array(owner: str, name: str, value) -> np.ndarray:
    if value is None or isinstance(value, (str, bytes, bool)):
        raise InputTypeError(f"{owner}.{name} must be an array of real numbers, got {value!r:.60}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise InputTypeError(f"{owner}.{name} must be a regular array of real numbers, got {value!r:.60}") from None
    if arr.dtype.kind not in "iuf":
        raise InputTypeError(f"{owner}.{name} must hold real numbers, got an array of {arr.dtype}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{owner}.{name} must be finite, got {arr.tolist()!r:.80}")
    return arr


def vector(owner: str, name: str, value, n: int) -> tuple[float, ...]:
    """A finite real ``n``-vector as a tuple of floats.

    Parameters
    ----------
    owner, name : str
        The class and the field, for the message.
    value : array_like, shape (n,)
        The vector (SI unit of the field).
    n : int
        Its length.

    Returns
    -------
    tuple of float
        The components.

    Raises
    ------
    InputTypeError
        Not real numbers.
    ShapeError
        Not of shape (n,).
    InputError
        Not finite.
    """
    arr = _array(owner, name, value)
    if arr.shape != (n,):
        raise ShapeError(f"{owner}.{name} must have shape ({n},), got {arr.shape}")
    return tuple(float(x) for x in arr)


def matrix(owner: str, name: str, value, n: int, *, spd: bool = False) -> tuple[tuple[float, ...], ...]:
    """A finite real ``n`` x ``n`` matrix as a tuple of row tuples.

    Parameters
    ----------
    owner, name : str
        The class and the field, for the message.
    value : array_like, shape (n, n)
        The matrix (SI unit of the field).
    n : int
        Its size.
    spd : bool, optional
        Also require it symmetric (to 1e-9 relative) and positive definite.

    Returns
    -------
    tuple of tuple of float
        The rows.

    Raises
    ------
    InputTypeError, ShapeError, InputError
        As :func:`vector`; InputError also when ``spd`` and the matrix is not symmetric positive
        definite (names the smallest eigenvalue).
    """
    arr = _array(owner, name, value)
    if arr.shape != (n, n):
        raise ShapeError(f"{owner}.{name} must have shape ({n}, {n}), got {arr.shape}")
    if spd:
        scale = max(float(np.max(np.abs(arr))), 1e-300)
        if np.max(np.abs(arr - arr.T)) > 1e-9 * scale:
            raise InputError(f"{owner}.{name} must be symmetric, got an asymmetry of "
                             f"{float(np.max(np.abs(arr - arr.T))):.3g}")
        low = float(np.min(np.linalg.eigvalsh(0.5 * (arr + arr.T))))
        if not low > 0.0:
            raise InputError(f"{owner}.{name} must be positive definite, got the smallest eigenvalue {low:.6g}")
    return tuple(tuple(float(x) for x in row) for row in arr)

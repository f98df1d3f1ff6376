"""The lazy grid of a sweep: the Cartesian product of named value lists, never expanded.

Point ``i`` is found by index arithmetic (``numpy.unravel_index``, the order of
``itertools.product``), so a 10^6-point grid costs its value lists, not 10^6 dicts; its
:meth:`Grid.key` identifies a sweep (the store of :mod:`.sweep_store` refuses another).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["Grid"]


@dataclass(frozen=True)
class Grid:
    """The Cartesian product of ``values[k]`` for ``names[k]``, in ``itertools.product`` order.

    The constructor's parameters are the attributes; :meth:`from_dict` checks the values.

    Parameters
    ----------
    names : tuple of str
        Parameter names, slowest-varying first.
    values : tuple of ndarray
        float64 values of each parameter (SI), each non-empty and finite.
    """

    names: tuple
    values: tuple

    @classmethod
    def from_dict(cls, grid: dict) -> Grid:
        """Grid of ``{name: values}``.

        Parameters
        ----------
        grid : dict
            Parameter name -> a number or a non-empty sequence of finite numbers (SI).

        Returns
        -------
        Grid
            The grid, names in the dict's order (the first varies slowest).

        Raises
        ------
        InputError
            An empty dict, or values that are empty or not finite.
        """
        if not grid:
            raise InputError("a sweep needs at least one parameter with values")
        vals = []
        for name, v in grid.items():
            a = np.atleast_1d(np.asarray(v, dtype=float)).ravel()
            if a.size == 0 or not np.all(np.isfinite(a)):
                raise InputError(f"sweep values of {name!r} must be a non-empty list of finite numbers, got {v!r}")
            vals.append(a)
        return cls(tuple(grid), tuple(vals))

    @property
    def shape(self) -> tuple:
        """Number of values per parameter."""
        return tuple(a.size for a in self.values)

    @property
    def size(self) -> int:
        """Number of points."""
        return math.prod(self.shape)

    def points(self, index: np.ndarray) -> np.ndarray:
        """Parameter values of some points.

        Parameters
        ----------
        index : array of int, shape (n,)
            Point numbers in ``[0, size)``.

        Returns
        -------
        ndarray, shape (n, k)
            The values of the k parameters at each point (SI).
        """
        idx = np.unravel_index(np.asarray(index, dtype=np.int64), self.shape)
        return np.stack([a[i] for a, i in zip(self.values, idx)], axis=-1)

    def key(self, context: str = "") -> str:
        """Identity of a sweep over this grid.

        Parameters
        ----------
        context : str
            What else fixes the result of a point (base design, options, version).

        Returns
        -------
        str
            SHA-256 (hex) of the names, the exact values (their bytes) and ``context``: equal
            keys mean equal sweeps.
        """
        h = hashlib.sha256(context.encode())
        for name, a in zip(self.names, self.values):
            h.update(name.encode() + b"\0" + a.astype("<f8").tobytes() + b"\1")
        return h.hexdigest()

    def describe(self) -> str:
        """Describe the grid for messages.

        Returns
        -------
        str
            One line, e.g. ``r: 121 values 0.06..0.09 x cone_limit: 1 value 0.785``.
        """
        parts = []
        for name, a in zip(self.names, self.values):
            span = f"{a[0]:.6g}" if a.size == 1 else f"{a.min():.6g}..{a.max():.6g}"
            parts.append(f"{name}: {a.size} value{'s' if a.size > 1 else ''} {span}")
        return " x ".join(parts)

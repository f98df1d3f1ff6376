"""The workspace as seen by the planner: named margins g(u) >= 0 in the axis chart.

A thin adapter so that the planner depends on one small interface, ``names`` plus
``evaluate(u[..., 2]) -> g[..., k]``. Extra constraints follow the :class:`ChartConstraints`
protocol (``names`` and ``evaluate_chart``), which :class:`~thrustvec_opt.analysis.constraints.ConstraintSet`
implements and custom constraints may declare by subclassing it. It wraps

* the closure margins of the three bars and the stroke range of the geometry, always (they
  name the cause first where a bar cannot close), and
* a :class:`thrustvec_opt.analysis.constraints.ConstraintSet` (the named device constraints): the one
  given, or :func:`thrustvec_opt.analysis.constraints.default_constraints` of the geometry.

Margins keep the units of their constraint (m^2 for closure, m for the stroke range, the
ConstraintSet's own otherwise); only their sign and the argmin are compared across names.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..analysis.constraints import default_constraints
from ..errors import InputTypeError
from ..model.symbolic import BRANCHES

__all__ = ["ChartConstraints", "WorkspaceModel"]


@runtime_checkable
class ChartConstraints(Protocol):
    """The planner's constraint interface: named margins g(u) >= 0 (feasible) in the axis chart.

    Attributes
    ----------
    names : tuple of str
        One name per constraint, in the order of the last axis of :meth:`evaluate_chart`.
    """

    names: tuple

    def evaluate_chart(self, u) -> np.ndarray:
        """Margins at chart points.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (n_x, n_y) of the thrust direction [dimensionless].

        Returns
        -------
        ndarray, shape (..., len(names))
            g >= 0 where feasible, in each constraint's own unit.
        """
        ...


class WorkspaceModel:
    """Named workspace margins of one mechanism, evaluated at chart points.

    Parameters
    ----------
    mechanism : Mechanism
        Supplies the geometry (stroke range) and the compiled closed form.
    constraints : ChartConstraints or None or False, optional
        Extra named constraints (a :class:`~thrustvec_opt.analysis.constraints.ConstraintSet` or any
        :class:`ChartConstraints`). ``None``: ``default_constraints(geometry)``. ``False``: closure
        margins and stroke range only.

    Raises
    ------
    InputTypeError
        If ``constraints`` does not have ``names`` and ``evaluate_chart``.
    """

    def __init__(self, mechanism, constraints=None):
        self.mechanism = mechanism
        g = mechanism.geometry
        if constraints is None:
            constraints = default_constraints(g)
        elif constraints is False:
            constraints = None
        elif not isinstance(constraints, ChartConstraints):
            raise InputTypeError(f"constraints must follow the ChartConstraints protocol (names and "
                                 f"evaluate_chart(u)), got {type(constraints).__name__}")
        self.constraints = constraints
        self._extra = tuple(constraints.names) if constraints is not None else ()
        self.names = (*BRANCHES, "stroke_min[d2]", "stroke_max[d2]", "stroke_min[d3]", "stroke_max[d3]",
                      *self._extra)

    @property
    def source(self) -> str:
        """Where the constraints come from (for reports)."""
        return "ConstraintSet" if self.constraints is not None else "closure margins + stroke range"

    def evaluate(self, u) -> np.ndarray:
        """Margins at chart points u (order of :attr:`names`); never raises on reach.

        Points outside the hemisphere or where a bar cannot close get negative margins
        (the stroke-range margins there are -inf, since the strokes are undefined).

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (dimensionless).

        Returns
        -------
        numpy.ndarray, shape (..., k)
            Margins: closure [m^2], stroke range [m], then the ConstraintSet's in their own units
            (compare signs, not sizes).
        """
        u = np.asarray(u, dtype=float)
        shape = u.shape[:-1]
        flat = u.reshape(-1, 2)
        rho2 = np.sum(flat * flat, axis=1)
        inside = rho2 < 1.0
        safe = np.where(inside[:, None], flat, 0.0)
        d, m = self.mechanism.functions.ik_chart(safe.T)
        d = np.asarray(d).T
        m = np.asarray(m).T.copy()
        m[~inside] = -np.inf
        g = self.mechanism.geometry
        closes = np.all(m >= 0.0, axis=1)
        with np.errstate(invalid="ignore"):
            stroke = np.stack([d[:, 0] - g.stroke_min, g.stroke_max - d[:, 0],
                               d[:, 1] - g.stroke_min, g.stroke_max - d[:, 1]], axis=1)
        stroke[~closes] = -np.inf
        parts = [m, stroke]
        if self.constraints is not None:
            extra = np.asarray(self.constraints.evaluate_chart(safe), dtype=float).reshape(-1, len(self._extra))
            extra = np.where(inside[:, None], extra, -np.inf)
            parts.append(extra)
        return np.concatenate(parts, axis=1).reshape(*shape, len(self.names))

    def first_violation(self, u, tol: float = 0.0):
        """The first point with a margin < -tol.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points, in path order.
        tol : float, optional
            Allowed violation, in each margin's unit (default 0).

        Returns
        -------
        tuple of (int, str, float) or None
            (flat index, name of the first failing margin in :attr:`names` order, its value), or
            None when every point is feasible.
        """
        g = self.evaluate(u).reshape(-1, len(self.names))
        bad = np.flatnonzero(np.any(~(g >= -tol), axis=1))
        if not bad.size:
            return None
        i = int(bad[0])
        # the first failing name in order: closure comes first, and where a bar cannot close
        # the stroke margins are undefined (-inf) and would hide the cause
        k = int(np.flatnonzero(~(g[i] >= -tol))[0])
        return i, self.names[k], float(g[i, k])

    def minimum(self, u):
        """The smallest margin over the points u.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points.

        Returns
        -------
        tuple of (float, str, int)
            (smallest margin, its constraint name, its flat point index); NaN margins count as -inf.
        """
        g = self.evaluate(u).reshape(-1, len(self.names))
        g = np.where(np.isnan(g), -np.inf, g)
        flat = int(np.argmin(g))
        i, k = divmod(flat, len(self.names))
        return float(g[i, k]), self.names[k], i

    def scan(self, u, times, stride: int = 10, with_stretches: bool = False):
        """The smallest margin over a sampled motion, evaluating only where it can be small.

        Every ``stride``-th point (and the last) first, then every point of the stretches
        between two evaluated points where a margin comes within twice its largest change
        between evaluated points of zero: elsewhere no smooth margin reaches zero in between.
        On a smooth motion this costs about 1 / ``stride`` of evaluating every point.

        Parameters
        ----------
        u : ndarray [N, 2]
            Chart points of the motion, in time order (dimensionless).
        times : ndarray [N]
            Their times [s] (or any parameter to report, e.g. s [rad]).
        stride : int
            Spacing of the first pass (default 10; 1: every point).
        with_stretches : bool
            Also return the indices of the points of the refined stretches.

        Returns
        -------
        tuple of (float, str, float)
            (smallest margin, in its constraint's unit; its constraint name; its ``times``
            value); NaN margins count as -inf.
        ndarray of int
            With ``with_stretches``: the indices of the points evaluated in the second pass.
        """
        n = u.shape[0]
        st = np.unique(np.concatenate([np.arange(0, n, stride), [n - 1]]))
        G = self.evaluate(u[st])
        G = np.where(np.isnan(G), -np.inf, G)
        best = (float(G.min()), self.names[int(np.argmin(G.min(axis=0)))],
                float(times[st[int(np.argmin(G.min(axis=1)))]]))
        if st.size > 1 and np.all(np.isfinite(G)):
            change = np.abs(np.diff(G, axis=0)).max(axis=0)
            close = np.flatnonzero(np.any(np.minimum(G[:-1], G[1:]) < 2.0 * change[None, :], axis=1))
        else:
            close = np.arange(max(st.size - 1, 0))
        idx = np.zeros(0, dtype=int)
        if close.size:
            idx = np.unique(np.concatenate([np.arange(st[c], st[min(c + 1, st.size - 1)] + 1) for c in close]))
            Gd = self.evaluate(u[idx])
            Gd = np.where(np.isnan(Gd), -np.inf, Gd)
            if Gd.min() < best[0]:
                best = (float(Gd.min()), self.names[int(np.argmin(Gd.min(axis=0)))],
                        float(times[idx[int(np.argmin(Gd.min(axis=1)))]]))
        return (best, idx) if with_stretches else best

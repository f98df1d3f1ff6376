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

Compiled evaluation. The CasADi VM costs ~13 us per point for the default constraints, so the
planner's check of a path (a strided scan of ``grid * dense`` points) took ~7 ms, half of a
v/a ``parameterise``. When the constraints are a plain :class:`ConstraintSet` of the
mechanism's own geometry (or ``False``), :meth:`WorkspaceModel.evaluate` runs the same
expressions compiled (:func:`thrustvec_opt.analysis.constraints.margins_function`, every number
an input, so one library per machine serves every geometry; :mod:`thrustvec_opt.native.margins`)
with the same rules where the kinematics are undefined; any other constraints, and a machine
without a C compiler, keep the VM (``evaluate(u, native=False)``; the tests compare the two).
"""
from __future__ import annotations

import weakref
from typing import Protocol, runtime_checkable

import numpy as np

from ..analysis.constraints import ConstraintSet, constraint_names, default_constraints, margins_function
from ..errors import BackendError, InputTypeError
from ..model import attitude
from ..model.symbolic import BRANCHES
from ..native.margins import open_margins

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
        self._kernel = None  # (MarginsKernel, q, sel), False when the VM evaluates; found on first use
        self._scans = weakref.WeakKeyDictionary()  # path -> {(length, n, stride): scan}, see scan_path

    def __getstate__(self):
        # a loaded library does not pickle, nor do weak references: the copy makes its own
        state = self.__dict__.copy()
        state["_kernel"] = None
        state["_scans"] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._kernel = None  # also for a pickle made before there was one
        self._scans = weakref.WeakKeyDictionary()

    def _compiled(self):
        """(kernel, q, sel) of the compiled margins, or None when the VM evaluates these constraints."""
        if self._kernel is None:
            self._kernel = self._open_kernel() or False
        return self._kernel or None

    def _open_kernel(self):
        c, geo = self.constraints, self.mechanism.geometry
        if c is None:
            # closure margins and stroke range only: the kernel's constraints (without bodies,
            # the fewest) are computed and not read, so zeros stand for their numbers
            bodies, q, sel = 0, np.zeros(22), np.zeros(0, dtype=np.int64)
            q[:7] = (*geo.parameters, geo.stroke_min, geo.stroke_max)
        elif (type(c) is ConstraintSet and tuple(c.geometry.parameters) == tuple(geo.parameters)
              and (c.geometry.stroke_min, c.geometry.stroke_max) == (geo.stroke_min, geo.stroke_max)):
            # only the plain set: a subclass may evaluate differently from its expressions
            bodies, q = len(c.limits.bodies), c.margin_parameters()
            every = constraint_names(c.limits, include_disabled=True)
            sel = np.array([every.index(n) for n in c.names], dtype=np.int64)
        else:
            return None
        kernel = open_margins(f"bodies={bodies}", lambda: margins_function(bodies))
        if kernel is None:
            return None
        return kernel, np.ascontiguousarray(q, dtype=np.float64), sel

    @property
    def source(self) -> str:
        """Where the constraints come from (for reports)."""
        return "ConstraintSet" if self.constraints is not None else "closure margins + stroke range"

    def evaluate(self, u, *, native: bool | None = None) -> np.ndarray:
        """Margins at chart points u (order of :attr:`names`); never raises on reach.

        Points outside the hemisphere or where a bar cannot close get negative margins
        (the stroke-range margins there are -inf, since the strokes are undefined).

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (dimensionless).
        native : bool, optional
            Compiled (True), the CasADi VM (False), or by default compiled where it applies (a
            plain ConstraintSet of the mechanism's geometry, or none, and a C compiler).

        Returns
        -------
        numpy.ndarray, shape (..., k)
            Margins: closure [m^2], stroke range [m], then the ConstraintSet's in their own units
            (compare signs, not sizes).

        Raises
        ------
        BackendError
            ``native=True`` where the compiled kernel does not apply or cannot be built.
        """
        u = np.asarray(u, dtype=float)
        shape = u.shape[:-1]
        flat = u.reshape(-1, 2)
        compiled = self._compiled() if native is not False else None
        if native and compiled is None:
            raise BackendError("the compiled workspace margins need a C compiler and a plain ConstraintSet of "
                               "the mechanism's geometry (or none)")
        if compiled is not None:
            kernel, q, sel = compiled
            return kernel.evaluate(flat, q, sel).reshape(*shape, len(self.names))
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
        return self.scan_points(lambda idx: u[idx], times, stride, with_stretches, count=u.shape[0])

    def scan_points(self, points, times, stride: int = 10, with_stretches: bool = False, *, count=None):
        """:meth:`scan` of a motion whose chart points are made on demand.

        The same two passes and result as ``scan(points(arange(N)), times, ...)``, but only the
        points the passes evaluate are made (a path's check needs its chart points at a tenth
        of its dense grid unless a margin comes near zero).

        Parameters
        ----------
        points : callable
            ``points(idx) -> ndarray [len(idx), 2]``: the chart points (dimensionless) of the
            motion's samples ``idx`` (increasing int indices into ``times``).
        times : ndarray [N]
            The samples' times [s] (or any parameter to report, e.g. s [rad]).
        stride : int
            Spacing of the first pass (default 10; 1: every point).
        with_stretches : bool
            Also return the indices of the points of the refined stretches.
        count : int, optional
            Number of samples N (default ``len(times)``).

        Returns
        -------
        tuple of (float, str, float)
            As :meth:`scan`.
        ndarray of int
            With ``with_stretches``: the indices of the points evaluated in the second pass.
        """
        n = len(times) if count is None else int(count)
        st = np.arange(0, n, stride)
        if not st.size or st[-1] != n - 1:
            st = np.append(st, n - 1)
        compiled = self._compiled()
        if compiled is not None:
            # the same pass in one C call (tvw_scan): the margins and what is decided from them
            kernel, q, sel = compiled
            _, low, col, row, near = kernel.scan(points(st), q, sel)
            best = (low, self.names[col], float(times[st[row]]))
            close = np.flatnonzero(near)
        else:
            G = self.evaluate(points(st))
            G = np.where(np.isnan(G), -np.inf, G)
            cmin = G.min(axis=0)
            best = (float(cmin.min()), self.names[int(np.argmin(cmin))],
                    float(times[st[int(np.argmin(G.min(axis=1)))]]))
            if st.size > 1 and np.all(np.isfinite(G)):
                change = np.abs(np.diff(G, axis=0)).max(axis=0)
                close = np.flatnonzero(np.any(np.minimum(G[:-1], G[1:]) < 2.0 * change[None, :], axis=1))
            else:
                close = np.arange(max(st.size - 1, 0))
        idx = np.zeros(0, dtype=int)
        if close.size:
            idx = np.unique(np.concatenate([np.arange(st[c], st[min(c + 1, st.size - 1)] + 1) for c in close]))
            Gd = self.evaluate(points(idx))
            Gd = np.where(np.isnan(Gd), -np.inf, Gd)
            if Gd.min() < best[0]:
                best = (float(Gd.min()), self.names[int(np.argmin(Gd.min(axis=0)))],
                        float(times[idx[int(np.argmin(Gd.min(axis=1)))]]))
        return (best, idx) if with_stretches else best

    def scan_path(self, path, n: int, stride: int = 10):
        """:meth:`scan_points` of a path's chart points at ``n`` equally spaced s in [0, length].

        The result of the package's own paths (:mod:`thrustvec_opt.planning.path`: their chart
        points are fixed when they are made) is kept per path object (weakly) and per (length,
        n, stride), so that re-planning the same path does not scan it again; any other path
        (a user's class may hold state that changes its points) is scanned on every call.

        Parameters
        ----------
        path : ChartPath
            The path (``path.jets(s)[0]``: chart points, dimensionless; ``path.length`` [rad]).
        n : int
            Number of points, s = linspace(0, length, n) [rad] (>= 1).
        stride : int
            Spacing of the first pass (default 10).

        Returns
        -------
        tuple of (float, str, float)
            As :meth:`scan`: the smallest margin found, its constraint, and its s [rad].
        """
        key = (float(path.length), int(n), int(stride))
        # only the package's own paths: their points are fixed at construction
        own = type(path).__module__ == "thrustvec_opt.planning.path" and n <= 10**7
        done = self._scans.get(path) if own else None
        if done is not None and key in done:
            return done[key]
        s = np.linspace(0.0, path.length, n)
        best = self.scan_points(lambda idx: path.jets(s[idx])[0], s, stride)
        if own:
            self._scans.setdefault(path, {})[key] = best
        return best

    def attitudes_feasible(self, path, attitudes) -> bool:
        """True when every margin is >= 0 at the attitudes (alpha, beta) [rad], e.g. a path's waypoints.

        Kept, like :meth:`scan_path`, per object of the package's own paths and per attitudes
        (their exact values), so that a path planned again is not checked again.

        Parameters
        ----------
        path : ChartPath
            The path the attitudes belong to (the key of what is kept).
        attitudes : ndarray, shape (k, 2)
            Finite (alpha, beta) [rad] with |beta| < 90 deg.

        Returns
        -------
        bool
            No margin of any attitude is below 0 (or NaN).
        """
        w = np.ascontiguousarray(attitudes, dtype=float)
        key = ("attitudes", w.shape, w.tobytes())
        own = type(path).__module__ == "thrustvec_opt.planning.path"
        done = self._scans.get(path) if own else None
        if done is not None and key in done:
            return done[key]
        fine = self.first_violation(attitude.euler_to_chart(w[:, 0], w[:, 1])) is None
        if own:
            self._scans.setdefault(path, {})[key] = fine
        return fine

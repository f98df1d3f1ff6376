"""Geometric attitude paths in the non-singular axis chart u = (n_x, n_y).

A path is a CasADi expression u(s) of one scalar path parameter s in [0, length]; s is
measured in radians of thrust-direction travel (exactly for great circles and coning circles,
as chord angles between waypoints for splines). Because the chart is smooth through the home
pose (beta = 0), so are paths that pass through it.

:meth:`ChartPath.bind` composes u(s) with the mechanism's closed-form inverse kinematics
(``Mechanism.functions.ik_chart``, called on the symbolic u(s)) and lets CasADi's algorithmic
differentiation produce the exact stroke derivatives dd/ds, d2d/ds2 and d3d/ds3 that the
time-optimal parameterisation needs.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import native
from ..errors import fmt_attitude
from ..model import attitude
from .limits import PlanningError

__all__ = ["ChartPath", "WaypointPath", "GreatCirclePath", "ConingPath", "BoundPath", "PathSamples"]


@dataclass(frozen=True)
class PathSamples:
    """A path sampled at parameters ``s`` (the result of :meth:`BoundPath.sample`).

    Parameters
    ----------
    s : numpy.ndarray, shape (N,)
        Path parameters [rad].
    u, du, ddu : numpy.ndarray, shape (N, 2)
        Chart point (dimensionless) and its first two s-derivatives [per rad^k].
    d : numpy.ndarray, shape (N, 2)
        Strokes (d2, d3) [m]; NaN where unreachable.
    dd, ddd, dddd : numpy.ndarray, shape (N, 2)
        First three s-derivatives of the strokes [m/rad^k].
    """

    s: np.ndarray
    u: np.ndarray
    du: np.ndarray
    ddu: np.ndarray
    d: np.ndarray
    dd: np.ndarray
    ddd: np.ndarray
    dddd: np.ndarray


class ChartPath:
    """A path u(s), s in [0, length] [rad], given as a CasADi expression builder.

    Parameters
    ----------
    expression : callable
        ``expression(s: casadi.SX) -> casadi.SX (2x1)``: the chart point at path parameter s.
    length : float
        End value of the path parameter [rad] (> 0).
    name : str, optional
        Label for reports and errors.

    Raises
    ------
    PlanningError
        If ``length`` is not finite and > 0, or ``expression`` does not return 2 components.
    """

    def __init__(self, expression, length: float, name: str = "path"):
        length = float(length)
        if not np.isfinite(length) or length <= 0.0:
            raise PlanningError(f"path {name!r}: length must be finite and > 0 rad, got {length!r}",
                                constraint="path length")
        self.length = length
        self.name = name
        s = ca.SX.sym("s")
        u = ca.vec(expression(s))
        if u.numel() != 2:
            raise PlanningError(f"path {name!r}: expression must return 2 components, got {u.numel()}")
        self._s = s
        fname = _fn_name(name)
        self._u = u
        du = ca.jacobian(u, s)
        ddu = ca.jacobian(du, s)
        dddu = ca.jacobian(ddu, s)
        self._chart_fn = ca.Function(f"{fname}_chart", [s], [u, du, ddu, dddu])

    def jets(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(u, du/ds, d2u/ds2, d3u/ds3) at path parameters s.

        The base class evaluates the CasADi expression (exact derivatives by AD); the concrete
        paths override it with the same closed forms in numpy (faster, same values).

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        u, du, ddu, dddu : numpy.ndarray, shape (N, 2)
            Chart point (dimensionless) and its s-derivatives [per rad^k].
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if s.size == 0:
            z = np.empty((0, 2))
            return z, z, z, z
        return tuple(np.asarray(x).T for x in self._chart_fn(s[None, :]))

    def chart(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u, du/ds, d2u/ds2) at path parameters s.

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        u, du, ddu : numpy.ndarray, shape (N, 2)
            Chart point (dimensionless) and its s-derivatives [per rad^k].
        """
        return self.jets(s)[:3]

    @property
    def closed(self) -> bool:
        """True when the path ends where it starts (a full coning circle, say)."""
        u0, u1 = self.jets([0.0, self.length])[0]
        return bool(np.linalg.norm(u1 - u0) < 1e-12)

    def attitude(self, s) -> tuple[np.ndarray, np.ndarray]:
        """(alpha, beta) at path parameters s.

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        alpha, beta : numpy.ndarray, shape (N,)
            Precession in [0, 2 pi) and nutation [rad].

        Raises
        ------
        WorkspaceError
            If the path leaves the chart (|u| >= 1) at some s.
        """
        return attitude.chart_to_euler(self.chart(s)[0])

    def describe(self, s: float) -> str:
        """Human-readable path point: 'path NAME at s=... rad (alpha=... deg, beta=... deg)'.

        Parameters
        ----------
        s : float
            Path parameter [rad].

        Returns
        -------
        str
            For error messages.
        """
        a, b = self.attitude([s])
        return f"path {self.name!r} at s={s:.6g} rad {fmt_attitude(float(a[0]), float(b[0]))}"

    def bind(self, mechanism) -> BoundPath:
        """Compose with the inverse kinematics of ``mechanism`` (exact stroke derivatives).

        Parameters
        ----------
        mechanism : Mechanism
            The mechanism (its geometry and compiled functions are used).

        Returns
        -------
        BoundPath
            The path bound to the mechanism.
        """
        return BoundPath(self, mechanism)


class BoundPath:
    """A :class:`ChartPath` composed with one mechanism's inverse kinematics.

    :meth:`sample` gives the exact stroke derivatives (first to third) at path points by the
    compiled stroke jets of :mod:`thrustvec_opt.native.kernels` (forward-mode AD of the closed form,
    applied to the path's own jet), so binding a path costs nothing. ``function`` - the
    casadi.Function s -> (u, du, ddu, d, dd, ddd, dddd), usable on symbolic s - is built on
    first use only (the reference NLP of the tests calls it that way).

    Parameters
    ----------
    path : ChartPath
        The path.
    mechanism : Mechanism
        The mechanism.
    """

    def __init__(self, path: ChartPath, mechanism):
        self.path = path
        self.mechanism = mechanism
        self._params = tuple(mechanism.geometry.parameters)
        self._function = None

    @property
    def function(self) -> ca.Function:
        """Symbolic s -> (u, du, ddu, d, dd, ddd, dddd) (SI, per rad^k)."""
        if self._function is None:
            path = self.path
            s, u = path._s, path._u
            d = self.mechanism.functions.ik_chart(u)[0]
            d1 = ca.jacobian(d, s)
            d2 = ca.jacobian(d1, s)
            d3 = ca.jacobian(d2, s)
            du = ca.jacobian(u, s)
            ddu = ca.jacobian(du, s)
            self._function = ca.Function(f"{_fn_name(path.name)}_strokes", [s], [u, du, ddu, d, d1, d2, d3])
        return self._function

    def jets(self, s):
        """The path's own jet at parameters s (its :meth:`ChartPath.jets`): what the compiled
        dense re-sampling (:func:`~thrustvec_opt.planning.acceptance.dense_ratios`) takes from the
        path; the stroke jets it computes itself.

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad]; not clipped to [0, length].

        Returns
        -------
        u, du, ddu, dddu : numpy.ndarray, shape (N, 2)
            Chart points (dimensionless) and their s-derivatives [per rad^k].
        """
        return self.path.jets(np.atleast_1d(np.asarray(s, dtype=float)))

    def sample(self, s) -> PathSamples:
        """Evaluate the path and its stroke derivatives at parameters s.

        Unreachable points give NaN strokes here; the planner checks the workspace first.

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        PathSamples
            Chart jets and strokes [m] with their s-derivatives [m/rad^k].
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        u, du, ddu, dddu = self.path.jets(s)
        d, d1, d2, d3, _ = native.stroke_jets(self._params, u, du, ddu, dddu)
        return PathSamples(s, u, du, ddu, d, d1, d2, d3)


def _fn_name(label: str) -> str:
    """A CasADi-valid function name derived from a free-text label."""
    clean = re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_")
    return "p_" + (clean or "path")


# ---------------------------------------------------------------------- concrete paths
def _check_attitudes(attitudes, what: str) -> np.ndarray:
    arr = np.asarray(attitudes, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise PlanningError(f"{what} must be a sequence of (alpha, beta) pairs [rad], got shape {arr.shape}")
    for i, (a, b) in enumerate(arr):
        if not (np.isfinite(a) and np.isfinite(b)):
            raise PlanningError(f"{what} {i} ({a!r}, {b!r}) is not finite", waypoint=i, constraint="finite")
        if not 0.0 <= b < np.pi / 2:
            raise PlanningError(f"{what} {i} {fmt_attitude(a, b)}: beta must be in [0, 90) deg",
                                waypoint=i, constraint="hemisphere", attitude=(a, b))
    return arr


def _natural_cubic(knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Second derivatives M [n, dim] of the natural cubic spline through (knots, values)."""
    n = knots.size
    M = np.zeros_like(values)
    if n < 3:
        return M
    h = np.diff(knots)
    A = np.zeros((n - 2, n - 2))
    rhs = np.zeros((n - 2, values.shape[1]))
    for i in range(1, n - 1):
        A[i - 1, i - 1] = 2.0 * (h[i - 1] + h[i])
        if i > 1:
            A[i - 1, i - 2] = h[i - 1]
        if i < n - 2:
            A[i - 1, i] = h[i]
        rhs[i - 1] = 6.0 * ((values[i + 1] - values[i]) / h[i] - (values[i] - values[i - 1]) / h[i - 1])
    M[1:-1] = np.linalg.solve(A, rhs)
    return M


class WaypointPath(ChartPath):
    """Attitude waypoints joined by a natural cubic spline (C2) in the chart u.

    The knots are the cumulative angles between consecutive waypoint axes, so s is close to
    the thrust direction's travel in radians.

    Parameters
    ----------
    attitudes : sequence of (alpha, beta)
        Waypoints [rad], at least two; consecutive waypoints must differ.
    name : str, optional
        Label.

    Raises
    ------
    PlanningError
        If an attitude is not finite or has beta outside [0, 90) deg, there are fewer than two waypoints, or
        two consecutive ones coincide.
    """

    def __init__(self, attitudes, name: str = "waypoints"):
        arr = _check_attitudes(attitudes, "waypoint")
        if arr.shape[0] < 2:
            raise PlanningError("a waypoint path needs at least two waypoints")
        self.waypoints = arr
        axes = attitude.euler_to_axis(arr[:, 0], arr[:, 1])
        steps = attitude.angle_between(axes[:-1], axes[1:])
        for i, st in enumerate(steps):
            if st < 1e-9:
                raise PlanningError(f"waypoint {i + 1} {fmt_attitude(*arr[i + 1])} repeats waypoint {i}: "
                                    "consecutive waypoints must differ", waypoint=i + 1,
                                    constraint="distinct waypoints", attitude=tuple(arr[i + 1]))
        knots = np.concatenate([[0.0], np.cumsum(steps)])
        values = axes[:, :2]
        M = _natural_cubic(knots, values)
        self.knots = knots
        hk = np.diff(knots)[:, None]
        # per piece: y0 + c1 t + c2 t^2 + c3 t^3 (the same coefficients as the expression below)
        self._coef = (values[:-1], (values[1:] - values[:-1]) / hk - hk * (2.0 * M[:-1] + M[1:]) / 6.0,
                      M[:-1] / 2.0, (M[1:] - M[:-1]) / (6.0 * hk))

        def expression(s):
            # piecewise cubic, selected with if_else so CasADi differentiates each piece exactly
            out = None
            for k in range(knots.size - 2, -1, -1):
                h = knots[k + 1] - knots[k]
                t = s - knots[k]
                y0, y1, m0, m1 = values[k], values[k + 1], M[k], M[k + 1]
                c1 = (y1 - y0) / h - h * (2.0 * m0 + m1) / 6.0
                piece = ca.vertcat(*[y0[j] + c1[j] * t + m0[j] / 2.0 * t**2 + (m1[j] - m0[j]) / (6.0 * h) * t**3
                                     for j in range(2)])
                out = piece if out is None else ca.if_else(s < knots[k + 1], piece, out)
            return out

        super().__init__(expression, float(knots[-1]), name)

    def jets(self, s):
        """(u, du/ds, d2u/ds2, d3u/ds3) at path parameters s.

        The same closed form as the path's CasADi expression, in numpy (faster, same values).

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        u, du, ddu, dddu : numpy.ndarray, shape (N, 2)
            Chart point (dimensionless) and its s-derivatives [per rad^k].
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, self.knots.size - 2)
        t = (s - self.knots[k])[:, None]
        c0, c1, c2, c3 = (c[k] for c in self._coef)
        return (c0 + t * (c1 + t * (c2 + t * c3)), c1 + t * (2.0 * c2 + 3.0 * t * c3), 2.0 * c2 + 6.0 * t * c3,
                np.broadcast_to(6.0 * c3, c3.shape).copy())


class GreatCirclePath(ChartPath):
    """A great-circle slew of the thrust direction from ``start`` to ``goal``.

    A slew between (a, b) and (a + pi, b) passes through the home pose; the chart is smooth
    there. s is the angle travelled [rad].

    Parameters
    ----------
    start, goal : (float, float)
        (alpha, beta) [rad], beta in [0, 90) deg.
    name : str, optional
        Label.

    Raises
    ------
    PlanningError
        If an attitude is not finite or has beta outside [0, 90) deg, or start and goal coincide.
    """

    def __init__(self, start, goal, name: str = "great circle"):
        arr = _check_attitudes([start, goal], "waypoint")
        n0, n1 = attitude.euler_to_axis(arr[:, 0], arr[:, 1])
        theta = float(attitude.angle_between(n0, n1))
        if theta < 1e-9:
            raise PlanningError(f"great circle: start and goal {fmt_attitude(*arr[0])} coincide",
                                waypoint=1, constraint="distinct waypoints")
        t = n1 - np.dot(n0, n1) * n0
        t = t / np.linalg.norm(t)
        self.start, self.goal = tuple(arr[0]), tuple(arr[1])
        self.waypoints = arr
        self._n0, self._t = n0[:2].copy(), t[:2].copy()
        super().__init__(lambda s: ca.vertcat(*[n0[j] * ca.cos(s) + t[j] * ca.sin(s) for j in range(2)]),
                         theta, name)

    def jets(self, s):
        """(u, du/ds, d2u/ds2, d3u/ds3) at path parameters s.

        The same closed form as the path's CasADi expression, in numpy (faster, same values).

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        u, du, ddu, dddu : numpy.ndarray, shape (N, 2)
            Chart point (dimensionless) and its s-derivatives [per rad^k].
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))[:, None]
        c, sn = np.cos(s), np.sin(s)
        a, b = self._n0[None, :], self._t[None, :]
        return a * c + b * sn, -a * sn + b * c, -(a * c + b * sn), a * sn - b * c


class ConingPath(ChartPath):
    """A coning circle: constant nutation ``beta``, precession from ``alpha0`` over ``sweep``.

    s = sin(beta) (alpha - alpha0) is the arc length travelled by the thrust direction [rad];
    a negative ``sweep`` cones clockwise.

    Parameters
    ----------
    beta : float
        Nutation [rad], in (0, 90) deg.
    alpha0 : float, optional
        Start precession [rad] (default 0).
    sweep : float, optional
        Precession swept [rad], non-zero (default 2 pi: a full circle).
    name : str, optional
        Label.

    Raises
    ------
    PlanningError
        If an attitude is not finite or has beta outside [0, 90) deg, beta <= 0, or ``sweep`` is zero or not
        finite.
    """

    def __init__(self, beta: float, alpha0: float = 0.0, sweep: float = 2 * np.pi, name: str = "coning"):
        _check_attitudes([(alpha0, beta)], "coning attitude")
        if beta <= 0.0:
            raise PlanningError(f"coning circle needs beta > 0, got {beta!r} rad", constraint="beta > 0")
        if not np.isfinite(sweep) or sweep == 0.0:
            raise PlanningError(f"coning sweep must be finite and non-zero, got {sweep!r} rad", constraint="sweep")
        sb = float(np.sin(beta))
        sign = 1.0 if sweep > 0 else -1.0
        self.beta, self.alpha0, self.sweep = float(beta), float(alpha0), float(sweep)
        self.waypoints = np.array([[alpha0, beta], [alpha0 + sweep, beta]])
        self._sb, self._sign = sb, sign
        super().__init__(lambda s: ca.vertcat(sb * ca.cos(alpha0 + sign * s / sb), sb * ca.sin(alpha0 + sign * s / sb)),
                         abs(sweep) * sb, name)

    def jets(self, s):
        """(u, du/ds, d2u/ds2, d3u/ds3) at path parameters s.

        The same closed form as the path's CasADi expression, in numpy (faster, same values).

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameters [rad] (a scalar is taken as N = 1); not clipped to [0, length].

        Returns
        -------
        u, du, ddu, dddu : numpy.ndarray, shape (N, 2)
            Chart point (dimensionless) and its s-derivatives [per rad^k].
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        sb, w = self._sb, self._sign / self._sb
        ph = self.alpha0 + w * s
        # written into the four result arrays directly (the dense re-sampling calls this on 1e5
        # points per block: stacked temporaries made it 0.19 us per point, twice the trigonometry)
        cs = np.empty((s.size, 2))
        ms = np.empty((s.size, 2))
        np.cos(ph, out=cs[:, 0])
        np.sin(ph, out=cs[:, 1])
        np.negative(cs[:, 1], out=ms[:, 0])
        ms[:, 1] = cs[:, 0]
        ddu = cs * (-sb * w * w)
        dddu = ms * (-sb * w**3)
        cs *= sb
        ms *= sb * w
        return cs, ms, ddu, dddu

"""Forward kinematics in the axis chart: damped Newton, the home-side check and the multistart.

A stroke pair has up to 8 loop-closure solutions (``docs/singularity.md``) and 2-4 in the
working assembly mode (S1 below R1, each slider joint on the bulkhead side of its S_i, zero
twist), of which exactly one is joined to home without crossing a direct-kinematic (type-2)
singularity: the one :meth:`Mechanism.forward <thrustvec_opt.kinematics.mechanism.Mechanism.forward>`
returns. :func:`newton_chart` solves d(u) = target from a start point (the same loop runs in C
in the batch library and, for one point, in :class:`~thrustvec_opt.native.points.PointKernels`,
with the same :data:`~thrustvec_opt.model.symbolic.FK_HALVINGS`); :class:`ForwardSolver` rejects
a solution on the wrong side of a singularity (the sign of det(dd/du) differs from home's),
recovers the home-side one from a polar grid of starts, and turns what remains into the errors
of the API (unreachable strokes, or a budget spent).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, WorkspaceError
from ..model import attitude
from ..model.geometry import Geometry
from ..model.symbolic import FK_HALVINGS, FK_UNREACHABLE_RESIDUAL, KinematicFunctions
from .arrays import unstack
from .pose import Pose

__all__ = ["ForwardResult", "ForwardSolver", "newton_chart"]


@dataclass(frozen=True)
class ForwardResult:
    """Result of :meth:`Mechanism.forward <thrustvec_opt.kinematics.mechanism.Mechanism.forward>`.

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


def newton_chart(functions: KinematicFunctions, u: np.ndarray, target: np.ndarray, tol: float, max_iter: int):
    """Damped Newton on d(u) = target in the chart, all points at once.

    The step is halved (at most ``FK_HALVINGS`` times) until the trial point stays reachable
    and the residual decreases (the reachable set is not convex); a point where no such step
    exists has stalled.

    Parameters
    ----------
    functions : KinematicFunctions
        The geometry's CasADi functions (``ik_chart``, ``jac_chart``).
    u : numpy.ndarray, shape (n, 2)
        Start chart points (dimensionless); overwritten with the iterates.
    target : numpy.ndarray, shape (n, 2)
        Stroke pairs to reach [m].
    tol : float
        Convergence tolerance on the max-norm stroke residual [m].
    max_iter : int
        Iteration budget.

    Returns
    -------
    u : numpy.ndarray, shape (n, 2)
        The last iterates (the solutions where converged).
    iterations : int
        Iterations of the slowest point.
    residual : numpy.ndarray, shape (n,)
        Max-norm stroke residuals [m].
    converged : numpy.ndarray of bool, shape (n,)
        Residual <= ``tol`` (on any branch: the home-side check is the caller's).
    unreachable : numpy.ndarray of bool, shape (n,)
        Stalled (no halved step lowers the residual) with a residual above
        ``FK_UNREACHABLE_RESIDUAL``.

    Raises
    ------
    WorkspaceError
        If a start point cannot close a bar (branch ``"guess"``).
    """
    fn = functions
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
        J = unstack(fn.jac_chart(u[idx].T), idx.size, 2, 2)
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


class ForwardSolver:
    """The forward kinematics of one geometry around a Newton loop: home side, multistart, verdicts.

    Holds what is computed once per geometry (the sign of det(dd/du) at home, the grid of
    starts of the multistart).

    Parameters
    ----------
    geometry : Geometry
        The geometry (its stroke range gates the single-point path).
    functions : KinematicFunctions
        Its CasADi functions (for example ``Mechanism.functions``).
    """

    def __init__(self, geometry: Geometry, functions: KinematicFunctions):
        self.geometry = geometry
        self.functions = functions
        self._home_det_sign = None
        self._seeds = None

    @property
    def home_det_sign(self) -> float:
        """Sign (+1.0 or -1.0) of det(d strokes / d u) at the home pose."""
        if self._home_det_sign is None:
            J0 = np.asarray(self.functions.jac_chart(np.zeros((2, 1))))
            self._home_det_sign = float(np.sign(np.linalg.det(J0)))
        return self._home_det_sign

    def newton(self, u: np.ndarray, target: np.ndarray, tol: float, max_iter: int):
        """:func:`newton_chart` with this geometry's functions.

        Parameters
        ----------
        u : numpy.ndarray, shape (n, 2)
            Start chart points (dimensionless); overwritten.
        target : numpy.ndarray, shape (n, 2)
            Stroke pairs [m].
        tol : float
            Tolerance on the stroke residual [m].
        max_iter : int
            Iteration budget.

        Returns
        -------
        tuple
            ``(u, iterations, residual [m], converged, unreachable)`` as :func:`newton_chart`.
        """
        return newton_chart(self.functions, u, target, tol, max_iter)

    def home_side(self, u: np.ndarray) -> np.ndarray:
        """True where det(d strokes / d u) has its home-pose sign.

        The point then lies on the home side of every direct-kinematic (type-2) singularity
        curve, where det changes sign.

        Parameters
        ----------
        u : numpy.ndarray, shape (n, 2)
            Reachable chart points (dimensionless).

        Returns
        -------
        numpy.ndarray of bool, shape (n,)
            Whether each point is on the home side.
        """
        sign = self.home_det_sign
        J = unstack(self.functions.jac_chart(u.T), u.shape[0], 2, 2)
        return np.sign(J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]) == sign

    def _segment_in_region(self, u: np.ndarray, samples: int = 64) -> bool:
        """Does the chart segment from home to ``u`` stay reachable and on the home side?"""
        t = np.linspace(0.0, 1.0, samples)[1:, None]
        pts = t * u[None, :]
        _, m = self.functions.ik_chart(pts.T)
        return bool(np.all(np.asarray(m) > 0.0) and np.all(self.home_side(pts)))

    def multistart(self, target: np.ndarray, tol: float, max_iter: int):
        """The working-mode solution of one stroke pair from a polar grid of starts, or None.

        Of the converged solutions, those joined to home by a chart segment that stays in the
        singularity-free, reachable region qualify (the region is star-shaped from home in
        every geometry we examined, docs/singularity.md); the smallest nutation wins.

        Parameters
        ----------
        target : numpy.ndarray, shape (2,)
            The stroke pair [m].
        tol : float
            Tolerance on the stroke residual [m].
        max_iter : int
            Iteration budget of each start.

        Returns
        -------
        numpy.ndarray, shape (2,), or None
            The chart point of the solution (dimensionless), or None when no start finds one.
        """
        if self._seeds is None:
            a = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
            b = np.radians(np.arange(5.0, 86.0, 5.0))
            A, B = np.meshgrid(a, b)
            seeds = attitude.euler_to_chart(A.ravel(), B.ravel())
            _, m = self.functions.ik_chart(seeds.T)
            seeds = seeds[np.all(np.asarray(m) > 0.0, axis=0)]
            self._seeds = seeds[self.home_side(seeds)]
        seeds = self._seeds.copy()
        u, _, resid, conv, _ = self.newton(seeds, np.broadcast_to(target, seeds.shape).copy(), tol, max_iter)
        cand = u[conv & self.home_side(u)]
        if cand.size == 0:
            return None
        order = np.argsort(np.hypot(cand[:, 0], cand[:, 1]))
        for k in order:
            if self._segment_in_region(cand[k]):
                return cand[k]
        return None

    def settle(self, target: np.ndarray, u: np.ndarray, resid: np.ndarray, converged: np.ndarray,
               unreachable: np.ndarray, tol: float, max_iter: int) -> None:
        """Keep the home-side solutions of a Newton solve, recover the others, or raise.

        Newton may land on another assembly of the same strokes beyond a direct-kinematic
        singularity, or stall on the closure boundary; both are retried by :meth:`multistart`.
        ``u``, ``resid``, ``converged`` and ``unreachable`` are updated in place.

        Parameters
        ----------
        target : numpy.ndarray, shape (n, 2)
            The stroke pairs [m].
        u : numpy.ndarray, shape (n, 2)
            Newton's final chart points (dimensionless).
        resid : numpy.ndarray, shape (n,)
            Its residuals [m].
        converged, unreachable : numpy.ndarray of bool, shape (n,)
            Its verdicts (as :func:`newton_chart`).
        tol : float
            Tolerance on the stroke residual [m].
        max_iter : int
            Iteration budget (of each multistart start, and for the message).

        Raises
        ------
        WorkspaceError
            For the first pair that is not reachable in the working assembly mode (Newton
            stalls far from it from every start, or reaches it only beyond a singularity).
        ConvergenceError
            For the first pair whose budget ran out; carries the residual [m].
        """
        wrong = converged & ~self.home_side(u)
        retry = np.flatnonzero(wrong | unreachable)
        for i in retry:
            found = self.multistart(target[i], tol, max_iter)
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

    def one(self, d2, d3, guess, tol, max_iter, points):
        """One stroke pair by the native Newton kernel, or None for the batch path.

        The loop of :func:`newton_chart` in C; anything but plain floats, a clean converged
        solution and the home side goes to the batch path (which raises, or recovers by
        multistart, exactly as for a batch).

        Parameters
        ----------
        d2, d3 : object
            As :meth:`Mechanism.forward <thrustvec_opt.kinematics.mechanism.Mechanism.forward>`:
            two floats [m], or a pair as ``d2`` and None.
        guess : object
            None (home) or a chart point as an ndarray of shape (2,).
        tol : object
            Tolerance on the stroke residual [m] (a float).
        max_iter : object
            Iteration budget (an int).
        points : callable
            ``points()`` -> the geometry's :class:`~thrustvec_opt.native.points.PointKernels`, or
            False without the library; called only once the inputs qualify.

        Returns
        -------
        ForwardResult or None
            The solution (0-d alpha and beta [rad]), or None.
        """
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
        pk = points()
        if not pk:
            return None
        code, x, y, resid, iters, det = pk.forward(a, b, u0, tol, max_iter)
        if code != 0:
            return None
        # the attribute first: a control loop calls this once per tick (the property costs ~0.1 us)
        sign = self._home_det_sign if self._home_det_sign is not None else self.home_det_sign
        if math.copysign(1.0, det) != sign:
            return None
        # attitude.chart_to_euler on one point, in scalar arithmetic (numpy costs ~50 us here)
        rho = math.hypot(x, y)
        beta = math.atan2(rho, math.sqrt(max(1.0 - rho * rho, 0.0)))
        alpha = math.atan2(y, x) % (2 * math.pi) if rho > 0.0 else 0.0
        if alpha >= 2 * math.pi:
            alpha = 0.0
        return ForwardResult(alpha=np.array(alpha), beta=np.array(beta), chart=np.array((x, y)), iterations=iters,
                             residual=resid, pose=None)

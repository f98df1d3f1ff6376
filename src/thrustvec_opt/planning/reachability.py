"""Velocity/acceleration TOPP by reachability analysis: O(N), exact for the discretised problem.

Discretisation (the one of TOPP-RA): nodes s_0 < ... < s_N, x_k = s_dot^2 at node k, the path
acceleration u_k = s_ddot constant on segment k, so x_{k+1} = x_k + 2 h_k u_k (x linear in s).
The limits at a node are linear in (u, x):

    d'^2 x <= v_max^2                          (velocity, a bound on x)
    -a_max <= d' u + d'' x <= a_max             (acceleration, per axis)

Two schemes say where the acceleration rows of step k are imposed:

``"collocation"``
    at node k only (with u_k); the scheme of TOPP-RA's ``Collocation`` and of the convex NLP
    ``solve_topp_nlp`` of ``tests/oracles/topp_nlp.py`` (the test oracle).
``"interpolation"``
    at node k *and* at node k+1, both with the segment's u_k (there x_{k+1} = x_k + 2 h u_k):
    TOPP-RA's ``Interpolation`` (its default), a little more conservative.

Algorithm: backward, the controllable set K_k = [lo_k, hi_k] of node k is the set of x_k from
which some admissible u_k lands in K_{k+1}; forward, from the start x_0 the largest admissible
x_{k+1} in K_{k+1} is taken (greedy). Each step is a two-variable LP: for fixed x the admissible
u form an interval [max of lower rows, min of upper rows], so K_k is bounded by the pairwise
intersections of the rows (closed form, no LP solver). Because the time
T = sum 2 h_k / (sqrt x_k + sqrt x_{k+1}) decreases in every x_k and the greedy profile is the
pointwise largest feasible one, it is the optimum of the discretised problem (TOPP-RA's
argument); the tests check it against the NLP to 1e-6 relative.

The passes run in compiled C (:mod:`thrustvec_opt.native.kernels`) or, without a compiler, in Python.
"""
from __future__ import annotations

import numpy as np

from .. import native
from .limits import ActuatorLimits, PlanningError

__all__ = ["SCHEMES", "rows", "velocity_bound", "solve_reachability", "prepare_reachability", "force_rows",
           "solve_force_limited"]

SCHEMES = ("collocation", "interpolation")


def velocity_bound(dd: np.ndarray, v_max) -> np.ndarray:
    """Largest x = s_dot^2 at each node allowed by per-axis speed limits.

    Parameters
    ----------
    dd : numpy.ndarray, shape (N, 2)
        Stroke derivatives d' = dd/ds [m/rad].
    v_max : array_like, shape (2,) or (N, 2)
        Speed limits [m/s], per axis (or local limits per node).

    Returns
    -------
    numpy.ndarray, shape (N,)
        min over axes of v_max^2 / d'^2 [rad^2/s^2]; +inf where d' = 0 on both axes.
    """
    v = np.broadcast_to(np.asarray(v_max, dtype=float), dd.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(dd != 0.0, v**2 / (dd * dd), np.inf)
    return np.min(q, axis=1)


def rows(dd: np.ndarray, ddd: np.ndarray, h: np.ndarray, a_max, scheme: str = "collocation"):
    """The linear rows ``a u_k + b x_k <= c`` of every step (the acceleration limits).

    Parameters
    ----------
    dd : numpy.ndarray, shape (N+1, 2)
        d' [m/rad] at the nodes.
    ddd : numpy.ndarray, shape (N+1, 2)
        d'' [m/rad^2] at the nodes.
    h : numpy.ndarray, shape (N,)
        Segment lengths [rad].
    a_max : array_like, shape (2,) or (N+1, 2)
        Acceleration limits [m/s^2].
    scheme : {"collocation", "interpolation"}, optional
        Where the rows of a step are imposed (see the module docstring).

    Returns
    -------
    a, b, c : numpy.ndarray, shape (N, R)
        R = 4 (collocation) or 8 (interpolation) rows per step; u = s_ddot [rad/s^2],
        x = s_dot^2 [rad^2/s^2], c [m/s^2].

    Raises
    ------
    PlanningError
        If ``scheme`` is unknown.
    """
    if scheme not in SCHEMES:
        raise PlanningError(f"unknown discretisation scheme {scheme!r}; use one of {SCHEMES}",
                            constraint="scheme")
    A, B = _rows_ab(dd, ddd, h, scheme)
    return A, B, _rows_c(a_max, dd.shape, h.size, scheme)


def _rows_ab(dd, ddd, h, scheme):
    """The left-hand sides (a, b) of :func:`rows` (they do not depend on a_max)."""
    n = h.size
    A = [dd[:n], -dd[:n]]
    B = [ddd[:n], -ddd[:n]]
    if scheme == "interpolation":
        a1 = dd[1:] + 2.0 * h[:, None] * ddd[1:]
        A += [a1, -a1]
        B += [ddd[1:], -ddd[1:]]
    return np.concatenate(A, axis=1), np.concatenate(B, axis=1)


def _rows_c(a_max, shape, n, scheme):
    """The right-hand side c of :func:`rows`."""
    amax = np.asarray(a_max, dtype=float)
    if amax.shape != shape:
        amax = np.broadcast_to(amax, shape)
    C = [amax[:n], amax[:n]]
    if scheme == "interpolation":
        C += [amax[1:], amax[1:]]
    return np.concatenate(C, axis=1)


def solve_reachability(s, dd, ddd, limits: ActuatorLimits, *, b_start: float = 0.0, b_end: float = 0.0,
                       scheme: str = "collocation", v_scale=None, a_scale=None, describe=None,
                       native_kernel: bool | None = None, extra_rows=None, x_cap=None):
    """Time-optimal x = s_dot^2 at the nodes of a path under velocity and acceleration limits.

    Parameters
    ----------
    s : array_like, shape (N+1,)
        Path nodes [rad], strictly increasing.
    dd, ddd : numpy.ndarray, shape (N+1, 2)
        Stroke derivatives d' [m/rad] and d'' [m/rad^2] at the nodes.
    limits : ActuatorLimits
        v_max [m/s] and a_max [m/s^2] are used (j_max is not).
    b_start, b_end : float, optional
        Fixed s_dot^2 at the first and last node [rad^2/s^2] (default 0: rest).
    scheme : {"collocation", "interpolation"}, optional
        Discretisation scheme (see the module docstring).
    v_scale, a_scale : array_like, shape (N+1,) or (N+1, 2), optional
        Scale the limits node by node (default 1; the planner tightens them where a dense check
        between the nodes fails).
    describe : callable, optional
        ``describe(s) -> str`` names a path point in messages; default ``"s=... rad"``.
    native_kernel : bool, optional
        Use the compiled passes (default, when available) or, with False, the Python loop.

    extra_rows : tuple of numpy.ndarray, optional
        (A, B, C), arrays of shape (N, R'): rows ``A u_k + B x_k <= C`` added at every step (the
        force rows of :func:`force_rows`).
    x_cap : numpy.ndarray, shape (N+1,), optional
        Caps x node by node [rad^2/s^2].

    Returns
    -------
    x : numpy.ndarray, shape (N+1,)
        The profile s_dot^2 [rad^2/s^2].
    lo, hi : numpy.ndarray, shape (N+1,)
        The controllable sets [rad^2/s^2].

    Raises
    ------
    PlanningError
        The nodes are not strictly increasing, the start or end speed exceeds the velocity
        limit, or no admissible profile exists (names the node where the controllable set became
        empty and the path point).
    """
    return prepare_reachability(s, dd, ddd, scheme)(limits, b_start=b_start, b_end=b_end, v_scale=v_scale,
                                                    a_scale=a_scale, describe=describe, native_kernel=native_kernel,
                                                    extra_rows=extra_rows, x_cap=x_cap)


def prepare_reachability(s, dd, ddd, scheme: str = "collocation"):
    """:func:`solve_reachability` of one grid, for several solves with other limits.

    What does not depend on the limits (the steps, the left-hand sides of the rows) is made
    once: the between-node refinement of the v/a plan re-solves the same grid with lowered
    limits several times (:func:`thrustvec_opt.planning.plan.va_plan`).

    Parameters
    ----------
    s : array_like, shape (N+1,)
        Path nodes [rad], strictly increasing.
    dd, ddd : numpy.ndarray, shape (N+1, 2)
        Stroke derivatives d' [m/rad] and d'' [m/rad^2] at the nodes.
    scheme : {"collocation", "interpolation"}, optional
        Discretisation scheme (see the module docstring).

    Returns
    -------
    callable
        ``solve(limits, *, b_start=0.0, b_end=0.0, v_scale=None, a_scale=None, describe=None,
        native_kernel=None, extra_rows=None, x_cap=None) -> (x, lo, hi)``: the arguments and
        result of :func:`solve_reachability`.

    Raises
    ------
    PlanningError
        The nodes are not strictly increasing, or ``scheme`` is unknown.
    """
    if scheme not in SCHEMES:
        raise PlanningError(f"unknown discretisation scheme {scheme!r}; use one of {SCHEMES}",
                            constraint="scheme")
    s = np.asarray(s, dtype=float)
    h = s[1:] - s[:-1]
    if not np.all(h > 0.0):
        raise PlanningError("path nodes must be strictly increasing", constraint="grid")
    A0, B0 = _rows_ab(dd, ddd, h, scheme)

    def solve(limits: ActuatorLimits, *, b_start: float = 0.0, b_end: float = 0.0, v_scale=None, a_scale=None,
              describe=None, native_kernel: bool | None = None, extra_rows=None, x_cap=None):
        vmax = np.asarray(limits.v_max, dtype=float)[None, :]
        amax = np.asarray(limits.a_max, dtype=float)[None, :]
        if v_scale is not None:
            vmax = vmax * np.reshape(v_scale, (-1, 1) if np.ndim(v_scale) == 1 else (-1, 2))
        if a_scale is not None:
            amax = amax * np.reshape(a_scale, (-1, 1) if np.ndim(a_scale) == 1 else (-1, 2))
        vb = velocity_bound(dd, vmax)
        scale = float(np.max(vb, where=np.isfinite(vb), initial=-np.inf))
        scale = scale if scale > -np.inf else 1.0
        vb = np.minimum(vb, 1e12 * scale)
        A, B, C = A0, B0, _rows_c(amax, dd.shape, h.size, scheme)
        if extra_rows is not None:
            A, B, C = (np.hstack([m, e]) for m, e in zip((A, B, C), extra_rows))
        if x_cap is not None:
            vb = np.minimum(vb, x_cap)
        tol = 1e-12 * scale
        where = (lambda k: describe(float(s[k]))) if describe else (lambda k: f"s={s[k]:.6g} rad")
        for which, bval, node in (("start", b_start, 0), ("end", b_end, s.size - 1)):
            if not (np.isfinite(bval) and bval >= 0.0) or bval > vb[node] * (1 + 1e-9):
                ratio = np.abs(dd[node]) * np.sqrt(max(bval, 0.0)) / np.broadcast_to(vmax, dd.shape)[node]
                k = int(np.argmax(ratio))
                raise PlanningError(
                    f"the {which} speed along the path gives |v[d{k + 2}]| = "
                    f"{abs(dd[node, k]) * np.sqrt(max(bval, 0.0)):.6g} m/s > v_max[d{k + 2}] = "
                    f"{np.broadcast_to(vmax, dd.shape)[node, k]:.6g} m/s at {where(node)}",
                    constraint=f"v_max[d{k + 2}]", s=float(s[node]))
        status, x, lo, hi = native.reach(A, B, C, vb, h, min(b_start, vb[0]), min(b_end, vb[-1]), tol,
                                         native=native_kernel)
        if status == -2:
            raise PlanningError(f"the start speed s_dot^2 = {b_start:.6g} rad^2/s^2 cannot be braked to the end "
                                f"within a_max (largest feasible {hi[0]:.6g}) at {where(0)}", constraint="a_max",
                                s=float(s[0]))
        if status >= 0:
            raise PlanningError(f"no admissible speed profile: the acceleration limits cannot be met at "
                                f"{where(status)} (even at rest the path curvature needs more than a_max)",
                                constraint="a_max", s=float(s[status]))
        return x, lo, hi

    return solve


def force_rows(coeffs, f_max, x_ref, f_scale=None):
    """Linear rows ``a u + b x <= c`` of |f_i| <= f_max at the first N nodes (collocation).

    The actuator forces along the path are f = A s_ddot + B s_dot^2 + C s_dot + D
    (:func:`thrustvec_opt.dynamics.path_force_coefficients`). The term C s_dot = C sqrt(x) is
    not linear in x. It is bounded for every x >= 0 by linear functions exact at x = x_ref:
    above by the tangent of sqrt at x_ref, below by min(x / sqrt(x_ref), sqrt(x_ref)) (two
    rows). The rows are therefore conservative everywhere and exact at x_ref.

    Parameters
    ----------
    coeffs : (A, B, C, D), array_like, each shape (N+1, 2)
        Force coefficients at the nodes: [N s^2/rad], [N s^2/rad^2], [N s/rad], [N].
    f_max : array_like, shape (2,)
        Force limits [N] per axis (``ActuatorLimits.f_max``).
    x_ref : array_like, shape (N+1,)
        Profile s_dot^2 [rad^2/s^2] at which the rows are exact (negative values taken as 0).
    f_scale : array_like, shape (N+1, 1) or (N+1, 2), optional
        Scales ``f_max`` node by node (default 1).

    Returns
    -------
    a, b, c : numpy.ndarray, shape (N, 12)
        Six rows per axis (three bounds of +f, three of -f); u = s_ddot [rad/s^2],
        x = s_dot^2 [rad^2/s^2], c [N]. Rows not involving the nonlinear term for the sign at
        hand are duplicates.
    """
    A, B, C, D = (np.asarray(c, dtype=float) for c in coeffs)
    fm = np.broadcast_to(np.asarray(f_max, dtype=float), A.shape)
    if f_scale is not None:
        fm = fm * f_scale
    n = A.shape[0] - 1
    A, B, C, D, fm = A[:n], B[:n], C[:n], D[:n], fm[:n]
    xr = np.maximum(np.asarray(x_ref, dtype=float)[:n], 0.0)
    # below ~1e-20 rad^2/s^2 the term is below 1e-10 |C|: bound it by the tangent at that floor
    sr = np.sqrt(np.maximum(xr, 1e-20))[:, None]
    pos = C >= 0
    Cp, Cn = np.where(pos, C, 0.0), np.where(pos, 0.0, C)
    # f <= f_max with C sqrt(x) <= Cp (sr/2 + x/(2 sr)) + Cn max(x/sr... ) -> for Cn the two pieces
    up_tan = (A, B + Cp / (2 * sr), fm - D - Cp * sr / 2)
    up_chord = (A, B + Cn / sr, fm - D)          # C < 0: C sqrt(x) <= C x / sr ...
    up_flat = (A, B, fm - D - Cn * sr)          # ... and <= C sr (the max of the two pieces)
    # -f <= f_max with -C sqrt(x) <= -Cn (sr/2 + x/(2 sr)) and, for C > 0, the two pieces
    lo_tan = (-A, -(B + Cn / (2 * sr)), fm + D + Cn * sr / 2)
    lo_chord = (-A, -(B + Cp / sr), fm + D)
    lo_flat = (-A, -B, fm + D + Cp * sr)
    # rows that do not involve the nonlinear term for the sign at hand collapse to duplicates
    groups = (up_tan, up_chord, up_flat, lo_tan, lo_chord, lo_flat)
    return tuple(np.hstack([g[q] for g in groups]) for q in range(3))


def solve_force_limited(s, dd, ddd, limits: ActuatorLimits, coeffs, x_start, *, b_start: float = 0.0,
                        f_scale=None, describe=None, max_iter: int = 40, rtol: float = 1e-10):
    """The v/a TOPP with force limits, by a fixed-point iteration on the profile.

    Each pass solves the reachability problem with the rows of :func:`force_rows` linearised at
    the previous profile (the first at ``x_start``, the kinematic optimum). The rows are
    conservative for every x, so every pass's profile meets the exact force limits at the nodes;
    and exact at the previous profile, which is therefore feasible for the next pass, so the
    profiles increase monotonically from the second pass on (the greedy profile is the pointwise
    largest feasible one). The iteration stops when they change by less than ``rtol`` of their
    maximum.

    Parameters
    ----------
    s : array_like, shape (N+1,)
        Path nodes [rad], strictly increasing.
    dd, ddd : numpy.ndarray, shape (N+1, 2)
        Stroke derivatives d' [m/rad] and d'' [m/rad^2] at the nodes.
    limits : ActuatorLimits
        v_max [m/s], a_max [m/s^2] and f_max [N] are used (f_max must be set).
    coeffs : (A, B, C, D), array_like, each shape (N+1, 2)
        Force coefficients of :func:`thrustvec_opt.dynamics.path_force_coefficients`.
    x_start : array_like, shape (N+1,)
        First linearisation profile s_dot^2 [rad^2/s^2] (the kinematic optimum).
    b_start : float, optional
        Fixed s_dot^2 at the first node [rad^2/s^2] (default 0: rest); the end is at rest.
    f_scale : array_like, shape (N+1, 1) or (N+1, 2), optional
        Scales f_max node by node (default 1).
    describe : callable, optional
        ``describe(s) -> str`` names a path point in messages; default ``"s=... rad"``.
    max_iter : int, optional
        Largest number of passes (default 40).
    rtol : float, optional
        Convergence: largest change of x between passes relative to max(x_start) (default 1e-10).

    Returns
    -------
    x : numpy.ndarray, shape (N+1,)
        The force-limited profile s_dot^2 [rad^2/s^2].
    passes : int
        Number of passes made (>= 2).

    Raises
    ------
    PlanningError
        If ``limits.f_max`` is not set, the load at vanishing speed already exceeds f_max
        (names the point), no admissible profile exists under the force limits (names the
        node), or the iteration does not converge in ``max_iter`` passes.
    """
    if limits.f_max is None:
        raise PlanningError("solve_force_limited needs ActuatorLimits.f_max", constraint="f_max")
    s = np.asarray(s, dtype=float)
    x = np.asarray(x_start, dtype=float).copy()
    scale = max(float(np.max(x)), 1e-300)
    # the load at vanishing speed (thrust, weight, buoyancy, Coulomb friction) is a floor no
    # speed profile can lower: name the first point where it exceeds f_max
    D = np.asarray(coeffs[3], dtype=float)
    fm = np.asarray(limits.f_max, dtype=float)[None, :] * (1.0 if f_scale is None else f_scale)
    over = np.argwhere(np.abs(D) > fm)
    if over.size:
        k, j = (int(v) for v in over[0])
        where = describe(float(s[k])) if describe else f"s={s[k]:.6g} rad"
        limit = fm[0, j] if fm.shape[0] == 1 else fm[k, j]
        raise PlanningError(f"even at vanishing speed actuator d{j + 2} needs |f| = {abs(D[k, j]):.6g} N > "
                            f"f_max[d{j + 2}] = {limit:.6g} N at {where} (propeller load, weight, buoyancy "
                            "and Coulomb friction)", constraint=f"f_max[d{j + 2}]", s=float(s[k]))
    for it in range(1, max_iter + 1):
        extra = force_rows(coeffs, limits.f_max, x, f_scale)
        try:
            new, _, _ = solve_reachability(s, dd, ddd, limits, b_start=b_start, extra_rows=extra,
                                           describe=describe)
        except PlanningError as exc:
            raise PlanningError(f"no admissible speed profile under the force limits f_max = {limits.f_max} N: "
                                f"{exc}", constraint="f_max", s=exc.s) from None
        change = float(np.max(np.abs(new - x)))
        x = new
        if it > 1 and change <= rtol * scale:
            return x, it
    raise PlanningError(f"the force-limited speed profile did not converge in {max_iter} passes "
                        f"(last change {change:.3g} of {scale:.3g} rad^2/s^2)", constraint="f_max")

"""Attitude error caused by geometric tolerances, error budgets, and the prototype's misses.

The controller commands the encoder strokes d_cmd = IK_nominal(alpha, beta). With the real
parameters p = p_nom + dp the same strokes give another axis. Implicit differentiation of
d(u, p) = d_cmd at fixed strokes gives the first-order error exactly::

    du/dp = -J_u^-1 dd/dp,        dh/dp = dh/du du/dp + dh/dp|_u

(J_u = dd/du, dd/dp, dh/du, dh/dp|_u from :class:`~thrustvec_opt.studies.extended_model.ExtendedModel`;
h is the axis the tilt sensor reports, u the chart point of the true axis). The axis error is
expressed in the tangent basis of the commanded axis, (e_beta, e_alpha), as the *angle* error
components (d beta, sin(beta) d alpha) in radians; its norm is the angle between commanded and
obtained axes.

Error budget: for tolerance half-widths T_j, the worst case over the box |dp_j| <= T_j of the
error angle is the radius of the zonotope G diag(T) [-1, 1]^k, computed as the maximum over
directions c of sum_j |c . G_j| T_j (720 directions: relative error below 3e-6); per component
it is sum_j |G_ij| T_j. The RMS assumes independent uniform errors on [-T_j, T_j].

``thrustvec tolerances`` prints :func:`tolerance_study`, the numbers quoted in docs/beyond_paper.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, GeometryError, InputError
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..model.geometry import Geometry, geometry_of
from ..util.interrupt import call_solver
from . import paper
from .extended_model import EXTENDED_PARAMETER_NAMES, PARAMETER_INDEX, ExtendedModel, nominal_parameters

__all__ = [
    "PLAUSIBLE_TOLERANCES", "tolerance_vector", "tangent_basis", "attitude_sensitivity",
    "ErrorBudget", "error_budget", "MissExplanation", "explain_misses", "PROTOTYPE_MISSES",
    "MISS_PARAMETER_SETS", "ToleranceStudy", "tolerance_study",
]

#: Plausible half-widths for a 3D-printed, hand-assembled prototype (SI): +-0.3 mm on bar lengths
#: and radii, +-0.5 mm on the slider zero positions, +-0.3 mm of a joint's position along its
#: circle (0.3/150 rad on the bulkhead, 0.3/75 rad on the platform), +-0.5 deg of tilt-sensor
#: mounting tilt and +-1 deg of its azimuth (yaw) mounting.
PLAUSIBLE_TOLERANCES = {
    "l1": 0.3e-3, "l2": 0.3e-3, "l3": 0.3e-3, "r": 0.3e-3, "R": 0.3e-3,
    "o2": 0.5e-3, "o3": 0.5e-3,
    "theta2": 0.3 / 150, "theta3": 0.3 / 150, "phi2": 0.3 / 75, "phi3": 0.3 / 75,
    "tilt_x": math.radians(0.5), "tilt_y": math.radians(0.5), "azimuth": math.radians(1.0),
}

#: The prototype experiment of the paper's Section 6.2: commanded and measured (alpha, beta) [deg]
#: (the paper's data, :data:`.paper.PROTOTYPE_MEASUREMENTS_DEG`).
PROTOTYPE_MISSES = paper.PROTOTYPE_MEASUREMENTS_DEG


def tolerance_vector(tolerances: dict) -> np.ndarray:
    """Tolerance half-widths in the order of :data:`~thrustvec_opt.studies.extended_model.EXTENDED_PARAMETER_NAMES`.

    Parameters
    ----------
    tolerances : dict
        Parameter name -> half-width [m or rad]; unnamed parameters get 0.

    Returns
    -------
    numpy.ndarray, shape (14,)
        Half-widths (SI).

    Raises
    ------
    GeometryError
        If a name is not an extended parameter, or a value is negative or not finite.
    """
    t = np.zeros(len(EXTENDED_PARAMETER_NAMES))
    for name, value in tolerances.items():
        if name not in PARAMETER_INDEX:
            raise GeometryError(f"unknown parameter {name!r} in tolerances; known: {list(EXTENDED_PARAMETER_NAMES)}")
        if not (math.isfinite(value) and value >= 0):
            raise GeometryError(f"tolerance of {name} must be finite and >= 0, got {value!r}")
        t[PARAMETER_INDEX[name]] = value
    return t


def tangent_basis(alpha, beta) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors e_beta, e_alpha of the tangent plane at the axis (alpha, beta).

    At beta = 0 (alpha = 0 by convention) they are e_x, e_y.

    Parameters
    ----------
    alpha, beta : array_like
        Precession and nutation [rad], broadcastable.

    Returns
    -------
    e_beta, e_alpha : numpy.ndarray, shape (..., 3)
        Unit vectors: d n / d beta and (d n / d alpha) / sin(beta).
    """
    a, b = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(beta, float))
    e_b = np.stack([np.cos(a) * np.cos(b), np.sin(a) * np.cos(b), -np.sin(b)], axis=-1)
    e_a = np.stack([-np.sin(a), np.cos(a), np.zeros_like(a)], axis=-1)
    return e_b, e_a


def attitude_sensitivity(geometry, alpha, beta, *, p=None, measured: bool = True,
                         model: ExtendedModel | None = None) -> np.ndarray:
    """First-order attitude error per unit parameter error.

    Row 0 is d beta, row 1 is sin(beta) d alpha (the tangential angle error) of the axis
    obtained when the nominal encoder strokes of (alpha, beta) are applied to a mechanism whose
    parameters differ from ``p``.

    Parameters
    ----------
    geometry : Geometry or Mechanism or None
        Nominal device (None: :meth:`Geometry.paper`), used when ``p`` is None.
    alpha, beta : array_like
        Commanded attitudes [rad], broadcastable; |beta| < 90 deg.
    p : array_like, shape (14,), optional
        Nominal extended parameters; default ``geometry`` with zero offsets.
    measured : bool, optional
        True (default): differentiate the axis the tilt sensor reports (including its mounting
        parameters); False: the true propeller axis.
    model : ExtendedModel, optional
        Reuse a built model (building one takes a second).

    Returns
    -------
    numpy.ndarray, shape (..., 2, 14)
        G [rad per SI unit of each parameter: rad/m for lengths, rad/rad for angles].

    Raises
    ------
    WorkspaceError
        If an attitude is not finite or outside the chart (|beta| >= 90 deg).
    """
    model = model if model is not None else ExtendedModel()
    g = geometry_of(geometry) if geometry is not None else Geometry.paper()
    p = nominal_parameters(g) if p is None else np.asarray(p, dtype=float)
    a, b = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(beta, float))
    shape = a.shape
    a = a.ravel()
    b = b.ravel()
    # The sensitivity is taken at the commanded *true* axis: at p_nom the sensor axis equals it
    # only if the sensor parameters are nominal, which is the case this function is for.
    u = attitude.euler_to_chart(a, b)
    Ju, Jp, Hu, Hp = model.inverse_jacobians(u, p)
    du_dp = -np.linalg.solve(Ju, Jp)
    if measured:
        dn_dp = Hu @ du_dp + Hp
    else:
        nz = np.sqrt(1.0 - np.sum(u * u, axis=-1))
        dn_du = np.zeros((u.shape[0], 3, 2))
        dn_du[:, 0, 0] = 1.0
        dn_du[:, 1, 1] = 1.0
        dn_du[:, 2, :] = -u / nz[:, None]
        dn_dp = dn_du @ du_dp
    e_b, e_a = tangent_basis(a, b)
    G = np.stack([np.einsum("ni,nik->nk", e_b, dn_dp), np.einsum("ni,nik->nk", e_a, dn_dp)], axis=1)
    return G.reshape(*shape, 2, len(EXTENDED_PARAMETER_NAMES))


@dataclass(frozen=True)
class ErrorBudget:
    """Attitude-error maps for a tolerance set (angles in degrees, leading shape = the grid's).

    The result of :func:`error_budget`; the constructor's parameters are the attributes.

    Parameters
    ----------
    alpha, beta : numpy.ndarray
        The attitudes evaluated [rad] (broadcast).
    worst_angle : numpy.ndarray
        Worst-case angle between commanded and obtained axes over the tolerance box [deg].
    worst_beta, worst_alpha : numpy.ndarray
        Worst-case |d beta| and |d alpha| (sum of |.|) [deg]; worst_alpha is inf at beta = 0.
    rms_angle : numpy.ndarray
        RMS angle for independent uniform errors [deg].
    contributions : numpy.ndarray, shape (..., 14)
        RMS angle contribution of each parameter [deg].
    """

    alpha: np.ndarray
    beta: np.ndarray
    worst_angle: np.ndarray
    worst_beta: np.ndarray
    worst_alpha: np.ndarray
    rms_angle: np.ndarray
    contributions: np.ndarray


def _zonotope_radius(G: np.ndarray, t: np.ndarray, n_dir: int = 720) -> np.ndarray:
    """max over dp in the box |dp_j| <= t_j of |G dp|, for G [N, 2, k]."""
    th = np.linspace(0.0, np.pi, n_dir, endpoint=False)
    c = np.stack([np.cos(th), np.sin(th)], axis=-1)  # [D, 2]
    proj = np.abs(np.einsum("di,nik->ndk", c, G)) @ t  # [N, D]
    return proj.max(axis=1)


def error_budget(geometry, alpha, beta, tolerances: dict, *, measured: bool = True,
                 model: ExtendedModel | None = None) -> ErrorBudget:
    """Worst-case and RMS attitude-error maps at attitudes (alpha, beta) for tolerance half-widths.

    Parameters
    ----------
    geometry : Geometry or Mechanism or None
        Nominal device (None: :meth:`Geometry.paper`).
    alpha, beta : array_like
        Commanded attitudes [rad], broadcastable.
    tolerances : dict
        Parameter name -> half-width [m or rad] (see :data:`PLAUSIBLE_TOLERANCES`).
    measured : bool, optional
        Errors of the sensor's axis (default) or of the true axis (see
        :func:`attitude_sensitivity`).
    model : ExtendedModel, optional
        Reuse a built model (building one takes a second).

    Returns
    -------
    ErrorBudget
        Error maps in degrees.

    Raises
    ------
    GeometryError
        If a tolerance is unknown, negative or not finite.
    WorkspaceError
        If an attitude is not finite or outside the chart (|beta| >= 90 deg).
    """
    t = tolerance_vector(tolerances)
    a, b = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(beta, float))
    G = attitude_sensitivity(geometry, a, b, measured=measured, model=model)
    shape = a.shape
    Gf = G.reshape(-1, 2, t.size)
    worst = _zonotope_radius(Gf, t)
    wc_beta = np.abs(Gf[:, 0, :]) @ t
    sb = np.sin(b.ravel())
    with np.errstate(divide="ignore"):
        wc_alpha = np.where(sb > 1e-12, (np.abs(Gf[:, 1, :]) @ t) / np.where(sb > 1e-12, sb, 1.0), np.inf)
    contrib = np.linalg.norm(Gf, axis=1) * t / math.sqrt(3.0)
    rms = np.sqrt(np.sum(contrib**2, axis=1))
    deg = np.degrees
    return ErrorBudget(alpha=a, beta=b, worst_angle=deg(worst).reshape(shape), worst_beta=deg(wc_beta).reshape(shape),
                       worst_alpha=deg(wc_alpha).reshape(shape), rms_angle=deg(rms).reshape(shape),
                       contributions=deg(contrib).reshape(*shape, t.size))


@dataclass(frozen=True)
class MissExplanation:
    """A parameter perturbation that reproduces the prototype's measured attitudes.

    The result of :func:`explain_misses`; the constructor's parameters are the attributes.

    Parameters
    ----------
    dp : numpy.ndarray, shape (14,)
        The perturbation (SI: m, rad).
    scaled : numpy.ndarray, shape (len(free),)
        dp / tolerance of the free parameters (|scaled| <= 1 is within tolerance).
    max_scaled : float
        Largest |scaled|.
    predicted : numpy.ndarray, shape (misses, 2)
        The measured (alpha, beta) [deg] that the *nonlinear* model predicts with p_nom + dp at
        the commanded strokes.
    target : numpy.ndarray, shape (misses, 2)
        The paper's measured values [deg].
    free : tuple of str
        The parameters allowed to move.
    method : str
        ``"least-norm"`` (min |scaled|_2) or ``"min-max"`` (min max_j |scaled_j|).
    """

    dp: np.ndarray
    scaled: np.ndarray
    max_scaled: float
    predicted: np.ndarray
    target: np.ndarray
    free: tuple
    method: str


def explain_misses(geometry: Geometry | None = None, tolerances: dict | None = None, *, free=None,
                   method: str = "least-norm", misses=PROTOTYPE_MISSES, iterations: int = 3,
                   model: ExtendedModel | None = None) -> MissExplanation:
    """Smallest tolerance-scaled perturbation that makes the sensor read the measured attitudes.

    Perturbs the ``free`` parameters so that the tilt sensor reads the paper's measured
    attitudes at the commanded ones. The linear problem G_s x = e (d beta and sin(beta) d alpha
    of every miss, x = dp / T) is solved for the least 2-norm or the least max-norm x (the
    latter by Ipopt), then refined by re-linearising at the perturbed parameters
    (``iterations`` Newton steps) so that the nonlinear model reproduces the misses;
    ``predicted`` verifies it.

    Parameters
    ----------
    geometry : Geometry or Mechanism, optional
        Nominal geometry; default :meth:`Geometry.paper`.
    tolerances : dict, optional
        Half-widths T [m or rad]; default :data:`PLAUSIBLE_TOLERANCES`.
    free : sequence of str, optional
        Parameters allowed to move; default every one with a positive tolerance.
    method : {"least-norm", "min-max"}, optional
        Norm minimised (default ``"least-norm"``).
    misses : sequence, optional
        ``((commanded (alpha, beta), measured (alpha, beta)), ...)`` [deg]; default
        :data:`PROTOTYPE_MISSES`.
    iterations : int, optional
        Re-linearisation steps (default 3, at least 1).
    model : ExtendedModel, optional
        Reuse a built model (building one takes a second).

    Returns
    -------
    MissExplanation
        The perturbation, its scaled size and the model's prediction.

    Raises
    ------
    InputError
        If ``method`` or a ``free`` name is unknown, or ``"min-max"`` has fewer free parameters than equations.
    GeometryError
        If a tolerance is invalid or a free parameter has no positive tolerance.
    ConvergenceError
        If the min-max solve fails.
    """
    if method not in ("least-norm", "min-max"):
        raise InputError(f"method must be 'least-norm' or 'min-max', got {method!r}")
    model = model if model is not None else ExtendedModel()
    g = geometry_of(geometry) if geometry is not None else Geometry.paper()
    tol = tolerance_vector(tolerances if tolerances is not None else PLAUSIBLE_TOLERANCES)
    free = (tuple(free) if free is not None else
            tuple(n for n in EXTENDED_PARAMETER_NAMES if tol[PARAMETER_INDEX[n]] > 0))
    unknown = [n for n in free if n not in PARAMETER_INDEX]
    if unknown:
        raise InputError(f"unknown free parameter(s) {unknown}; known: {list(EXTENDED_PARAMETER_NAMES)}")
    idx = [PARAMETER_INDEX[n] for n in free]
    if any(tol[i] <= 0 for i in idx):
        raise GeometryError("every free parameter needs a positive tolerance")
    cmd = np.radians(np.array([m[0] for m in misses], dtype=float))
    meas = np.radians(np.array([m[1] for m in misses], dtype=float))
    p_nom = nominal_parameters(g)
    d_cmd = Mechanism(g).inverse(cmd[:, 0], cmd[:, 1])
    e_b, e_a = tangent_basis(cmd[:, 0], cmd[:, 1])
    T = tol[idx]
    dp = np.zeros_like(p_nom)
    for _ in range(max(1, iterations)):
        p = p_nom + dp
        _, h = model.forward(d_cmd, p)
        # residual in the tangent frame of the commanded axis, and its exact Jacobian
        _, Jh, Jq = model.forward_jacobians(d_cmd, p)
        n_target = attitude.euler_to_axis(meas[:, 0], meas[:, 1])
        err = np.concatenate([np.stack([e_b[i] @ (n_target[i] - h[i]), e_a[i] @ (n_target[i] - h[i])])
                              for i in range(len(misses))])
        Gs = np.concatenate([np.stack([e_b[i] @ Jh[i], e_a[i] @ Jh[i]]) for i in range(len(misses))])[:, idx] * T
        x_prev = dp[idx] / T
        step = _solve_scaled(Gs, err, x_prev, method)
        dp[idx] = (x_prev + step) * T
    _, h = model.forward(d_cmd, p_nom + dp)
    al, be = attitude.axis_to_euler(h)
    x = dp[idx] / T
    return MissExplanation(dp=dp, scaled=x, max_scaled=float(np.max(np.abs(x))),
                           predicted=np.degrees(np.stack([al, be], axis=-1)), target=np.degrees(meas),
                           free=free, method=method)


def _solve_scaled(Gs: np.ndarray, err: np.ndarray, x_prev: np.ndarray, method: str) -> np.ndarray:
    """Step s with Gs s = err minimising |x_prev + s| in the 2-norm or the max-norm."""
    if method == "least-norm":
        # min |x_prev + s|_2 s.t. Gs s = err: project -x_prev onto the affine solution set.
        # lstsq gives the least-norm solution, or the least-squares one when fewer parameters
        # than equations are free (then the misses are not reproduced: see ``predicted``).
        x_new = np.linalg.lstsq(Gs, err + Gs @ x_prev, rcond=None)[0]
        return x_new - x_prev
    k = Gs.shape[1]
    if k < Gs.shape[0]:
        raise InputError(f"method 'min-max' needs at least {Gs.shape[0]} free parameters, got {k}")
    x = ca.SX.sym("x", k)
    t = ca.SX.sym("t")
    g = ca.vertcat(ca.mtimes(ca.DM(Gs), x) - (err + Gs @ x_prev), x - t, -x - t)
    solver = ca.nlpsol("minmax", "ipopt", {"x": ca.vertcat(x, t), "f": t, "g": g},
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-12})
    m = Gs.shape[0]
    sol = call_solver(solver, x0=np.zeros(k + 1),
                      lbg=np.concatenate([np.zeros(m), -np.inf * np.ones(2 * k)]), ubg=np.zeros(m + 2 * k))
    if not solver.stats()["success"]:
        raise ConvergenceError(f"min-max perturbation solve failed: {solver.stats()['return_status']}",
                               residual=float("nan"))
    return np.asarray(sol["x"]).ravel()[:k] - x_prev


#: The parameter sets :func:`tolerance_study` explains the misses with.
MISS_PARAMETER_SETS = {
    "all parameters": None,
    "mechanism only (no sensor)": tuple(n for n in EXTENDED_PARAMETER_NAMES if n not in ("tilt_x", "tilt_y",
                                                                                         "azimuth")),
    "sensor only": ("tilt_x", "tilt_y", "azimuth"),
}


@dataclass(frozen=True)
class ToleranceStudy:
    """Outcome of :func:`tolerance_study`.

    Parameters
    ----------
    tolerances : dict
        The tolerance half-widths used {name: SI value}.
    explanations : dict
        {(set label, method): MissExplanation} for the sets of :data:`MISS_PARAMETER_SETS`
        (min-max only for sets of at least 4 parameters).
    budget : ErrorBudget
        The error maps over the grid ``alpha`` 0..355 deg step 5, ``beta`` 0.5..36.6 deg (12 rings).
    miss_budgets : tuple of (commanded (alpha, beta) [deg], measured miss [deg], ErrorBudget)
        The budget at each of the prototype's two commanded attitudes, with the angle between
        the commanded and the measured axis.
    """

    tolerances: dict
    explanations: dict
    budget: ErrorBudget
    miss_budgets: tuple


def tolerance_study(geometry: Geometry | None = None, tolerances: dict | None = None, *,
                    model: ExtendedModel | None = None) -> ToleranceStudy:
    """Explain the prototype's two misses by tolerances and map the attitude-error budget.

    Parameters
    ----------
    geometry : Geometry or Mechanism, optional
        The nominal geometry (default: the paper's).
    tolerances : dict, optional
        Tolerance half-widths {name: SI value} (default :data:`PLAUSIBLE_TOLERANCES`).
    model : ExtendedModel, optional
        The extended model (default: a new one).

    Returns
    -------
    ToleranceStudy
        The explanations of the misses, the budget map and the budgets at the misses.

    Raises
    ------
    GeometryError
        If a tolerance name is unknown or a free parameter has no positive tolerance.
    """
    model = model if model is not None else ExtendedModel()
    g = geometry_of(geometry) if geometry is not None else Geometry.paper()
    tol = dict(tolerances if tolerances is not None else PLAUSIBLE_TOLERANCES)
    explanations = {}
    for label, free in MISS_PARAMETER_SETS.items():
        methods = ("least-norm", "min-max") if free is None or len(free) >= 4 else ("least-norm",)
        for method in methods:
            explanations[(label, method)] = explain_misses(g, tol, free=free, method=method, model=model)
    A, B = np.meshgrid(np.radians(np.arange(0, 360, 5.0)), np.radians(np.linspace(0.5, 36.6, 12)))
    budget = error_budget(g, A, B, tol, model=model)
    misses = []
    for cmd, meas in PROTOTYPE_MISSES:
        n_c = attitude.euler_to_axis(*np.radians(cmd))
        miss = math.degrees(float(attitude.angle_between(n_c, attitude.euler_to_axis(*np.radians(meas)))))
        misses.append((cmd, miss, error_budget(g, np.radians(cmd[0]), np.radians(cmd[1]), tol, model=model)))
    return ToleranceStudy(tolerances=tol, explanations=explanations, budget=budget, miss_budgets=tuple(misses))

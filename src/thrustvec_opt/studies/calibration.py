"""Geometric calibration: the extended model's parameters fitted to measurements by least squares.

:func:`calibrate` fits a chosen subset of the parameters of
:class:`~thrustvec_opt.studies.extended_model.ExtendedModel` to measured pairs (encoder strokes,
sensor attitude) by least squares with Ipopt (``casadi.nlpsol``) in a lifted formulation: the
loop-closure unknowns of every sample are decision variables and the closure equations are
constraints, so the NLP is pure SX with an exact Hessian. Two error models:

* ``kind="attitude"``: the sensor attitude is noisy, the strokes exact (a prototype with an
  inclinometer); residual = the equal-angle tilt error of the axis [rad].
* ``kind="strokes"``: the attitude is exact, the strokes noisy (the paper's Table 1, whose
  attitudes are the inputs and whose strokes are rounded to 1e-4 mm); residual [m].

At the optimum the residual Jacobian with respect to the free parameters, dr/dp (exact,
through the rootfinder), gives the covariance s^2 (J^T J)^-1 and, from the SVD of the
column-scaled J, the parameter combinations the data cannot separate.

The data sets and studies built on the fit (the paper's Table 1, synthetic prototypes of known
truth) are :mod:`.calibration_studies`; ``thrustvec calibrate`` prints them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, InputError, ShapeError
from ..model import attitude
from ..model.geometry import Geometry
from ..util.interrupt import call_solver
from .extended_model import (
    EXTENDED_PARAMETER_NAMES,
    PARAMETER_INDEX,
    PARAMETER_UNITS,
    ExtendedModel,
    axis_tilt,
    extended_expressions,
    geometry_from_parameters,
    nominal_parameters,
    tilt_expression,
)

__all__ = ["CalibrationResult", "calibrate"]


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate` (SI units: metres, radians).

    The constructor's parameters are the attributes.

    Parameters
    ----------
    parameters : ndarray (14,)
        Full extended parameter vector at the optimum (fixed ones at their given values).
    free : tuple[str, ...]
        Names of the fitted parameters, the order of ``std``, ``covariance``, ``correlation``.
    std, covariance, correlation : ndarray
        1-sigma uncertainty, covariance s^2 (J^T J)^-1 and correlation of the free parameters.
    sigma : float
        Residual standard deviation used for the covariance: the given one, or the estimate
        sqrt(RSS / (m - k)) [rad for ``attitude``, m for ``strokes``].
    rms : float
        RMS of the residuals at the optimum (same unit as ``sigma``).
    max_abs : float
        Largest absolute residual.
    dof : int
        m - k (residuals minus free parameters).
    jacobian : ndarray (m, k)
        Exact dr/dp_free at the optimum.
    singular_values : ndarray (k,)
        Singular values of the column-scaled Jacobian J diag(scale) (scale: 1 mm for lengths,
        1 deg for angles), largest first.
    singular_vectors : ndarray (k, k)
        Right singular vectors (columns), in the scaled parameters.
    kind : str
        ``"attitude"`` or ``"strokes"``.
    """

    parameters: np.ndarray
    free: tuple
    std: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    sigma: float
    rms: float
    max_abs: float
    dof: int
    jacobian: np.ndarray
    singular_values: np.ndarray
    singular_vectors: np.ndarray
    kind: str

    def geometry(self, template: Geometry | None = None) -> Geometry:
        """The calibrated :class:`Geometry` (l1, l2, l3, r, R only).

        Parameters
        ----------
        template : Geometry, optional
            Supplies the stroke range; default :meth:`Geometry.paper`.

        Returns
        -------
        Geometry
            Named ``"calibrated"``.
        """
        return geometry_from_parameters(self.parameters, template)

    def value(self, name: str) -> float:
        """The calibrated value of one parameter (SI).

        Parameters
        ----------
        name : str
            One of :data:`EXTENDED_PARAMETER_NAMES` (free or fixed).

        Returns
        -------
        float
            The value [m or rad, see :data:`PARAMETER_UNITS`].

        Raises
        ------
        InputError
            If ``name`` is not an extended parameter.
        """
        if name not in PARAMETER_INDEX:
            raise InputError(f"unknown parameter {name!r}; known: {list(EXTENDED_PARAMETER_NAMES)}")
        return float(self.parameters[PARAMETER_INDEX[name]])

    def uncertainty(self, name: str) -> float:
        """1-sigma uncertainty of a free parameter (SI).

        Parameters
        ----------
        name : str
            A name of :attr:`free`.

        Returns
        -------
        float
            Standard deviation [m or rad].

        Raises
        ------
        InputError
            If ``name`` was not fitted (fixed parameters have no uncertainty here).
        """
        if name not in self.free:
            raise InputError(f"{name!r} was not a free parameter of this calibration; free: {list(self.free)}")
        return float(self.std[self.free.index(name)])

    @property
    def condition_number(self) -> float:
        """Ratio of largest to smallest scaled singular value (inf if rank deficient)."""
        s = self.singular_values
        return float(s[0] / s[-1]) if s[-1] > 0 else math.inf

    def weak_directions(self, threshold: float = 1e-3) -> list[dict]:
        """Parameter combinations the data cannot separate.

        Right singular vectors whose singular value is below ``threshold`` times the largest.

        Parameters
        ----------
        threshold : float, optional
            Relative singular-value threshold (default 1e-3).

        Returns
        -------
        list of dict
            ``{"singular_value": float, "combination": {name: weight}}`` per weak direction, weights
            (above 0.05) in the scaled parameters (1 mm for lengths, 1 deg for angles).
        """
        out = []
        s = self.singular_values
        for j in np.flatnonzero(s < threshold * s[0]):
            v = self.singular_vectors[:, j]
            out.append({"singular_value": float(s[j]),
                        "combination": {n: float(c) for n, c in zip(self.free, v) if abs(c) > 0.05}})
        return out


def _scale_of(name: str) -> float:
    return 1e-3 if PARAMETER_UNITS[name] == "m" else math.radians(1.0)


def calibrate(strokes, measured, *, free, p0=None, kind: str = "attitude", sigma: float | None = None,
              model: ExtendedModel | None = None) -> CalibrationResult:
    """Least-squares fit of the ``free`` extended parameters to measured samples.

    Parameters
    ----------
    strokes : array_like [N, 2]
        Encoder strokes (d2, d3) [m].
    measured : array_like [N, 2]
        Measured attitudes (alpha, beta) [rad] (sensor attitude for ``kind="attitude"``, exact
        commanded attitude for ``kind="strokes"``).
    free : sequence of str
        Names (from :data:`EXTENDED_PARAMETER_NAMES`) of the parameters to fit.
    p0 : array_like (14,), optional
        Start and values of the fixed parameters; default :func:`nominal_parameters`.
    kind : {"attitude", "strokes"}
        Which quantity carries the noise (see the module docstring).
    sigma : float, optional
        Known residual standard deviation [rad or m]; default: estimated from the residuals.
    model : ExtendedModel, optional
        Reuse a built model (building one takes a second).

    Returns
    -------
    CalibrationResult
        Parameters at the optimum, their covariance and the identifiability analysis.

    Raises
    ------
    InputError
        If ``kind`` is unknown, ``free`` is empty, has duplicates or unknown names, the data
        are not finite, there are not more residuals (2 N) than free parameters, or
        ``sigma`` <= 0.
    ShapeError
        If ``strokes`` and ``measured`` have different numbers of rows, or ``p0`` is not (14,).
    GeometryError
        If ``p0`` is non-physical (a length <= 0, a sensor tilt of norm >= 1, non-finite).
    ConvergenceError
        If Ipopt does not converge (or the model's closure solve fails).
    """
    if kind not in ("attitude", "strokes"):
        raise InputError(f"kind must be 'attitude' or 'strokes', got {kind!r}")
    model = model if model is not None else ExtendedModel()
    free = tuple(free)
    unknown = [f for f in free if f not in PARAMETER_INDEX]
    if unknown or not free or len(set(free)) != len(free):
        raise InputError(f"free must be distinct names from {list(EXTENDED_PARAMETER_NAMES)}, got {list(free)}")
    d = np.asarray(strokes, dtype=float).reshape(-1, 2)
    ab = np.asarray(measured, dtype=float).reshape(-1, 2)
    if d.shape != ab.shape:
        raise ShapeError(f"strokes {d.shape} and measured attitudes {ab.shape} must have the same number of rows")
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(ab))):
        raise InputError("strokes and measured attitudes must be finite")
    n = d.shape[0]
    k = len(free)
    m_res = 2 * n
    if m_res <= k:
        raise InputError(f"{n} samples give {m_res} residuals, not more than the {k} free parameters")
    if sigma is not None and not sigma > 0:
        raise InputError(f"sigma must be > 0, got {sigma!r}")
    p_start = model.check_parameters(nominal_parameters() if p0 is None else p0)
    idx = [PARAMETER_INDEX[f] for f in free]
    scale = np.array([_scale_of(f) for f in free])
    n_meas = attitude.euler_to_axis(ab[:, 0], ab[:, 1])
    u_meas = n_meas[:, :2]
    q_meas = axis_tilt(n_meas)

    # Lifted NLP: p = p_start + S z on the free entries; per sample closure unknowns.
    z = ca.SX.sym("z", k)
    p_sym = ca.SX(p_start)
    for j, i in enumerate(idx):
        p_sym[i] = p_start[i] + scale[j] * z[j]
    fixed_scale = 1e-3 if kind == "strokes" else 1e-3  # residual units: mm or mrad inside the NLP
    res, cons, xs, x0s = [], [], [], []
    if kind == "attitude":
        # Start at the measured attitudes, not at the start geometry's forward kinematics of the
        # strokes: a prototype's strokes near the workspace rim (beta = 36.6 deg) may lie outside
        # what the start geometry reaches at all (5 of the seeds 100..139 did).
        start = model.start_state(d, p_start, guess=u_meas).T
    else:
        start = np.vstack([u_meas.T, model.closure_unknowns(u_meas, p_start).T])
    for s in range(n):
        if kind == "attitude":
            x = ca.SX.sym(f"x{s}", 6)
            e = extended_expressions(x[:2], x[2:], p_sym)
            cons += [e["closure"], e["strokes"] - d[s]]
            res.append((tilt_expression(e["sensor"]) - q_meas[s]) / fixed_scale)
            x0s.append(start[:, s])
        else:
            x = ca.SX.sym(f"w{s}", 4)
            e = extended_expressions(ca.DM(u_meas[s]), x, p_sym)
            cons.append(e["closure"])
            res.append((e["strokes"] - d[s]) / fixed_scale)
            x0s.append(start[2:, s])
        xs.append(x)
    r_all = ca.vertcat(*res)
    nlp = {"x": ca.vertcat(z, *xs), "f": 0.5 * ca.sumsqr(r_all), "g": ca.vertcat(*cons)}
    # IPOPT cuts back a step that leaves the bars' closure domain (NaN there): CasADi's warning about
    # each such evaluation is not news for the user. Noise below ~1e-3 deg leaves the dual
    # infeasibility at a round-off floor of ~2e-10 that tol 1e-12 never reaches, hence the
    # acceptable level.
    solver = ca.nlpsol("calibration", "ipopt", nlp, {
        "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "show_eval_warnings": False,
        "ipopt.tol": 1e-12, "ipopt.acceptable_tol": 1e-9, "ipopt.max_iter": 300})
    ng = nlp["g"].shape[0]
    sol = call_solver(solver, x0=np.concatenate([np.zeros(k), *x0s]), lbg=np.zeros(ng),
                      ubg=np.zeros(ng))
    stats = solver.stats()
    if not stats["success"] and stats["return_status"] not in ("Solved_To_Acceptable_Level",):
        raise ConvergenceError(f"calibration did not converge: Ipopt returned {stats['return_status']}",
                               residual=float(sol["f"]))
    x_opt = np.asarray(sol["x"]).ravel()
    zopt = x_opt[:k]
    p_opt = p_start.copy()
    p_opt[idx] = p_start[idx] + scale * zopt

    # Exact reduced Jacobian at the optimum (through the rootfinder: implicit differentiation).
    if kind == "attitude":
        # warm-started at the NLP's own chart points, for the same reason as its start
        u_nlp = x_opt[k:].reshape(n, 6)[:, :2]
        u_fit, h_fit = model.forward(d, p_opt, guess=u_nlp)
        r = (axis_tilt(h_fit) - q_meas).ravel()
        _, _, Jq = model.forward_jacobians(d, p_opt, guess=u_fit)
        J = Jq[:, :, idx].reshape(m_res, k)
    else:
        d_fit, _ = model.inverse(u_meas, p_opt)
        r = (d_fit - d).ravel()
        _, Jp, _, _ = model.inverse_jacobians(u_meas, p_opt)
        J = Jp[:, :, idx].reshape(m_res, k)
    if not (np.all(np.isfinite(J)) and np.all(np.isfinite(r))):
        # the SVD below would fail with numpy's own message
        raise ConvergenceError("calibration did not converge: the residuals or their Jacobian are not finite at "
                               "Ipopt's optimum (a sample beyond the fitted geometry's workspace)",
                               residual=float(sol["f"]))
    dof = m_res - k
    rss = float(r @ r)
    s_used = float(sigma) if sigma is not None else math.sqrt(rss / dof)
    Js = J * scale
    U_, sv, Vt = np.linalg.svd(Js, full_matrices=False)
    # Pseudo-inverse keeps the covariance finite (and huge) along directions the data cannot see.
    tol = sv[0] * 1e-14
    inv = np.where(sv > tol, 1.0 / np.where(sv > tol, sv, 1.0) ** 2, np.inf)
    with np.errstate(invalid="ignore"):
        cov_scaled = (Vt.T * np.where(np.isfinite(inv), inv, 1e300)) @ Vt
    cov = s_used**2 * cov_scaled * np.outer(scale, scale)
    std = np.sqrt(np.diag(cov))
    corr = cov / np.outer(std, std)
    return CalibrationResult(parameters=p_opt, free=free, std=std, covariance=cov, correlation=corr,
                             sigma=s_used, rms=math.sqrt(rss / m_res), max_abs=float(np.max(np.abs(r))),
                             dof=dof, jacobian=J, singular_values=sv, singular_vectors=Vt.T, kind=kind)

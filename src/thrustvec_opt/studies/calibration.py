"""Geometric calibration of the RS+2PRS mechanism: an extended parametric model and least squares.

The extended model
------------------
The closed form of :mod:`thrustvec_opt.model.symbolic` assumes the joints sit exactly at 0, 120 and
240 deg; that symmetry is what makes the platform twist vanish (gamma = -alpha). A real (3D
printed) prototype has joints slightly off those angles, slider encoders with zero offsets and
a tilt sensor glued on slightly askew. :class:`ExtendedModel` adds those parameters
(:data:`EXTENDED_PARAMETER_NAMES`, SI: metres and radians)::

    l1 l2 l3 r R            bar lengths and joint-circle radii (as Geometry)
    o2 o3                   slider encoder zero offsets: reading = model stroke + o_i
    theta2 theta3           angular offsets of P2, P3 on the bulkhead circle (nominal 120, 240 deg)
    phi2 phi3               angular offsets of S2, S3 on the platform circle (nominal 120, 240 deg)
    tilt_x tilt_y           tilt-sensor mounting: the sensor's reference axis in the platform
                            frame is (tilt_x, tilt_y, sqrt(1 - tilt_x^2 - tilt_y^2))
    azimuth                 azimuth reference of the sensor: it reports Rz(azimuth) of the axis

R1 and S1 stay at angle 0: they define the bulkhead and platform x-axes (a common rotation of
all platform joints is a pure twist, invisible to the axis).

With the joint angles off their symmetric values the twist is no longer zero and no longer
has a closed form, so the model is built *on top of* :func:`symbolic.axis_expressions`: the
platform rotation is its zero-twist rotation T0(n) followed by an unknown twist psi about the
platform normal, T = T0(n) Rz(psi) (so T e_z = n still), and (psi, x_o, y_o, z_o) solve the
four loop-closure equations (S_i in the vertical plane of its bulkhead joint, i = 1..3, and
|R1 S1| = l1) by a CasADi ``rootfinder`` started from the closed form (psi = 0 and the
closed-form origin). CasADi differentiates through the rootfinder by the implicit function
theorem, so every Jacobian below is exact. At the nominal values of the extra parameters the
model reproduces :func:`~thrustvec_opt.model.symbolic.axis_expressions` (tested).

Calibration
-----------
:func:`calibrate` fits a chosen subset of the parameters to measured pairs (encoder strokes,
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

``thrustvec calibrate`` prints the Table 1 and synthetic studies (:func:`table1_study`,
:func:`synthetic_study`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, GeometryError, InputError, ShapeError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..model.geometry import Geometry
from ..model.symbolic import axis_expressions
from ..util.interrupt import call_solver

__all__ = [
    "EXTENDED_PARAMETER_NAMES", "BASE_PARAMETER_NAMES", "PARAMETER_UNITS", "TABLE1",
    "nominal_parameters", "geometry_from_parameters", "table1_study", "synthetic_study",
    "SyntheticStudy", "TABLE1_FREE_SETS", "ExtendedModel", "CalibrationResult", "calibrate",
    "table1_measurements", "synthetic_measurements",
]

BASE_PARAMETER_NAMES = ("l1", "l2", "l3", "r", "R")
EXTENDED_PARAMETER_NAMES = BASE_PARAMETER_NAMES + (
    "o2", "o3", "theta2", "theta3", "phi2", "phi3", "tilt_x", "tilt_y", "azimuth")
#: Unit of each extended parameter (SI).
PARAMETER_UNITS = dict(zip(EXTENDED_PARAMETER_NAMES, ("m",) * 7 + ("rad",) * 7))
_NP = len(EXTENDED_PARAMETER_NAMES)
_IDX = {name: i for i, name in enumerate(EXTENDED_PARAMETER_NAMES)}

#: The paper's Table 1: (alpha [deg], beta [deg], P2R2 [mm], P3R3 [mm]), 21 rows. The printed row
#: at alpha = 190 deg reads (37.7984, 52.5458); the table's own mirror symmetry
#: d2(alpha) = d3(360 deg - alpha) (rows 170 and 190) shows both are typos of (34.7984, 52.8458),
#: which is what is stored here.
TABLE1 = np.array([
    (0, 0, 0, 0), (10, 10, -17.0477, -20.1788), (20, 20, -31.2626, -41.7985),
    (30, 30, -39.9409, -59.2448), (40, 36.6, -35.2916, -62.2278), (50, 36.6, -18.0474, -52.8458),
    (60, 36.6, 0, -43.4968), (70, 36.6, 18.0474, -34.7984), (80, 36.6, 35.2916, -26.9362),
    (90, 36.6, 50.8755, -19.7709), (170, 36.6, 52.8458, 34.7984), (180, 36.6, 43.4968, 43.4968),
    (190, 36.6, 34.7984, 52.8458), (290, 36.6, -34.7984, 18.0474), (300, 36.6, -43.4968, 0),
    (310, 36.6, -52.8458, -18.0474), (320, 36.6, -62.2278, -35.2916), (330, 30, -59.2448, -39.9409),
    (340, 20, -41.7985, -31.2626), (350, 10, -20.1788, -17.0477), (360, 0, 0, 0),
])

_TWO_PI_3 = 2.0 * math.pi / 3.0


def nominal_parameters(geometry: Geometry | None = None, **changes) -> np.ndarray:
    """Extended parameter vector of a geometry with zero offsets (SI), optionally changed.

    Parameters
    ----------
    geometry : Geometry, optional
        Supplies l1, l2, l3, r, R; default :meth:`Geometry.paper`.
    **changes : float
        Values by :data:`EXTENDED_PARAMETER_NAMES` (metres, radians).

    Returns
    -------
    numpy.ndarray, shape (14,)
        In the order of :data:`EXTENDED_PARAMETER_NAMES`.

    Raises
    ------
    GeometryError
        If a name in ``changes`` is not an extended parameter.
    """
    g = geometry if geometry is not None else Geometry.paper()
    p = np.zeros(_NP)
    p[:5] = g.parameters
    for name, value in changes.items():
        if name not in _IDX:
            raise GeometryError(f"unknown extended parameter {name!r}; known: {list(EXTENDED_PARAMETER_NAMES)}")
        p[_IDX[name]] = float(value)
    return p


def geometry_from_parameters(p, template: Geometry | None = None) -> Geometry:
    """The :class:`Geometry` of the first five entries (l1, l2, l3, r, R) of ``p``.

    Parameters
    ----------
    p : array_like, shape (>= 5,)
        Extended parameter vector; entries 0-4 in metres.
    template : Geometry, optional
        Supplies the stroke range; default :meth:`Geometry.paper`.

    Returns
    -------
    Geometry
        Named ``"calibrated"``.

    Raises
    ------
    GeometryError
        If the lengths are non-physical.
    """
    t = template if template is not None else Geometry.paper()
    p = np.asarray(p, dtype=float)
    return t.replace(**dict(zip(BASE_PARAMETER_NAMES, map(float, p[:5]))), name="calibrated")


def _rz(angle):
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _model_expressions(u, w, p):
    """Closure residual (4), encoder strokes (2), margins (3), sensor axis (3), joints for SX u, w, p."""
    l1, l2, l3, r, R, o2, o3, th2, th3, ph2, ph3, tx, ty, az = (p[i] for i in range(_NP))
    nz = ca.sqrt(1 - u[0] ** 2 - u[1] ** 2)
    base = axis_expressions(u[0], u[1], nz, (l1, l2, l3, r, R))
    T = ca.mtimes(base["rotation"], _rz(w[0]))
    origin = w[1:4]
    theta = (0, _TWO_PI_3 + th2, 2 * _TWO_PI_3 + th3)
    phi = (0, _TWO_PI_3 + ph2, 2 * _TWO_PI_3 + ph3)
    S = [ca.mtimes(T, ca.vertcat(r * ca.cos(f), r * ca.sin(f), 0)) + origin for f in phi]
    radial = [ca.vertcat(ca.cos(t), ca.sin(t), 0) for t in theta]
    tangent = [ca.vertcat(-ca.sin(t), ca.cos(t), 0) for t in theta]
    P = [R * e for e in radial]
    closure = [ca.dot(S[i], tangent[i]) for i in range(3)]
    closure.append(ca.sumsqr(S[0] - P[0]) - l1**2)
    lengths = (l1, l2, l3)
    offsets = (o2, o3)
    strokes, slider = [], []
    margins = [l1**2 - ca.dot(S[0] - P[0], radial[0]) ** 2]
    z_home_1 = ca.sqrt(l1**2 - (R - r) ** 2)
    for i in (1, 2):
        h = ca.dot(S[i] - P[i], radial[i])
        m = lengths[i] ** 2 - h**2
        z = S[i][2] + ca.sqrt(m)
        z_home = ca.sqrt(lengths[i] ** 2 - (R - r) ** 2) - z_home_1
        strokes.append(z_home - z + offsets[i - 1])
        margins.append(m)
        slider.append(z)
    m_sensor = ca.vertcat(tx, ty, ca.sqrt(1 - tx**2 - ty**2))
    sensor = ca.mtimes(_rz(az), ca.mtimes(T, m_sensor))
    return {
        "closure": ca.vertcat(*closure), "strokes": ca.vertcat(*strokes), "margins": ca.vertcat(*margins),
        "sensor": sensor, "rotation": T, "origin": origin, "S": ca.horzcat(*S),
        "P": ca.horzcat(*P), "slider_z": ca.vertcat(*slider), "w0": ca.vertcat(0, base["origin"]),
    }


def _tilt(n):
    """Equal-angle tilt vector beta (cos alpha, sin alpha) of a unit axis, smooth at the pole."""
    rho2 = n[0] ** 2 + n[1] ** 2
    rho = ca.sqrt(rho2 + 1e-300)
    # beta / sin(beta) = atan2(rho, nz) / rho, replaced by its series near the pole (0/0 there).
    ratio = ca.if_else(rho2 > 1e-12, ca.atan2(rho, n[2]) / rho, (1 + rho2 / 6) / n[2])
    return ratio * n[:2]


def _tilt_np(n):
    return attitude.euler_to_tilt(*attitude.axis_to_euler(n))


class ExtendedModel:
    """Kinematics with the extended parameters (see the module docstring), exact derivatives.

    All methods take chart points u = (n_x, n_y) of the *true* propeller axis [..., 2], encoder
    strokes [..., 2] [m] and a parameter vector ``p`` (14,) in SI (see :func:`nominal_parameters`).
    """

    def __init__(self):
        u = ca.SX.sym("u", 2)
        w = ca.SX.sym("w", 4)
        p = ca.SX.sym("p", _NP)
        e = _model_expressions(u, w, p)
        self._expr_fn = ca.Function("extended", [u, w, p],
                                    [e["closure"], e["strokes"], e["margins"], e["sensor"], e["w0"]])
        self._pose_fn = ca.Function("extended_pose", [u, w, p],
                                    [e["rotation"], e["origin"], e["S"], e["P"], e["slider_z"]])
        opts = {"abstol": 1e-14, "max_iter": 50, "error_on_fail": True}
        # IK: (psi, origin) from the closure equations at given u.
        G = ca.Function("G", [w, ca.vertcat(u, p)], [e["closure"]])
        ik_rf = ca.rootfinder("ik_closure", "newton", G, opts)
        U = ca.MX.sym("u", 2)
        Pm = ca.MX.sym("p", _NP)
        _, _, _, _, w0 = self._expr_fn(U, ca.MX.zeros(4), Pm)
        W = ik_rf(w0, ca.vertcat(U, Pm))
        _, d, marg, h, _ = self._expr_fn(U, W, Pm)
        self._ik = ca.Function("ext_ik", [U, Pm], [d, h, W, marg])
        self._ik_jac = ca.Function("ext_ik_jac", [U, Pm],
                                   [ca.jacobian(d, U), ca.jacobian(d, Pm), ca.jacobian(h, U), ca.jacobian(h, Pm)])
        # FK: (u, psi, origin) from closure + stroke equations at given encoder strokes.
        x = ca.SX.sym("x", 6)
        dt = ca.SX.sym("d", 2)
        ex = _model_expressions(x[:2], x[2:], p)
        H = ca.Function("H", [x, ca.vertcat(dt, p)], [ca.vertcat(ex["closure"], ex["strokes"] - dt)])
        fk_rf = ca.rootfinder("fk_closure", "newton", H, opts)
        D = ca.MX.sym("d", 2)
        X0 = ca.MX.sym("x0", 6)
        X = fk_rf(X0, ca.vertcat(D, Pm))
        _, _, _, hs, _ = self._expr_fn(X[:2], X[2:], Pm)
        self._fk = ca.Function("ext_fk", [X0, D, Pm], [X[:2], hs, X[2:]])
        self._fk_jac = ca.Function("ext_fk_jac", [X0, D, Pm],
                                   [ca.jacobian(X[:2], Pm), ca.jacobian(hs, Pm), ca.jacobian(_tilt(hs), Pm)])
        self._tilt_fn = ca.Function("tilt", [u], [_tilt(ca.vertcat(u, ca.sqrt(1 - ca.sumsqr(u))))])

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _params(p) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        if p.shape != (_NP,):
            raise ShapeError(f"extended parameters must have shape ({_NP},), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise GeometryError(f"extended parameters must be finite, got {p.tolist()}")
        bad = np.flatnonzero(p[:5] <= 0)
        if bad.size:
            raise GeometryError(f"{BASE_PARAMETER_NAMES[bad[0]]}={p[bad[0]]!r} m must be > 0")
        if p[11] ** 2 + p[12] ** 2 >= 1:
            raise GeometryError(f"sensor tilt (tilt_x, tilt_y)=({p[11]}, {p[12]}) must have norm < 1")
        return p

    @staticmethod
    def _points(name, x) -> tuple[np.ndarray, tuple]:
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != (2,):
            raise ShapeError(f"{name} must have a last dimension of 2, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise WorkspaceError(f"{name} must be finite, got {x.tolist()}")
        return np.ascontiguousarray(x).reshape(-1, 2), x.shape[:-1]

    @staticmethod
    def _cols(m, n, rows, cols):
        return np.asarray(m).reshape(rows, n, cols).transpose(1, 0, 2)

    def _call(self, fn, *args):
        try:
            return fn(*args)
        except RuntimeError as exc:
            raise ConvergenceError(f"the extended model's closure solve failed ({exc.args[0].splitlines()[-1]}); "
                                   "the parameters are probably too far from a buildable geometry",
                                   residual=float("nan")) from None

    # ------------------------------------------------------------------ kinematics
    def inverse(self, u, p) -> tuple[np.ndarray, np.ndarray]:
        """Encoder strokes and sensor axis at true chart points ``u``.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points of the true propeller axis (dimensionless).
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).

        Returns
        -------
        strokes : numpy.ndarray, shape (..., 2)
            Encoder readings (d2, d3) [m] (model stroke + zero offset).
        sensor : numpy.ndarray, shape (..., 3)
            The axis the tilt sensor reports (unit vector).

        Raises
        ------
        WorkspaceError
            If ``u`` is not finite or a bar cannot close (negative margin).
        ShapeError
            If ``p`` is not (14,) or the points do not end in a dimension of 2.
        GeometryError
            If ``p`` is non-physical (non-finite, a length <= 0, a sensor tilt of norm >= 1).
        ConvergenceError
            If the closure solve fails (parameters far from a buildable geometry).
        """
        flat, shape = self._points("chart point u", u)
        p = self._params(p)
        d, h, _, m = self._call(self._ik, flat.T, p)
        m = np.asarray(m)
        if np.any(m < 0):
            i = int(np.flatnonzero(np.any(m < 0, axis=0))[0])
            raise WorkspaceError(f"chart point u={flat[i].tolist()} is not reachable with these parameters "
                                 f"(closure margin {m[:, i].min():.3g} m^2 < 0)", index=i)
        return np.asarray(d).T.reshape(*shape, 2), np.asarray(h).T.reshape(*shape, 3)

    def inverse_jacobians(self, u, p):
        """Exact derivatives of the encoder strokes d and the sensor axis h at fixed true chart points u.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points of the true axis.
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).

        Returns
        -------
        dd_du : numpy.ndarray, shape (..., 2, 2)
            [m per unit of chart coordinate].
        dd_dp : numpy.ndarray, shape (..., 2, 14)
            [m per parameter unit: 1 for lengths, m/rad for angles].
        dh_du : numpy.ndarray, shape (..., 3, 2)
            Dimensionless.
        dh_dp : numpy.ndarray, shape (..., 3, 14)
            [per parameter unit: 1/m or 1/rad].

        Raises
        ------
        WorkspaceError
            If ``u`` is not finite.
        ShapeError
            If ``p`` is not (14,) or the points do not end in a dimension of 2.
        GeometryError
            If ``p`` is non-physical (non-finite, a length <= 0, a sensor tilt of norm >= 1).
        ConvergenceError
            If the closure solve fails (parameters far from a buildable geometry).
        """
        flat, shape = self._points("chart point u", u)
        p = self._params(p)
        n = flat.shape[0]
        Ju, Jp, Hu, Hp = self._call(self._ik_jac, flat.T, p)
        return (self._cols(Ju, n, 2, 2).reshape(*shape, 2, 2), self._cols(Jp, n, 2, _NP).reshape(*shape, 2, _NP),
                self._cols(Hu, n, 3, 2).reshape(*shape, 3, 2), self._cols(Hp, n, 3, _NP).reshape(*shape, 3, _NP))

    def _start(self, flat_d, p, guess):
        """Initial guess (u, psi, origin) [N, 6]: nominal-geometry FK of the offset-free strokes."""
        mech = Mechanism(geometry_from_parameters(p))
        if guess is None:
            res = mech.forward(flat_d - p[5:7])
            u0 = res.chart.reshape(-1, 2)
        else:
            u0 = np.broadcast_to(np.asarray(guess, dtype=float), flat_d.shape).reshape(-1, 2)
        _, _, _, _, w0 = self._expr_fn(u0.T, np.zeros((4, u0.shape[0])), p)
        return np.vstack([u0.T, np.asarray(w0)])

    def forward(self, strokes, p, guess=None) -> tuple[np.ndarray, np.ndarray]:
        """True chart point and sensor axis of encoder strokes.

        Parameters
        ----------
        strokes : array_like, shape (..., 2)
            Encoder readings (d2, d3) [m].
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).
        guess : array_like, shape (2,) or (..., 2), optional
            Chart points that warm-start the solve; default: the nominal-geometry
            :meth:`Mechanism.forward` of the strokes less the zero offsets.

        Returns
        -------
        u : numpy.ndarray, shape (..., 2)
            Chart point of the true axis.
        sensor : numpy.ndarray, shape (..., 3)
            The axis the sensor reports (unit vector).

        Raises
        ------
        WorkspaceError
            If the strokes are not finite or (without ``guess``) not reachable.
        ShapeError
            If ``p`` is not (14,) or the points do not end in a dimension of 2.
        GeometryError
            If ``p`` is non-physical (non-finite, a length <= 0, a sensor tilt of norm >= 1).
        ConvergenceError
            If the closure solve fails (parameters far from a buildable geometry).
        """
        flat, shape = self._points("strokes", strokes)
        p = self._params(p)
        x0 = self._start(flat, p, guess)
        u, h, _ = self._call(self._fk, x0, flat.T, p)
        return np.asarray(u).T.reshape(*shape, 2), np.asarray(h).T.reshape(*shape, 3)

    def forward_jacobians(self, strokes, p, guess=None):
        """Exact parameter derivatives at fixed encoder strokes (implicit differentiation).

        Parameters
        ----------
        strokes : array_like, shape (..., 2)
            Encoder readings [m].
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).
        guess : array_like, optional
            Warm start chart points (as :meth:`forward`).

        Returns
        -------
        du_dp : numpy.ndarray, shape (..., 2, 14)
            Of the true chart point [per parameter unit].
        dh_dp : numpy.ndarray, shape (..., 3, 14)
            Of the sensor axis.
        dq_dp : numpy.ndarray, shape (..., 2, 14)
            Of the sensor's tilt vector q [rad per parameter unit].

        Raises
        ------
        WorkspaceError
            If the strokes are not finite or not reachable.
        ShapeError
            If ``p`` is not (14,) or the points do not end in a dimension of 2.
        GeometryError
            If ``p`` is non-physical (non-finite, a length <= 0, a sensor tilt of norm >= 1).
        ConvergenceError
            If the closure solve fails (parameters far from a buildable geometry).
        """
        flat, shape = self._points("strokes", strokes)
        p = self._params(p)
        n = flat.shape[0]
        x0 = self._start(flat, p, guess)
        Ju, Jh, Jq = self._call(self._fk_jac, x0, flat.T, p)
        return (self._cols(Ju, n, 2, _NP).reshape(*shape, 2, _NP), self._cols(Jh, n, 3, _NP).reshape(*shape, 3, _NP),
                self._cols(Jq, n, 2, _NP).reshape(*shape, 2, _NP))

    def pose(self, u, p) -> dict:
        """Joint positions and platform pose at one true chart point.

        Parameters
        ----------
        u : array_like, shape (2,)
            Chart point of the true axis.
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).

        Returns
        -------
        dict
            ``rotation`` (3, 3), ``origin`` (3,) [m], ``S`` (3, 3) (column i = S_i) [m],
            ``P`` (3, 3) (bulkhead joints) [m], ``slider_z`` (2,) [m], ``twist`` [rad].

        Raises
        ------
        ShapeError
            If ``p`` is not (14,) or the points do not end in a dimension of 2.
        GeometryError
            If ``p`` is non-physical (non-finite, a length <= 0, a sensor tilt of norm >= 1).
        ConvergenceError
            If the closure solve fails (parameters far from a buildable geometry).
        """
        u = np.asarray(u, dtype=float).reshape(2)
        p = self._params(p)
        _, _, w, _ = self._call(self._ik, u, p)
        rot, org, S, P, z = self._pose_fn(u, w, p)
        return {"rotation": np.asarray(rot), "origin": np.asarray(org).ravel(), "S": np.asarray(S),
                "P": np.asarray(P), "slider_z": np.asarray(z).ravel(), "twist": float(np.asarray(w)[0, 0])}


# ---------------------------------------------------------------------- least squares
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
        if name not in _IDX:
            raise InputError(f"unknown parameter {name!r}; known: {list(EXTENDED_PARAMETER_NAMES)}")
        return float(self.parameters[_IDX[name]])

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
    unknown = [f for f in free if f not in _IDX]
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
    p_start = model._params(nominal_parameters() if p0 is None else p0)
    idx = [_IDX[f] for f in free]
    scale = np.array([_scale_of(f) for f in free])
    n_meas = attitude.euler_to_axis(ab[:, 0], ab[:, 1])
    u_meas = n_meas[:, :2]
    q_meas = _tilt_np(n_meas)

    # Lifted NLP: p = p_start + S z on the free entries; per sample closure unknowns.
    z = ca.SX.sym("z", k)
    p_sym = ca.SX(p_start)
    for j, i in enumerate(idx):
        p_sym[i] = p_start[i] + scale[j] * z[j]
    fixed_scale = 1e-3 if kind == "strokes" else 1e-3  # residual units: mm or mrad inside the NLP
    res, cons, xs, x0s = [], [], [], []
    if kind == "attitude":
        start = model._start(d, p_start, None)
    else:
        _, _, w_start, _ = model._ik(u_meas.T, p_start)
        start = np.vstack([u_meas.T, np.asarray(w_start)])
    for s in range(n):
        if kind == "attitude":
            x = ca.SX.sym(f"x{s}", 6)
            e = _model_expressions(x[:2], x[2:], p_sym)
            cons += [e["closure"], e["strokes"] - d[s]]
            res.append((_tilt(e["sensor"]) - q_meas[s]) / fixed_scale)
            x0s.append(start[:, s])
        else:
            x = ca.SX.sym(f"w{s}", 4)
            e = _model_expressions(ca.DM(u_meas[s]), x, p_sym)
            cons.append(e["closure"])
            res.append((e["strokes"] - d[s]) / fixed_scale)
            x0s.append(start[2:, s])
        xs.append(x)
    r_all = ca.vertcat(*res)
    nlp = {"x": ca.vertcat(z, *xs), "f": 0.5 * ca.sumsqr(r_all), "g": ca.vertcat(*cons)}
    solver = ca.nlpsol("calibration", "ipopt", nlp, {
        "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-12,
        "ipopt.acceptable_tol": 1e-10, "ipopt.max_iter": 300})
    ng = nlp["g"].shape[0]
    sol = call_solver(solver, x0=np.concatenate([np.zeros(k), *x0s]), lbg=np.zeros(ng),
                      ubg=np.zeros(ng))
    stats = solver.stats()
    if not stats["success"] and stats["return_status"] not in ("Solved_To_Acceptable_Level",):
        raise ConvergenceError(f"calibration did not converge: Ipopt returned {stats['return_status']}",
                               residual=float(sol["f"]))
    zopt = np.asarray(sol["x"]).ravel()[:k]
    p_opt = p_start.copy()
    p_opt[idx] = p_start[idx] + scale * zopt

    # Exact reduced Jacobian at the optimum (through the rootfinder: implicit differentiation).
    if kind == "attitude":
        u_fit, h_fit = model.forward(d, p_opt)
        r = (_tilt_np(h_fit) - q_meas).ravel()
        _, _, Jq = model.forward_jacobians(d, p_opt, guess=u_fit)
        J = Jq[:, :, idx].reshape(m_res, k)
    else:
        d_fit, _ = model.inverse(u_meas, p_opt)
        r = (d_fit - d).ravel()
        _, Jp, _, _ = model.inverse_jacobians(u_meas, p_opt)
        J = Jp[:, :, idx].reshape(m_res, k)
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


# ---------------------------------------------------------------------- data sets
def table1_measurements() -> tuple[np.ndarray, np.ndarray]:
    """The paper's Table 1 (typo-corrected, see :data:`TABLE1`) as calibration data.

    Returns
    -------
    strokes : numpy.ndarray, shape (21, 2)
        (d2, d3) [m].
    attitudes : numpy.ndarray, shape (21, 2)
        (alpha, beta) [rad].
    """
    t = TABLE1
    return t[:, 2:4] / 1000.0, np.radians(t[:, 0:2])


def synthetic_measurements(p_true, attitudes, sigma_deg: float, seed: int,
                           model: ExtendedModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Simulated prototype data.

    Exact encoder strokes of true attitudes under ``p_true`` and the sensor attitude with
    isotropic Gaussian noise of ``sigma_deg`` per tilt component.

    Parameters
    ----------
    p_true : array_like, shape (14,)
        The true extended parameters (SI).
    attitudes : array_like, shape (N, 2)
        True (alpha, beta) [rad].
    sigma_deg : float
        Noise standard deviation per tilt-vector component [deg].
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    model : ExtendedModel, optional
        Reuse a built model.

    Returns
    -------
    strokes : numpy.ndarray, shape (N, 2)
        Encoder readings [m].
    measured : numpy.ndarray, shape (N, 2)
        Noisy sensor (alpha, beta) [rad].

    Raises
    ------
    WorkspaceError
        If a true attitude is unreachable under ``p_true``.
    """
    model = model if model is not None else ExtendedModel()
    ab = np.asarray(attitudes, dtype=float).reshape(-1, 2)
    u = attitude.euler_to_chart(ab[:, 0], ab[:, 1])
    d, h = model.inverse(u, p_true)
    q = _tilt_np(h) + np.random.default_rng(seed).normal(0.0, math.radians(sigma_deg), size=(ab.shape[0], 2))
    a, b = attitude.tilt_to_euler(q)
    return d, np.stack([a, b], axis=-1)


#: The free-parameter sets of :func:`table1_study`: r alone, the lengths, the lengths and offsets.
TABLE1_FREE_SETS = (("r",), ("l1", "l2", "l3", "r", "R"), ("l1", "l2", "l3", "r", "R", "o2", "o3"))
#: Half-widths of the random errors of :func:`synthetic_study`'s prototypes [m, m, rad].
SYNTHETIC_ERRORS = {"lengths": 4e-4, "offsets": 5e-4, "angles": math.radians(0.5)}


def table1_study(model: ExtendedModel | None = None) -> list[CalibrationResult]:
    """Calibrate against the paper's Table 1 read as stroke measurements.

    The table's strokes are printed to 1e-4 mm, so they are fitted with the rounding noise
    sigma = 1e-4 mm / sqrt(12) (uniform rounding), for each free set of :data:`TABLE1_FREE_SETS`.

    Parameters
    ----------
    model : ExtendedModel, optional
        The extended model to fit (default: a new one; passing one reuses its compiled functions).

    Returns
    -------
    list of CalibrationResult
        One result per free set, in the order of :data:`TABLE1_FREE_SETS` (kind ``"strokes"``,
        residuals in metres).
    """
    model = model if model is not None else ExtendedModel()
    d, ab = table1_measurements()
    return [calibrate(d, ab, free=free, kind="strokes", sigma=1e-7 / math.sqrt(12), model=model)
            for free in TABLE1_FREE_SETS]


@dataclass(frozen=True)
class SyntheticStudy:
    """Outcome of :func:`synthetic_study`: calibrations of random prototypes of known truth.

    Parameters
    ----------
    results : tuple of CalibrationResult
        One calibration per seed (all 14 parameters free, kind ``"attitude"``).
    true_parameters : ndarray, shape (n_seeds, 14)
        The prototypes' true extended parameters (SI: m, rad).
    chi2 : ndarray, shape (n_seeds,)
        e^T C^-1 e of the parameter error e = fitted - true with the reported covariance C: a
        chi-square variable with 14 degrees of freedom when the covariance is honest.
    sensor_sigma : float
        The simulated tilt-sensor noise [rad].
    attitudes : ndarray, shape (n, 2)
        The commanded attitudes (alpha, beta) [rad].
    """

    results: tuple
    true_parameters: np.ndarray
    chi2: np.ndarray
    sensor_sigma: float
    attitudes: np.ndarray

    @property
    def dof(self) -> int:
        """Degrees of freedom of the summed chi-square (14 per seed)."""
        return int(self.true_parameters.size)


def synthetic_study(seeds: int = 5, *, sensor_sigma: float = math.radians(0.05), first_seed: int = 100,
                    model: ExtendedModel | None = None) -> SyntheticStudy:
    """Calibrate random prototypes of the paper geometry and compare with their known truth.

    Each prototype perturbs the paper geometry by uniform random errors (lengths +-0.4 mm,
    slider offsets +-0.5 mm, angles +-0.5 deg: :data:`SYNTHETIC_ERRORS`), is "measured" at 37
    attitudes (home and a 12 x 3 grid up to beta = 36.6 deg) with Gaussian tilt-sensor noise,
    and calibrated with all 14 parameters free. The chi-square of the parameter errors against
    the reported covariance tests that the uncertainties are honest.

    Parameters
    ----------
    seeds : int, optional
        Number of prototypes, >= 1 (default 5).
    sensor_sigma : float, optional
        Tilt-sensor noise standard deviation [rad] (default 0.05 deg), > 0.
    first_seed : int, optional
        Seed of the first prototype; prototype k uses ``first_seed + k`` (default 100).
    model : ExtendedModel, optional
        The extended model (default: a new one).

    Returns
    -------
    SyntheticStudy
        The calibrations, the true parameters and the chi-square of each prototype.

    Raises
    ------
    InputError
        If ``seeds`` < 1 or ``sensor_sigma`` is not a positive finite number.
    """
    if isinstance(seeds, bool) or not isinstance(seeds, (int, np.integer)) or seeds < 1:
        raise InputError(f"seeds must be an integer >= 1, got {seeds!r}")
    if not (isinstance(sensor_sigma, (int, float)) and math.isfinite(sensor_sigma) and sensor_sigma > 0):
        raise InputError(f"sensor_sigma must be a positive number of radians, got {sensor_sigma!r}")
    model = model if model is not None else ExtendedModel()
    A, B = np.meshgrid(np.radians(np.arange(0, 360, 30.0)), np.radians([10.0, 22.0, 36.6]))
    atts = np.vstack([[0.0, 0.0], np.stack([A.ravel(), B.ravel()], axis=-1)])
    results, truths, chi2 = [], [], []
    e = SYNTHETIC_ERRORS
    for k in range(int(seeds)):
        seed = first_seed + k
        rng = np.random.default_rng(seed)
        p_true = nominal_parameters()
        p_true[:5] += rng.uniform(-e["lengths"], e["lengths"], 5)
        p_true[5:7] += rng.uniform(-e["offsets"], e["offsets"], 2)
        p_true[7:14] += rng.uniform(-e["angles"], e["angles"], 7)
        dm, meas = synthetic_measurements(p_true, atts, math.degrees(sensor_sigma), seed, model=model)
        res = calibrate(dm, meas, free=EXTENDED_PARAMETER_NAMES, sigma=sensor_sigma, model=model)
        err = res.parameters - p_true
        results.append(res)
        truths.append(p_true)
        chi2.append(float(err @ np.linalg.solve(res.covariance, err)))
    return SyntheticStudy(results=tuple(results), true_parameters=np.array(truths), chi2=np.array(chi2),
                          sensor_sigma=float(sensor_sigma), attitudes=atts)

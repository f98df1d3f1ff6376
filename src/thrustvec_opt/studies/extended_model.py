"""The extended parametric model of the RS+2PRS mechanism: joint-angle offsets, encoder zeros, sensor mounting.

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

The fit of these parameters to measurements is :mod:`.calibration`; the tolerance budgets
built on the model's Jacobians are :mod:`.sensitivity`.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, GeometryError, ShapeError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from ..model import attitude
from ..model.geometry import PARAMETER_NAMES, Geometry
from ..model.symbolic import axis_expressions

__all__ = [
    "EXTENDED_PARAMETER_NAMES", "BASE_PARAMETER_NAMES", "PARAMETER_UNITS", "PARAMETER_INDEX",
    "nominal_parameters", "geometry_from_parameters", "extended_expressions", "tilt_expression", "axis_tilt",
    "ExtendedModel",
]

#: The Geometry's own parameters, the first five of the extended model.
BASE_PARAMETER_NAMES = PARAMETER_NAMES
EXTENDED_PARAMETER_NAMES = BASE_PARAMETER_NAMES + (
    "o2", "o3", "theta2", "theta3", "phi2", "phi3", "tilt_x", "tilt_y", "azimuth")
#: Unit of each extended parameter (SI).
PARAMETER_UNITS = dict(zip(EXTENDED_PARAMETER_NAMES, ("m",) * 7 + ("rad",) * 7))
#: Position of each extended parameter in a parameter vector.
PARAMETER_INDEX = {name: i for i, name in enumerate(EXTENDED_PARAMETER_NAMES)}
_NP = len(EXTENDED_PARAMETER_NAMES)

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
        if name not in PARAMETER_INDEX:
            raise GeometryError(f"unknown extended parameter {name!r}; known: {list(EXTENDED_PARAMETER_NAMES)}")
        p[PARAMETER_INDEX[name]] = float(value)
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


def extended_expressions(u, w, p) -> dict:
    """CasADi expressions of the extended model at a true chart point, closure unknowns and parameters.

    Parameters
    ----------
    u : casadi.SX or casadi.DM, shape (2,)
        Chart point (n_x, n_y) of the true propeller axis (dimensionless).
    w : casadi.SX, shape (4,)
        Loop-closure unknowns: the platform twist psi [rad] and the origin (x_o, y_o, z_o) [m].
    p : casadi.SX, shape (14,)
        Extended parameters in the order of :data:`EXTENDED_PARAMETER_NAMES` (m, rad).

    Returns
    -------
    dict
        ``closure`` (4,): loop-closure residuals (three of S_i off its joint's plane [m], one
        |R1 S1|^2 - l1^2 [m^2]), zero when ``w`` solves the closure; ``strokes`` (2,): encoder
        readings [m]; ``margins`` (3,): bar closure margins [m^2] (>= 0 when the bars reach);
        ``sensor`` (3,): the axis the tilt sensor reports; ``rotation`` (3, 3); ``origin`` (3,)
        [m]; ``S``, ``P`` (3, 3): platform and bulkhead joints (columns) [m]; ``slider_z`` (2,)
        [m]; ``w0`` (4,): the closed-form start (psi = 0 and the symmetric model's origin).
    """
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


def tilt_expression(n):
    """Equal-angle tilt vector beta (cos alpha, sin alpha) of a unit axis, smooth at the pole.

    Parameters
    ----------
    n : casadi.SX or casadi.MX, shape (3,)
        Unit axis (dimensionless).

    Returns
    -------
    casadi.SX or casadi.MX, shape (2,)
        The tilt vector [rad], differentiable everywhere on the upper hemisphere.
    """
    rho2 = n[0] ** 2 + n[1] ** 2
    rho = ca.sqrt(rho2 + 1e-300)
    # beta / sin(beta) = atan2(rho, nz) / rho, replaced by its series near the pole (0/0 there).
    ratio = ca.if_else(rho2 > 1e-12, ca.atan2(rho, n[2]) / rho, (1 + rho2 / 6) / n[2])
    return ratio * n[:2]


def axis_tilt(n) -> np.ndarray:
    """Equal-angle tilt vector of unit axes, numerically (the value of :func:`tilt_expression`).

    Parameters
    ----------
    n : array_like, shape (..., 3)
        Unit axes (dimensionless).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        Tilt vectors beta (cos alpha, sin alpha) [rad].
    """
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
        e = extended_expressions(u, w, p)
        self._expr_fn = ca.Function("extended", [u, w, p],
                                    [e["closure"], e["strokes"], e["margins"], e["sensor"], e["w0"]])
        self._pose_fn = ca.Function("extended_pose", [u, w, p],
                                    [e["rotation"], e["origin"], e["S"], e["P"], e["slider_z"]])
        # A Newton step may leave the bars' closure domain (a sqrt of a negative margin): CasADi then
        # prints a warning per NaN before the step is cut back, or the failure becomes an error here
        opts = {"abstol": 1e-14, "max_iter": 50, "error_on_fail": True, "show_eval_warnings": False}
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
        ex = extended_expressions(x[:2], x[2:], p)
        H = ca.Function("H", [x, ca.vertcat(dt, p)], [ca.vertcat(ex["closure"], ex["strokes"] - dt)])
        fk_rf = ca.rootfinder("fk_closure", "newton", H, opts)
        D = ca.MX.sym("d", 2)
        X0 = ca.MX.sym("x0", 6)
        X = fk_rf(X0, ca.vertcat(D, Pm))
        _, _, _, hs, _ = self._expr_fn(X[:2], X[2:], Pm)
        self._fk = ca.Function("ext_fk", [X0, D, Pm], [X[:2], hs, X[2:]])
        self._fk_jac = ca.Function("ext_fk_jac", [X0, D, Pm],
                                   [ca.jacobian(X[:2], Pm), ca.jacobian(hs, Pm), ca.jacobian(tilt_expression(hs), Pm)])

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def check_parameters(p) -> np.ndarray:
        """An extended parameter vector as floats, refused when it is not a buildable mechanism.

        Parameters
        ----------
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).

        Returns
        -------
        numpy.ndarray, shape (14,)
            ``p`` as float64.

        Raises
        ------
        ShapeError
            If ``p`` is not (14,).
        GeometryError
            If ``p`` is non-finite, a length is <= 0 or the sensor tilt has norm >= 1.
        """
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
        p = self.check_parameters(p)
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
        p = self.check_parameters(p)
        n = flat.shape[0]
        Ju, Jp, Hu, Hp = self._call(self._ik_jac, flat.T, p)
        return (self._cols(Ju, n, 2, 2).reshape(*shape, 2, 2), self._cols(Jp, n, 2, _NP).reshape(*shape, 2, _NP),
                self._cols(Hu, n, 3, 2).reshape(*shape, 3, 2), self._cols(Hp, n, 3, _NP).reshape(*shape, 3, _NP))

    def closure_unknowns(self, u, p) -> np.ndarray:
        """The loop-closure unknowns at true chart points: the twist and origin the closure solve finds.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points of the true axis.
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).

        Returns
        -------
        numpy.ndarray, shape (..., 4)
            Platform twist psi [rad] and origin (x_o, y_o, z_o) [m] (the ``w`` of
            :func:`extended_expressions`).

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
        p = self.check_parameters(p)
        _, _, w, _ = self._call(self._ik, flat.T, p)
        return np.asarray(w).T.reshape(*shape, 4)

    def start_state(self, strokes, p, guess=None) -> np.ndarray:
        """Where the forward solve at encoder strokes starts: chart point, twist and origin.

        Parameters
        ----------
        strokes : array_like, shape (..., 2)
            Encoder readings (d2, d3) [m].
        p : array_like, shape (14,)
            Extended parameter vector, SI (see :func:`nominal_parameters`).
        guess : array_like, shape (2,) or (..., 2), optional
            Chart points to start from; default: the nominal-geometry :meth:`Mechanism.forward`
            of the strokes less the zero offsets.

        Returns
        -------
        numpy.ndarray, shape (..., 6)
            The chart point u (2), the twist psi = 0 [rad] and the closed-form origin [m] of
            :func:`extended_expressions` at u (the unknowns ``x`` of :meth:`forward`).

        Raises
        ------
        WorkspaceError
            If the strokes are not finite or (without ``guess``) not reachable.
        ShapeError
            If ``p`` is not (14,) or the points do not end in a dimension of 2.
        GeometryError
            If ``p`` is non-physical (non-finite, a length <= 0, a sensor tilt of norm >= 1).
        """
        flat, shape = self._points("strokes", strokes)
        p = self.check_parameters(p)
        return self._start(flat, p, guess).T.reshape(*shape, 6)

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
        p = self.check_parameters(p)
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
        p = self.check_parameters(p)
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
        p = self.check_parameters(p)
        _, _, w, _ = self._call(self._ik, u, p)
        rot, org, S, P, z = self._pose_fn(u, w, p)
        return {"rotation": np.asarray(rot), "origin": np.asarray(org).ravel(), "S": np.asarray(S),
                "P": np.asarray(P), "slider_z": np.asarray(z).ravel(), "twist": float(np.asarray(w)[0, 0])}

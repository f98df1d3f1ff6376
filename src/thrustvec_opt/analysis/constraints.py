"""Named workspace constraints g(u) >= 0 of the real device, as exact CasADi expressions.

Every constraint is a smooth (or piecewise-smooth, see below) CasADi SX expression of the
non-singular axis chart u = (n_x, n_y) (:mod:`thrustvec_opt.model.symbolic`), built from
:func:`thrustvec_opt.model.symbolic.axis_expressions`, so exact derivatives come from CasADi's AD and
the expressions can be embedded into other NLPs (the planner, design optimisation).

Units of g (chosen so that one unit of every constraint is a comparable physical distance
to the limit; ``margin`` takes the minimum over these mixed units, so compare signs, not sizes,
across groups):

=====================  ==========================================================  ========
group / names          g                                                           unit
=====================  ==========================================================  ========
``assembly_bar{i}``    (l_i^2 - h_i^2) / (2 l_i) - assembly_margin; h_i the bar's   m
                       horizontal offset. Equals l_i - h_i to first order at the
                       closure limit h_i = l_i, and is polynomial (smooth) in u.
``stroke_min_d{i}``    d_i - stroke_min                                            m
``stroke_max_d{i}``    stroke_max - d_i                                            m
``cone_S{i}``          (cos theta_i - cos L) / sin L, theta_i the angle between     rad
                       bar i and its joint housing's axis, L = cone_limit. Equals
                       L - theta_i to first order at the limit; smooth through
                       theta_i = 0 (an angle itself has a kink there).
``clearance_*``        dist(segment a, segment b) - (radius_a + radius_b +          m
                       clearance): bar i vs each platform body (capsules) and
                       bar vs bar.
``singularity``        mu(u) - singularity_margin, mu the normalised measure of     1
                       :func:`thrustvec_opt.analysis.singularity.measure_expression`
``paper_s5``           the paper's Section-5 criterion with z = bulkhead normal     rad
                       e_z: (n_z - c_1) / sqrt(1 - c_1^2), c_1 = (S1R1 . e_z) / l1.
                       Zero exactly where (S1R1 . e_z)/l1 = cos beta; equals
                       theta_1 - beta to first order (theta_1 = angle of bar 1
                       from e_z).
``paper_s5_spindle``   the same with z = the spindle axis n (the platform normal):  rad
                       (n_z - c_n) / sqrt(1 - c_n^2), c_n = (S1R1 . n) / l1.
=====================  ==========================================================  ========

Smoothness. The segment-segment distance is computed with the exact clamped closest-point
construction (Ericson, *Real-Time Collision Detection*, 5.1.9). The squared distance is the
minimum of a smooth function over [0, 1]^2, hence C1 wherever the minimiser is unique
(Danskin's theorem), i.e. everywhere except when the two segments are parallel with
overlapping projections (there the value is still exact and Lipschitz, but the derivative may
jump). ``paper_s5`` is non-smooth only where bar 1 is vertical, ``paper_s5_spindle`` only where
bar 1 is parallel to the spindle, and ``singularity`` where mu = 0 (|det| kink); none of these
points is feasible for the constraint in question.

Beyond the closure limit of a bar the kinematics (square roots) are undefined: there the
``assembly_*`` constraints stay finite and negative, while the others evaluate to NaN in the
raw expressions; :meth:`ConstraintSet.evaluate_chart` returns ``-inf`` (violated) for them.

Symbolic geometry (design optimisation). :func:`parametric_expressions` builds the same
constraints with the geometry (l1, l2, l3, r, R, stroke_min, stroke_max) given as CasADi SX,
so IPOPT gets exact derivatives with respect to the design too. The default housing axes are
then derived symbolically (:func:`home_bar_directions_expression`), so they move with the
geometry exactly as :class:`ConstraintSet` re-derives them numerically for each geometry.

Joint housing axes (cone limit): by default each bar's direction at the home pose in the
platform frame, derived for each geometry (why: :mod:`thrustvec_opt.analysis.device_limits`).
"""
from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from ..errors import DeviceLimitsError, HomeInfeasibleError, InputError, InputTypeError, ShapeError, renamed
from ..model import attitude
from ..model.attitude import real_array
from ..model.geometry import AXES, Geometry, geometry_of
from ..model.symbolic import axis_expressions, chart_axis

# re-exported: DeviceLimits and its names were defined here (thrustvec_opt.constraints of the flat layout)
from .device_limits import DEFAULT_BODIES, GROUPS, Capsule, DeviceLimits, constraint_names
from .singularity_measure import measure_expression

__all__ = [
    "Capsule", "DeviceLimits", "ConstraintSet", "default_constraints", "constraint_names",
    "DeviceLimitsError", "HomeInfeasibleError", "GROUPS", "DEFAULT_BODIES", "PARAMETER_KEYS", "geometry_values",
    "home_bar_directions_expression", "parametric_expressions", "margins_function", "MARGIN_PARAMETERS",
]


def _segment_distance(p1, q1, p2, q2):
    """Exact distance [m] between segments p1-q1 and p2-q2 (CasADi SX 3-vectors).

    Ericson's clamped closest-point construction; C1 except for parallel overlapping segments.
    """
    d1 = q1 - p1
    d2 = q2 - p2
    rr = p1 - p2
    a = ca.dot(d1, d1)
    e = ca.dot(d2, d2)
    f = ca.dot(d2, rr)
    b = ca.dot(d1, d2)
    c = ca.dot(d1, rr)
    denom = a * e - b * b
    # For (nearly) parallel segments any s is a valid start; the relative floor keeps the
    # division finite (and its derivative) without changing non-parallel results.
    s = ca.fmin(ca.fmax((b * f - c * e) / ca.fmax(denom, 1e-12 * a * e), 0), 1)
    t = (b * s + f) / e
    s_lo = ca.fmin(ca.fmax(-c / a, 0), 1)
    s_hi = ca.fmin(ca.fmax((b - c) / a, 0), 1)
    s = ca.if_else(t < 0, s_lo, ca.if_else(t > 1, s_hi, s))
    t = ca.fmin(ca.fmax(t, 0), 1)
    diff = (p1 + s * d1) - (p2 + t * d2)
    return ca.sqrt(ca.dot(diff, diff))


#: Keys of a parameter mapping accepted by :func:`parametric_expressions` (Geometry fields).
PARAMETER_KEYS = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max")


def geometry_values(geometry: Geometry) -> dict:
    """The numeric :data:`PARAMETER_KEYS` of ``geometry`` as a dict (metres).

    Parameters
    ----------
    geometry : Geometry
        The geometry.

    Returns
    -------
    dict
        ``l1, l2, l3, r, R, stroke_min, stroke_max`` -> float [m].

    Raises
    ------
    InputTypeError
        If ``geometry`` is not a Geometry.
    """
    if not isinstance(geometry, Geometry):
        raise InputTypeError(f"geometry must be a thrustvec_opt.Geometry, got {type(geometry).__name__}")
    return {k: getattr(geometry, k) for k in PARAMETER_KEYS}


def home_bar_directions_expression(params) -> list:
    """Unit bar directions S_i -> R_i at home, in the platform frame (T = I at home).

    Derived from :func:`~thrustvec_opt.model.symbolic.axis_expressions` at u = 0 (n = e_z), so
    they follow the geometry when it is a decision variable. |R_i - S_i| = l_i exactly.

    Parameters
    ----------
    params : sequence
        (l1, l2, l3, r, R) [m], floats or CasADi SX.

    Returns
    -------
    list of casadi.SX
        Three 3x1 unit vectors (dimensionless), one per bar.
    """
    zero = ca.SX(0)
    ex = axis_expressions(zero, zero, ca.SX(1), params)
    return [(ex["Rj"][:, i] - ex["S"][:, i]) / params[i] for i in range(3)]


def _build_expressions(u, geometry, limits: DeviceLimits, home_dirs=None) -> dict:
    """All constraint expressions (enabled or not) by name, as SX scalars of the chart u.

    ``geometry`` is a :class:`Geometry` or a mapping of :data:`PARAMETER_KEYS` to floats or
    CasADi SX (symbolic design parameters). ``home_dirs`` are the numeric home bar
    directions (platform frame); ``None`` derives them from the (possibly symbolic) geometry.
    """
    values = geometry_values(geometry) if isinstance(geometry, Geometry) else dict(geometry)
    missing = [k for k in PARAMETER_KEYS if k not in values]
    if missing:
        raise InputError(f"geometry parameters missing: {missing}; need {list(PARAMETER_KEYS)}")
    if limits.joint_axes is not None:
        axes = [ca.DM(a) for a in limits.joint_axes]
    elif home_dirs is not None:
        axes = [ca.DM(a) for a in home_dirs]
    else:
        axes = None
    bodies = [(b.name, ca.DM(b.start), ca.DM(b.end), b.radius) for b in limits.bodies]
    return _expressions(u, values, limits.assembly_margin, math.cos(limits.cone_limit), math.sin(limits.cone_limit),
                        axes, bodies, limits.bar_radius, limits.clearance, limits.singularity_margin)


def _expressions(u, values, assembly_margin, cos_cone, sin_cone, axes, bodies, bar_radius, clearance,
                 singularity_margin) -> dict:
    """The constraint expressions of :func:`_build_expressions` from its numbers, each a float or SX.

    The one construction of the constraints: numeric (:class:`ConstraintSet`) or with every
    number an input (:func:`margins_function`, the compiled workspace check). ``axes``: three
    3x1 housing axes or None (the home bar directions of ``values``); ``bodies``: (name,
    start 3x1, end 3x1, radius) per platform body [m].
    """
    params = tuple(values[k] for k in ("l1", "l2", "l3", "r", "R"))
    lengths = params[:3]
    nx, ny, nz = chart_axis(u)
    ex = axis_expressions(nx, ny, nz, params)
    T, S, Rj, d, m = ex["rotation"], ex["S"], ex["Rj"], ex["strokes"], ex["margins"]
    origin = ex["origin"]
    n = ex["axis"]
    g = {}
    for i in range(3):
        g[f"assembly_bar{i + 1}"] = m[i] / (2 * lengths[i]) - assembly_margin
    for k, di in enumerate(AXES):
        g[f"stroke_min_{di}"] = d[k] - values["stroke_min"]
        g[f"stroke_max_{di}"] = values["stroke_max"] - d[k]
    if axes is None:
        axes = home_bar_directions_expression(params)
    bars = []
    for i in range(3):
        bar = Rj[:, i] - S[:, i]  # S_i -> R_i, length l_i exactly
        bars.append((S[:, i], Rj[:, i]))
        housing = ca.mtimes(T, axes[i])
        cos_theta = ca.dot(bar, housing) / lengths[i]
        g[f"cone_S{i + 1}"] = (cos_theta - cos_cone) / sin_cone
    for i in range(3):
        for name, start, end, radius in bodies:
            p = ca.mtimes(T, start) + origin
            q = ca.mtimes(T, end) + origin
            dist = _segment_distance(bars[i][0], bars[i][1], p, q)
            g[f"clearance_bar{i + 1}_{name}"] = dist - (bar_radius + radius + clearance)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        dist = _segment_distance(bars[i][0], bars[i][1], bars[j][0], bars[j][1])
        g[f"clearance_bar{i + 1}_bar{j + 1}"] = dist - (2 * bar_radius + clearance)
    g["singularity"] = measure_expression(u, params) - singularity_margin
    bar1 = Rj[:, 0] - S[:, 0]
    c1 = bar1[2] / lengths[0]
    g["paper_s5"] = (nz - c1) / ca.sqrt(1 - c1**2)
    cn = ca.dot(bar1, n) / lengths[0]
    g["paper_s5_spindle"] = (nz - cn) / ca.sqrt(1 - cn**2)
    return g


#: Leading entries of the parameter vector of :func:`margins_function` (then 7 per body:
#: start (3), end (3), radius [m]).
MARGIN_PARAMETERS = (*PARAMETER_KEYS, "assembly_margin", "cos_cone_limit", "sin_cone_limit",
                     *(f"axis{i}_{c}" for i in (1, 2, 3) for c in "xyz"), "bar_radius", "clearance",
                     "singularity_margin")


@functools.lru_cache(maxsize=4)
def margins_function(bodies: int) -> ca.Function:
    """Every constraint of :func:`constraint_names` (``include_disabled``) with all its numbers as inputs.

    The kernel of the compiled workspace check (:mod:`thrustvec_opt.planning.workspace`): the
    expressions of :class:`ConstraintSet`, with the geometry and the :class:`DeviceLimits`
    numbers an input instead of constants, so that one compiled library serves every geometry
    and every set of limits with the same number of platform bodies.

    Parameters
    ----------
    bodies : int
        Number of platform bodies (``len(DeviceLimits.bodies)``), >= 0.

    Returns
    -------
    casadi.Function
        ``margins(u, q) -> (m, d, g)``: u the chart point (2x1, dimensionless), q the numbers of
        :data:`MARGIN_PARAMETERS` then 7 per body (:meth:`ConstraintSet.margin_parameters`);
        m the closure margins of the three bars [m^2], d the strokes (d2, d3) [m], g every
        constraint in the order of ``constraint_names(limits, include_disabled=True)`` (units
        per name: see the module docstring; NaN where the kinematics are undefined).
    """
    u = ca.SX.sym("u", 2)
    nq = len(MARGIN_PARAMETERS) + 7 * int(bodies)
    q = ca.SX.sym("q", nq)
    values = {k: q[i] for i, k in enumerate(PARAMETER_KEYS)}
    b0 = len(MARGIN_PARAMETERS)
    axes = [q[10 + 3 * i:13 + 3 * i] for i in range(3)]
    bods = [(f"body{j}", q[b0 + 7 * j:b0 + 7 * j + 3], q[b0 + 7 * j + 3:b0 + 7 * j + 6], q[b0 + 7 * j + 6])
            for j in range(int(bodies))]
    g = _expressions(u, values, q[7], q[8], q[9], axes, bods, q[19], q[20], q[21])
    params = [q[i] for i in range(5)]
    ex = axis_expressions(*chart_axis(u), params)
    return ca.Function("margins", [u, q], [ex["margins"], ex["strokes"], ca.vertcat(*g.values())],
                       ["u", "q"], ["m", "d", "g"], {"cse": True})


def parametric_expressions(u, values, limits: DeviceLimits | None = None) -> ca.SX:
    """The enabled constraints of ``limits`` as an SX k-vector of chart point and geometry.

    With numeric ``values`` the result equals :meth:`ConstraintSet.expressions` (to rounding).

    Parameters
    ----------
    u : casadi.SX
        2x1 chart point u = (n_x, n_y) (any SX expression, e.g. of other decision variables).
    values : mapping
        :data:`PARAMETER_KEYS` -> float or casadi.SX: bar lengths, radii and stroke range [m].
        Symbolic entries make the constraints differentiable with respect to the geometry
        (design optimisation); the joint-housing axes (when ``limits.joint_axes`` is None)
        are the home bar directions of that same symbolic geometry.
    limits : DeviceLimits, optional
        Numeric constraint parameters (default :class:`DeviceLimits`); its enabled names give
        the order of the result (:func:`constraint_names`). Units per name: see the module
        docstring.

    Returns
    -------
    casadi.SX, shape (k, 1)
        g(u, values), the constraints g >= 0 in the order of :func:`constraint_names`.

    Raises
    ------
    ShapeError
        If ``u`` is not a 2x1 casadi.SX.
    InputTypeError
        If ``limits`` is not a DeviceLimits.
    InputError
        If ``values`` has an unknown key or misses one of :data:`PARAMETER_KEYS`.
    """
    if not isinstance(u, ca.SX) or u.shape != (2, 1):
        raise ShapeError(f"u must be a 2x1 casadi.SX, got {type(u).__name__} {getattr(u, 'shape', '')}")
    limits = limits if limits is not None else DeviceLimits()
    if not isinstance(limits, DeviceLimits):
        raise InputTypeError(f"limits must be a DeviceLimits, got {type(limits).__name__}")
    unknown = sorted(set(values) - set(PARAMETER_KEYS))
    if unknown:
        raise InputError(f"unknown geometry parameter(s) {unknown}; known: {list(PARAMETER_KEYS)}")
    allg = _build_expressions(u, values, limits)
    return ca.vertcat(*[allg[n] for n in constraint_names(limits)])


def _home_bar_directions(geometry: Geometry):
    """Unit directions S_i -> R_i at home in the platform frame (T = I at home), as floats.

    The numbers of :func:`home_bar_directions_expression` (no Mechanism, no compiled function).
    """
    params = [float(getattr(geometry, k)) for k in ("l1", "l2", "l3", "r", "R")]
    dirs = home_bar_directions_expression(params)
    return tuple(tuple(float(c) for c in np.asarray(ca.evalf(d)).ravel()) for d in dirs)


class ConstraintSet:
    """The enabled constraints g(u) >= 0 of one (geometry, limits) pair, compiled once.

    Parameters
    ----------
    geometry : Geometry
        The geometry.
    limits : DeviceLimits, optional
        Constraint parameters; default :class:`DeviceLimits`.

    Attributes
    ----------
    geometry : Geometry
        As given.
    limits : DeviceLimits
        As given (or the default).
    names : tuple[str, ...]
        Names of the enabled constraints, the order of every k-vector below.
    function_chart : casadi.Function
        ``g(u)``: u (2x1) -> g (k x 1), units per name (see the module docstring).
    jacobian_chart : casadi.Function
        ``dg/du``: u (2x1) -> (k x 2).

    Raises
    ------
    InputTypeError
        If ``geometry`` is not a Geometry or ``limits`` not a DeviceLimits.
    """

    def __init__(self, geometry: Geometry, limits: DeviceLimits | None = None):
        if not isinstance(geometry, Geometry):
            raise InputTypeError(f"geometry must be a thrustvec_opt.Geometry, got {type(geometry).__name__}")
        limits = limits if limits is not None else DeviceLimits()
        if not isinstance(limits, DeviceLimits):
            raise InputTypeError(f"limits must be a DeviceLimits, got {type(limits).__name__}")
        self.geometry = geometry
        self.limits = limits
        self.names = constraint_names(limits)
        self._home_dirs = _home_bar_directions(geometry)
        u = ca.SX.sym("u", 2)
        allg = _build_expressions(u, geometry, limits, self._home_dirs)
        g = ca.vertcat(*[allg[n] for n in self.names])
        self._u_sym, self._g_sym = u, g
        self.function_chart = ca.Function("constraints_chart", [u], [g], ["u"], ["g"])
        self.jacobian_chart = ca.Function("constraints_jac_chart", [u], [ca.jacobian(g, u)], ["u"], ["dg_du"])

    def __repr__(self) -> str:
        return f"ConstraintSet({self.geometry.name}, {len(self.names)} constraints)"

    def margin_parameters(self) -> np.ndarray:
        """The numbers of this set as the parameter vector of :func:`margins_function`.

        Returns
        -------
        numpy.ndarray, shape (22 + 7 * len(limits.bodies),)
            :data:`MARGIN_PARAMETERS` (geometry [m], assembly margin [m], cosine and sine of the
            cone limit, housing axes, bar radius [m], clearance [m], singularity margin), then per
            body its start and end [m] and radius [m].
        """
        lim, gv = self.limits, geometry_values(self.geometry)
        axes = lim.joint_axes if lim.joint_axes is not None else self._home_dirs
        q = [gv[k] for k in PARAMETER_KEYS]
        q += [lim.assembly_margin, math.cos(lim.cone_limit), math.sin(lim.cone_limit)]
        q += [float(c) for a in axes for c in np.asarray(a, dtype=float).ravel()]
        q += [lim.bar_radius, lim.clearance, lim.singularity_margin]
        for b in lim.bodies:
            q += [*b.start, *b.end, b.radius]
        return np.asarray(q, dtype=float)


    def __reduce__(self):
        # CasADi SX graphs do not pickle on their own; the set is rebuilt from its two inputs
        return (ConstraintSet, (self.geometry, self.limits))

    def expressions(self, u_sym) -> ca.SX:
        """The k-vector of enabled constraints as CasADi SX of a 2x1 SX chart point ``u_sym``.

        For embedding into other NLPs (``g >= 0`` there).

        Parameters
        ----------
        u_sym : casadi.SX
            2x1 chart point; any SX expression (for example u of another decision variable).

        Returns
        -------
        casadi.SX, shape (k, 1)
            The constraints, order :attr:`names`; units per name: see the module docstring (m, rad or 1).

        Raises
        ------
        ShapeError
            If ``u_sym`` is not a 2x1 casadi.SX.
        """
        if not isinstance(u_sym, ca.SX) or u_sym.shape != (2, 1):
            raise ShapeError(f"u_sym must be a 2x1 casadi.SX, got {type(u_sym).__name__} {getattr(u_sym, 'shape', '')}")
        return ca.substitute(self._g_sym, self._u_sym, u_sym)

    # ------------------------------------------------------------------ numeric evaluation
    def evaluate_chart(self, u) -> np.ndarray:
        """Constraint values g at chart points u = (n_x, n_y).

        Where a bar cannot close, constraints whose kinematics are undefined there are
        returned as ``-inf`` (violated); the ``assembly_*`` entries stay finite.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (dimensionless), |u| < 1.

        Returns
        -------
        numpy.ndarray, shape (..., k)
            g, order :attr:`names`; units per name: see the module docstring (m, rad or 1).

        Raises
        ------
        InputTypeError
            If ``u`` is not real numbers.
        ShapeError
            If the last dimension of ``u`` is not 2.
        WorkspaceError
            If ``u`` is not finite or some |u| >= 1.
        """
        u = real_array("chart points u", u).astype(float, copy=False)
        if u.shape[-1:] != (2,):
            raise ShapeError(f"chart points must have a last dimension of 2, got shape {u.shape}")
        attitude.chart_to_axis(u)  # rejects non-finite points and |u| >= 1
        flat = np.ascontiguousarray(u).reshape(-1, 2)
        g = np.asarray(self.function_chart(flat.T)).T
        g = np.where(np.isnan(g), -np.inf, g)
        return g.reshape(*u.shape[:-1], len(self.names))

    def evaluate(self, alpha, beta) -> np.ndarray:
        """Constraint values g at attitudes (alpha, beta) (broadcast); |beta| < 90 deg.

        Parameters
        ----------
        alpha, beta : array_like
            Precession and nutation [rad], broadcastable.

        Returns
        -------
        numpy.ndarray, shape (..., k)
            g, order :attr:`names`; units per name: see the module docstring (m, rad or 1).

        Raises
        ------
        WorkspaceError
            If an angle is not finite or |beta| >= 90 deg.
        """
        return self.evaluate_chart(attitude.euler_to_chart(alpha, beta))

    def margin(self, alpha, beta) -> np.ndarray:
        """Smallest constraint value min_k g_k at (alpha, beta).

        Parameters
        ----------
        alpha, beta : array_like
            Precession and nutation [rad], broadcastable; |beta| < 90 deg.

        Returns
        -------
        numpy.ndarray, shape broadcast(alpha, beta).shape
            min_k g_k in mixed units (m, rad, 1): its sign is meaningful (>= 0 feasible), not its size.

        Raises
        ------
        WorkspaceError
            As :meth:`evaluate`.
        """
        return np.min(self.evaluate(alpha, beta), axis=-1)

    def active(self, alpha, beta) -> np.ndarray:
        """Name of the binding (smallest) constraint at (alpha, beta).

        Parameters
        ----------
        alpha, beta : array_like
            Precession and nutation [rad], broadcastable; |beta| < 90 deg.

        Returns
        -------
        numpy.ndarray of str (object dtype), shape broadcast(alpha, beta).shape
            Entries of :attr:`names`.

        Raises
        ------
        WorkspaceError
            As :meth:`evaluate`.
        """
        idx = np.argmin(self.evaluate(alpha, beta), axis=-1)
        return np.asarray(self.names, dtype=object)[idx]

    def margin_chart(self, u) -> np.ndarray:
        """Smallest constraint value min_k g_k at chart points u.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (dimensionless), |u| < 1.

        Returns
        -------
        numpy.ndarray, shape (...)
            min_k g_k in mixed units (sign meaningful, see :meth:`margin`).

        Raises
        ------
        WorkspaceError
            As :meth:`evaluate_chart`.
        """
        return np.min(self.evaluate_chart(u), axis=-1)

    def active_chart(self, u) -> np.ndarray:
        """Name of the binding (smallest) constraint at chart points u.

        Parameters
        ----------
        u : array_like, shape (..., 2)
            Chart points (dimensionless), |u| < 1.

        Returns
        -------
        numpy.ndarray of str (object dtype), shape (...)
            Entries of :attr:`names`.

        Raises
        ------
        WorkspaceError
            As :meth:`evaluate_chart`.
        """
        idx = np.argmin(self.evaluate_chart(u), axis=-1)
        return np.asarray(self.names, dtype=object)[idx]

    def check_home(self) -> None:
        """Check that the home pose satisfies every enabled constraint.

        Raises
        ------
        HomeInfeasibleError
            If some g < 0 (or NaN) at u = 0; names the most violated constraint and its value.
        """
        g = self.evaluate_chart(np.zeros(2))
        bad = np.flatnonzero(~(g >= 0.0))
        if bad.size:
            k = int(bad[np.argmin(g[bad])])
            raise HomeInfeasibleError(
                f"the home pose (beta = 0) of geometry {self.geometry.name!r} violates constraint "
                f"{self.names[k]!r}: g = {g[k]:.6g} < 0 (see thrustvec_opt.analysis.constraints for its unit)",
                constraint=self.names[k], value=float(g[k]))


@functools.lru_cache(maxsize=32)
def _cached(geometry: Geometry, limits: DeviceLimits) -> ConstraintSet:
    return ConstraintSet(geometry, limits)


def default_constraints(geometry: Geometry, limits: DeviceLimits | None = None, *,
                        check_home: bool = True) -> ConstraintSet:
    """The (cached) :class:`ConstraintSet` of ``geometry`` and ``limits`` (default limits).

    Parameters
    ----------
    geometry : Geometry or Mechanism
        The device (a Mechanism's geometry is used).
    limits : DeviceLimits, optional
        Constraint parameters; default :class:`DeviceLimits`.
    check_home : bool, optional
        Check that the home pose is feasible (default True).

    Returns
    -------
    ConstraintSet
        Shared between calls with equal arguments (an LRU cache of 32).

    Raises
    ------
    InputTypeError
        If ``geometry`` is neither a Geometry nor a Mechanism.
    HomeInfeasibleError
        With ``check_home``, naming the first enabled constraint that the home pose violates.
    """
    geometry = geometry_of(geometry)
    cs = _cached(geometry, limits if limits is not None else DeviceLimits())
    if check_home:
        cs.check_home()
    return cs


# The old name stays importable for one release; it said less about which limits it meant.
__getattr__ = renamed(__name__, LimitsError=DeviceLimitsError)

"""CasADi expressions of the closed-form kinematics, built once and compiled to Functions.

The primary description of the attitude is the propeller axis n = T e_z. The platform rotation
of the RS+2PRS mechanism has zero twist (the paper's gamma = -alpha), i.e. it is the rotation
that carries e_z to n along the great circle, and with w = e_z x n = (-n_y, n_x, 0)::

    T = I + [w]x + [w]x^2 / (1 + n_z)             (Rodrigues, no division by sin(beta))

so every quantity is an algebraic function of the axis chart u = (n_x, n_y), smooth through
the home pose. The Euler description (alpha, beta) of the paper is obtained by substituting
n = (cos a sin b, sin a sin b, cos b); it is singular at beta = 0 only because alpha is.

Platform origin (paper eqs. 9, 10, rewritten with (1 - cos b) / sin^2 b = 1 / (1 + cos b))::

    x_o = -(r/2) (n_x^2 - n_y^2) / (1 + n_z),   y_o = r n_x n_y / (1 + n_z)

z_o closes bar 1 with S1 below R1 (paper eq. 12); each slider joint R_i sits on the vertical
line through P_i, at distance l_i from S_i and on the bulkhead side of S_i (paper Section 4).
The stroke d_i is the slider's travel from its home position, positive towards -z, which is
the sign of the paper's formula d = M2P2 - sqrt(l2^2 - M2S2^2) and of its Table 1.

The three "closure margins" l_i^2 - (horizontal offset)^2 are the square-root arguments; a
negative margin means the bar cannot close (the attitude is not reachable).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

__all__ = ["axis_expressions", "KinematicFunctions", "build_functions", "BRANCHES", "PARAMETER_SYMBOLS",
           "FK_UNREACHABLE_RESIDUAL", "FK_HALVINGS"]

#: A Newton solve that stalls with a larger stroke residual [m] is reported as unreachable
#: (:meth:`Mechanism.forward <thrustvec_opt.kinematics.mechanism.Mechanism.forward>` and the generated C).
FK_UNREACHABLE_RESIDUAL = 1e-7
#: Step halvings tried per Newton iteration (the C code uses the same number). A point whose
#: Newton step must be cut below 2**-FK_HALVINGS to lower the residual has stalled: the linear
#: model has lost its meaning there (Newton sits at a fold of the stroke map, where det J changes
#: sign, or on the closure boundary). Unreachable strokes stall within a few iterations this way
#: instead of creeping along a fold until the budget runs out, so that the verdict (stalled far
#: from the target = unreachable) does not depend on ``max_iter`` or on rounding differences
#: between the CasADi VM and the compiled C loop.
FK_HALVINGS = 10

#: Human-readable names of the three closure branches, in margin order.
BRANCHES = ("bar 1 (R1-S1)", "bar 2 (P2-R2-S2)", "bar 3 (P3-R3-S3)")

_C120 = -0.5
_S120 = 3.0**0.5 / 2.0
# Unit vectors of joints 1, 2, 3 at 0, 120, 240 deg (platform and bulkhead share them).
_DIRS = ((1.0, 0.0), (_C120, _S120), (_C120, -_S120))


def _skew(w):
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]),
        ca.horzcat(w[2], 0, -w[0]),
        ca.horzcat(-w[1], w[0], 0),
    )


def axis_expressions(nx, ny, nz, params) -> dict:
    """Symbolic pose of the mechanism for a propeller axis n = (nx, ny, nz).

    Parameters
    ----------
    nx, ny, nz : casadi.SX
        Components of the unit propeller axis in the bulkhead frame (nz > -1).
    params : sequence
        (l1, l2, l3, r, R) in metres, floats or CasADi symbols (for calibration and design).

    Returns
    -------
    dict of casadi.SX
        ``rotation`` (3x3), ``origin`` (3x1) [m], ``S`` (3x3, column i = joint S_i) [m],
        ``Rj`` (3x3, column i = bulkhead-side joint of bar i) [m], ``strokes`` (2x1) [m],
        ``margins`` (3x1) [m^2], ``axis`` (3x1).
    """
    l1, l2, l3, r, R = params
    lengths = (l1, l2, l3)
    w = ca.vertcat(-ny, nx, 0)
    W = _skew(w)
    T = ca.SX.eye(3) + W + ca.mtimes(W, W) / (1 + nz)
    xo = -(r / 2) * (nx**2 - ny**2) / (1 + nz)
    yo = r * nx * ny / (1 + nz)

    plat = [ca.mtimes(T, ca.vertcat(r * c, r * s, 0)) for c, s in _DIRS]
    # Bar 1 swings in the plane y = 0 about R1 = (R, 0, 0).
    a1 = plat[0][0] + xo - R
    m1 = l1**2 - a1**2
    s1z = -ca.sqrt(m1)
    zo = s1z - plat[0][2]
    origin = ca.vertcat(xo, yo, zo)
    S = [p + origin for p in plat]

    margins = [m1]
    slider_z = []
    z_home_1 = ca.sqrt(l1**2 - (R - r) ** 2)
    strokes = []
    for i in (1, 2):
        c, s = _DIRS[i]
        hx = S[i][0] - R * c
        hy = S[i][1] - R * s
        m = lengths[i] ** 2 - hx**2 - hy**2
        margins.append(m)
        z = S[i][2] + ca.sqrt(m)
        slider_z.append(z)
        z_home = ca.sqrt(lengths[i] ** 2 - (R - r) ** 2) - z_home_1
        strokes.append(z_home - z)

    Rj = ca.horzcat(
        ca.vertcat(R, 0, 0),
        ca.vertcat(R * _DIRS[1][0], R * _DIRS[1][1], slider_z[0]),
        ca.vertcat(R * _DIRS[2][0], R * _DIRS[2][1], slider_z[1]),
    )
    return {
        "rotation": T,
        "origin": origin,
        "S": ca.horzcat(*S),
        "Rj": Rj,
        "strokes": ca.vertcat(*strokes),
        "margins": ca.vertcat(*margins),
        "axis": ca.vertcat(nx, ny, nz),
    }


def euler_axis(alpha, beta):
    """Propeller axis of precession alpha and nutation beta, as CasADi expressions.

    Parameters
    ----------
    alpha, beta : casadi.SX or float
        Precession and nutation [rad].

    Returns
    -------
    tuple of casadi.SX
        (n_x, n_y, n_z) = (cos a sin b, sin a sin b, cos b), a unit vector.
    """
    return (ca.cos(alpha) * ca.sin(beta), ca.sin(alpha) * ca.sin(beta), ca.cos(beta))


def chart_axis(u):
    """Propeller axis of the chart point u = (n_x, n_y), |u| < 1, as CasADi expressions.

    Parameters
    ----------
    u : casadi.SX, shape (2,)
        Chart point (dimensionless).

    Returns
    -------
    tuple of casadi.SX
        (u_0, u_1, sqrt(1 - |u|^2)), a unit vector on the upper hemisphere.
    """
    return (u[0], u[1], ca.sqrt(1 - u[0] ** 2 - u[1] ** 2))


PARAMETER_SYMBOLS = ca.SX.sym("p", 5)


@dataclass(frozen=True)
class KinematicFunctions:
    """The compiled ``casadi.Function`` objects of one geometry.

    Every function accepts horizontally stacked inputs (1xN rows) and then evaluates N points.

    Parameters
    ----------
    ik_euler : casadi.Function
        ``ik_euler(alpha, beta) -> (strokes 2x1 [m], margins 3x1 [m^2])``, angles in rad.
    jac_euler : casadi.Function
        ``jac_euler(alpha, beta) -> d strokes / d(alpha, beta), 2x2 [m/rad]``.
    pose_euler : casadi.Function
        ``pose_euler(alpha, beta) -> (rotation, origin, S, Rj, strokes, margins, axis)``
        (see :func:`axis_expressions` for shapes and units).
    ik_chart : casadi.Function
        ``ik_chart(u) -> (strokes [m], margins [m^2])`` with u = (n_x, n_y).
    jac_chart : casadi.Function
        ``jac_chart(u) -> d strokes / d u, 2x2 [m]`` (u is dimensionless).
    pose_chart : casadi.Function
        ``pose_chart(u) -> (rotation, origin, S, Rj, strokes, margins, axis)``.
    """

    ik_euler: ca.Function
    jac_euler: ca.Function
    pose_euler: ca.Function
    ik_chart: ca.Function
    jac_chart: ca.Function
    pose_chart: ca.Function


POSE_OUTPUTS = ("rotation", "origin", "S", "Rj", "strokes", "margins", "axis")


def build_functions(params) -> KinematicFunctions:
    """Build and compile the kinematic Functions for numeric parameters.

    Parameters
    ----------
    params : sequence of float
        (l1, l2, l3, r, R) [m], the order of :data:`thrustvec_opt.model.geometry.PARAMETER_NAMES`.

    Returns
    -------
    KinematicFunctions
        The six Functions, in the Euler and in the chart description.
    """
    alpha = ca.SX.sym("alpha")
    beta = ca.SX.sym("beta")
    u = ca.SX.sym("u", 2)
    params = tuple(float(p) for p in params)
    ee = axis_expressions(*euler_axis(alpha, beta), params)
    ec = axis_expressions(*chart_axis(u), params)
    ab = ca.vertcat(alpha, beta)
    pose_e = [ee[k] for k in POSE_OUTPUTS]
    pose_c = [ec[k] for k in POSE_OUTPUTS]
    return KinematicFunctions(
        ik_euler=ca.Function("ik_euler", [alpha, beta], [ee["strokes"], ee["margins"]],
                             ["alpha", "beta"], ["strokes", "margins"]),
        jac_euler=ca.Function("jac_euler", [alpha, beta], [ca.jacobian(ee["strokes"], ab)],
                              ["alpha", "beta"], ["jacobian"]),
        pose_euler=ca.Function("pose_euler", [alpha, beta], pose_e, ["alpha", "beta"], list(POSE_OUTPUTS)),
        ik_chart=ca.Function("ik_chart", [u], [ec["strokes"], ec["margins"]], ["u"], ["strokes", "margins"]),
        jac_chart=ca.Function("jac_chart", [u], [ca.jacobian(ec["strokes"], u)], ["u"], ["jacobian"]),
        pose_chart=ca.Function("pose_chart", [u], pose_c, ["u"], list(POSE_OUTPUTS)),
    )

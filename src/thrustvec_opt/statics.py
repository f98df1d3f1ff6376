"""Actuator forces that hold the propeller against its thrust and reaction torque (virtual work).

The mechanism has two degrees of freedom, the axis chart u = (n_x, n_y). A virtual motion
du moves the strokes by dd = J_u du and the platform by the twist

    dc = (dc/du) du         (thrust application point c = o + h n, h along the axis)
    omega = sum_j vee(dT/du_j T^T) du_j

(all exact, from the CasADi expressions of :func:`thrustvec_opt.symbolic.axis_expressions`).
For a wrench on the platform of force F n at c and torque tau n, static equilibrium (zero
virtual work of all forces for every admissible virtual motion) reads

    f . J_u du + (F n . dc/du + tau n . Omega) du = 0   for all du
    =>  f = -J_u^-T Q,   Q_j = F n . dc/du_j + tau n . Omega_j.

Only the two components Q of the wrench that do work along the mechanism's two DOF reach the
actuators; the other four wrench components are carried by the bars and joints as constraint
forces (they do no virtual work). The thrust does work as the axis tilts because c moves
along n (the platform origin shifts, eqs. 9-12 of the paper) and the reaction torque does work
because the zero-twist rotation has a spin component omega . n = (cos beta - 1) d alpha.

Sign convention: f_i > 0 is a force on slider i in its +d direction (towards -z, away from
the bulkhead); F > 0 pushes the platform along +n (a propeller driving the vehicle forward
along the paper's +z); tau > 0 is a torque about +n on the platform. SI: N, N m, m.

Run ``python -m thrustvec_opt.statics`` for the workspace maxima quoted in the docs.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import attitude
from .errors import InputError, WorkspaceError
from .geometry import Geometry
from .kinematics import Mechanism
from .resources import check_samples
from .symbolic import axis_expressions

__all__ = ["ForceMap", "actuator_forces_chart", "actuator_forces", "generalized_forces_chart", "force_map"]


def _vee(M):
    return ca.vertcat(M[2, 1], M[0, 2], M[1, 0])


_CACHE: dict = {}


def _functions(geometry: Geometry) -> ca.Function:
    key = geometry.parameters
    if key not in _CACHE:
        u = ca.SX.sym("u", 2)
        h = ca.SX.sym("h")
        e = axis_expressions(u[0], u[1], ca.sqrt(1 - u[0] ** 2 - u[1] ** 2), geometry.parameters)
        T, n = e["rotation"], e["axis"]
        c = e["origin"] + h * n
        dc = ca.jacobian(c, u)
        omega = ca.horzcat(*[_vee(ca.mtimes(ca.jacobian(ca.vec(T), u[j]).reshape((3, 3)), T.T)) for j in range(2)])
        Ju = ca.jacobian(e["strokes"], u)
        _CACHE[key] = ca.Function("statics", [u, h], [Ju, dc, omega, n, e["margins"]],
                                  ["u", "h"], ["Ju", "dc", "omega", "n", "margins"])
    return _CACHE[key]


def _check_inputs(name, value):
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {value!r}")
    return arr


def generalized_forces_chart(u, geometry: Geometry | None = None, *, thrust=0.0, torque=0.0, offset=0.0):
    """(Q [..., 2], J_u [..., 2, 2]): the generalized force of the wrench in the chart u and the
    stroke Jacobian, for thrust [N] along n at ``offset`` [m] along the axis from the platform
    origin and ``torque`` [N m] about n."""
    g = geometry if geometry is not None else Geometry.paper()
    mech = Mechanism(g)
    u = np.asarray(u, dtype=float)
    mech.inverse_chart(u)  # raises WorkspaceError (named branch) when unreachable
    flat = np.ascontiguousarray(u).reshape(-1, 2)
    shape = u.shape[:-1]
    F = np.broadcast_to(_check_inputs("thrust", thrust), shape).ravel()
    tau = np.broadcast_to(_check_inputs("torque", torque), shape).ravel()
    h = float(_check_inputs("offset", offset))
    N = flat.shape[0]
    Ju, dc, om, n, _ = _functions(g)(flat.T, h)

    def unstack(m, r, c):
        return np.asarray(m).reshape(r, N, c).transpose(1, 0, 2)

    Ju = unstack(Ju, 2, 2)
    dc = unstack(dc, 3, 2)
    om = unstack(om, 3, 2)
    n = np.asarray(n).T
    Q = F[:, None] * np.einsum("ni,nij->nj", n, dc) + tau[:, None] * np.einsum("ni,nij->nj", n, om)
    return Q.reshape(*shape, 2), Ju.reshape(*shape, 2, 2)


def actuator_forces_chart(u, geometry: Geometry | None = None, *, thrust=0.0, torque=0.0, offset=0.0) -> np.ndarray:
    """Slider forces (f2, f3) [N], shape [..., 2], holding chart points u = (n_x, n_y) against a
    thrust [N] along the axis (applied ``offset`` [m] along it from the platform origin) and a
    reaction torque [N m] about it. Raises WorkspaceError at unreachable or singular points."""
    Q, Ju = generalized_forces_chart(u, geometry, thrust=thrust, torque=torque, offset=offset)
    det = np.linalg.det(Ju)
    scale = np.max(np.abs(Ju), axis=(-1, -2)) ** 2
    bad = np.abs(det) <= 1e-12 * scale
    if np.any(bad):
        i = int(np.flatnonzero(bad.ravel())[0])
        raise WorkspaceError(f"the stroke Jacobian is singular at chart point {np.reshape(u, (-1, 2))[i].tolist()}: "
                             "the actuators cannot hold a general load there", index=i, branch="singular")
    return -np.linalg.solve(np.swapaxes(Ju, -1, -2), Q[..., None])[..., 0]


def actuator_forces(alpha, beta, geometry: Geometry | None = None, *, thrust=0.0, torque=0.0,
                    offset=0.0) -> np.ndarray:
    """Slider forces (f2, f3) [N] at attitudes (alpha, beta) [rad]; see :func:`actuator_forces_chart`."""
    a = _check_inputs("alpha", alpha)
    b = _check_inputs("beta", beta)
    if np.any(np.abs(b) >= np.pi / 2):
        raise WorkspaceError(f"|beta| must be < 90 deg, got max {np.degrees(np.max(np.abs(b))):.6g} deg")
    return actuator_forces_chart(attitude.euler_to_chart(a, b), geometry, thrust=thrust, torque=torque, offset=offset)


@dataclass(frozen=True)
class ForceMap:
    """Slider forces over a polar grid of attitudes.

    ``alpha``, ``beta`` [rad] grids (shape [nb, na]); ``forces`` [nb, na, 2] [N];
    ``max_abs`` the largest |f_i| [N] and ``argmax`` its (alpha, beta) [rad] and slider index.
    """

    alpha: np.ndarray
    beta: np.ndarray
    forces: np.ndarray
    max_abs: float
    argmax: tuple


def force_map(geometry: Geometry | None = None, *, beta_max: float = np.radians(36.6), thrust=50.0, torque=0.0,
              offset=0.0, n_alpha: int = 73, n_beta: int = 13) -> ForceMap:
    """Slider forces over alpha in [0, 360) deg x beta in [0, ``beta_max``] [rad] (the grid includes
    both ends of beta) for a given thrust [N], torque [N m] and application offset [m]."""
    if not 0 < beta_max < np.pi / 2:
        raise InputError(f"beta_max must be in (0, 90) deg, got {np.degrees(beta_max):.6g} deg")
    if n_alpha < 1 or n_beta < 2:
        raise InputError(f"need n_alpha >= 1 and n_beta >= 2, got {n_alpha}, {n_beta}")
    check_samples(float(n_alpha) * float(n_beta), f"a {n_alpha} x {n_beta} force map")
    a = np.linspace(0.0, 2 * np.pi, n_alpha, endpoint=False)
    b = np.linspace(0.0, beta_max, n_beta)
    A, B = np.meshgrid(a, b)
    f = actuator_forces(A, B, geometry, thrust=thrust, torque=torque, offset=offset)
    k = int(np.argmax(np.abs(f)))
    i, j, s = np.unravel_index(k, f.shape)
    return ForceMap(alpha=A, beta=B, forces=f, max_abs=float(np.abs(f).max()),
                    argmax=(float(A[i, j]), float(B[i, j]), int(s) + 2))


def _main(argv=None) -> None:  # pragma: no cover - numbers quoted in docs/beyond_paper.md
    import argparse

    ap = argparse.ArgumentParser(prog="python -m thrustvec_opt.statics")
    ap.add_argument("--figures", metavar="DIR", help="write beyond_forces.png")
    args = ap.parse_args(argv)
    for g in (Geometry.paper(), Geometry.table1()):
        for label, kw in (("thrust 50 N", {"thrust": 50.0}), ("torque 1 N m", {"torque": 1.0, "thrust": 0.0}),
                          ("thrust 50 N + torque 1 N m", {"thrust": 50.0, "torque": 1.0})):
            fm = force_map(g, n_alpha=361, n_beta=38, **kw)
            a, b, s = fm.argmax
            home = actuator_forces_chart(np.zeros(2), g, **kw)
            print(f"{g.name}: {label}: max |f| = {fm.max_abs:.2f} N (slider {s} at alpha={np.degrees(a):.1f} deg, "
                  f"beta={np.degrees(b):.1f} deg); at home f = {np.round(home, 3).tolist()} N")
    if args.figures:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from .sensitivity import _save

        fm = force_map(Geometry.paper(), thrust=50.0, n_alpha=121, n_beta=25)
        fig, axes = plt.subplots(1, 2, subplot_kw={"projection": "polar"}, figsize=(10, 4.6))
        lim = np.abs(fm.forces).max()
        for k, ax in enumerate(axes):
            A = np.concatenate([fm.alpha, fm.alpha[:, :1] + 2 * np.pi], axis=1)
            B = np.concatenate([fm.beta, fm.beta[:, :1]], axis=1)
            V = np.concatenate([fm.forces[..., k], fm.forces[:, :1, k]], axis=1)
            pc = ax.pcolormesh(A, np.degrees(B), V, shading="auto", cmap="coolwarm", vmin=-lim, vmax=lim)
            ax.set_title(f"slider {k + 2} force f{k + 2} [N]", fontsize=10)
            ax.set_rlabel_position(90)
            fig.colorbar(pc, ax=ax, shrink=0.8)
        fig.suptitle("Paper geometry, thrust 50 N along the axis (f > 0: away from the bulkhead)", fontsize=10)
        _save(fig, f"{args.figures}/beyond_forces.png")
        plt.close(fig)


if __name__ == "__main__":  # pragma: no cover
    _main()

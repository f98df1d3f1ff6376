"""Manoeuvre planning: minimum-time or minimum-energy optimal control of the vehicle.

:func:`plan_manoeuvre` solves one optimal control problem (OCP) for a goal of
:mod:`thrustvec_opt.vehicle.goals`, turns its propeller attitude into a verified, exportable
stroke :class:`~thrustvec_opt.planning.trajectory.Trajectory` with the planner's own machinery,
and checks it by simulating those stroke setpoints.

The OCP (N intervals, direct collocation: Radau IIA of degree 3, order 5):

* State (20): the vehicle's 12 (x, y, z NED [m], phi, theta, psi [rad], u, v, w [m/s], p, q, r
  [rad/s]), the propeller rate n [rev/s], the device axis in its non-singular chart
  u = (n_x, n_y) (:mod:`thrustvec_opt.model.attitude`; beta = 0 is a singularity of the Euler
  angles, not of the mechanism) with its first and second time derivatives, and the duration T
  [s] (constant along the horizon: kept as a state so that the problem is a plain stage-wise OCP,
  the structure FATROP exploits).
* Controls (3): the chart's third derivative (piecewise constant, so the attitude is a C2
  piecewise cubic in time) and the propeller rate's derivative n_dot [rev/s^2].
* Constraints at every node and interval midpoint: the device's workspace, the named
  constraints g(u) >= margin of :class:`~thrustvec_opt.analysis.constraints.ConstraintSet` (its
  CasADi expressions, the real workspace boundary, not an inscribed cone; those that bind within
  3 deg of the boundary, :func:`_binding_constraints` — for the paper geometry the stroke range
  and the three joint cones — while the acceptance test checks all of them on the emitted
  ticks); the sliders' stroke velocity, acceleration (node, midpoint) and jerk (both ends,
  midpoint) through the exact derivatives of the closed-form inverse kinematics (d = IK(u),
  d_dot = J(u) u_dot, ... by CasADi's AD along the chart's jet) within the planner's limits (the
  actuators' less ruckig's margins, :func:`~thrustvec_opt.planning.margins.planning_limits`)
  times ``1 - slack``; the propeller rate and its rate; depth, pitch and roll bounds.
* Objective: ``"time"``: T (free final time) plus a small jerk regularisation; ``"energy"``: the
  propeller's shaft energy at fixed T, the integral of 2 pi n Q(n, J) dt (trapezoidal, the
  open-water torque of :class:`~thrustvec_opt.vehicle.thruster.Thruster`).

The NLP is assembled by hand from one *stage* (the interval's variables X_k, U_k, Z_k and
X_k+1): its constraints, its Jacobian and its Lagrangian Hessian are SX functions derived once
and called N times through ``casadi.Function.map``; X_k+1 enters a stage only through the linear
gap rows, so the NLP's Hessian is block diagonal and its Jacobian block banded, and the blocks
are placed in the sparse NLP matrices given to IPOPT (``grad_f``, ``jac_g``, ``hess_lag``).
This replaced an ``Opti`` build whose expanded Hessian took CasADi far longer to construct than
a solve, and CasADi's own derivatives of the mapped graph (slow seeded sweeps). With
``compiled=True`` the stage functions are compiled C (:data:`KERNEL_FLAGS`, the package's
compiled-library cache), several times faster per evaluation than CasADi's virtual machine.
Solvers: IPOPT (MUMPS, exact Hessian) and FATROP (``solver="fatrop"``: the same stage order
declared to its Riccati solver, ``structure_detection="manual"``, on CasADi's own derivatives of
the expanded NLP, since its interface takes no user derivative functions). Both reach the same
optimum; their times are benchmark rows (``benchmarks/bench_vehicle.py``), not claims here.

Actuator forces (with ``limits.actuators.f_max``): the sliders' forces of the inverse dynamics
(:mod:`thrustvec_opt.dynamics.model`) with the *real* propeller load at the state — the
open-water thrust and torque at the shaft speed and the velocity relative to the water, the
rotor's spin, gravity from the vehicle's roll and pitch — at every node, interval midpoint and
the end, |f| <= (1 - slack) (f_max - F_c) (Coulomb friction F_c of either sign; viscous kept),
then checked again on a dense re-sampling (:data:`FORCE_SAMPLES` per interval,
:func:`_check_forces`). The planner's own force model (a constant propeller load) is not used.

From the OCP to the stroke setpoints (the choice of timing). :meth:`Planner.follow
<thrustvec_opt.planning.planner.Planner.follow>` re-times a path to the *device's* minimum time,
which is not the timing the vehicle's motion was planned with: a 90 deg turn of several seconds
would see its tilt sequence compressed into a fraction of a second, and the simulated track
would not be the planned one. So the OCP's attitude is given to the planner as a
*time-parameterised* path (:class:`TimedChartPath`: path parameter s = time [s]) traversed at
s_dot = 1, and verified exactly as the planner verifies its own plans: the exact stroke v/a/j
on the dense re-sampling (``dense`` samples per control tick) against the planning and the
actuators' limits (:func:`~thrustvec_opt.planning.acceptance.dense_ratios`,
:func:`~thrustvec_opt.planning.acceptance.plan_ratios`), ruckig's certificate of every tick
transition (:func:`~thrustvec_opt.planning.enforce.certify_ticks`) and the planner's acceptance
test (workspace margins by scan, tick finite differences, path and tracking deviation;
:meth:`AcceptanceTest.accept_plan <thrustvec_opt.planning.acceptance.AcceptanceTest.accept_plan>`).
Where the dense check finds a limit exceeded between the OCP's nodes, the OCP is re-solved with
more slack (warm-started), up to three times.

The propeller: the consistency check drives it with the OCP's own shaft-speed profile
(:func:`~thrustvec_opt.vehicle.simulate.simulate` with ``rpm=`` a profile: piecewise linear
between the nodes, as the piecewise-constant n_dot makes it), so minimum-time and minimum-energy
plans are checked alike.

Consistency check: the returned trajectory's stroke setpoints are simulated
(:func:`~thrustvec_opt.vehicle.simulate.simulate`: strokes -> forward kinematics -> thrust axis)
with the OCP's propeller rate; the simulated position must stay within ``track_tolerance``
(1 %) of the distance travelled of the OCP's prediction at every node, and the goal must be met
within 1 deg (heading) and 1 % (depth change, point distance) — otherwise
:class:`ManoeuvreConsistencyError` names the tolerance and both numbers.
"""
from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..analysis.constraints import default_constraints
from ..analysis.workspace import beta_max
from ..dynamics.loads import Payload, PropellerLoad
from ..dynamics.model import dynamics_functions, parameter_vector
from ..errors import InputError, InputTypeError, ManoeuvreConsistencyError, PlanningError
from ..kinematics.mechanism import mechanism_of
from ..native.toolchain import find_compiler, open_library
from ..planning.acceptance import CERTIFY_TOLERANCE, dense_ratios, plan_ratios
from ..planning.enforce import EnforcedSamples, certify_ticks
from ..planning.jerk import TimeProfile
from ..planning.path import ChartPath
from ..planning.planner import Planner
from ..planning.trajectory import Trajectory
from .goals import DepthChange, Goal, HeadingChange, Helix, ManoeuvreLimits, ReachPoint, TurningCircle
from .simulate import VehicleRun, simulate
from .system import auv_system
from .thruster import Thruster

__all__ = ["plan_manoeuvre", "ManoeuvrePlan", "SolveStats", "ManoeuvreConsistencyError", "TimedChartPath",
           "trim", "OBJECTIVES", "SOLVERS", "STATE_NAMES", "CONTROL_NAMES", "KERNEL_FLAGS", "ocp_problem",
           "goal_values", "ocp_dynamics"]

OBJECTIVES = ("time", "energy")
SOLVERS = ("ipopt", "fatrop")
#: Names and order of the OCP's state (SI: m, rad, m/s, rad/s, rev/s, chart 1, 1/s, 1/s^2, s).
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "n",
               "ux", "uy", "ux_dot", "uy_dot", "ux_ddot", "uy_ddot", "T")
#: Names and order of the OCP's controls (1/s^3, 1/s^3, rev/s^2).
CONTROL_NAMES = ("ux_dddot", "uy_dddot", "n_dot")
_NX, _NU = len(STATE_NAMES), len(CONTROL_NAMES)
_IU, _IUD, _IUDD, _IT, _IN = slice(13, 15), slice(15, 17), slice(17, 19), 19, 12
#: Largest |u| component of the chart in the OCP (the workspace ends well inside, |u| < 0.75).
_CHART_BOX = 0.95
#: Relative weight of the jerk regularisation of the minimum-time objective: small enough that
#: the duration moves by well under 1 % (measured), large enough to make the bang-bang tilt unique.
_REGULARISATION = 1e-4
#: Slack factors (fraction of each planning limit kept free) of the successive OCP solves when
#: the dense re-sampling between the nodes finds a limit exceeded.
_SLACKS = (0.03, 0.08, 0.15, 0.3)


@dataclass(frozen=True)
class SolveStats:
    """How the OCP was solved.

    Parameters
    ----------
    solver : str
        ``"ipopt"`` or ``"fatrop"``.
    status : str
        The solver's return status.
    success : bool
        Whether the solver reported success.
    iterations : int
        Iterations of the last solve.
    solve_time : float
        The solver's own wall time in the last solve [s] (``t_wall_total`` of its statistics; see
        ``constructed``).
    build_time : float
        Wall time of declaring the NLP [s] (0 when a cached problem was re-used).
    total_time : float
        Wall time of every solve of this plan, construction included (re-solves with more slack
        included) [s].
    solves : int
        Number of solves (1 unless the dense check asked for more slack).
    slack : float
        The fraction of each planning limit kept free in the accepted solve.
    warm : bool
        Whether the solve was warm-started from a previous plan.
    constructed : bool
        Whether ``solve_time`` includes the construction of the NLP's derivative functions (CasADi
        builds them lazily in the first solve of a new problem; a cached problem's solves do not).
    """

    solver: str
    status: str
    success: bool
    iterations: int
    solve_time: float
    build_time: float
    total_time: float
    solves: int
    slack: float
    warm: bool
    constructed: bool = False


@dataclass(frozen=True)
class ManoeuvrePlan:
    """A planned manoeuvre: the OCP's solution, its stroke trajectory and its simulation.

    Parameters
    ----------
    goal : Goal
        The goal planned for.
    objective : str
        ``"time"`` or ``"energy"``.
    times : ndarray [N+1]
        Node times [s].
    states : ndarray [N+1, 20]
        The OCP's states at the nodes, columns :data:`STATE_NAMES` (SI).
    controls : ndarray [N, 3]
        The controls per interval, columns :data:`CONTROL_NAMES`.
    strokes : ndarray [N+1, 2]
        The strokes (d2, d3) [m] at the nodes (inverse kinematics of the chart).
    duration : float
        T [s].
    energy : float
        Shaft energy of the propeller over the manoeuvre [J].
    trajectory : Trajectory
        The verified stroke setpoints at the control rate (the exportable result).
    run : VehicleRun or None
        The simulation of ``trajectory`` (None with ``check=False``).
    stats : SolveStats
        Solver statistics.
    errors : dict
        The consistency check's measured errors: ``track`` [m] (largest position difference at
        the nodes), ``distance`` [m] (the OCP's distance travelled), ``track_ratio`` (their ratio),
        ``heading`` [rad], ``depth`` [m], ``point`` [m] (those the goal has); empty without a check.
    start : ndarray [13]
        The start state (trimmed straight run) the plan and the simulation begin from.
    notes : tuple of str
        What the planning did besides the plain solve.
    """

    goal: Goal
    objective: str
    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    strokes: np.ndarray
    duration: float
    energy: float
    trajectory: Trajectory
    run: VehicleRun | None
    stats: SolveStats
    errors: dict = field(default_factory=dict)
    start: np.ndarray = field(default_factory=lambda: np.zeros(13))
    notes: tuple = ()

    def state(self, name: str) -> np.ndarray:
        """One column of :attr:`states` by name.

        Parameters
        ----------
        name : str
            One of :data:`STATE_NAMES`.

        Returns
        -------
        ndarray [N+1]
            The state at the nodes (SI).

        Raises
        ------
        InputError
            An unknown name.
        """
        if name not in STATE_NAMES:
            raise InputError(f"unknown state {name!r}; known: {list(STATE_NAMES)}")
        return self.states[:, STATE_NAMES.index(name)]

    @property
    def chart(self) -> np.ndarray:
        """The planned chart points u = (n_x, n_y) at the nodes, [N+1, 2] (dimensionless)."""
        return self.states[:, _IU]

    def summary(self) -> dict:
        """JSON-serialisable summary (SI and degrees).

        Returns
        -------
        dict
            Goal, objective, duration [s], energy [J], solve statistics, consistency errors and the
            trajectory's summary.
        """
        return {"goal": self.goal.describe(), "objective": self.objective, "duration_s": self.duration,
                "energy_J": self.energy, "stats": dataclasses.asdict(self.stats),
                "errors": {k: float(v) for k, v in self.errors.items()},
                "trajectory": self.trajectory.summary(), "notes": list(self.notes)}


class TimedChartPath(ChartPath):
    """A C2 piecewise-cubic chart path whose parameter is time: s = t [s].

    The OCP's attitude as the planner's path: node k at s = t_k carries (u, u_dot, u_ddot) and
    the constant third derivative of its interval, so the path's s-derivatives are the attitude's
    time derivatives and a traversal at s_dot = 1 keeps the OCP's timing.

    Parameters
    ----------
    t : ndarray [N+1]
        Node times [s], increasing from 0.
    u, ud, udd : ndarray [N+1, 2]
        Chart point and its first two time derivatives at the nodes [1, 1/s, 1/s^2].
    w : ndarray [N, 2]
        Third derivative per interval [1/s^3].
    name : str, optional
        Label.

    Raises
    ------
    PlanningError
        Times that do not increase, or arrays of the wrong shape.
    """

    def __init__(self, t, u, ud, udd, w, name: str = "vehicle manoeuvre"):
        t = np.asarray(t, float)
        u, ud, udd, w = (np.asarray(a, float) for a in (u, ud, udd, w))
        n = t.size - 1
        if n < 1 or np.any(np.diff(t) <= 0):
            raise PlanningError("a timed chart path needs increasing node times", constraint="node times")
        if u.shape != (n + 1, 2) or ud.shape != (n + 1, 2) or udd.shape != (n + 1, 2) or w.shape != (n, 2):
            raise PlanningError(f"timed chart path: shapes {u.shape}, {ud.shape}, {udd.shape}, {w.shape} do not "
                                f"match {n + 1} nodes", constraint="shape")
        self.knots = t
        self._coef = (u[:-1], ud[:-1], udd[:-1] / 2.0, w / 6.0)
        coef = self._coef

        def expression(s):
            out = None
            for k in range(n - 1, -1, -1):
                tau = s - t[k]
                piece = ca.vertcat(*[coef[0][k, j] + tau * (coef[1][k, j] + tau * (coef[2][k, j] + tau * coef[3][k, j]))
                                     for j in range(2)])
                out = piece if out is None else ca.if_else(s < t[k + 1], piece, out)
            return out

        super().__init__(expression, float(t[-1]), name)

    def jets(self, s):
        """(u, du/dt, d2u/dt2, d3u/dt3) at times s [s] (the closed form in numpy).

        Parameters
        ----------
        s : array_like, shape (M,)
            Times [s]; not clipped.

        Returns
        -------
        u, du, ddu, dddu : numpy.ndarray, shape (M, 2)
            Chart point and its time derivatives [1/s^k].
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, self.knots.size - 2)
        tau = (s - self.knots[k])[:, None]
        c0, c1, c2, c3 = (c[k] for c in self._coef)
        return (c0 + tau * (c1 + tau * (c2 + tau * c3)), c1 + tau * (2.0 * c2 + 3.0 * tau * c3),
                2.0 * c2 + 6.0 * tau * c3, 6.0 * c3)

    def describe(self, s: float) -> str:
        """'path NAME at t=... s (alpha=..., beta=...)': s is time on this path.

        Parameters
        ----------
        s : float
            Time [s].

        Returns
        -------
        str
            For error messages.
        """
        return super().describe(s).replace(f"at s={s:.6g} rad", f"at t={s:.6g} s")


# ----------------------------------------------------------------------------- the model
def _system(vehicle, thruster):
    """The AUV system function and an SX stage dynamics f(X, U) of the OCP's 20 states."""
    sysf = auv_system(vehicle, thruster)
    X = ca.SX.sym("X", _NX)
    U = ca.SX.sym("U", _NU)
    vc = ca.SX.sym("vc", 3)
    xdot = sysf(X[:13], X[_IU], X[_IUD], U[2], ca.DM.zeros(2), vc)
    f = ca.vertcat(xdot, X[_IUD], X[_IUDD], U[:2], 0)
    return sysf, ca.Function("ocp_rhs", [X, U, vc], [f])


def _stage(rhs, substeps: int, N: int) -> ca.Function:
    """One interval of RK4 (``substeps`` steps of T / (N substeps)): X_k, U_k -> X_{k+1}."""
    X = ca.SX.sym("X", _NX)
    U = ca.SX.sym("U", _NU)
    vc = ca.SX.sym("vc", 3)
    h = X[_IT] / (N * substeps)
    x = X
    for _ in range(substeps):
        k1 = rhs(x, U, vc)
        k2 = rhs(x + h / 2 * k1, U, vc)
        k3 = rhs(x + h / 2 * k2, U, vc)
        k4 = rhs(x + h * k3, U, vc)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("ocp_stage", [X, U, vc], [x])


#: Radau IIA collocation points of degree 3 on [0, 1] (order 5; the last is the interval's end).
_RADAU = (0.0, *ca.collocation_points(3, "radau"))


def _collocation_matrix() -> np.ndarray:
    """C[r, j] = dL_r/dtau (tau_j): the derivative of the Lagrange basis at the points."""
    tau = np.asarray(_RADAU)
    d = tau.size
    C = np.zeros((d, d))
    for r in range(d):
        coeff = np.poly1d([1.0])
        for m in range(d):
            if m != r:
                coeff *= np.poly1d([1.0, -tau[m]]) / (tau[r] - tau[m])
        der = np.polyder(coeff)
        C[r] = [der(t) for t in tau]
    return C


def _collocation(rhs13, N: int) -> ca.Function:
    """One Radau interval: (X_k, U_k, Z_k[13 x 3]) -> (X_{k+1}, collocation residuals [39]).

    The vehicle's 13 states are collocated; the chart's jet is a cubic with constant third
    derivative and advances exactly (Radau of degree 3 is exact on it).
    """
    X = ca.SX.sym("X", _NX)
    U = ca.SX.sym("U", _NU)
    Z = ca.SX.sym("Z", 13, 3)
    vc = ca.SX.sym("vc", 3)
    T = X[_IT]
    h = T / N
    C = _collocation_matrix()
    pts = [X[:13]] + [Z[:, j] for j in range(3)]
    u0, ud0, udd0, w = X[_IU], X[_IUD], X[_IUDD], U[:2]
    res = []
    for j in range(1, 4):
        tau = _RADAU[j] * h
        u = u0 + ud0 * tau + udd0 * tau**2 / 2 + w * tau**3 / 6
        ud = ud0 + udd0 * tau + w * tau**2 / 2
        xp = sum(C[r, j] * pts[r] for r in range(4))
        f = rhs13(pts[j], u, ud, U[2], ca.DM.zeros(2), vc)
        res.append(xp - h * f)
    xn = ca.vertcat(Z[:, 2], u0 + ud0 * h + udd0 * h**2 / 2 + w * h**3 / 6, ud0 + udd0 * h + w * h**2 / 2,
                    udd0 + w * h, T)
    return ca.Function("ocp_collocation", [X, U, Z, vc], [xn, ca.vertcat(*res)])


#: How far beyond the workspace boundary [rad of nutation] a constraint must be violated somewhere
#: to be kept in the OCP (:func:`_binding_constraints`).
_BINDING_BAND = math.radians(3.0)


def _binding_constraints(constraints) -> list:
    """Indices of the constraints that bind near the workspace boundary (kept in the OCP).

    The others hold with room everywhere inside the boundary and 3 deg beyond it (sampled on
    180 rays x 40 nutations): their Hessians would cost more than the rest of the NLP (the
    capsule clearances and the singularity measure, measured) without ever becoming active.
    The acceptance test checks every constraint on the emitted ticks regardless.
    """
    alpha = np.linspace(0.0, 2 * np.pi, 181)[:-1]
    bm, _ = beta_max(constraints, alpha)
    frac = np.linspace(0.0, 1.0, 40)
    beta = (bm[:, None] + _BINDING_BAND) * frac[None, :]
    g = constraints.evaluate(np.broadcast_to(alpha[:, None], beta.shape), beta)
    return [i for i in range(len(constraints.names)) if np.any(g[..., i] < 0.0)]


def _stroke_jets(mechanism) -> ca.Function:
    """(u, u_dot, u_ddot, u_dddot) -> strokes d [m] and their exact time derivatives v, a, j."""
    u, ud, udd, w = (ca.SX.sym(n, 2) for n in ("u", "ud", "udd", "w"))
    d = mechanism.functions.ik_chart(u)[0]

    def ddt(e):
        # the total time derivative along the chart's jet (chain rule through u, u_dot, u_ddot)
        return ca.jtimes(e, u, ud) + ca.jtimes(e, ud, udd) + ca.jtimes(e, udd, w)

    v = ddt(d)
    a = ddt(v)
    j = ddt(a)
    return ca.Function("stroke_jets", [u, ud, udd, w], [d, v, a, j], ["u", "ud", "udd", "w"], ["d", "v", "a", "j"])


def _actuator_forces(vehicle, thruster, mechanism, payload) -> ca.Function:
    """(X [20], u, u_dot, u_ddot [chart, 1/s, 1/s^2], v_c [3]) -> slider forces [N], Coulomb friction excluded.

    The inverse dynamics of :mod:`thrustvec_opt.dynamics.model` with the *real* propeller load
    at the state: the open-water thrust and shaft torque at the shaft speed n and the velocity
    relative to the water, the rotor's spin 2 pi n, and gravity in the device frame from the
    vehicle's roll and pitch (the hull taken as an inertial frame, as the model takes it).
    Coulomb friction F_c sign(d_dot) is non-smooth: the OCP bounds |f| <= f_max - F_c instead,
    which holds for either sign; viscous friction is kept.
    """
    X, vc = ca.SX.sym("X", _NX), ca.SX.sym("vc", 3)
    u, ud, udd = ca.SX.sym("u", 2), ca.SX.sym("ud", 2), ca.SX.sym("udd", 2)
    p0 = parameter_vector(payload, PropellerLoad(rotor_inertia=thruster.rotor_inertia), None)
    p0[23] = 0.0  # Coulomb friction: in the bound, not in the rows
    a = thruster.axis_body(u)
    nu_r = vehicle.relative_velocity(X[:12], vc)
    T, Q = thruster.thrust(nu_r, X[_IN], a)
    phi, theta = X[3], X[4]
    g_body = vehicle.gravity * ca.vertcat(-ca.sin(theta), ca.sin(phi) * ca.cos(theta), ca.cos(phi) * ca.cos(theta))
    g_dev = ca.mtimes(ca.DM(np.asarray(thruster.R_bd)).T, g_body)
    p = ca.vertcat(ca.DM(p0[:13]), T, thruster.spin * Q, ca.DM(p0[15:17]), thruster.spin * 2 * math.pi * X[_IN],
                   ca.DM(p0[18:20]), g_dev, ca.DM(p0[23:25]))
    f = dynamics_functions(mechanism.geometry)["chart"](u, ud, udd, p)[0]
    return ca.Function("ocp_forces", [X, u, ud, udd, vc], [f], ["X", "u", "ud", "udd", "vc"], ["f"])


def trim(vehicle, thruster=None, speed: float = 1.5, *, rpm_max: float | None = None, system=None) -> np.ndarray:
    """The straight, steady run at surge ``speed`` with the device at home (a trim by Newton).

    Solves xdot = 0 for the propeller rate, roll, pitch, sway, heave and the body rates (the
    shaft torque rolls the hull a little; the restoring moments hold it), at x = y = z = psi = 0.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    thruster : Thruster, optional
        The propulsion (default ``Thruster.for_vehicle(vehicle)``).
    speed : float
        Surge speed [m/s].
    rpm_max : float, optional
        Largest propeller rate [rpm] (default the thruster's ``n_max``).
    system : casadi.Function, optional
        A prebuilt :func:`~thrustvec_opt.vehicle.system.auv_system` of the same vehicle and thruster.

    Returns
    -------
    ndarray [13]
        The state (12 vehicle states, SI, and n [rev/s]).

    Raises
    ------
    PlanningError
        If no trim exists below ``rpm_max`` (the speed is beyond what the propeller can hold:
        names the rate needed or the limit), or Newton does not converge.
    """
    thruster = thruster if thruster is not None else Thruster.for_vehicle(vehicle)
    sysf = system if system is not None else auv_system(vehicle, thruster)
    n_max = (rpm_max if rpm_max is not None else _thruster_rpm_max(thruster)) / 60.0
    z = ca.SX.sym("z", 8)  # n, phi, theta, v, w, p, q, r
    x = ca.vertcat(0, 0, 0, z[1], z[2], 0, speed, z[3], z[4], z[5], z[6], z[7], z[0])
    f = sysf(x, ca.DM.zeros(2), ca.DM.zeros(2), 0, ca.DM.zeros(2), ca.DM.zeros(3))
    res = f[[3, 4, 6, 7, 8, 9, 10, 11]]
    F = ca.Function("trim", [z], [res, ca.jacobian(res, z)])
    zk = np.zeros(8)
    zk[0] = 0.5 * n_max
    for _ in range(60):
        r, J = (np.asarray(v, float) for v in F(zk))
        r = r.ravel()
        if np.linalg.norm(r) < 1e-11:
            break
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        lam = 1.0
        while lam > 1e-4:
            zn = zk + lam * step
            if np.linalg.norm(np.asarray(F(zn)[0]).ravel()) < np.linalg.norm(r):
                break
            lam /= 2
        zk = zn
    else:
        raise PlanningError(f"no straight steady run at {speed:g} m/s found (trim residual {np.linalg.norm(r):.3g})",
                            constraint="trim")
    if not 0.0 < zk[0] <= n_max * (1 + 1e-9):
        raise PlanningError(f"a straight run at {speed:g} m/s needs {60 * zk[0]:.6g} rpm, beyond rpm_max = "
                            f"{60 * n_max:.6g} rpm", constraint="rpm_max")
    return np.asarray(ca.evalf(ca.substitute(x, z, ca.DM(zk)))).ravel()


def _thruster_rpm_max(thruster) -> float:
    """The thruster's largest shaft speed [rpm] (``Thruster.n_max`` is in rev/s)."""
    return 60.0 * float(thruster.n_max)


def _thruster_ndot_max(thruster) -> float:
    """The thruster's largest shaft acceleration [rev/s^2]."""
    return float(thruster.ndot_max)


def _shaft_power(vehicle, thruster) -> ca.Function:
    """(state X of the OCP, current v_c [3]) -> shaft power 2 pi n Q [W] of the open-water model.

    The torque at the velocity through the water (as the dynamics and the force rows take it).
    """
    X, vc = ca.SX.sym("X", _NX), ca.SX.sym("vc", 3)
    a = thruster.axis_body(X[_IU])
    _, Q = thruster.thrust(vehicle.relative_velocity(X[:12], vc), X[_IN], a)
    return ca.Function("shaft_power", [X, vc], [2 * math.pi * X[_IN] * Q])


# ----------------------------------------------------------------------------- the problem
class _Problem:
    """One built OCP (goal kind, N, objective, solver, limits), parametric in start and goal.

    Every interval's constraints are one SX function of (X_k, U_k, Z_k, X_k+1, parameters); its
    Jacobian and Lagrangian Hessian are derived once and mapped over the N stages (see the
    module docstring).
    """

    def __init__(self, vehicle, thruster, mechanism, constraints, limits: ManoeuvreLimits, plan_limits, kind,
                 N: int, objective: str, solver: str, max_cpu_time: float, warm: bool = False,
                 compiled: bool | str = False, nmpc: bool = False):
        t0 = _time.perf_counter()
        self.N, self.kind, self.objective, self.solver = N, kind, objective, solver
        sysf, rhs = _system(vehicle, thruster)
        self.system, self.rhs = sysf, rhs
        colloc = _collocation(sysf, N)
        jets = _stroke_jets(mechanism)
        self.jets = jets
        power = _shaft_power(vehicle, thruster)
        self.power = power
        us = ca.SX.sym("u", 2)
        rows = _binding_constraints(constraints)
        self.workspace_names = tuple(constraints.names[i] for i in rows)
        g_ws = ca.Function("workspace", [us], [constraints.expressions(us)[rows]])
        vmax = np.asarray(plan_limits.v_max)
        amax = np.asarray(plan_limits.a_max)
        jmax = np.asarray(plan_limits.j_max)
        n_lo, n_hi = limits.rpm_min / 60.0, (limits.rpm_max or _thruster_rpm_max(thruster)) / 60.0
        ndot = _thruster_ndot_max(thruster)
        margin = limits.workspace_margin

        # ---- the stage function (scaled variables in, scaled residuals out)
        Xs_k, Us_k, Xs_n = ca.SX.sym("Xk", _NX), ca.SX.sym("Uk", _NU), ca.SX.sym("Xn", _NX)
        Zs_k = ca.SX.sym("Zk", 13, 3)
        sc, usc, prm = ca.SX.sym("scale", _NX), ca.SX.sym("uscale", _NU), ca.SX.sym("prm", 5)  # slack, wsm, v_c
        keep, wsm, vcs = 1 - prm[0], prm[1], prm[2:5]
        x, u_k, xn_ = sc * Xs_k, usc * Us_k, sc * Xs_n
        xn, res = colloc(x, u_k, ca.repmat(sc[:13], 1, 3) * Zs_k, vcs)
        eq = ca.vertcat(Xs_n - xn / sc, res / ca.repmat(sc[:13], 3, 1))
        w = u_k[:2]
        h = x[_IT] / N
        u_mid = x[_IU] + x[_IUD] * h / 2 + x[_IUDD] * h**2 / 8 + w * h**3 / 48
        ud_mid = x[_IUD] + x[_IUDD] * h / 2 + w * h**2 / 8
        udd_mid = x[_IUDD] + w * h / 2
        _, v0, a0, j0 = jets(x[_IU], x[_IUD], x[_IUDD], w)
        _, vm, am, jm = jets(u_mid, ud_mid, udd_mid, w)
        # the interval's end from the exact cubic (= X_k+1's chart by the gap equations): the
        # stage's constraints then depend on its own variables only (FATROP's stage structure)
        j1 = jets(xn[_IU], xn[_IUD], xn[_IUDD], w)[3]
        # the workspace at the node and at the interval's midpoint (the exact cubic there: between
        # the nodes the attitude rides the curved boundary, measured 3e-3 rad outside otherwise);
        # v, a at the node and the midpoint, j at both ends and the midpoint (the stroke rates move
        # with J(u) inside the interval: measured 5 % over a_max, 20 % over j_max, nodes only)
        ws = ca.vertcat(g_ws(x[_IU]), g_ws(u_mid)) - margin * wsm
        box = ca.vertcat(v0 / (keep * vmax), a0 / (keep * amax), j0 / (keep * jmax), j1 / (keep * jmax),
                         vm / (keep * vmax), am / (keep * amax), jm / (keep * jmax))
        fmax = limits.actuators.f_max
        self.forces = None
        self.payload = payload = limits.payload if limits.payload is not None else Payload()
        if fmax is not None:
            # the sliders' forces with the real thrust at the node and the interval's midpoint
            # (the vehicle's states there: the mean of the interval's ends), against f_max less
            # the Coulomb friction (see _actuator_forces)
            forces = self.forces = _actuator_forces(vehicle, thruster, mechanism, payload)
            f_eff = np.asarray(fmax) - payload.coulomb
            f0 = forces(x, x[_IU], x[_IUD], x[_IUDD], vcs)
            fm = forces((x + xn) / 2, u_mid, ud_mid, udd_mid, vcs)
            box = ca.vertcat(box, f0 / (keep * f_eff), fm / (keep * f_eff))
        cost_reg = h * ca.sumsqr(Us_k[:2])
        cost_n = h * x[_IN] / n_hi
        cost_e = h * (power(x, vcs) + power(xn, vcs)) / 2
        F = ca.Function("ocp_interval", [Xs_k, Us_k, Zs_k, Xs_n, sc, usc, prm], [eq, ws, box, cost_reg, cost_n, cost_e])
        _, vN, aN, _ = jets(xn_[_IU], xn_[_IUD], xn_[_IUDD], ca.DM.zeros(2))
        box_end = ca.vertcat(vN / (keep * vmax), aN / (keep * amax))
        if fmax is not None:
            box_end = ca.vertcat(box_end, forces(xn_, xn_[_IU], xn_[_IUD], xn_[_IUDD], vcs) / (keep * f_eff))
        FN = ca.Function("ocp_end", [Xs_n, sc, prm], [g_ws(xn_[_IU]) - margin * wsm, box_end])

        # ---- the NLP, stage-wise: w = (X_0, U_0, Z_0, X_1, U_1, Z_1, ..., X_N), every stage's
        # variables together (the order FATROP's structure needs; the collocation states count as
        # the stage's controls there)
        nv = _NX + _NU + 39
        self.nv = nv
        npar = _NX + 5 + 5 + _NX + _NU
        # one stage in SX: y = (X_k, U_k, Z_k), xn = X_k+1, p = (start, goal, prm, scale, uscale)
        y, xs_n, ps = ca.SX.sym("y", nv), ca.SX.sym("xn", _NX), ca.SX.sym("p", npar)
        P_s, goal_s, prm_s = ps[:_NX], ps[_NX:_NX + 5], ps[_NX + 5:_NX + 10]
        sc_s, usc_s = ps[_NX + 10:2 * _NX + 10], ps[2 * _NX + 10:]
        eq, ws, box, c_reg, c_n, c_e = F(y[:_NX], y[_NX:_NX + _NU], ca.reshape(y[_NX + _NU:], 13, 3), xs_n, sc_s,
                                         usc_s, prm_s)
        # per stage: collocation, workspace, stroke rates, then the gap X_k+1 = f(X_k, U_k, Z_k)
        # (its chart and T rows first, that involve X_k directly: FATROP's order)
        if solver == "fatrop":
            # FATROP's interface: the stage's gap first, then its path constraints
            gk = ca.vertcat(eq[:_NX], eq[_NX:], ws, box)
        else:
            gk = ca.vertcat(eq[_NX:], ws, box, eq[13:_NX], eq[:13])
        self.stage_rows = (39, ws.shape[0], box.shape[0], _NX)
        if objective == "time":
            # the propeller's rate hardly shortens the last moments of a manoeuvre, so the optimum
            # leaves it free there; rewarding a high rate a little makes the minimum-time rpm
            # profile unique (the ramp to rpm_max; T itself: w's T entry, below)
            ck = _REGULARISATION * (c_reg - c_n) / sc_s[_IT]
        else:
            # scaled by the energy of the start's cruise over the horizon (the objective ~ 1)
            ck = c_e / (power(P_s, prm_s[2:5]) * goal_s[4]) + _REGULARISATION * c_reg / sc_s[_IT]
        lam_k, sigma = ca.SX.sym("lam", gk.shape[0]), ca.SX.sym("sigma")
        ng_s = gk.shape[0]
        stage = ca.Function("ocp_stage_g", [y, xs_n, ps], [gk, ck])
        stage_d = ca.Function("ocp_stage_jac", [y, xs_n, ps], [ca.jacobian(gk, y), ca.jacobian(gk, xs_n)])
        stage_grad = ca.Function("ocp_stage_grad", [y, ps], [ca.gradient(ck, y)])
        # the stage's Lagrangian Hessian: X_k+1 enters the stage linearly (the gap rows), so the
        # NLP's Hessian is block diagonal, one 62 x 62 block per stage
        stage_h = ca.Function("ocp_stage_hess", [y, xs_n, ps, sigma, lam_k],
                              [ca.triu(ca.hessian(sigma * ck + ca.dot(lam_k, gk), y)[0])])
        # the end: workspace, stroke v/a at rest and the goal's terminal conditions
        xN = sc_s * xs_n
        terms = [xN[_IU], xN[_IUD], xN[_IUDD]]
        if kind in (HeadingChange, TurningCircle, Helix, ReachPoint):
            terms += [xN[5] - goal_s[0], xN[11]]
        if kind in (DepthChange, Helix):
            terms += [xN[2] - goal_s[1], xN[10]]
        if kind is DepthChange:
            terms += [xN[4] - P_s[4]]
        if kind is ReachPoint:
            terms += [xN[0] - goal_s[2], xN[1] - goal_s[3]]
        ws_N, box_N = FN(xs_n, sc_s, prm_s)
        gN = ca.vertcat(ws_N, box_N, *terms)
        lam_N = ca.SX.sym("lam_N", gN.shape[0])
        end = ca.Function("ocp_end_g", [xs_n, ps], [gN, ca.jacobian(gN, xs_n)])
        end_h = ca.Function("ocp_end_hess", [xs_n, ps, lam_N], [ca.triu(ca.hessian(ca.dot(lam_N, gN), xs_n)[0])])
        self.kernels = {f.name(): f for f in (stage, stage_d, stage_grad, stage_h, end, end_h)}
        lib = _compiled_kernels(self.kernels, build=compiled is True) if compiled and solver == "ipopt" else None
        self.compiled = lib is not None
        # the NLP's own f and g stay in CasADi's VM: IPOPT's interface derives its final
        # multipliers from them by AD, which compiled code has not
        stage_vm, end_vm = stage, end
        if lib is not None:
            stage, stage_d, stage_grad, stage_h, end, end_h = (lib[f.name()] for f in
                                                                (stage, stage_d, stage_grad, stage_h, end, end_h))

        # ---- the NLP in MX: N mapped calls of the stage functions, their blocks placed in the
        # NLP's sparse Jacobian and Hessian (CasADi's own derivatives of the mapped graph cost
        # ~0.2 s per evaluation at N = 50: seeded sweeps through the map; measured)
        w = ca.MX.sym("w", nv * N + _NX)
        p = ca.MX.sym("p", npar)
        V = ca.reshape(w[:nv * N], nv, N)
        XN = w[nv * N:]
        Xnext = ca.horzcat(V[:_NX, 1:], XN)

        def objective_and_constraints(stage_fn, end_fn):
            Gm, Cm = stage_fn.map(N, "serial")(V, Xnext, p)
            # T/scale_T is w's T entry: the minimum-time objective's linear part
            return ca.sum2(Cm) + (w[_IT] if objective == "time" else 0), ca.vertcat(ca.vec(Gm), end_fn(XN, p)[0])

        f, g = objective_and_constraints(stage, end)
        f_vm, g_vm = objective_and_constraints(stage_vm, end_vm)
        JN = end(XN, p)[1]
        Jy, Jx = stage_d.map(N, "serial")(V, Xnext, p)
        gC = stage_grad.map(N, "serial")(V, p)
        Jy_blocks, Jx_blocks = ca.horzsplit(Jy, nv), ca.horzsplit(Jx, _NX)
        zero_pad = ca.MX(ng_s, nv - _NX)
        J_own = ca.horzcat(ca.diagcat(*Jy_blocks), ca.MX(ng_s * N, _NX))
        J_next = ca.horzcat(ca.MX(ng_s * N, nv),
                            ca.diagcat(*[ca.horzcat(b, zero_pad) for b in Jx_blocks[:-1]], Jx_blocks[-1]))
        J = ca.vertcat(J_own + J_next, ca.horzcat(ca.MX(gN.shape[0], nv * N), JN))
        grad = ca.vertcat(ca.vec(gC), ca.MX(_NX, 1))
        if objective == "time":
            grad = grad + ca.DM(ca.Sparsity.triplet(nv * N + _NX, 1, [_IT], [0]), 1.0)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
        Hm = stage_h.map(N, "serial")(V, Xnext, p, lam_f, ca.reshape(lam_g[:ng_s * N], ng_s, N))
        H = ca.diagcat(*ca.horzsplit(Hm, nv), end_h(XN, p, lam_g[ng_s * N:]))
        # the solver interfaces copy f, g and the gradient as dense vectors: structural zeros
        # there would leave their entries unwritten (measured: garbage, run-to-run different)
        f, g, grad = ca.densify(f), ca.densify(g), ca.densify(grad)
        funcs = {"grad_f": ca.Function("ocp_grad_f", [w, p], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
                 "jac_g": ca.Function("ocp_jac_g", [w, p], [g, J], ["x", "p"], ["g", "jac_g_x"]),
                 "hess_lag": ca.Function("ocp_hess_lag", [w, p, lam_f, lam_g], [H],
                                         ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])}
        inf = np.inf
        lo_stage = np.concatenate([np.zeros(39), np.zeros(ws.shape[0]), -np.ones(box.shape[0]), np.zeros(_NX)])
        hi_stage = np.concatenate([np.zeros(39), np.full(ws.shape[0], inf), np.ones(box.shape[0]), np.zeros(_NX)])
        if solver == "fatrop":
            lo_stage, hi_stage = np.roll(lo_stage, _NX), np.roll(hi_stage, _NX)
        nterm = gN.shape[0] - ws_N.shape[0] - box_N.shape[0]
        self.lbg = np.concatenate([np.tile(lo_stage, N), np.zeros(ws_N.shape[0]), -np.ones(box_N.shape[0]),
                                   np.zeros(nterm)])
        self.ubg = np.concatenate([np.tile(hi_stage, N), np.full(ws_N.shape[0], inf), np.ones(box_N.shape[0]),
                                   np.zeros(nterm)])
        # the bounds of the (unscaled) variables; divided by the scale at every solve
        lo = np.full((nv, N + 1), -inf)
        hi = np.full((nv, N + 1), inf)
        lo[_IN, 1:], hi[_IN, 1:] = n_lo, n_hi
        lo[4, 1:], hi[4, 1:] = -limits.pitch_max, limits.pitch_max
        lo[3, 1:], hi[3, 1:] = -limits.roll_max, limits.roll_max
        lo[_IU, 1:], hi[_IU, 1:] = -_CHART_BOX, _CHART_BOX
        z_lo, z_hi = limits.depth
        lo[2, 1:], hi[2, 1:] = z_lo, z_hi
        # minimum time: the propeller only spins up (its optimum anyway; it keeps the profile unique)
        lo[_NX + 2, :N] = 0.0 if objective == "time" else -ndot
        hi[_NX + 2, :N] = ndot
        if objective == "time":
            lo[_IT, 0], hi[_IT, 0] = 0.05, 1e4
        self.lbx_si = np.concatenate([lo[:, :N].ravel(order="F"), lo[:_NX, N]])
        self.ubx_si = np.concatenate([hi[:, :N].ravel(order="F"), hi[:_NX, N]])
        self.nlp = {"x": w, "p": p, "f": f_vm, "g": g_vm}
        if solver == "ipopt":
            # lam_p would need the derivatives of the NLP's graph (the compiled kernels have none)
            opts = {"print_time": False, **funcs, "calc_lam_p": False,
                    "ipopt": {"print_level": 0, "sb": "yes", "max_cpu_time": max_cpu_time, "tol": 1e-7,
                              "acceptable_tol": 1e-5, "max_iter": 1000, "mu_strategy": "adaptive",
                              # MUMPS's own row/column scaling of the KKT matrix costs ~40 % of
                              # IPOPT's time here and changes neither the iterations nor the
                              # optimum (measured, N = 50: 0.95-1.27 s -> 0.65-0.71 s per solve)
                              "mumps_permuting_scaling": 0, "mumps_scaling": 0}}
            if warm:
                # a re-solve near a previous optimum (an NMPC step): start from its multipliers
                # with a small barrier parameter instead of IPOPT's cold 0.1
                opts["ipopt"].update({"warm_start_init_point": "yes", "mu_init": 1e-4, "mu_strategy": "monotone",
                                      "warm_start_bound_push": 1e-6, "warm_start_bound_frac": 1e-6,
                                      "warm_start_slack_bound_push": 1e-6, "warm_start_slack_bound_frac": 1e-6,
                                      "warm_start_mult_bound_push": 1e-6})
            if warm and nmpc:
                # a closed loop's re-solve: the next one follows a control period later, so an
                # inexact optimum (tol 1e-5) from a smaller barrier serves; what runs is checked
                # (measured, the disturbed 90 deg turn: median 23 -> 9 iterations, same goal error)
                opts["ipopt"].update({"tol": 1e-5, "mu_init": 1e-6})
        else:
            nu = _NU + 39
            ng = [sum(self.stage_rows) - _NX] * N + [gN.shape[0]]
            opts = {"print_time": False, "expand": True, "structure_detection": "manual", "N": N, "nx": [_NX] * (N + 1),
                    "nu": [nu] * N + [0], "ng": ng, "debug": False,
                    "fatrop": {"print_level": 0, "max_iter": 1000, "tol": 1e-7}}
        self.opts = opts
        self.nlpsolver = ca.nlpsol("ocp", solver, self.nlp, opts)
        self.build_time = _time.perf_counter() - t0

    def force_need(self, X, u, ud, udd, current) -> np.ndarray:
        """The sliders' force need |f| + F_c [N] at samples, with the real thrust (f_max set).

        Parameters
        ----------
        X : ndarray [M, >= 13]
            The vehicle's states and shaft speed at the samples (the OCP's state order).
        u, ud, udd : ndarray [M, 2]
            The chart and its first two time derivatives there.
        current : array_like (3,)
            The ocean current (NED) [m/s].

        Returns
        -------
        ndarray [M, 2]
            |f| plus the Coulomb friction (either sign), to compare with ``f_max``.
        """
        Xf = np.zeros((len(u), _NX))
        Xf[:, :min(np.shape(X)[1], _NX)] = np.asarray(X)[:, :_NX]
        f = np.asarray(self.forces.map(len(u))(Xf.T, np.asarray(u).T, np.asarray(ud).T, np.asarray(udd).T,
                                               np.asarray(current, float))).T
        return np.abs(f) + self.payload.coulomb

    def solve(self, start, goal_values, slack, scale, uscale, guess_X, guess_U, current, lam=None,
              measured_start: bool = False, first_box=None):
        N, nv = self.N, self.nv
        # the start: the vehicle's 13 states (the chart at rest at u = 0), or all but T (a
        # closed loop's measured state, the chart's jet included)
        start = np.asarray(start, float)
        P = np.concatenate([start, [0.0] * (_NX - start.size)])
        p = np.concatenate([P, goal_values, [slack, 1.0 + 100.0 * slack], current, scale, uscale])
        vscale = np.concatenate([scale, uscale, np.tile(scale[:13], 3)])
        wscale = np.concatenate([np.tile(vscale, N), scale])
        lbx, ubx = self.lbx_si / wscale, self.ubx_si / wscale
        # the start state is fixed (its duration entry is free, or the fixed horizon's)
        lbx[:_IT] = ubx[:_IT] = P[:_IT] / scale[:_IT]
        if self.objective == "energy":
            lbx[_IT] = ubx[_IT] = goal_values[4] / scale[_IT]
        # the collocation states on the straight line between the nodes
        Zg = np.stack([guess_X[:-1, :13] + t * (guess_X[1:, :13] - guess_X[:-1, :13]) for t in _RADAU[1:]], axis=2)
        # (the stage's Z is 13 x 3, stored by columns)
        V0 = np.concatenate([guess_X[:-1], guess_U, Zg.transpose(0, 2, 1).reshape(N, 39)], axis=1) / vscale
        x0 = np.concatenate([V0.ravel(), guess_X[-1] / scale])
        lbg, ubg = self.lbg, self.ubg
        if measured_start:
            # a measured start (a closed loop) is fixed as it is: it lies between the previous
            # plan's nodes, where the stroke rates and the workspace may use the slack, so the
            # rows of the start node alone (its workspace values, stroke v and a: functions of
            # the fixed X_0 only) are freed; every row the controls move stays (the loop checks
            # what ran against the actuators' limits)
            lbg, ubg = lbg.copy(), ubg.copy()
            n_ws = self.stage_rows[1]
            off = (_NX if self.solver == "fatrop" else 0) + 39
            box = off + n_ws
            rows = np.r_[off:off + n_ws // 2, box:box + 4]
            if self.forces is not None:
                # the start node's forces too (rows 14, 15 of the stroke-rate block: f0)
                rows = np.r_[rows, box + 14:box + 16]
            lbg[rows], ubg[rows] = -np.inf, np.inf
            if first_box is not None:
                # the first interval's stroke-rate rows against other bounds (the closed loop: the
                # actuators' own limits, which the previous plan kept between its nodes)
                nb = self.stage_rows[2]
                ubg[box:box + nb] = first_box
                lbg[box:box + nb] = -np.asarray(first_box)
                lbg[rows], ubg[rows] = -np.inf, np.inf
        args = {"x0": x0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if lam is not None and self.solver == "ipopt":
            args["lam_g0"], args["lam_x0"] = lam[0], lam[1]
            if lam[4] is not None and lam[4].shape == x0.shape and np.array_equal(lam[2], scale):
                # the previous solution itself, shifted onto this start where it was re-sampled
                x0 = np.where(lbx == ubx, x0, lam[4])
                args["x0"] = x0
        t0 = _time.perf_counter()
        sol = self.nlpsolver(**args)
        elapsed = _time.perf_counter() - t0
        stats = self.nlpsolver.stats()
        wv = np.asarray(sol["x"]).ravel()
        V = wv[:nv * N].reshape(N, nv) * vscale
        Xv = np.vstack([V[:, :_NX], wv[nv * N:] * scale])
        Uv = V[:, _NX:_NX + _NU]
        # the multipliers belong to this scaling of the variables and rows: kept together
        # (the primal point too: its collocation states are not in the plan's node states)
        lam_new = (np.asarray(sol["lam_g"]).ravel(), np.asarray(sol["lam_x"]).ravel(), scale.copy(), uscale.copy(),
                   wv.copy())
        status = str(stats.get("return_status", "unknown"))
        iters = int(stats.get("iter_count", -1))
        ok = bool(stats.get("success", False)) and np.all(np.isfinite(wv))
        # the solver's own wall time; ``elapsed`` adds the lazy construction of the NLP's
        # derivative functions on the first solve of a built problem
        own = float(stats.get("t_wall_total", elapsed))
        return Xv, Uv, ok, status, iters, own, elapsed, lam_new


#: Compiler flags of the OCP's kernels: the stage Hessian is ~280k operations (~9 MB of C);
#: -O1 builds it in ~45 s and runs it 12x faster than CasADi's virtual machine, -O0 in ~28 s at
#: half that speed (measured, 2 shared cores), -O3 longer still for little more.
KERNEL_FLAGS = ("-std=c99", "-O1", "-fno-math-errno", "-fPIC", "-shared")


def _kernel_sources(kernels: dict) -> dict:
    cg = ca.CodeGenerator("tvm_ocp.c", {"with_header": False})
    for f in kernels.values():
        cg.add(f)
    with tempfile.TemporaryDirectory(prefix="thrustvec_ocp_") as tmp:
        cg.generate(tmp + os.sep)
        return {"tvm_ocp.c": Path(tmp, "tvm_ocp.c").read_text()}


def _compiled_kernels(kernels: dict, build: bool) -> dict | None:
    """The stage functions as compiled ``casadi.external`` s, from the disk cache or built now.

    ``build=False``: only a library already cached (else None: the caller keeps CasADi's VM).
    None also without a compiler or when the build fails (the toolchain's one warning says why).
    """
    names = list(kernels)
    sources = {}

    def text():
        sources.update(_kernel_sources(kernels))
        return sources

    def declare(lib):
        for n in names:
            getattr(lib, n)

    opened = open_library("thrustvec_ocp", text, declare, what="the manoeuvre OCP's kernels", flags=KERNEL_FLAGS,
                          build=False)
    if opened is None and build and find_compiler() is not None:
        print("compiling the manoeuvre OCP's kernels (once per vehicle, device, limits and N; about 45 s on "
              "2 cores) ...", file=sys.stderr, flush=True)
        opened = open_library("thrustvec_ocp", lambda: sources or text(), declare,
                              what="the manoeuvre OCP's kernels", flags=KERNEL_FLAGS)
    if opened is None:
        return None
    return {n: ca.external(n, str(opened[1])) for n in names}


_PROBLEMS: dict = {}


def _problem(key, build):
    # one NLP per (model, device, limits, goal kind, N, objective, solver): re-solves (a warm NMPC
    # step, the slack rounds) skip the symbolic build, which costs more than a warm solve
    prob = _PROBLEMS.get(key)
    if prob is None:
        if len(_PROBLEMS) >= 16:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        prob = _PROBLEMS[key] = build()
        return prob, False
    return prob, True


def ocp_problem(vehicle, thruster, mechanism, constraints, limits, plan_limits, kind, N, *, warm: bool,
                compiled: bool | None, max_cpu_time: float = 20.0, objective: str = "time", solver: str = "ipopt",
                nmpc: bool = False):
    """The built minimum-time OCP of a goal kind, for re-solves from a measured state (a closed loop).

    Parameters
    ----------
    vehicle : Vehicle
        The controller's hull model.
    thruster : Thruster
        The propulsion.
    mechanism : Mechanism
        The device.
    constraints : ConstraintSet
        Its workspace constraints (``default_constraints(mechanism.geometry, limits.device)``).
    limits : ManoeuvreLimits
        The manoeuvre's limits.
    plan_limits : ActuatorLimits
        The planner's limits (``Planner(...).plan_limits``: the actuators' less ruckig's margins).
    kind : type
        The goal class (``HeadingChange``, ...).
    N : int
        Intervals.
    warm : bool
        IPOPT's warm-start settings (small barrier, the previous multipliers) or its cold ones.
    compiled : bool or None
        As for :func:`plan_manoeuvre`.
    max_cpu_time : float
        CPU-time cap of a solve [s].
    objective, solver : str
        As for :func:`plan_manoeuvre`.
    nmpc : bool
        With ``warm``: a closed loop's re-solve settings (IPOPT tol 1e-5, barrier from 1e-6).

    Returns
    -------
    object
        The problem (cached per settings, shared with :func:`plan_manoeuvre`); its ``solve(start,
        goal_values, slack, scale, uscale, guess_X, guess_U, current, lam, measured_start,
        first_box)`` returns ``(X [N+1, 20], U [N, 3], ok, status, iterations, solver time [s],
        wall time [s], multipliers)``; ``jets`` is the strokes' exact (d, v, a, j) along the
        chart's jet (m, m/s, m/s^2, m/s^3).
    """
    return _built_problem(vehicle, thruster, mechanism, constraints, limits, plan_limits, kind, N, objective,
                          solver, max_cpu_time, warm, compiled, nmpc)[0]


def goal_values(goal, duration: float | None = None) -> np.ndarray:
    """The OCP's goal parameters of ``goal``.

    Parameters
    ----------
    goal : Goal
        The goal.
    duration : float, optional
        The fixed horizon of a minimum-energy plan [s].

    Returns
    -------
    ndarray (5,)
        (delta_psi [rad], delta_z [m], x [m], y [m], fixed T [s] or 0).
    """
    return _goal_values(goal, duration)


def ocp_dynamics(vehicle, thruster) -> ca.Function:
    """The OCP's state derivative.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The propulsion.

    Returns
    -------
    casadi.Function
        f(X [20], U [3], v_c [3] NED m/s) -> dX/dt (:data:`STATE_NAMES`, :data:`CONTROL_NAMES`, SI).
    """
    return _system(vehicle, thruster)[1]


def _built_problem(vehicle, thruster, mechanism, constraints, limits, plan_limits, kind, N, objective, solver,
                   max_cpu_time, warm, compiled, nmpc=False):
    """The (cached) built OCP of these settings and whether it came from the cache."""
    key = (vehicle, thruster, mechanism.geometry, constraints, limits, plan_limits, kind, N, objective, solver,
           float(max_cpu_time), bool(warm), compiled, bool(nmpc))
    try:
        hash(key)
    except TypeError:
        key = None

    def build():
        return _Problem(vehicle, thruster, mechanism, constraints, limits, plan_limits, kind, N, objective, solver,
                        max_cpu_time, warm, compiled if compiled is not None else "cached", nmpc)

    return _problem(key, build) if key is not None else (build(), False)


# ----------------------------------------------------------------------------- guesses
def _simulate_chart(stage_map, start, chart, T, N, n_profile=None):
    """RK4 of the OCP's states under a chart profile chart(t) (callable -> (u, ud, udd, w))."""
    t = np.linspace(0.0, T, N + 1)
    X = np.zeros((N + 1, _NX))
    X[0, :13] = start
    X[0, _IT] = T
    U = np.zeros((N, _NU))
    for k in range(N + 1):
        u, ud, udd, w = chart(t[k])
        X[k, _IU], X[k, _IUD], X[k, _IUDD] = u, ud, udd
        if k < N:
            U[k, :2] = w
            X[k + 1] = np.asarray(stage_map(X[k], U[k], np.zeros(3))).ravel()
            X[k + 1, 13:19] = 0.0  # overwritten by the profile at the next node
    return t, X, U


def _bump(direction, amplitude, T, reverse: bool = False):
    """A smooth tilt-and-return profile (sin^2, or one period of sin^3 with ``reverse``) and its jet."""
    d = np.asarray(direction, float)

    def chart(t):
        x = math.pi * min(max(t / T, 0.0), 1.0)
        om = math.pi / T
        if not reverse:
            # sin^2 x = (1 - cos 2x) / 2
            f = (1 - math.cos(2 * x)) / 2
            f1 = om * math.sin(2 * x)
            f2 = 2 * om**2 * math.cos(2 * x)
            f3 = -4 * om**3 * math.sin(2 * x)
        else:
            f = math.sin(2 * x) / 1.0 * math.sin(x) ** 2
            # differentiate numerically: only a guess
            hs = 1e-4 * T
            vals = [math.sin(2 * math.pi * min(max((t + i * hs) / T, 0.0), 1.0)) *
                    math.sin(math.pi * min(max((t + i * hs) / T, 0.0), 1.0)) ** 2 for i in (-1, 0, 1)]
            f1 = (vals[2] - vals[0]) / (2 * hs)
            f2 = (vals[2] - 2 * vals[1] + vals[0]) / hs**2
            f3 = 0.0
        return amplitude * f * d, amplitude * f1 * d, amplitude * f2 * d, amplitude * f3 * d
    return chart


def _steering(rhs, start):
    """Chart directions of the largest yaw and pitch acceleration at the start (sensitivities)."""
    X = ca.SX.sym("X", _NX)
    f = rhs(X, ca.DM.zeros(_NU), ca.DM.zeros(3))
    J = ca.Function("sens", [X], [ca.jacobian(f[[10, 11]], X[_IU])])
    x0 = np.concatenate([start, np.zeros(_NX - 13)])
    S = np.asarray(J(x0))  # rows (q_dot, r_dot), columns (ux, uy)
    yaw = S[1] / max(np.linalg.norm(S[1]), 1e-12)
    pitch = S[0] / max(np.linalg.norm(S[0]), 1e-12)
    return yaw, pitch


def _reach(constraints, direction, margin):
    """|u| of the workspace boundary along a chart direction, less the margin (a ray of beta_max)."""
    alpha = math.atan2(direction[1], direction[0]) % (2 * math.pi)
    b, _ = beta_max(constraints, np.array([alpha]))
    return math.sin(float(b[0])) * (1 - 10 * margin) - 1e-3


# ----------------------------------------------------------------------------- the API
def _check(vehicle, device, goal, objective, N, solver, substeps, duration, max_cpu_time, compiled=False):
    if not isinstance(goal, Goal):
        raise InputTypeError(f"goal must be a HeadingChange, DepthChange, Helix, TurningCircle or ReachPoint, "
                             f"got {type(goal).__name__}")
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if solver not in SOLVERS:
        raise InputError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if solver == "fatrop" and not ca.has_nlpsol("fatrop"):
        raise InputError("solver 'fatrop' is not available in this CasADi build; use 'ipopt'")
    for name, val, lo, hi in (("N", N, 5, 1000), ("substeps", substeps, 1, 20)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or not lo <= val <= hi:
            raise InputError(f"{name} must be an integer in [{lo}, {hi}], got {val!r}")
    if duration is not None:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
                math.isfinite(duration) and 0.1 <= duration <= 1e4):
            raise InputError(f"duration must be a number in [0.1, 1e4] s, got {duration!r}")
        if objective != "energy":
            raise InputError("duration is the fixed horizon of objective='energy'; the minimum-time plan finds its own")
    if isinstance(max_cpu_time, bool) or not isinstance(max_cpu_time, (int, float)) or not max_cpu_time > 0:
        raise InputError(f"max_cpu_time must be a number > 0 s, got {max_cpu_time!r}")
    if compiled not in (True, False, None):
        raise InputError(f"compiled must be True, False or None, got {compiled!r}")


def _goal_values(goal, T_fixed):
    dpsi = getattr(goal, "delta_psi", getattr(goal, "psi", 0.0))
    dz = getattr(goal, "delta_z", 0.0)
    return np.array([dpsi, dz, getattr(goal, "x", 0.0), getattr(goal, "y", 0.0), T_fixed or 0.0])


def _guess(prob, substeps, constraints, limits, goal, start):
    """A physical first guess: a smooth tilt towards the goal, its duration by secant on the goal."""
    yaw_dir, pitch_dir = _steering(prob.rhs, start)
    N = prob.N
    dpsi = float(getattr(goal, "delta_psi", 0.0))
    dz = float(getattr(goal, "delta_z", 0.0))
    if isinstance(goal, ReachPoint):
        dpsi = math.atan2(goal.y, goal.x) if goal.x > 0 or goal.y else goal.psi
    yaw_d = np.sign(dpsi) * yaw_dir if abs(dpsi) > 0 else np.zeros(2)
    pitch_d = -np.sign(dz) * pitch_dir if abs(dz) > 0 else np.zeros(2)
    if isinstance(goal, Helix):
        direction = yaw_d + 0.5 * pitch_d
    else:
        direction = yaw_d if abs(dpsi) > 0 else pitch_d
    direction = direction / max(np.linalg.norm(direction), 1e-12)
    amp = 0.7 * _reach(constraints, direction, limits.workspace_margin)

    def miss(T):
        prof = _bump(direction, amp, T, reverse=abs(dpsi) == 0)
        # RK4 steps of at most 50 ms: the yaw rate answers a tilt within ~0.3 s (measured), so
        # longer steps of a long guess diverge
        sub = max(substeps, math.ceil(T / (N * 0.05)))
        _, X, U = _simulate_chart(_stage(prob.rhs, sub, N), start, prof, T, N)
        if abs(dpsi) > 0:
            return X[-1, 5] - dpsi, X, U
        return X[-1, 2] - dz, X, U

    speed = goal.speed
    if isinstance(goal, ReachPoint):
        T = math.hypot(goal.x, goal.y) / speed * 1.2
    elif abs(dpsi) > 0:
        # ~0.6 rad/s: the REMUS-class hull's yaw rate at full tilt (measured 0.66 rad/s)
        T = max(2.0, abs(dpsi) / 0.6)
    else:
        T = max(2.0, abs(dz) / (0.3 * speed) * 2)
    m, X, U = miss(T)
    # a few secant steps on T: the guess reaches roughly the goal (an exact one is the OCP's job)
    T_prev, m_prev = T * 1.5, miss(T * 1.5)[0]
    for _ in range(8):
        if abs(m) < 0.05 * max(abs(dpsi), abs(dz), 1e-3) or m == m_prev:
            break
        Tn = T - m * (T - T_prev) / (m - m_prev)
        Tn = min(max(Tn, 0.5 * T), 2.0 * T, 600.0)
        T_prev, m_prev = T, m
        T = max(Tn, 0.5)
        m, X, U = miss(T)
    X[:, _IT] = T
    U[:, 2] = 0.0
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(U))):
        # a guess that diverged: the straight run at the start, the OCP finds its way from there
        X = np.tile(np.concatenate([start, np.zeros(_NX - 13)]), (N + 1, 1))
        X[:, 0] = goal.speed * np.linspace(0.0, T, N + 1)
        X[:, _IT] = T
        U = np.zeros((N, _NU))
    return X, U


def _scales(guess_X, start, goal, thruster):
    span = max(np.abs(guess_X[:, :3]).max(), 1.0)
    speed = max(goal.speed, 0.1)
    T = float(guess_X[0, _IT])
    scale = np.array([span, span, span, 1, 1, 1, speed, speed, speed, 1, 1, 1,
                      max(abs(start[12]), 1.0), 0.5, 0.5, 1.0, 1.0, 5.0, 5.0, T])
    uscale = np.array([50.0, 50.0, _thruster_ndot_max(thruster)])
    return scale, uscale


def plan_manoeuvre(vehicle, device, goal: Goal, *, thruster=None, limits: ManoeuvreLimits | None = None,
                   objective: str = "time", N: int = 50, solver: str = "ipopt", duration: float | None = None,
                   substeps: int = 2, current=(0.0, 0.0, 0.0), rate: float = 1000.0, check: bool = True,
                   track_tolerance: float = 0.01, heading_tolerance: float = math.radians(1.0),
                   goal_tolerance: float = 0.01, sim_dt: float = 0.01, warm_start: ManoeuvrePlan | None = None,
                   max_cpu_time: float = 20.0, compiled: bool | None = False) -> ManoeuvrePlan:
    """Plan a manoeuvre of ``vehicle`` steered by ``device`` (optimal control, then the planner, then a check).

    See the module docstring for the OCP, the timing choice and the consistency check.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (SI).
    device : Geometry or Mechanism
        The thrust-vectoring mechanism.
    goal : HeadingChange, DepthChange, Helix, TurningCircle or ReachPoint
        What to do (relative to a straight steady run at ``goal.speed``).
    thruster : Thruster, optional
        The propulsion (default ``Thruster.for_vehicle(vehicle)``).
    limits : ManoeuvreLimits, optional
        Actuator, device, rpm and vehicle state limits (default :class:`ManoeuvreLimits`).
    objective : {"time", "energy"}
        Minimum time (free T), or minimum shaft energy at the fixed ``duration``.
    N : int
        Shooting intervals (5 to 1000; default 50).
    solver : {"ipopt", "fatrop"}
        The NLP solver (FATROP exploits the stage structure; both give the same optimum).
    duration : float, optional
        The horizon of ``objective="energy"`` [s] (default 1.3 times the minimum time, planned first).
    substeps : int
        RK4 steps per interval of the initial guess's simulation (default 2).
    current : (float, float, float)
        Constant ocean current, NED [m/s] (the OCP and the simulation).
    rate : float
        Control rate of the stroke setpoints [Hz] (default 1 kHz).
    check : bool
        Simulate the setpoints and check them against the OCP (default True).
    track_tolerance : float
        Largest position difference between simulation and OCP at the nodes, as a fraction of the
        distance travelled (default 1 %).
    heading_tolerance : float
        Largest heading error of the simulation at the end [rad] (default 1 deg).
    goal_tolerance : float
        Largest depth / point error at the end, as a fraction of the goal's depth change or
        distance (default 1 %).
    sim_dt : float
        Step of the simulation [s].
    warm_start : ManoeuvrePlan, optional
        A previous plan: its states and controls (re-sampled onto this N) start the solve, and its
        multipliers too when the problem is the same (IPOPT).
    max_cpu_time : float
        CPU-time cap of each solve [s] (default 20).
    compiled : bool or None
        The OCP's stage functions as compiled C (:data:`KERNEL_FLAGS`; about 10x faster per
        iteration than CasADi's virtual machine): True builds them if the disk cache has none
        (about 45 s, once per vehicle, device, limits, goal kind and N; a line on stderr says
        so), None uses them only when already cached, False (default) never. Without a
        compiler (or when the build fails) the virtual machine is used, with one warning.

    Returns
    -------
    ManoeuvrePlan
        The plan: OCP solution, verified stroke trajectory, simulation, solver statistics.

    Raises
    ------
    InputError, InputTypeError
        Bad arguments (named with the accepted range).
    PlanningError
        A goal the vehicle cannot reach under the limits (the speed beyond ``rpm_max``, a depth
        outside ``limits.depth``), a solve that fails (names the solver's status), a trajectory
        the planner's acceptance test refuses (names the limit).
    ManoeuvreConsistencyError
        The simulated setpoints miss the OCP's prediction (names the tolerance and the numbers).
    """
    _check(vehicle, device, goal, objective, N, solver, substeps, duration, max_cpu_time, compiled)
    limits = limits if limits is not None else ManoeuvreLimits()
    if not isinstance(limits, ManoeuvreLimits):
        raise InputTypeError(f"limits must be a ManoeuvreLimits, got {type(limits).__name__}")
    thruster = thruster if thruster is not None else Thruster.for_vehicle(vehicle)
    current = np.asarray(current, float).reshape(3)
    if not np.all(np.isfinite(current)):
        raise InputError(f"current must be finite, got {current.tolist()}")
    mechanism = mechanism_of(device)
    constraints = default_constraints(mechanism.geometry, limits.device)
    if isinstance(goal, (DepthChange, Helix)):
        lo, hi = limits.depth
        if not lo <= goal.delta_z <= hi:
            raise PlanningError(f"{goal.describe()}: the depth change {goal.delta_z:g} m leaves the allowed depth "
                                f"range [{lo:g}, {hi:g}] m (limits.depth)", constraint="depth")
    if objective == "energy" and duration is None:
        fastest = plan_manoeuvre(vehicle, device, goal, thruster=thruster, limits=limits, objective="time", N=N,
                                 solver=solver, substeps=substeps, current=current, rate=rate, check=False,
                                 max_cpu_time=max_cpu_time, compiled=compiled)
        duration = 1.3 * fastest.duration
        warm_start = warm_start or fastest
    # the planner checks v/a/j; the force limit needs the real, varying thrust, which its force
    # model (a constant propeller load) has not: the OCP's force rows and _check_forces own it
    planner = Planner(mechanism, dataclasses.replace(limits.actuators, f_max=None), constraints=constraints,
                      rate=rate)
    rpm_max = limits.rpm_max or _thruster_rpm_max(thruster)
    prob, cached = _built_problem(vehicle, thruster, mechanism, constraints, limits, planner.plan_limits, type(goal),
                                  N, objective, solver, max_cpu_time, warm_start is not None, compiled)
    build_time = 0.0 if cached else prob.build_time
    start = trim(vehicle, thruster, goal.speed, rpm_max=rpm_max, system=prob.system)
    notes = []
    lam = None
    warm = warm_start is not None
    if warm:
        gX, gU = _resample(warm_start, N)
        if duration is not None:
            gX[:, _IT] = duration
        lam = getattr(warm_start, "_lam", None)
        # the multipliers and primal point belong to one problem: the same rows and variables
        # (goal kind, objective, force rows, N, solver), else only the states start the solve
        if lam is not None and not (warm_start.stats.solver == solver and warm_start.objective == objective
                                    and type(warm_start.goal) is type(goal) and lam[0].size == prob.lbg.size
                                    and lam[1].size == prob.lbx_si.size):
            lam = None
    else:
        gX, gU = _guess(prob, substeps, constraints, limits, goal, start)
        if duration is not None:
            gX[:, _IT] = duration
    scale, uscale = _scales(gX, start, goal, thruster) if lam is None else (lam[2], lam[3])
    gvals = _goal_values(goal, duration)
    total = 0.0
    solves = 0
    last_error = None
    # coarse grids leave the stroke rates more room between the nodes: start with more slack
    slacks = _SLACKS if N >= 40 else _SLACKS[1:]
    if warm and getattr(warm_start.stats, "slack", 0.0) in slacks:
        slacks = slacks[slacks.index(warm_start.stats.slack):]
    for slack in slacks:
        Xv, Uv, ok, status, iters, elapsed, wall, lam_new = prob.solve(start, gvals, slack, scale, uscale, gX, gU,
                                                                        current, lam)
        total += wall
        solves += 1
        if not ok:
            fm = limits.actuators.f_max
            forces_text = "" if fm is None else f", f_max = ({fm[0]:g}, {fm[1]:g}) N with the real thrust"
            raise PlanningError(f"{goal.describe()}: the {solver} solve of the OCP failed ({status}, {iters} "
                                f"iterations, {elapsed:.3g} s); the goal may be beyond the limits (rpm_max = "
                                f"{rpm_max:g} rpm, the workspace, v/a/j of the sliders{forces_text}, |pitch| <= "
                                f"{math.degrees(limits.pitch_max):g} deg)", constraint=f"{solver}: {status}")
        stats = SolveStats(solver, status, ok, iters, elapsed, build_time, total, solves, slack, warm,
                           constructed=(solves == 1 and not cached))
        try:
            traj, note = _trajectory(planner, Xv, Uv, elapsed)
        except PlanningError as exc:
            last_error = exc
            notes.append(f"slack {slack:g}: {exc}; re-solved with more slack")
            gX, gU, lam = Xv, Uv, lam_new
            continue
        notes.append(note)
        break
    else:
        raise PlanningError(f"{goal.describe()}: the OCP's attitude exceeds a limit between its nodes even with "
                            f"{slacks[-1]:g} of every limit kept free: {last_error}",
                            constraint=getattr(last_error, "constraint", None))
    if prob.forces is not None:
        _check_forces(prob, Xv, Uv, current, limits, goal)
    times = np.linspace(0.0, Xv[0, _IT], N + 1)
    strokes = np.asarray(prob.jets(Xv[:, _IU].T, Xv[:, _IUD].T, Xv[:, _IUDD].T, np.zeros((2, N + 1)))[0]).T
    h = Xv[0, _IT] / N
    pw = np.asarray(prob.power.map(N + 1)(Xv.T, current)).ravel()
    energy = float(h * np.sum((pw[:-1] + pw[1:]) / 2))
    plan = ManoeuvrePlan(goal=goal, objective=objective, times=times, states=Xv, controls=Uv, strokes=strokes,
                         duration=float(Xv[0, _IT]), energy=energy, trajectory=traj, run=None, stats=stats,
                         start=start, notes=tuple(notes))
    object.__setattr__(plan, "_lam", lam_new)
    if not check:
        return plan
    run, errors = _consistency(vehicle, mechanism, thruster, plan, current, sim_dt, track_tolerance,
                               heading_tolerance, goal_tolerance)
    out = dataclasses.replace(plan, run=run, errors=errors)
    object.__setattr__(out, "_lam", lam_new)
    return out


#: Samples per interval of the dense force check (:func:`_check_forces`).
FORCE_SAMPLES = 8


def _check_forces(prob, X, U, current, limits, goal):
    """The sliders' forces on a dense re-sampling of the plan, with the real thrust, against f_max.

    The chart from its exact cubic in every interval, the vehicle's states linear between the
    nodes; |f| + F_c (the Coulomb friction, either sign) <= f_max, else a PlanningError naming
    the time, the slider and the force.
    """
    N = U.shape[0]
    h = X[0, _IT] / N
    tau = (np.arange(FORCE_SAMPLES) + 0.5) / FORCE_SAMPLES
    k = np.repeat(np.arange(N), FORCE_SAMPLES)
    s = np.tile(tau, N) * h
    w = U[k, :2]
    u0, ud0, udd0 = X[k][:, _IU], X[k][:, _IUD], X[k][:, _IUDD]
    u = u0 + ud0 * s[:, None] + udd0 * s[:, None] ** 2 / 2 + w * s[:, None] ** 3 / 6
    ud = ud0 + udd0 * s[:, None] + w * s[:, None] ** 2 / 2
    udd = udd0 + w * s[:, None]
    frac = np.tile(tau, N)[:, None]
    Xs = X[k] * (1 - frac) + X[k + 1] * frac
    need = prob.force_need(Xs, u, ud, udd, current)
    payload = prob.payload
    ratio = need / np.asarray(limits.actuators.f_max)
    worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if not ratio[worst] <= 1.0 + 1e-6:
        t = (k[worst[0]] + tau[worst[0] % FORCE_SAMPLES]) * h
        raise PlanningError(f"{goal.describe()}: slider d{worst[1] + 2} needs {need[worst]:.4g} N at t = {t:.3f} s "
                            f"(with the real thrust and {payload.coulomb:g} N of Coulomb friction), over f_max = "
                            f"{limits.actuators.f_max[worst[1]]:g} N", constraint=f"f_max[d{worst[1] + 2}]")
    return float(np.max(ratio))


def _resample(plan: ManoeuvrePlan, N: int):
    """A previous plan's states and controls on N intervals (linear in normalised time)."""
    n0 = plan.states.shape[0] - 1
    s0 = np.linspace(0, 1, n0 + 1)
    s1 = np.linspace(0, 1, N + 1)
    X = np.stack([np.interp(s1, s0, plan.states[:, i]) for i in range(_NX)], axis=1)
    c0 = (np.arange(n0) + 0.5) / n0
    c1 = (np.arange(N) + 0.5) / N
    U = np.stack([np.interp(c1, c0, plan.controls[:, i]) for i in range(_NU)], axis=1)
    return X, U


def _trajectory(planner: Planner, X, U, solve_time):
    """The OCP's attitude as a verified Trajectory at the OCP's timing (see the module docstring)."""
    N = U.shape[0]
    T = float(X[0, _IT])
    t = np.linspace(0.0, T, N + 1)
    path = TimedChartPath(t, X[:, _IU], X[:, _IUD], X[:, _IUDD], U[:, :2])
    bound = path.bind(planner.mechanism)
    profile = TimeProfile(t=t, s=t.copy(), sd=np.ones(N + 1), sdd=np.zeros(N + 1), sigma=np.zeros(N),
                          solve_time=solve_time, status="vehicle OCP (s = t)")
    per = dense_ratios(bound, profile, planner.plan_limits, planner.dt, planner.dense)
    ok, worst, ratios = plan_ratios(per, planner.plan_limits, planner.limits)
    if not ok:
        k = max(ratios, key=ratios.get)
        raise PlanningError(f"the OCP's attitude reaches {worst:.6g} of a planning limit between its nodes "
                            f"({k}: {ratios[k]:.6g} of the actuators')", constraint=k)
    dt = planner.dt
    n = int(math.ceil(T / dt - 1e-9)) + 1
    ticks = np.minimum(np.arange(n) * dt, T)
    P = bound.sample(ticks)
    pos, vel, acc = P.d, P.dd.copy(), P.ddd.copy()
    cert = certify_ticks(pos, vel, acc, planner.limits, dt)
    if not cert.ok(CERTIFY_TOLERANCE, planner.limits, dt):
        raise PlanningError(f"ruckig does not reproduce the OCP's stroke ticks (largest deviation "
                            f"{cert.position:.3g} m)", constraint="ruckig tracking")
    vel[-1] = 0.0
    acc[-1] = 0.0
    jerk = np.zeros_like(acc)
    jerk[1:] = np.diff(acc, axis=0) / dt
    emitted = EnforcedSamples(ticks, pos, vel, acc, jerk, ticks, pos, vel, acc)
    traj = planner.acceptance.accept_plan(emitted, P.u, ticks, path, planned_duration=T, planned_ratios=ratios,
                                          solve_time=solve_time, route="vehicle manoeuvre (OCP timing)",
                                          notes=[f"the OCP's attitude at its own timing (s = t), {N} intervals"])
    return traj, f"dense check: largest ratio {worst:.4g} of the planning limits"


def _consistency(vehicle, mechanism, thruster, plan: ManoeuvrePlan, current, dt, track_tol, heading_tol, goal_tol):
    """Simulate the plan's stroke setpoints and compare with the OCP (raises on a missed tolerance)."""
    # the propeller follows the OCP's own shaft speed: piecewise linear between the nodes (n_dot
    # is a piecewise-constant control), held after the end
    # (clipped to n_max: IPOPT meets its bounds to its tolerance, ~1e-8 relative)
    times, n = plan.times, np.clip(plan.states[:, _IN], -thruster.n_max, thruster.n_max)

    def rpm_profile(t):
        return 60.0 * np.interp(t, times, n)

    run = simulate(vehicle, mechanism, plan.trajectory, plan.duration, thruster=thruster, current=tuple(current),
                   dt=dt, x0=plan.start.copy(), rpm=rpm_profile)
    pos_sim = np.stack([np.interp(plan.times, run.t, run.eta[:, i]) for i in range(3)], axis=1)
    pos_ocp = plan.states[:, :3]
    distance = float(np.sum(np.linalg.norm(np.diff(pos_ocp, axis=0), axis=1)))
    track = float(np.linalg.norm(pos_sim - pos_ocp, axis=1).max())
    errors = {"track": track, "distance": distance, "track_ratio": track / max(distance, 1e-12)}
    g = plan.goal
    end = run.eta[-1]
    what = []
    if errors["track_ratio"] > track_tol:
        what.append(("track", f"the simulated track is {track:.4g} m from the OCP's prediction, "
                     f"{100 * errors['track_ratio']:.3g} % of the {distance:.4g} m travelled (tolerance "
                     f"{100 * track_tol:g} %)", track, track_tol * distance))
    if isinstance(g, (HeadingChange, TurningCircle, Helix, ReachPoint)):
        target = g.psi if isinstance(g, ReachPoint) else g.delta_psi
        err = float(abs(end[5] - target))
        errors["heading"] = err
        if err > heading_tol:
            what.append(("heading", f"the simulated heading misses the goal by {math.degrees(err):.4g} deg "
                         f"(tolerance {math.degrees(heading_tol):g} deg)", err, heading_tol))
    if isinstance(g, (DepthChange, Helix)):
        err = float(abs(end[2] - g.delta_z))
        errors["depth"] = err
        if err > goal_tol * abs(g.delta_z):
            what.append(("depth", f"the simulated depth misses the goal by {err:.4g} m, "
                         f"{100 * err / abs(g.delta_z):.3g} % of {abs(g.delta_z):g} m (tolerance "
                         f"{100 * goal_tol:g} %)", err, goal_tol * abs(g.delta_z)))
    if isinstance(g, ReachPoint):
        err = float(math.hypot(end[0] - g.x, end[1] - g.y))
        dist = math.hypot(g.x, g.y)
        errors["point"] = err
        if err > goal_tol * dist:
            what.append(("point", f"the simulated end point misses the goal by {err:.4g} m, {100 * err / dist:.3g} % "
                         f"of {dist:.4g} m (tolerance {100 * goal_tol:g} %)", err, goal_tol * dist))
    if what:
        name, msg, measured, tol = what[0]
        raise ManoeuvreConsistencyError(f"{g.describe()}: " + "; ".join(w[1] for w in what),
                                        constraint=name, measured=measured, tolerance=tol)
    return run, errors

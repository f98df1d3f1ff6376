"""Closed loop: the manoeuvre OCP re-solved from the measured state (shrinking-horizon NMPC).

:func:`track_manoeuvre` plans a goal with the controller's model (:func:`plan_manoeuvre`, the
nominal plan), then runs the *plant* — the same hull with other added mass and damping
(:meth:`Vehicle.perturbed <thrustvec_opt.vehicle.hull.Vehicle.perturbed>`), in a current the
controller measures (or, with ``known_current=False``, does not know) — and every ``1/rate`` s
re-solves the OCP from the plant's measured state (the 12 vehicle states, the shaft speed, and
the device chart with its first two time derivatives, which the controller commands itself) to
the same goal, warm-started from the previous solution shifted by one control period, with the
multipliers and the variable scaling of the previous step, to IPOPT's tolerance 1e-5 (an inexact
optimum: the next re-solve follows a period later; what ran is checked). The first control period of each
solution (the chart's piecewise-constant third derivative and the shaft's rate) is applied to
the plant, integrated by RK4 at ``dt`` steps. The horizon shrinks with the manoeuvre (free
final time); once less than two control periods (and at least 0.5 s, ``_TAIL``) remain, the
last solution is applied to its end. Every re-solve starts from the chart jet the device is at,
so the commanded attitude is C2 across the re-plans. A warm re-solve that fails is retried with
IPOPT's cold settings over the remaining time stretched 1, 1.5 and 2.5 times (the plant may now
need to overshoot the goal and come back); the run's notes list each retry. The re-solve's
start node is the measured state, between the previous plan's nodes: its own rows are freed and
its first interval's stroke v, a are held to 97 % of the actuators' limits (the later intervals
to the planning limits with the nominal plan's slack).

Checks of the result (a closed loop that breaks a limit is an error, not a run): the strokes'
velocity, acceleration and jerk of the executed attitude, through the exact inverse-kinematics
derivatives on every RK4 step, within the actuators' limits; the chart inside the workspace
(the constraint set's margins, on every step); a failed re-solve raises
:class:`~thrustvec_opt.errors.PlanningError` with the step and the solver's status.

Reported: the track error against the nominal plan (position at equal times, while the nominal
plan runs), the goal errors at the end (heading, yaw rate), and per step the solver's wall time
and iterations. The re-solves of the device's stroke segment through :meth:`Planner.retarget`
(the issue's route to exportable setpoints for a closed loop) are not done here: the executed
attitude is checked against the limits directly (above), not turned into a ``Trajectory``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..analysis.constraints import default_constraints
from ..errors import InputError, InputTypeError, ManoeuvreConsistencyError, PlanningError
from ..kinematics.mechanism import mechanism_of
from ..planning.planner import Planner
from ..util.interrupt import checkpoint
from ..util.resources import progress_bar
from .checks import number
from .goals import HeadingChange, ManoeuvreLimits, TurningCircle
from .hull import Vehicle
from .manoeuvre import CONTROL_NAMES, STATE_NAMES, ManoeuvrePlan, goal_values, ocp_dynamics, ocp_problem, plan_manoeuvre
from .thruster import Thruster

__all__ = ["track_manoeuvre", "ClosedLoopRun", "GOALS"]

_NX, _NU = len(STATE_NAMES), len(CONTROL_NAMES)
_IT = STATE_NAMES.index("T")
_IU = slice(STATE_NAMES.index("ux"), STATE_NAMES.index("uy") + 1)
_IUD = slice(STATE_NAMES.index("ux_dot"), STATE_NAMES.index("uy_dot") + 1)
_IUDD = slice(STATE_NAMES.index("ux_ddot"), STATE_NAMES.index("uy_ddot") + 1)

#: Goals the closed loop accepts: those whose terminal conditions are absolute in the world frame
#: (heading, yaw rate); a depth change also fixes the final pitch to the start's, which a
#: re-solve from the measured state would move.
GOALS = (HeadingChange, TurningCircle)


#: Remaining manoeuvre time [s] below which the loop stops re-solving and runs the last
#: solution to its end: N intervals over the last few tenths of a second are a hard, nearly
#: degenerate NLP (measured: IPOPT's iterations grow from ~25 to 60-350 below 0.3 s), and
#: what is left there is the return of the tilt to rest.
_TAIL = 0.5
#: Fraction of the actuators' v and a limits the first interval of a re-solve may use.
_FIRST_INTERVAL = 0.97
#: Horizon stretch factors of the cold retries after a failed warm re-solve.
_RETRIES = (1.0, 1.5, 2.5)


@dataclass(frozen=True)
class ClosedLoopRun:
    """A closed-loop run of the plant under the re-solved OCP.

    Parameters
    ----------
    times : ndarray [M]
        Time [s].
    states : ndarray [M, 13]
        The plant's states (x, y, z [m], phi, theta, psi [rad], u, v, w [m/s], p, q, r
        [rad/s], n [rev/s]).
    chart : ndarray [M, 2]
        The device's chart u (n_x, n_y) commanded.
    strokes : ndarray [M, 2]
        The slider strokes (d2, d3) [m] of that chart.
    nominal : ManoeuvrePlan
        The open-loop plan with the controller's model (no current).
    step_times : ndarray [K]
        Start time of each re-solve [s].
    solve_times : ndarray [K]
        Wall time of each re-solve [s] (the solver's own, IPOPT's ``t_wall_total``).
    iterations : ndarray [K]
        Iterations of each re-solve.
    horizons : ndarray [K]
        The remaining manoeuvre time T each re-solve found [s].
    errors : dict
        ``track`` [m]: largest distance to the nominal plan's position at equal times (while it
        runs); ``distance`` [m]: the nominal plan's distance travelled; ``heading`` [rad]: the
        final heading error; ``yaw_rate`` [rad/s]: the final |r|; ``limit_ratio``: the largest
        |stroke rate| / actuator limit over v, a, j; ``workspace_margin``: the smallest
        constraint value (>= 0 inside).
    rate : float
        Re-solve rate [Hz].
    notes : tuple of str
        What the loop did besides the plain re-solves.
    """

    times: np.ndarray
    states: np.ndarray
    chart: np.ndarray
    strokes: np.ndarray
    nominal: ManoeuvrePlan
    step_times: np.ndarray
    solve_times: np.ndarray
    iterations: np.ndarray
    horizons: np.ndarray
    errors: dict = field(default_factory=dict)
    rate: float = 10.0
    notes: tuple = ()

    def summary(self) -> dict:
        """Plain numbers of the run.

        Returns
        -------
        dict
            ``duration`` [s], ``steps``, the :attr:`errors` (SI), the median and largest solve
            time [s] and the median iterations.
        """
        st = self.solve_times
        return {"duration": float(self.times[-1]), "steps": int(st.size), **{k: float(v) for k, v in
                                                                             self.errors.items()},
                "solve_time_median": float(np.median(st)) if st.size else 0.0,
                "solve_time_max": float(np.max(st)) if st.size else 0.0,
                "iterations_median": float(np.median(self.iterations)) if st.size else 0.0}


def _rk4_step(rhs) -> ca.Function:
    """One RK4 step of the OCP's 20-state dynamics with the step h an input."""
    X, U, vc, h = ca.SX.sym("X", _NX), ca.SX.sym("U", _NU), ca.SX.sym("vc", 3), ca.SX.sym("h")
    k1 = rhs(X, U, vc)
    k2 = rhs(X + h / 2 * k1, U, vc)
    k3 = rhs(X + h / 2 * k2, U, vc)
    k4 = rhs(X + h * k3, U, vc)
    return ca.Function("plant_step", [X, U, vc, h], [X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])


def _shifted(X, U, shift):
    """A solution's nodes and controls moved on by ``shift`` seconds (the rest of its horizon)."""
    N = U.shape[0]
    T = X[0, _IT]
    t_old = np.linspace(0.0, T, N + 1)
    t_new = shift + np.linspace(0.0, T - shift, N + 1)
    Xs = np.stack([np.interp(t_new, t_old, X[:, i]) for i in range(_NX)], axis=1)
    mid = (t_new[:-1] + t_new[1:]) / 2
    idx = np.clip(np.searchsorted(t_old, mid, side="right") - 1, 0, N - 1)
    Xs[:, _IT] = T - shift
    return Xs, U[idx].copy()


def track_manoeuvre(vehicle: Vehicle, device, goal, *, plant: Vehicle | None = None, current=(0.0, 0.0, 0.0),
                    rate: float = 10.0, N: int = 20, thruster: Thruster | None = None,
                    limits: ManoeuvreLimits | None = None, compiled: bool | None = True, dt: float = 0.01,
                    settle: float = 1.0, max_cpu_time: float = 5.0, known_current: bool = True,
                    heading_tolerance: float = math.radians(1.0), progress: bool | None = None) -> ClosedLoopRun:
    """Steer ``plant`` to ``goal`` by re-solving the manoeuvre OCP of ``vehicle`` at ``rate`` Hz.

    See the module docstring for the loop, its checks and what it reports.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    device : Geometry or Mechanism
        The thrust-vectoring mechanism.
    goal : HeadingChange or TurningCircle
        What to do, from a straight steady run at ``goal.speed`` (see :data:`GOALS`).
    plant : Vehicle, optional
        The simulated hull (default ``vehicle``: no model error), e.g.
        ``vehicle.perturbed(added_mass=1.1, damping=0.9)``.
    current : (float, float, float)
        Constant ocean current acting on the plant, NED [m/s].
    known_current : bool
        True (default): the controller's re-solves use the current (as an AUV measures it, by
        its DVL's water track against the bottom track); the nominal plan does not. False: the
        controller plans without it and sees it only through the measured state (its model
        then explains the drift as sideslip, and its re-solves are likely to fail).
    rate : float
        Re-solve rate [Hz], in [1, 100] (default 10).
    N : int
        Intervals of each re-solve (default 20).
    thruster : Thruster, optional
        Default ``Thruster.for_vehicle(vehicle)`` (the plant has the same propulsion).
    limits : ManoeuvreLimits, optional
        As for :func:`plan_manoeuvre`.
    compiled : bool or None
        As for :func:`plan_manoeuvre` (default True: the compiled stage functions).
    dt : float
        RK4 step of the plant [s] (at most 1/(2 rate)).
    settle : float
        Simulated time after the last plan's end [s] (chart at rest), for the final errors.
    max_cpu_time : float
        CPU-time cap of each re-solve [s] (> 0).
    heading_tolerance : float
        Largest final heading error [rad] (default 1 deg): a run that ends farther off raises.
    progress : bool, optional
        Progress bar over the control steps (None: after 2 s).

    Returns
    -------
    ClosedLoopRun
        The run, the nominal plan, the per-step solve statistics and the errors.

    Raises
    ------
    InputError, InputTypeError
        Bad arguments (named with the accepted range).
    PlanningError
        The nominal plan or a re-solve fails (the step's time and the solver's status), or the
        executed attitude breaks an actuator limit (v, a, j; f_max with the real thrust when
        set) or leaves the workspace (named).
    ManoeuvreConsistencyError
        The run ends farther than ``heading_tolerance`` off the goal's heading.
    """
    if not isinstance(goal, GOALS):
        raise InputTypeError(f"track_manoeuvre takes a HeadingChange or TurningCircle goal (terminal conditions "
                             f"absolute in the world frame), got {type(goal).__name__}")
    if not isinstance(vehicle, Vehicle) or (plant is not None and not isinstance(plant, Vehicle)):
        raise InputTypeError("vehicle and plant must be Vehicle instances")
    rate = number("track_manoeuvre", "rate", rate, minimum=1.0, maximum=100.0)
    max_cpu_time = number("track_manoeuvre", "max_cpu_time", max_cpu_time, positive=True)
    heading_tolerance = number("track_manoeuvre", "heading_tolerance", heading_tolerance, positive=True)
    if not isinstance(known_current, (bool, np.bool_)):
        raise InputTypeError(f"known_current must be True or False, got {known_current!r}")
    dt = number("track_manoeuvre", "dt", dt, positive=True, maximum=0.5 / rate)
    settle = number("track_manoeuvre", "settle", settle, minimum=0.0, maximum=600.0)
    current = np.asarray(current, float).reshape(3)
    if not np.all(np.isfinite(current)):
        raise InputError(f"current must be finite, got {current.tolist()}")
    plant = plant if plant is not None else vehicle
    limits = limits if limits is not None else ManoeuvreLimits()
    thruster = thruster if thruster is not None else Thruster.for_vehicle(vehicle)
    mechanism = mechanism_of(device)
    constraints = default_constraints(mechanism.geometry, limits.device)

    nominal = plan_manoeuvre(vehicle, mechanism, goal, thruster=thruster, limits=limits, N=N, check=False,
                             compiled=compiled, max_cpu_time=max(max_cpu_time, 20.0))
    lam = getattr(nominal, "_lam", None)
    planner = Planner(mechanism, limits.actuators, constraints=constraints)
    prob = ocp_problem(vehicle, thruster, mechanism, constraints, limits, planner.plan_limits, type(goal), N,
                       warm=True, compiled=compiled, max_cpu_time=max_cpu_time, nmpc=True)
    cold = ocp_problem(vehicle, thruster, mechanism, constraints, limits, planner.plan_limits, type(goal), N,
                       warm=False, compiled=compiled, max_cpu_time=max_cpu_time)
    step = _rk4_step(ocp_dynamics(plant, thruster))
    jets = prob.jets
    scale, uscale = lam[2], lam[3]
    gvals = goal_values(goal)
    # the re-solves keep the nominal plan's slack (a smaller one let the executed rates between
    # the nodes pass the actuators' limits, measured); what ran is checked after the loop
    slack = nominal.stats.slack
    period = 1.0 / rate
    seen = current if known_current else np.zeros(3)
    # the first interval of a re-solve starts between the previous plan's nodes: its stroke
    # v and a against most of the actuators' limits (which the previous plan kept there; the
    # rest, :data:`_FIRST_INTERVAL`, for the excursions between its node, midpoint and end),
    # the rows' own scale being (1 - slack) x the planning limits; jerk (the control) as planned
    keep = 1.0 - slack
    act, pl = limits.actuators, planner.plan_limits
    fv = _FIRST_INTERVAL * np.asarray(act.v_max) / (keep * np.asarray(pl.v_max))
    fa = _FIRST_INTERVAL * np.asarray(act.a_max) / (keep * np.asarray(pl.a_max))
    first_box = np.concatenate([fv, fa, [1.0] * 4, fv, fa, [1.0] * 2])
    # (the force rows, with f_max, as planned)
    first_box = np.concatenate([first_box, np.ones(prob.stage_rows[2] - first_box.size)])

    x = np.concatenate([nominal.start, np.zeros(_NX - 13)])
    X, U = nominal.states.copy(), nominal.controls.copy()
    t = 0.0
    times, states, charts = [0.0], [x[:13].copy()], [x[_IU].copy()]
    jet_log = [np.concatenate([x[_IU], x[_IUD], x[_IUDD], U[0, :2]])]
    step_times, solve_times, iterations, horizons, notes = [], [], [], [], []
    n_steps = math.ceil(nominal.duration * rate)
    bar = progress_bar(total=n_steps, desc="closed loop", unit="step", expected_seconds=0.3 * n_steps,
                       progress=progress)

    def advance(x, X, U, span):
        """Apply a solution's controls to the plant for ``span`` seconds; the new state and log."""
        nonlocal t
        h_int = X[0, _IT] / U.shape[0]
        done = 0.0
        while done < span - 1e-12:
            k = min(int(done / h_int + 1e-9), U.shape[0] - 1)
            # up to the next interval boundary or the end of the span, in steps of at most dt
            end = min((k + 1) * h_int, span) if k < U.shape[0] - 1 else span
            h = min(dt, end - done)
            x = np.asarray(step(x, U[k], current, h)).ravel()
            done += h
            t += h
            times.append(t)
            states.append(x[:13].copy())
            charts.append(x[_IU].copy())
            jet_log.append(np.concatenate([x[_IU], x[_IUD], x[_IUDD], U[k, :2]]))
        return x

    try:
        while X[0, _IT] >= max(2 * period, _TAIL):
            checkpoint()  # a signal recorded by the CLI's handler stops the loop between re-solves
            x = advance(x, X, U, period)
            gX, gU = _shifted(X, U, period)
            gX[0, :_IT] = x[:_IT]
            Xn, Un, ok, status, iters, own, _, lam_new = prob.solve(x[:_IT], gvals, slack, scale, uscale, gX, gU,
                                                                   seen, (lam[0], lam[1], scale, uscale, None),
                                                                   measured_start=True, first_box=first_box)
            for stretch in _RETRIES if not ok else ():
                # a warm start (small barrier, old multipliers) can end in a local infeasibility
                # when the plant has moved away from the plan (a turn that must now overshoot and
                # come back): IPOPT's cold settings from the shifted guess over a longer horizon
                gXs = gX.copy()
                gXs[:, _IT] *= stretch
                Xn, Un, ok, status, iters2, own2, _, lam_new = cold.solve(x[:_IT], gvals, slack, scale, uscale, gXs,
                                                                         gU, seen, None, measured_start=True,
                                                                         first_box=first_box)
                notes.append(f"t = {t:.2f} s: the warm re-solve failed; re-solved cold over {stretch:g} x the "
                             f"remaining time: {status} in {iters2} iterations")
                iters, own = iters + iters2, own + own2
                if ok:
                    break
            if not ok:
                raise PlanningError(f"{goal.describe()}: the closed loop's re-solve at t = {t:.2f} s failed "
                                    f"({status}, {iters} iterations); the plant has left what the controller "
                                    f"can steer back within the limits", constraint=f"ipopt: {status}")
            step_times.append(t)
            solve_times.append(own)
            iterations.append(iters)
            horizons.append(Xn[0, _IT])
            X, U, lam = Xn, Un, lam_new
            bar.update(1)
        # the last solution to its end, then the chart at rest
        x = advance(x, X, U, X[0, _IT])
        if settle > 0:
            # the last plan ends at rest (its terminal conditions): hold the chart there
            Xr = np.zeros((2, _NX))
            Xr[0, _IT] = settle
            x = advance(x, Xr, np.zeros((1, _NU)), settle)
    finally:
        bar.close()
    times_a, states_a, chart_a = np.array(times), np.array(states), np.array(charts)
    jl = np.array(jet_log)
    d, v, a, j = (np.asarray(o).T for o in jets(jl[:, 0:2].T, jl[:, 2:4].T, jl[:, 4:6].T, jl[:, 6:8].T))
    act = limits.actuators
    ratios = {"v": np.max(np.abs(v) / np.asarray(act.v_max)), "a": np.max(np.abs(a) / np.asarray(act.a_max)),
              "j": np.max(np.abs(j) / np.asarray(act.j_max))}
    worst = max(ratios, key=ratios.get)
    if ratios[worst] > 1.0 + 1e-9:
        raise PlanningError(f"{goal.describe()}: the closed loop's executed attitude needs {ratios[worst]:.4f} x "
                            f"the actuators' {worst}_max", constraint=f"{worst}_max")
    g = constraints.evaluate_chart(chart_a)
    margin = float(np.min(g))
    if margin < 0.0:
        name = constraints.names[int(np.argmin(np.min(g, axis=0)))]
        raise PlanningError(f"{goal.describe()}: the closed loop's executed attitude leaves the workspace "
                            f"({name} = {margin:.3g})", constraint=name)
    # the track against the nominal plan at equal times (while it runs)
    run_t = times_a <= nominal.duration
    nom = np.stack([np.interp(times_a[run_t], nominal.times, nominal.states[:, i]) for i in range(3)], axis=1)
    track = float(np.max(np.linalg.norm(states_a[run_t, :3] - nom, axis=1)))
    distance = float(np.sum(np.linalg.norm(np.diff(nominal.states[:, :3], axis=0), axis=1)))
    psi_goal = float(gvals[0])
    heading = float((states_a[-1, 5] - psi_goal + math.pi) % (2 * math.pi) - math.pi)
    if prob.forces is not None:
        # the sliders' forces of what ran, with the plant's thrust at each step (the OCP's model)
        need = prob.force_need(states_a, jl[:, 0:2], jl[:, 2:4], jl[:, 4:6], current) / np.asarray(act.f_max)
        if np.max(need) > 1.0 + 1e-6:
            k = np.unravel_index(int(np.argmax(need)), need.shape)
            raise PlanningError(f"{goal.describe()}: the closed loop's executed motion needs {need[k]:.4f} x "
                                f"f_max of slider d{k[1] + 2} at t = {times_a[k[0]]:.2f} s", constraint="f_max")
        ratios["f"] = float(np.max(need))
    errors = {"track": track, "distance": distance, "heading": heading, "yaw_rate": float(abs(states_a[-1, 11])),
              "limit_ratio": float(max(ratios.values())), "workspace_margin": margin}
    if abs(heading) > heading_tolerance:
        raise ManoeuvreConsistencyError(
            f"{goal.describe()}: the closed loop ends {math.degrees(abs(heading)):.3g} deg off the goal's heading "
            f"(tolerance {math.degrees(heading_tolerance):g} deg)", constraint="heading", measured=abs(heading),
            tolerance=heading_tolerance)
    if not np.any(np.abs(current) > 0) and plant is vehicle:
        notes.append("no disturbance: the plant is the controller's model")
    return ClosedLoopRun(times=times_a, states=states_a, chart=chart_a, strokes=d, nominal=nominal,
                         step_times=np.array(step_times), solve_times=np.array(solve_times),
                         iterations=np.array(iterations, int), horizons=np.array(horizons), errors=errors,
                         rate=rate, notes=tuple(notes))

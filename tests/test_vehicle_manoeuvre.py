"""Manoeuvre planning of the vehicle: the OCP, its stroke trajectory and the consistency check.

Expected values are independent of the planner: the heading and depth goals are the goals'
numbers; the workspace margins are the ConstraintSet evaluated numerically on a dense
re-sampling of the emitted chart; the stroke rates are finite differences of the emitted
strokes against the ActuatorLimits; the reference turn is a plain RK4 of the system with the
device held at its workspace boundary.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from oracles.reference_turn import reference_turn

from thrustvec_opt.analysis.constraints import default_constraints
from thrustvec_opt.errors import InputError, InputTypeError, PlanningError
from thrustvec_opt.model.geometry import Geometry
from thrustvec_opt.vehicle.goals import DepthChange, HeadingChange, Helix, ManoeuvreLimits, ReachPoint, TurningCircle
from thrustvec_opt.vehicle.hull import Vehicle
from thrustvec_opt.vehicle.manoeuvre import (
    ManoeuvreConsistencyError,
    TimedChartPath,
    plan_manoeuvre,
)
from thrustvec_opt.vehicle.thruster import Thruster

GEOMETRY = Geometry.paper()
VEHICLE = Vehicle.remus100()


@pytest.fixture(scope="module")
def turn90():
    return plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), N=50)


@pytest.fixture(scope="module")
def turn_minus90():
    return plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(-90.0), 1.5), N=50)


# ----------------------------------------------------------------------------- goals
@pytest.mark.parametrize("make, field", [
    (lambda: HeadingChange(float("nan"), 1.5), "delta_psi"),
    (lambda: HeadingChange(0.0, 1.5), "zero-length"),
    (lambda: HeadingChange(1.0, 0.0), "speed"),
    (lambda: HeadingChange(1.0, float("inf")), "speed"),
    (lambda: DepthChange(0.0), "zero-length"),
    (lambda: DepthChange(float("nan")), "delta_z"),
    (lambda: Helix(1.0, 0.0), "Helix.delta_z"),
    (lambda: TurningCircle(0.0), "turns"),
    (lambda: ReachPoint(0.0, 0.0), "zero-length"),
    (lambda: ReachPoint(float("nan"), 1.0), "ReachPoint.x"),
    (lambda: ManoeuvreLimits(pitch_max=0.0), "pitch_max"),
    (lambda: ManoeuvreLimits(depth=(5.0, 1.0)), "z_min < z_max"),
])
def test_bad_goals_refused_naming_the_limit(make, field):
    with pytest.raises(InputError, match=field):
        make()


def test_goal_types_refused():
    with pytest.raises(InputTypeError):
        HeadingChange("90", 1.5)
    with pytest.raises(InputTypeError, match="goal must be"):
        plan_manoeuvre(VEHICLE, GEOMETRY, 1.57)


def test_unreachable_goals_name_the_limit():
    # a speed the propeller cannot hold at its rpm limit
    with pytest.raises(PlanningError, match="rpm_max"):
        plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(1.0, 9.0), N=20, check=False)
    # a depth change outside the allowed depth range
    with pytest.raises(PlanningError, match="limits.depth"):
        plan_manoeuvre(VEHICLE, GEOMETRY, DepthChange(5.0), limits=ManoeuvreLimits(depth=(-1.0, 2.0)), N=20)


def test_timed_chart_path_is_the_piecewise_cubic():
    t = np.array([0.0, 1.0, 2.0])
    u = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.05]])
    ud = np.array([[0.0, 0.0], [0.1, 0.02], [0.0, 0.0]])
    udd = np.zeros((3, 2))
    w = np.array([[0.3, 0.0], [-0.1, 0.1]])
    p = TimedChartPath(t, u, ud, udd, w)
    s = np.array([0.25, 1.5])
    uu, du, ddu, dddu = p.jets(s)
    expected = u[0] + ud[0] * 0.25 + w[0] * 0.25**3 / 6
    assert np.allclose(uu[0], expected)
    assert np.allclose(dddu, w)
    # the CasADi expression (exact AD) agrees with the numpy closed form
    ref = [np.asarray(v).T for v in p._chart_fn(s[None, :])]
    for a, b in zip((uu, du, ddu, dddu), ref):
        assert np.allclose(a, b)


# ----------------------------------------------------------------------------- the 90 deg turn
def test_heading_reached_in_ocp_and_simulation(turn90):
    plan = turn90
    assert plan.stats.success
    psi = plan.state("psi")
    assert abs(psi[-1] - math.radians(90.0)) < math.radians(1e-3)
    # the simulated stroke setpoints reach the goal heading within 1 deg
    assert abs(plan.run.eta[-1, 5] - math.radians(90.0)) < math.radians(1.0)
    assert plan.errors["track_ratio"] < 0.01
    assert plan.errors["heading"] < math.radians(1.0)


def test_constraints_hold_on_dense_resampling(turn90):
    traj = turn90.trajectory
    cs = default_constraints(GEOMETRY, ManoeuvreLimits().device)
    # the emitted ticks (1 kHz) evaluated numerically: every workspace margin >= 0
    g = cs.evaluate_chart(traj.chart)
    assert g.min() >= 0.0, cs.names[int(np.argmin(g.min(axis=0)))]
    # stroke rates by finite differences within the actuators' limits
    lim = ManoeuvreLimits().actuators
    dt = 1.0 / traj.rate
    v = np.diff(traj.strokes, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    j = np.diff(a, axis=0) / dt
    assert np.all(np.abs(v) <= np.asarray(lim.v_max) * (1 + 1e-6))
    assert np.all(np.abs(a) <= np.asarray(lim.a_max) * (1 + 1e-6))
    assert np.all(np.abs(j) <= np.asarray(lim.j_max) * (1 + 1e-6))
    # the OCP's own nodes: rpm and pitch within their bounds
    rpm = 60 * turn90.state("n")
    assert rpm.max() <= 1525.0 * (1 + 1e-6)
    assert np.abs(turn90.state("theta")).max() <= ManoeuvreLimits().pitch_max + 1e-6


def test_minimum_time_beats_constant_tilt_reference(turn90):
    t_ref, run = reference_turn(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5))
    # the reference does the same task (heading reached, yaw rate stopped, device home) by a
    # tilt-hold-counter-tilt of ruckig slews, simulated: a feasible manoeuvre the optimum beats
    assert abs(run.eta[-1, 5] - math.radians(90.0)) < math.radians(0.5)
    assert abs(run.nu[-1, 5]) < math.radians(0.5)
    assert turn90.duration <= t_ref


def test_mirrored_goals_give_mirrored_plans():
    # the hull and the mechanism are mirror-symmetric about the vertical plane (the device's
    # x-z plane maps to the body's x-z plane); the propeller's shaft torque and the spinning
    # rotor are not, so they are switched off here
    th = Thruster.for_vehicle(VEHICLE, torque_factor=0.0, rotor_inertia=0.0)
    a = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), thruster=th, N=30, check=False)
    b = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(-90.0), 1.5), thruster=th, N=30, check=False)
    assert abs(a.duration - b.duration) <= 1e-4 * a.duration
    for name in ("y", "psi", "r", "v", "phi"):
        sa, sb = a.state(name), b.state(name)
        assert np.allclose(sa, -sb, atol=1e-3 * max(np.abs(sa).max(), 1e-3)), name
    for name in ("x", "u", "theta", "n"):
        sa, sb = a.state(name), b.state(name)
        assert np.allclose(sa, sb, atol=1e-3 * max(np.abs(sa).max(), 1e-3)), name


def test_propeller_torque_breaks_the_symmetry_slightly(turn90, turn_minus90):
    # with the shaft torque's roll moment the two turns differ, by well under 1 % (measured 0.17 %)
    assert abs(turn90.duration - turn_minus90.duration) <= 0.01 * turn90.duration
    assert abs(turn_minus90.run.eta[-1, 5] + math.radians(90.0)) < math.radians(1.0)


def test_trajectory_is_exportable(turn90):
    traj = turn90.trajectory
    assert traj.verification.ok()
    assert traj.route.startswith("vehicle manoeuvre")
    assert abs(traj.duration - turn90.duration) <= 1.0 / traj.rate


@pytest.fixture(scope="module")
def turn90_n20():
    return plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), N=20, check=False)


def test_fatrop_same_optimum(turn90_n20):
    # the same NLP declared to FATROP's stage structure: a second, independent solver of it
    import casadi as ca
    if not ca.has_nlpsol("fatrop"):
        pytest.skip("no fatrop in this CasADi build")
    plan = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), N=20, solver="fatrop",
                          check=False)
    assert plan.stats.solver == "fatrop" and plan.stats.success
    assert abs(plan.duration - turn90_n20.duration) <= 1e-4 * turn90_n20.duration
    assert np.max(np.abs(plan.states[:, :3] - turn90_n20.states[:, :3])) <= 1e-3 * np.ptp(turn90_n20.states[:, 0])


def test_compiled_kernels_same_optimum(turn90_n20):
    # the stage functions as compiled C evaluate the same expressions as CasADi's VM
    from thrustvec_opt.native.toolchain import find_compiler
    if find_compiler() is None:
        pytest.skip("no C compiler")
    plan = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), N=20, check=False,
                          compiled=True)
    assert plan.stats.iterations == turn90_n20.stats.iterations
    assert abs(plan.duration - turn90_n20.duration) <= 1e-9 * turn90_n20.duration
    np.testing.assert_allclose(plan.states, turn90_n20.states, rtol=1e-7, atol=1e-9)


def test_compiled_argument_checked():
    with pytest.raises(InputError, match="compiled"):
        plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), compiled="yes")


def test_warm_start_resolve(turn90):
    cold = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), N=20, check=False)
    goal = HeadingChange(math.radians(88.0), 1.5)
    warm = plan_manoeuvre(VEHICLE, GEOMETRY, goal, N=20, check=False, warm_start=cold)
    again = plan_manoeuvre(VEHICLE, GEOMETRY, goal, N=20, check=False)  # the same goal, cold
    # the warm start reaches the same optimum (IPOPT's warm start saves few iterations here:
    # measured 15-22 against 17-20 cold, so their numbers are reported, not compared)
    assert warm.stats.warm and not again.stats.warm
    assert abs(warm.duration - again.duration) <= 1e-3 * again.duration
    assert abs(warm.state("psi")[-1] - math.radians(88.0)) < 1e-5


def test_depth_change():
    plan = plan_manoeuvre(VEHICLE, GEOMETRY, DepthChange(3.0, 1.5), N=40)
    assert abs(plan.run.eta[-1, 2] - 3.0) <= 0.03
    assert np.abs(plan.state("theta")).max() <= ManoeuvreLimits().pitch_max + 1e-6


def test_energy_objective_uses_less_energy():
    goal = HeadingChange(math.radians(45.0), 1.5)
    fast = plan_manoeuvre(VEHICLE, GEOMETRY, goal, N=30, check=False)
    eco = plan_manoeuvre(VEHICLE, GEOMETRY, goal, N=30, objective="energy", duration=1.3 * fast.duration)
    assert eco.energy < fast.energy
    assert abs(eco.duration - 1.3 * fast.duration) < 1e-6
    # the minimum-energy plan varies the shaft speed (it is not the ramp to rpm_max) and its
    # setpoints, simulated with that rpm profile, reproduce it
    n = eco.state("n")
    assert np.ptp(n) > 0.05 * np.max(n)
    assert eco.run is not None and eco.errors["track_ratio"] <= 0.01
    assert eco.errors["heading"] <= math.radians(1.0)
    # at the simulation's steps the shaft speed is the OCP's piecewise-linear profile
    np.testing.assert_allclose(eco.run.rpm, 60.0 * np.interp(eco.run.t, eco.times, n), rtol=1e-9, atol=1e-6)


def test_consistency_error_names_tolerance(turn90):
    with pytest.raises(ManoeuvreConsistencyError, match="tolerance") as info:
        plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(90.0), 1.5), N=50, track_tolerance=1e-9,
                       heading_tolerance=1e-12)
    assert info.value.constraint in ("track", "heading")
    assert info.value.measured > info.value.tolerance


@pytest.mark.parametrize("goal", [Helix(math.radians(90.0), 3.0, 1.5), TurningCircle(1.0, 1.5),
                                  ReachPoint(10.0, 10.0, math.radians(90.0), 1.5)], ids=["helix", "circle", "point"])
def test_other_goals_reached_in_simulation(goal):
    plan = plan_manoeuvre(VEHICLE, GEOMETRY, goal, N=30)
    end = plan.run.eta[-1]
    psi = goal.psi if isinstance(goal, ReachPoint) else goal.delta_psi
    assert abs(end[5] - psi) < math.radians(1.0)
    if isinstance(goal, Helix):
        assert abs(end[2] - goal.delta_z) <= 0.01 * abs(goal.delta_z)
    if isinstance(goal, ReachPoint):
        assert math.hypot(end[0] - goal.x, end[1] - goal.y) <= 0.01 * math.hypot(goal.x, goal.y)
    if isinstance(goal, TurningCircle):
        # a full circle: the track comes back near the start line, its diameter a few body lengths
        assert np.ptp(plan.run.eta[:, 1]) < 10 * VEHICLE.length
    assert plan.errors["track_ratio"] < 0.01


# ----------------------------------------------------------------------------- force limits
def _sampled_forces(plan, mechanism, payload, thruster):
    """Slider forces along the plan by the numeric dynamics API, one propeller load per sample."""
    from thrustvec_opt.dynamics.forces import actuator_forces_chart
    from thrustvec_opt.dynamics.loads import PropellerLoad

    X, U = plan.states, plan.controls
    N = U.shape[0]
    h = plan.duration / N
    out = []
    for k in range(N):
        for tau in (0.1, 0.35, 0.6, 0.85):
            s = tau * h
            w = U[k, :2]
            u = X[k, 13:15] + X[k, 15:17] * s + X[k, 17:19] * s**2 / 2 + w * s**3 / 6
            ud = X[k, 15:17] + X[k, 17:19] * s + w * s**2 / 2
            udd = X[k, 17:19] + w * s
            x = X[k] * (1 - tau) + X[k + 1] * tau
            a = np.asarray(thruster.axis_body(u)).ravel()
            T, Q = (float(v) for v in thruster.thrust(x[6:12], x[12], a))
            phi, theta = x[3], x[4]
            g_body = VEHICLE.gravity * np.array([-np.sin(theta), np.sin(phi) * np.cos(theta),
                                                 np.cos(phi) * np.cos(theta)])
            load = PropellerLoad(thrust=T, torque=thruster.spin * Q, rotor_inertia=thruster.rotor_inertia,
                                 spin_rate=thruster.spin * 2 * np.pi * x[12])
            out.append(actuator_forces_chart(mechanism, payload, load, u, ud, udd,
                                             gravity=np.asarray(thruster.R_bd).T @ g_body))
    return np.array(out).reshape(-1, 2)


@pytest.fixture(scope="module")
def force_plans():
    import dataclasses

    from thrustvec_opt.dynamics.loads import Payload
    from thrustvec_opt.kinematics.mechanism import Mechanism
    from thrustvec_opt.vehicle.goals import default_actuator_limits
    from thrustvec_opt.vehicle.thruster import Thruster

    mech, thruster, payload = Mechanism(), Thruster.for_vehicle(VEHICLE), Payload()
    goal = HeadingChange(math.radians(90.0), 1.5)
    free = plan_manoeuvre(VEHICLE, mech, goal, N=30, check=False)
    peak = float(np.max(np.abs(_sampled_forces(free, mech, payload, thruster))))
    f_max = 0.85 * peak
    lim = ManoeuvreLimits(actuators=dataclasses.replace(default_actuator_limits(), f_max=(f_max, f_max)))
    limited = plan_manoeuvre(VEHICLE, mech, goal, N=30, limits=lim)
    return free, limited, peak, f_max, _sampled_forces(limited, mech, payload, thruster)


def test_force_limit_holds_with_the_real_thrust(force_plans):
    free, limited, peak, f_max, forces = force_plans
    # an independent look (the numeric dynamics API, the thrust of the open-water model at each
    # sample's state, Coulomb friction by the sign of the motion) on other samples than the OCP's
    assert np.max(np.abs(forces)) <= f_max * (1 + 1e-6)
    # the limit binds: the free plan needed more, and the limited plan is slower
    assert peak > f_max
    assert limited.duration > free.duration
    assert limited.errors["track_ratio"] <= 0.01


def test_force_limit_below_the_friction_refused():
    import dataclasses

    from thrustvec_opt.vehicle.goals import default_actuator_limits
    with pytest.raises(InputError, match="Coulomb"):
        ManoeuvreLimits(actuators=dataclasses.replace(default_actuator_limits(), f_max=(0.5, 0.5)))


def test_warm_start_from_another_goal_kind_uses_only_the_states():
    # the multipliers of another problem (other rows) are not reused: the solve starts from the
    # states and plans (it crashed with a CasADi shape error before)
    turn = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(math.radians(30.0), 1.5), N=10, check=False)
    dive = plan_manoeuvre(VEHICLE, GEOMETRY, DepthChange(1.0, 1.5), N=10, check=False, warm_start=turn)
    assert dive.stats.success and dive.stats.warm
    assert abs(dive.states[-1, 2] - 1.0) <= 1e-6

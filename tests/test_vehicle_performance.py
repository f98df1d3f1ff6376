"""The vehicle's turning performance (thrustvec_opt.vehicle.performance) against independent numbers.

* The steady circle of :func:`steady_turn` (a least-squares circle through the last revolution of
  the RK4 track) against a separate integration of the same model by SciPy's DOP853 at tight
  tolerances, whose diameter is taken from the kinematics of the end state instead: in a steady
  turn the body origin moves on a circle of radius V_h / psi_dot (V_h the horizontal speed over
  ground, psi_dot the heading rate of the Euler-angle kinematics).
* Physics: mirrored commands (rudder +-15 deg, tilt to starboard and port) give mirrored circles;
  with the hull's linear damping removed every force of the model scales with U^2, so the
  rudder's circle does not depend on the speed (similarity), while with it (the speed-independent
  linear yaw damping of remus100.m) the circle shrinks as the speed grows; a smaller tilt turns
  wider.
* :func:`yaw_tilt` holds every workspace constraint at the margin along the ray (dense scan).
* :class:`VehicleMetrics` in a sweep returns the numbers of a direct call, and refuses bad values.
"""
from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis.constraints import DeviceLimits, default_constraints
from thrustvec_opt.analysis.workspace import beta_max, workspace_boundary
from thrustvec_opt.errors import ActuatorLimitsError, ConvergenceError, InputError, InputTypeError
from thrustvec_opt.planning import ActuatorLimits
from thrustvec_opt.studies.design import sweep
from thrustvec_opt.vehicle import (
    Fins,
    HeadingChange,
    ManoeuvreLimits,
    Thruster,
    Vehicle,
    VehicleMetrics,
    auv_system,
    plan_manoeuvre,
    steady_turn,
    turning_performance,
    yaw_tilt,
)
from thrustvec_opt.vehicle.manoeuvre import trim

VEHICLE = Vehicle.remus100()
GEOMETRY = Geometry.paper()
MECH = Mechanism(GEOMETRY)


def _chart(alpha, beta):
    return math.sin(beta) * np.array([math.cos(alpha), math.sin(alpha)])


def _dop853_diameter(vehicle, chart=(0.0, 0.0), fins=None, speed=1.0, duration=400.0):
    """Steady-turn diameter [m] and heading rate [rad/s] by solve_ivp of the 13-state model, from the
    end state's kinematics (independent of the RK4 roll and of the circle fit)."""
    th = Thruster.for_vehicle(vehicle)
    fin_model = Fins.for_vehicle(vehicle) if fins is not None else None
    f = auv_system(vehicle, th, fin_model)
    x0 = trim(vehicle, th, speed)
    u = np.asarray(chart, float)
    df = np.zeros(2) if fins is None else np.asarray(fins, float)

    def rhs(t, x):
        return np.asarray(f(x, u, np.zeros(2), 0.0, df, np.zeros(3)), float).ravel()

    sol = solve_ivp(rhs, (0.0, duration), x0, method="DOP853", rtol=1e-10, atol=1e-10)
    assert sol.success
    x = sol.y[:, -1]
    phi, theta, psi = x[3:6]
    p, q, r = x[9:12]
    psi_dot = (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)
    # the velocity over ground in NED: R(phi, theta, psi) (u, v, w); its horizontal part
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), \
        math.sin(psi)
    R = np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                  [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
                  [-st, ct * sf, ct * cf]])
    v_ned = R @ x[6:9]
    return 2 * math.hypot(v_ned[0], v_ned[1]) / abs(psi_dot), psi_dot


@pytest.fixture(scope="module")
def full_tilt():
    beta = yaw_tilt(MECH, alpha=0.5 * math.pi)
    return beta, steady_turn(VEHICLE, MECH, strokes=MECH.inverse_chart(_chart(0.5 * math.pi, beta)), speed=1.0)


def test_the_tilted_circle_matches_an_independent_dop853_run(full_tilt):
    beta, st = full_tilt
    d_ref, rate_ref = _dop853_diameter(VEHICLE, chart=_chart(0.5 * math.pi, beta), duration=200.0)
    assert st.diameter == pytest.approx(d_ref, rel=2e-4)
    assert st.yaw_rate == pytest.approx(rate_ref, rel=2e-4)
    assert st.mismatch < 1e-6 and st.roundness < 1e-6 and st.revolutions >= 3
    # the speed over ground and the circle agree with each other too: U = r_psi * D / 2 (horizontal
    # part; the turn sinks slowly)
    assert st.speed * math.cos(math.asin(min(1.0, abs(st.sink_rate) / st.speed))) == pytest.approx(
        abs(st.yaw_rate) * st.diameter / 2, rel=1e-3)


def test_the_rudder_circle_matches_an_independent_dop853_run():
    st = steady_turn(VEHICLE, MECH, fins=(math.radians(15), 0.0), speed=1.0)
    d_ref, rate_ref = _dop853_diameter(VEHICLE, fins=(math.radians(15), 0.0), duration=400.0)
    assert st.diameter == pytest.approx(d_ref, rel=2e-4)
    assert st.yaw_rate == pytest.approx(rate_ref, rel=2e-4)


def test_mirrored_commands_give_mirrored_circles(full_tilt):
    beta, st = full_tilt
    port = steady_turn(VEHICLE, MECH, strokes=MECH.inverse_chart(_chart(1.5 * math.pi, beta)), speed=1.0)
    assert np.sign(st.yaw_rate) == 1 and np.sign(port.yaw_rate) == -1   # alpha = 90 deg turns to starboard
    # the shaft torque's roll breaks the symmetry a little, nothing more
    assert port.diameter == pytest.approx(st.diameter, rel=1e-3)
    assert abs(port.yaw_rate) == pytest.approx(st.yaw_rate, rel=1e-3)
    rs = [steady_turn(VEHICLE, MECH, fins=(s * math.radians(15), 0.0), speed=1.0) for s in (1, -1)]
    assert rs[0].yaw_rate > 0 > rs[1].yaw_rate
    assert rs[0].diameter == pytest.approx(rs[1].diameter, rel=1e-3)


def test_rudder_circles_scale_with_speed_as_the_damping_says():
    rudder = (math.radians(15), 0.0)
    with_linear = [steady_turn(VEHICLE, MECH, fins=rudder, speed=s).diameter for s in (0.5, 1.0, 2.0)]
    # the linear yaw damping does not grow with the speed while the rudder's moment grows with U^2
    assert with_linear[0] > with_linear[1] > with_linear[2]
    # without linear damping every force is quadratic in the speed: the same circle at any speed
    quadratic = Vehicle.remus100(t_surge=1e9, t_sway=1e9, t_yaw=1e9)
    d = [steady_turn(quadratic, MECH, fins=rudder, speed=s).diameter for s in (0.5, 2.0)]
    assert d[0] == pytest.approx(d[1], rel=5e-3)
    assert d[0] < with_linear[2]


def test_a_smaller_tilt_turns_wider(full_tilt):
    beta, st = full_tilt
    half = steady_turn(VEHICLE, MECH, strokes=MECH.inverse_chart(_chart(0.5 * math.pi, 0.5 * beta)), speed=1.0)
    assert half.diameter > 1.5 * st.diameter
    assert half.speed > st.speed   # less thrust off the axis: less speed lost


def test_yaw_tilt_holds_every_constraint_at_the_margin():
    cs = default_constraints(GEOMETRY)
    for alpha in (0.5 * math.pi, 1.5 * math.pi):
        edge = float(beta_max(cs, np.array([alpha]))[0][0])
        assert yaw_tilt(GEOMETRY, alpha=alpha, margin=0.0) == edge
        b = yaw_tilt(GEOMETRY, alpha=alpha, margin=2e-3)
        assert 0 < b < edge
        scan = np.linspace(0.0, b, 400)
        g = np.array([np.asarray(cs.function_chart(_chart(alpha, x))).ravel() for x in scan])
        assert g.min() >= 2e-3 - 1e-12
        assert g[-1].min() == pytest.approx(2e-3, abs=1e-9)   # the margin binds at the tilt
    with pytest.raises(InputError, match="margin"):
        yaw_tilt(GEOMETRY, margin=0.5)


def test_a_turn_that_is_not_steady_in_time_is_refused():
    with pytest.raises(ConvergenceError, match="heading changed by only"):
        steady_turn(VEHICLE, MECH, speed=1.0, max_duration=30.0)   # home: a straight run
    with pytest.raises(InputError, match="speed"):
        steady_turn(VEHICLE, MECH, speed=20.0)


def test_turning_performance_without_the_ocp():
    m = turning_performance(GEOMETRY, vehicle=VEHICLE, speed=1.0, turn=False)
    wb = workspace_boundary(GEOMETRY, resolution=math.radians(1.0))
    assert m["beta_max"] == wb.inscribed_cone
    assert m["diameter_L"] == m["diameter"] / VEHICLE.length
    assert m["rudder_diameter_L"] == m["rudder_diameter"] / VEHICLE.length
    assert "heading_time" not in m
    assert m["yaw_tilt"] == yaw_tilt(GEOMETRY, alpha=0.5 * math.pi)   # the paper geometry: symmetric
    # the vectored thrust's quarter turn from the step command is faster than the rudder's
    assert m["quarter_time"] < m["rudder_quarter_time"]


def test_vehicle_metrics_in_a_sweep_return_the_numbers_of_a_direct_call():
    vm = VehicleMetrics(turn=False)
    assert vm.names == ("beta_max", "yaw_tilt", "diameter", "diameter_L", "yaw_rate", "turn_speed", "sink_rate",
                        "quarter_time", "rudder_diameter", "rudder_diameter_L", "rudder_yaw_rate", "rudder_speed",
                        "rudder_quarter_time")
    assert pickle.loads(pickle.dumps(vm)) == vm
    grid = {"cone_limit": [math.radians(40.0), math.radians(50.0)], "speed": [0.5, 1.5]}
    table = sweep(grid, metrics=vm, progress=False, max_workers=2)
    assert (table["error"] == "").all()
    for row in table:
        direct = vm(GEOMETRY, DeviceLimits(cone_limit=float(row["cone_limit"])), speed=float(row["speed"]))
        for n in vm.names:
            assert row[n] == direct[n], n   # bit for bit
    # a smaller joint swing shrinks the workspace and widens the circle
    a, b = table[(table["speed"] == 0.5)]
    assert a["beta_max"] < b["beta_max"] and a["diameter"] > b["diameter"]
    assert a["rudder_diameter"] == b["rudder_diameter"]   # the rudder does not care


def test_vehicle_metrics_refuse_bad_values():
    with pytest.raises(InputError, match="speed: 20 m/s is outside"):
        sweep({"speed": [1.0, 20.0]}, metrics=VehicleMetrics(turn=False), progress=False)
    with pytest.raises(ActuatorLimitsError, match="v_max"):
        sweep({"v_max": [1e-9, 0.05]}, metrics=VehicleMetrics(), progress=False)
    with pytest.raises(InputError, match="VehicleMetrics.rudder must be <="):
        VehicleMetrics(rudder=math.radians(30))
    with pytest.raises(InputError, match="intervals"):
        VehicleMetrics(intervals=2)
    with pytest.raises(InputTypeError, match="vehicle must be a Vehicle"):
        VehicleMetrics(vehicle="REMUS")
    with pytest.raises(InputError, match="no parameter 'rpm'"):
        VehicleMetrics()(GEOMETRY, DeviceLimits(), rpm=1000.0)
    assert VehicleMetrics(compare_rudder=False, turn=True).names[-3:] == ("heading_time", "heading_slack", "peak_force")


@pytest.mark.slow
def test_the_heading_time_is_the_planners_minimum_time():
    actuators = ActuatorLimits(0.05, 0.2, 2.0)
    m = turning_performance(GEOMETRY, vehicle=VEHICLE, speed=1.0, actuators=actuators, compare_rudder=False)
    th = Thruster.for_vehicle(VEHICLE)
    rpm = 60.0 * float(trim(VEHICLE, th, 1.0)[12]) * (1 + 1e-9)
    plan = plan_manoeuvre(VEHICLE, GEOMETRY, HeadingChange(0.5 * math.pi, speed=1.0), N=30,
                          limits=ManoeuvreLimits(actuators=actuators, rpm_max=rpm))
    assert m["heading_time"] == pytest.approx(plan.duration, rel=1e-9)
    assert m["heading_slack"] == plan.stats.slack
    # the simulated setpoints turned the vehicle by 90 deg, with the propeller at the cruise rate
    assert plan.run.eta[-1, 5] == pytest.approx(0.5 * math.pi, abs=math.radians(1.0))
    assert np.max(plan.run.rpm) <= rpm * (1 + 1e-6)
    assert m["peak_force"] > 0

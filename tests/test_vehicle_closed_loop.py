"""The closed loop (issue 27, section 4): the manoeuvre OCP re-solved at 10 Hz from a disturbed plant.

The plant is the REMUS 100 with 10 % more added mass and 10 % less damping in a 0.2 m/s cross
current; the controller plans with the nominal model. Expected values from physics and from
the limits, not from the loop itself: the goal (heading, yaw rate at rest), the actuators'
limits checked again here by finite differences of the logged strokes, the workspace checked
again on the logged chart, and the current's drift direction.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt.analysis.constraints import default_constraints
from thrustvec_opt.errors import InputError, InputTypeError
from thrustvec_opt.kinematics.mechanism import Mechanism
from thrustvec_opt.vehicle import DepthChange, HeadingChange, ManoeuvreLimits, Vehicle, track_manoeuvre

VEHICLE = Vehicle.remus100()
DEVICE = Mechanism()
GOAL = HeadingChange(math.radians(90.0), 1.5)


@pytest.fixture(scope="module")
def disturbed():
    return track_manoeuvre(VEHICLE, DEVICE, GOAL, plant=VEHICLE.perturbed(added_mass=1.1, damping=0.9),
                           current=(0.0, 0.2, 0.0), progress=False)


@pytest.mark.slow
def test_the_disturbed_plant_reaches_the_goal(disturbed):
    assert abs(disturbed.errors["heading"]) <= math.radians(1.0)
    # at rest in yaw at the end (the goal's terminal condition)
    assert disturbed.errors["yaw_rate"] <= 0.01
    # the final heading from the logged states themselves
    assert abs(disturbed.states[-1, 5] - math.pi / 2) <= math.radians(1.0)


@pytest.mark.slow
def test_re_solved_at_the_rate(disturbed):
    steps = np.diff(disturbed.step_times)
    assert steps.size >= 10
    np.testing.assert_allclose(steps, 0.1, atol=1e-9)
    # the horizon shrinks by about one period per step (free final time)
    assert disturbed.horizons[-1] < disturbed.horizons[0]
    assert disturbed.solve_times.size == disturbed.iterations.size == disturbed.horizons.size


@pytest.mark.slow
def test_executed_strokes_within_the_actuators_limits(disturbed):
    # finite differences of the logged strokes (an independent look at what ran)
    t, d = disturbed.times, disturbed.strokes
    keep = np.diff(t) > 1e-6
    v = np.diff(d, axis=0)[keep] / np.diff(t)[keep][:, None]
    act = ManoeuvreLimits().actuators
    assert np.max(np.abs(v) / np.asarray(act.v_max)) <= 1.0 + 1e-3
    assert disturbed.errors["limit_ratio"] <= 1.0


@pytest.mark.slow
def test_executed_chart_inside_the_workspace(disturbed):
    g = default_constraints(DEVICE.geometry, ManoeuvreLimits().device).evaluate_chart(disturbed.chart)
    assert np.min(g) >= 0.0


@pytest.mark.slow
def test_the_current_carries_the_vehicle_its_way(disturbed):
    # a current to the east (+y): the run ends east of the nominal plan's still-water track
    nominal_end = disturbed.nominal.states[-1, 1]
    at_nominal_end = np.interp(disturbed.nominal.duration, disturbed.times, disturbed.states[:, 1])
    assert at_nominal_end > nominal_end
    assert disturbed.errors["track"] > 0.1


def test_goal_kind_checked():
    with pytest.raises(InputTypeError, match="HeadingChange or TurningCircle"):
        track_manoeuvre(VEHICLE, DEVICE, DepthChange(2.0, 1.5))


def test_rate_and_step_checked():
    with pytest.raises(InputError, match="rate"):
        track_manoeuvre(VEHICLE, DEVICE, GOAL, rate=0.5)
    with pytest.raises(InputError, match="dt"):
        track_manoeuvre(VEHICLE, DEVICE, GOAL, rate=10.0, dt=0.2)
    with pytest.raises(InputError, match="current"):
        track_manoeuvre(VEHICLE, DEVICE, GOAL, current=(0.0, float("nan"), 0.0))


def test_perturbed_scales_added_mass_and_damping():
    p = VEHICLE.perturbed(added_mass=1.1, damping=0.9)
    np.testing.assert_allclose(np.asarray(p.added_mass), 1.1 * np.asarray(VEHICLE.added_mass))
    assert p.drag_coefficient == pytest.approx(0.9 * VEHICLE.drag_coefficient)
    assert p.t_yaw == pytest.approx(VEHICLE.t_yaw / 0.9)
    assert p.name.endswith("+perturbed")
    with pytest.raises(InputError, match="added_mass"):
        VEHICLE.perturbed(added_mass=3.0)

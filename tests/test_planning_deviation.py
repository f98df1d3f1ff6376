"""planning.deviation: the angle from attitudes to a path, by local projection.

Expected values by hand: an axis at nutation beta0 + delta is |delta| from the coning circle at
beta0 (its nearest point has the same precession angle); an axis tilted out of a great circle's
plane by delta is |delta| from it; beyond a path's end the nearest point is the end.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import ActuatorLimits, ConingPath, GreatCirclePath, Planner
from thrustvec_opt.planning.deviation import path_deviation

r = math.radians
LIM = ActuatorLimits.from_mm(50, 200, 2000)


@pytest.fixture(scope="module")
def planner():
    return Planner(Mechanism(Geometry.table1()), LIM)


def test_closed_coning_loop_measures_its_true_deviation(planner):
    traj = planner.follow(ConingPath(r(20), alpha0=r(10), sweep=2 * math.pi))
    assert traj.path_deviation_deg < 1e-6  # the first generation reported 0.0137 deg here
    assert np.allclose(np.degrees(traj.beta), 20.0, atol=1e-6)


def test_the_deviation_from_a_coning_circle_is_the_nutation_error():
    beta0, alpha0 = r(20), r(10)
    path = ConingPath(beta0, alpha0=alpha0, sweep=r(300))
    rng = np.random.default_rng(3)
    alpha = alpha0 + rng.uniform(0.05, r(290), 200)
    delta = rng.uniform(-r(2), r(2), 200)
    axes = attitude.euler_to_axis(alpha, beta0 + delta)
    # a guess off the foot point by up to 0.02 rad: the projection finds it
    s_guess = np.sin(beta0) * (alpha - alpha0) + rng.uniform(-0.02, 0.02, 200)
    np.testing.assert_allclose(path_deviation(path, axes, s_guess), np.abs(delta), atol=1e-12)


def test_the_deviation_from_a_great_circle_is_the_tilt_out_of_its_plane_and_the_end_beyond_it():
    n0, n1 = attitude.euler_to_axis(r(40), r(20)), attitude.euler_to_axis(r(100), r(25))
    path = GreatCirclePath((r(40), r(20)), (r(100), r(25)))
    normal = np.cross(n0, n1) / np.linalg.norm(np.cross(n0, n1))
    along = np.cross(normal, n0)  # n(s) = cos(s) n0 + sin(s) along, s in [0, length]
    assert path.length == pytest.approx(float(np.arccos(np.dot(n0, n1))), rel=1e-12)
    s = np.linspace(0.1, path.length - 0.1, 50)
    delta = np.linspace(-r(3), r(3), 50)
    on = np.cos(s)[:, None] * n0 + np.sin(s)[:, None] * along
    axes = np.cos(delta)[:, None] * on + np.sin(delta)[:, None] * normal
    np.testing.assert_allclose(path_deviation(path, axes, s + 0.01), np.abs(delta), atol=1e-12)
    # past the end along the same circle, the nearest path point is the end (clamped)
    past = np.array([0.01, 0.03])
    beyond = np.cos(path.length + past)[:, None] * n0 + np.sin(path.length + past)[:, None] * along
    np.testing.assert_allclose(path_deviation(path, beyond, np.full(2, path.length)), past, atol=1e-12)


def test_a_zero_window_measures_at_the_guess_itself():
    path = ConingPath(r(20), sweep=r(180))
    axes = attitude.euler_to_axis(np.array([0.5, 1.0]), np.array([r(21), r(19)]))
    s = np.array([0.1, 0.4])
    at_guess = attitude.angle_between(axes, attitude.chart_to_axis(path.jets(s)[0]))
    np.testing.assert_array_equal(path_deviation(path, axes, s, window=0.0), at_guess)


def test_points_that_stop_early_are_measured_at_least_as_far_as_a_fine_scan_says():
    # the projection stops a point once its Newton step is below STOP_STEP; the reference is a
    # brute-force scan of the path on a 1e-7 rad grid around each foot point (the smallest angle
    # over it is within (1e-7)^2 of the true distance: it bounds the answer above, to that)
    from thrustvec_opt.planning.deviation import STOP_STEP

    beta0 = r(30)
    path = ConingPath(beta0, alpha0=r(5), sweep=r(200))
    rng = np.random.default_rng(11)
    s_true = rng.uniform(0.1, path.length - 0.1, 40)
    u, du, _, _ = path.jets(s_true)
    n = attitude.chart_to_axis(u)
    # off the path by 1e-9 .. 1e-3 rad across it, and guessed at, near or away from the foot point
    side = np.cross(n, attitude.chart_to_axis(u + 1e-6 * du) - n)
    side /= np.linalg.norm(side, axis=1)[:, None]
    off = 10.0 ** rng.uniform(-9, -3, 40)
    axes = np.cos(off)[:, None] * n + np.sin(off)[:, None] * side
    guess = s_true + rng.choice([0.0, 1e-13, 1e-8, 1e-3], 40)
    got = path_deviation(path, axes, guess)
    for k in range(40):
        grid = s_true[k] + np.linspace(-2e-5, 2e-5, 401)
        scan = attitude.angle_between(np.repeat(axes[k:k + 1], grid.size, 0),
                                      attitude.chart_to_axis(path.jets(grid)[0])).min()
        assert got[k] <= scan + 1e-14
        assert got[k] >= off[k] * (1 - 1e-6) - 1e-14   # never below the true distance
    assert STOP_STEP <= 1e-12

"""planning.warm_start: the jerk stage's start guess.

Expected values from independent sources: the end states a guess must hold (rest at the path's
end, the start state at t = 0), finite differences of its own s and s_dot (a guess must be
dynamically consistent), and the jerk bound of an average over a window (the step over the
window).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner, StartState
from thrustvec_opt.planning.jerk import sample_time_profile
from thrustvec_opt.planning.warm_start import profile_guess, smoothed, started, va_guess

r = math.radians


def _trapezoid(T=2.0, a=3.0, ta=0.4):
    """s(t) of a trapezoid in s_dot: accelerate at a for ta, cruise, brake at -a (exact)."""
    def warm(t):
        t = np.asarray(t, dtype=float)
        v = a * ta
        sdd = np.where(t < ta, a, np.where(t > T - ta, -a, 0.0))
        sd = np.where(t < ta, a * t, np.where(t > T - ta, a * (T - t), v))
        s = np.where(t < ta, a * t**2 / 2, np.where(t > T - ta, v * (T - ta) - a * (T - t) ** 2 / 2,
                                                      v * t - v * ta / 2))
        return s, sd, sdd
    warm.duration = T
    return warm


def test_the_jerk_stage_start_guess_holds_the_end_states():
    # the guess built from a v/a profile must start in the start state and end at rest at the
    # path's end: its first version kept a_max at the last node (IPOPT then crawled)
    T, L, a = 2.0, 1.5, 3.0  # a trapezoid in s_dot: accelerate, cruise, brake at +-a

    def warm(t):
        t = np.asarray(t, dtype=float)
        ta = 0.4
        v = a * ta
        sdd = np.where(t < ta, a, np.where(t > T - ta, -a, 0.0))
        sd = np.where(t < ta, a * t, np.where(t > T - ta, a * (T - t), v))
        s = np.where(t < ta, a * t**2 / 2, np.where(t > T - ta, v * (T - ta) - a * (T - t) ** 2 / 2,
                                                      v * t - v * ta / 2))
        return s, sd, sdd
    warm.duration = T
    g = smoothed(warm, L, width=0.1)
    assert g.duration == pytest.approx(T + 0.1, rel=1e-3)
    s, sd, sdd = g(np.array([0.0, g.duration]))
    assert s[0] == pytest.approx(0.0, abs=1e-12) and s[1] == pytest.approx(L, rel=1e-12)
    assert sd == pytest.approx([0.0, 0.0], abs=1e-9 * a) and sdd == pytest.approx([0.0, 0.0], abs=1e-9 * a)
    # the averaged acceleration ramps: its jerk is the step over the window, a / 0.1 s
    t = np.linspace(0.0, g.duration, 20001)
    jerk = np.diff(g(t)[2]) / np.diff(t)
    assert np.max(np.abs(jerk)) <= 1.01 * (L / (a * 0.4 * (T - 0.4))) * a / 0.1


def _consistent(guess, t):
    """Largest mismatch of s_dot with ds/dt and of s_ddot with d(s_dot)/dt (central differences)."""
    s, sd, sdd = guess(t)
    h = t[1] - t[0]
    return (np.max(np.abs((s[2:] - s[:-2]) / (2 * h) - sd[1:-1])),
            np.max(np.abs((sd[2:] - sd[:-2]) / (2 * h) - sdd[1:-1])))


def test_a_started_guess_starts_in_the_state_and_keeps_the_rest_of_the_profile():
    warm = _trapezoid()
    state = StartState(0.7, -2.0)
    w = 0.2
    g = started(warm, state, w)
    assert g.duration == warm.duration
    s0, sd0, sdd0 = (float(x[0]) for x in g(np.array([0.0])))
    assert s0 == 0.0 and sd0 == pytest.approx(0.7, abs=1e-15) and sdd0 == pytest.approx(-2.0, abs=1e-12)
    # the Hermite blend of the speed error integrates to (dv / 2 + da w / 12) w over [0, w]: from
    # there on s is the profile's shifted by that, s_dot and s_ddot are the profile's own
    dv, da = 0.7 - 0.0, -2.0 - 3.0
    shift = (dv / 2 + da * w / 12) * w
    t = np.linspace(w, warm.duration, 101)
    s, sd, sdd = g(t)
    ws, wsd, wsdd = warm(t)
    np.testing.assert_allclose(s, ws + shift, atol=1e-12)
    np.testing.assert_allclose(sd, wsd, atol=1e-12)
    np.testing.assert_allclose(sdd, wsdd, atol=1e-12)
    # inside the blend the guess is its own derivative (away from the profile's kinks)
    err_v, err_a = _consistent(g, np.linspace(0.0, 0.9 * w, 2001))
    assert err_v < 1e-6 and err_a < 1e-5


def test_a_guess_already_in_the_state_is_left_alone():
    warm = _trapezoid()
    assert started(warm, StartState(0.0, 3.0), 0.2) is warm
    assert started(warm, StartState(0.5, 0.0), 0.0) is warm


@pytest.fixture(scope="module")
def plan():
    pl = Planner(Mechanism(Geometry.table1()), ActuatorLimits.from_mm(50, 200, 2000))
    return pl, pl.parameterise(GreatCirclePath((r(40), r(20)), (r(100), r(25))))


def test_the_va_guess_is_the_stretched_optimum_smoothed_from_rest_to_rest(plan):
    pl, p = plan
    length = p.bound.path.length
    width = min(a / j for a, j in zip(pl.plan_limits.a_max, pl.plan_limits.j_max))
    g = va_guess(p.va, length, width)
    # 5 % slower than the v/a optimum, plus the smoothing window
    assert g.duration == pytest.approx(1.05 * p.va.duration + width, rel=1e-3)
    s, sd, sdd = g(np.array([0.0, g.duration]))
    assert s == pytest.approx([0.0, length], abs=1e-12)
    assert sd[0] == 0.0 and sdd == pytest.approx([0.0, 0.0], abs=1e-12)
    # never faster than the v/a optimum's own peak speed slowed by the stretch (averaging only lowers peaks)
    t = np.linspace(0.0, g.duration, 4001)
    peak = np.sqrt(np.max(p.va.b)) / 1.05
    assert np.max(g(t)[1]) <= peak * (1 + 1e-3)
    # the end speed is the trapezoidal integral of the averaged s_ddot across the v/a profile's
    # jumps: at rest to that integration error only (measured 4.4e-4 of the peak speed here)
    assert sd[1] <= 1e-3 * peak
    # from a moving start it starts in that state
    moving = va_guess(p.va, length, width, StartState(0.3, 0.1))
    assert tuple(float(x[0]) for x in moving(np.array([0.0])))[1:] == pytest.approx((0.3, 0.1), abs=1e-12)


def test_a_profile_guess_samples_the_profile(plan):
    _, p = plan
    g = profile_guess(p.profile)
    assert g.duration == p.profile.duration
    t = np.linspace(0.0, p.duration, 77)
    for got, want in zip(g(t), sample_time_profile(p.profile, t)[:3]):
        np.testing.assert_array_equal(got, want)


def test_the_guess_of_a_profile_far_shorter_than_its_window_is_made_on_a_bounded_grid():
    # issue 24, item 6: a tiny cone's v/a optimum lasts ~1e-8 s against a 0.1 s jerk phase; a
    # step of duration / 4000 made the grid 4000 w / T long (4e10 steps here: a MemoryError, and
    # at 1e-7 deg minutes of box averaging that no signal could stop). The guess must still start
    # from rest at 0, end at the path's end, move forward only and last the profile plus the
    # window (its end speed is the trapezoidal integral of a profile shorter than one step: ~L / w)
    T, L, w = 1e-8, 3e-9, 0.1
    warm = _trapezoid(T=T, a=L / (0.4 * T * (T - 0.4 * T)), ta=0.4 * T)
    g = smoothed(warm, L, width=w)
    assert g.duration == pytest.approx(T + w, rel=1e-3)
    t = np.linspace(0.0, g.duration, 1001)
    s, sd, _ = g(t)
    assert s[0] == 0.0 and s[-1] == pytest.approx(L, rel=1e-12) and sd[0] == 0.0
    assert np.all(np.diff(s) >= 0.0) and np.all(sd >= 0.0) and np.max(sd) <= 2.0 * L / w

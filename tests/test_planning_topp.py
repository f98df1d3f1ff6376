"""The v/a stage against independent solutions: a forward-backward integration of the
maximum-velocity curve written here, and a quadrature of the pure velocity-limited time.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import (
    ActuatorLimits,
    ConingPath,
    GreatCirclePath,
    PlanningError,
    solve_topp,
)
from thrustvec_opt.planning.topp import sample_parameterisation


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


# ----------------------------------------------------------------------------- TOPP optimality
def _forward_backward(S, lim):
    """Classic time-optimal parameterisation: integrate max acceleration forward and max
    deceleration backward under the max-velocity curve (same collocation as TOPP-RA)."""
    d1, d2 = S.dd, S.ddd
    v, a = np.asarray(lim.v_max), np.asarray(lim.a_max)
    vb = np.min(v**2 / np.maximum(d1**2, 1e-300), axis=1)
    h = np.diff(S.s)

    def arange(k, b):
        lo, hi = -np.inf, np.inf
        for j in range(2):
            c = d2[k, j] * b
            l_, u_ = (-a[j] - c) / d1[k, j], (a[j] - c) / d1[k, j]
            if d1[k, j] < 0:
                l_, u_ = u_, l_
            lo, hi = max(lo, l_), min(hi, u_)
        return lo, hi

    n = S.s.size - 1
    bwd = np.zeros(n + 1)
    for k in range(n - 1, -1, -1):
        # largest b_k from which b_{k+1} <= bwd[k+1] is reachable with the decel at node k: bisection
        lo_b, hi_b = 0.0, vb[k]
        for _ in range(60):
            mid = 0.5 * (lo_b + hi_b)
            amin, amax = arange(k, mid)
            ok = amin <= amax and mid + 2 * h[k] * amin <= bwd[k + 1]
            lo_b, hi_b = (mid, hi_b) if ok else (lo_b, mid)
        bwd[k] = lo_b
    b = np.zeros(n + 1)
    for k in range(n):
        amin, amax = arange(k, b[k])
        b[k + 1] = min(b[k] + 2 * h[k] * amax, bwd[k + 1])
    rb = np.sqrt(b)
    return float(np.sum(2 * h / (rb[:-1] + rb[1:])))


def test_topp_matches_forward_backward_integration(mech):
    path = GreatCirclePath((0.3, math.radians(30)), (0.3 + math.pi * 0.8, math.radians(25)))
    S = path.bind(mech).sample(np.linspace(0, path.length, 201))
    lim = ActuatorLimits((0.05, 0.04), (0.2, 0.3), 2.0)
    r = solve_topp(S, lim)
    assert r.duration == pytest.approx(_forward_backward(S, lim), rel=2e-4)


def test_topp_velocity_limited_equals_quadrature(mech):
    # with a huge acceleration limit the optimum moves at the velocity limit: T = int max_j |d'_j|/v_j ds
    path = ConingPath(math.radians(25), sweep=math.radians(300))
    lim = ActuatorLimits(0.05, 1e4, 1e6)
    b = path.bind(mech)
    # the discrete problem spends about one extra segment time at each end (b = 0 there), so
    # use a fine grid: 2000 segments, a 1e-3 effect
    r = solve_topp(b.sample(np.linspace(0, path.length, 2001)), lim)
    fine = b.sample(np.linspace(0, path.length, 20001))
    integrand = np.max(np.abs(fine.dd) / 0.05, axis=1)
    expected = float(np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(fine.s)))
    assert r.duration == pytest.approx(expected, rel=2e-3)




# ----------------------------------------------------------------------------- sampling and refusals
def test_sampling_a_va_profile_integrates_its_own_speed(mech):
    # s(t) must be the integral of the sampled s_dot(t), and s_dot that of s_ddot: finite
    # differences of the samples at 0.1 ms steps, and the nodes reached at the node times
    path = GreatCirclePath((0.3, math.radians(30)), (0.3 + math.pi * 0.8, math.radians(25)))
    S = path.bind(mech).sample(np.linspace(0, path.length, 101))
    res = solve_topp(S, ActuatorLimits((0.05, 0.04), (0.2, 0.3), 2.0))
    h = 1e-4
    t = np.arange(0.0, res.duration, h)
    s, sd, sdd, sddd = sample_parameterisation(res, t)
    mid = 0.5 * (sd[1:] + sd[:-1])
    # exact for a constant s_ddot between two samples; the samples that straddle a node see two
    inside = np.searchsorted(res.t, t[:-1], side="right") == np.searchsorted(res.t, t[1:], side="right")
    np.testing.assert_allclose(np.diff(s)[inside] / h, mid[inside], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(sd)[inside] / h, sdd[:-1][inside], rtol=0, atol=1e-7)
    assert np.all(sddd == 0.0)
    # at the node times (from inside the segment before) the nodes themselves
    before = res.t[1:] * (1 - 1e-13)
    np.testing.assert_allclose(sample_parameterisation(res, before)[0], res.s[1:], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sample_parameterisation(res, res.t)[1], np.sqrt(res.b), rtol=0, atol=1e-9)


@pytest.mark.parametrize("field,axis", [("dd", 1), ("ddd", 0), ("dddd", 1)])
def test_a_single_non_finite_derivative_is_an_unreachable_point(mech, field, axis):
    path = ConingPath(math.radians(25))
    S = path.bind(mech).sample(np.linspace(0, path.length, 51))
    bad = getattr(S, field).copy()
    bad[17, axis] = np.nan
    with pytest.raises(PlanningError, match="not reachable at") as exc:
        solve_topp(dataclasses.replace(S, **{field: bad}), ActuatorLimits(0.05, 0.2, 2.0))
    assert exc.value.constraint == "reachable" and exc.value.s == pytest.approx(S.s[17])

"""native.dense: the compiled dense re-sampling's two C loops, against numpy and by hand.

The whole re-sampling is compared with the numpy code bit for bit in
``test_planning_acceptance.py``; here the loops themselves: the profile's cubics against
``sample_time_profile`` at the same times, the per-interval maxima of a hand-made block (the
node rule, NaN kept), and the refusal of an ``out`` the loop would write outside of.
"""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.errors import ShapeError
from thrustvec_opt.native import dense as native_dense
from thrustvec_opt.native import native_available
from thrustvec_opt.planning.jerk import TimeProfile, sample_time_profile

pytestmark = pytest.mark.skipif(not native_available(), reason="no C compiler: the numpy re-sampling runs instead")


@pytest.fixture(scope="module")
def params():
    return Mechanism(Geometry.table1()).geometry.parameters


def _profile():
    rng = np.random.default_rng(4)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.2, 12))])
    sg = rng.uniform(-3, 3, 12)
    s, sd, sdd = [0.0], [0.0], [0.0]
    for k in range(12):   # exact cubics between the nodes
        h = t[k + 1] - t[k]
        s.append(s[-1] + sd[-1] * h + sdd[-1] * h**2 / 2 + sg[k] * h**3 / 6)
        sd.append(sd[-1] + sdd[-1] * h + sg[k] * h**2 / 2)
        sdd.append(sdd[-1] + sg[k] * h)
    return TimeProfile(t=t, s=np.array(s), sd=np.array(sd), sdd=np.array(sdd), sigma=sg, solve_time=0.0,
                       status="test", iterations=0, jerk_limited=True)


def test_the_profile_loop_is_sample_time_profile_at_the_same_times():
    prof = _profile()
    m = 1001
    step = prof.duration / (m - 1)
    for i0, n in ((0, 400), (400, 601)):
        s, sd, sdd, sddd, k = native_dense.profile_sample(prof.t, prof.s, prof.sd, prof.sdd, prof.sigma, i0, n,
                                                          step, prof.duration, i0 + n == m)
        t = np.arange(i0, i0 + n) * step
        if i0 + n == m:
            t[-1] = prof.duration
        ref = sample_time_profile(prof, t)
        for a, b in zip((s, sd, sdd, sddd), ref):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(k, np.clip(np.searchsorted(prof.t, t, side="right") - 1, 0, prof.t.size - 2))


def test_each_interval_keeps_its_largest_ratio_and_the_sample_opening_the_next(params):
    # a straight chart line at constant path speed: v = d' s_dot, so the ratios follow |d'| (from
    # the compiled stroke jets, the same kernel); interval maxima by hand with numpy
    m = 60
    s = np.linspace(0.0, 0.3, m)
    u = np.stack([0.1 + s * 0.5, 0.05 - s * 0.2], axis=1)
    u1 = np.tile([0.5, -0.2], (m, 1))
    z = np.zeros((m, 2))
    sd, sdd, sddd = np.full(m, 0.7), np.full(m, 0.3), np.full(m, -0.2)
    k = np.repeat(np.arange(6), 10).astype(np.int64)
    lim = np.array([0.01, 0.02, 0.1, 0.2, 1.0, 2.0])
    out = np.zeros((6, 6))
    native_dense.dense_ratios_block(params, u, u1, z, z, sd, sdd, sddd, k, -1, lim, out)
    from thrustvec_opt.native import stroke_jets

    _, d1, d2, d3, _ = stroke_jets(params, u, u1, z, z)
    q = np.hstack([np.abs(d1 * sd[:, None]), np.abs(d1 * sdd[:, None] + d2 * (sd**2)[:, None]),
                   np.abs(d1 * sddd[:, None] + 3 * d2 * (sd * sdd)[:, None] + d3 * (sd**3)[:, None])]) / lim
    for i in range(6):
        take = list(range(10 * i, 10 * i + 10)) + ([10 * i + 10] if i < 5 else [])
        np.testing.assert_array_equal(out[i], q[take].max(axis=0))


def test_a_non_finite_sample_is_never_dropped_from_the_maxima(params):
    # C's fmax would drop a NaN (and a comparison-based maximum forget it at the next sample);
    # the running maximum keeps it, so a plan with one non-finite sample is never accepted
    m = 50
    u = np.tile([0.1, 0.2], (m, 1))
    z = np.zeros((m, 2))
    u1 = np.tile([0.3, -0.1], (m, 1))
    u[7] = np.nan
    sd = np.full(m, 0.5)
    k = np.repeat(np.arange(5), 10).astype(np.int64)
    out = np.zeros((5, 6))
    native_dense.dense_ratios_block(params, u, u1, z, z, sd, sd, sd, k, -1, np.ones(6), out)
    assert np.all(np.isnan(out[0])) and np.all(np.isfinite(out[1:]))
    # the first sample of an interval counts in the one before it too: NaN there poisons both
    u[7] = [0.1, 0.2]
    u[10] = np.nan
    out[:] = 0.0
    native_dense.dense_ratios_block(params, u, u1, z, z, sd, sd, sd, k, -1, np.ones(6), out)
    assert np.all(np.isnan(out[0])) and np.all(np.isnan(out[1])) and np.all(np.isfinite(out[2:]))


def test_an_out_the_loop_would_write_outside_of_is_refused(params):
    m = 5
    u = np.tile([0.1, 0.2], (m, 1))
    sd = np.ones(m)
    k = np.arange(m, dtype=np.int64)
    with pytest.raises(ShapeError, match="interval indices"):
        native_dense.dense_ratios_block(params, u, u, u, u, sd, sd, sd, k, -1, np.ones(6), np.zeros((4, 6)))
    with pytest.raises(ShapeError, match="C-contiguous"):
        native_dense.dense_ratios_block(params, u, u, u, u, sd, sd, sd, k, -1, np.ones(6), np.zeros((6, 5)))

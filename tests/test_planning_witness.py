"""The witness of a tick transition (``enforce.witness_ratios``) against ruckig, its authority.

``certify_ticks`` proves most transitions with an explicit three-phase jerk profile instead of
calling ruckig; these tests check (1) the witness by a second construction in exact rational
arithmetic, and (2) on adversarial transitions (ruckig's own profiles at their limits, states
at and beyond every limit, position, velocity and acceleration jumps of every size, ruckig's
recorded numerical failure) that no transition the witness proves is one that ruckig refuses
or reaches off the plan.
"""
from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, ConingPath, Planner
from thrustvec_opt.planning.acceptance import CERTIFY_TOLERANCE
from thrustvec_opt.planning.enforce import (
    NEAR_LIMIT,
    RUCKIG_EVERY,
    _make_otg,
    _retry,
    certify_ticks,
    ruckig_motion,
    witness_ratios,
)

LIM = ActuatorLimits.from_mm(50, 200, 2000)
DT = 1e-3


# ----------------------------------------------------------------------------- a second construction
def _exact_witness(p0, v0, a0, p1, v1, a1, T):
    """The three jerks of equal thirds joining (p0, v0, a0) to (p1, v1, a1) in T, in rationals.

    Solved by Gaussian elimination on the end conditions written as integrals of the phases
    (not the closed-form inverse of the module), from the exact values of the floats."""
    F = Fraction
    p0, v0, a0, p1, v1, a1, T = (F(x) for x in (p0, v0, a0, p1, v1, a1, T))
    h = T / 3
    # state after a phase of jerk j from (p, v, a): each column is the effect of one jerk
    rows = []
    for k in range(3):
        t0 = k * h   # phase k on [t0, t0 + h]; its effect at T on a, v, p
        rows.append((h, h * (T - t0) - h * h / 2,
                     ((T - t0) ** 3 - (T - t0 - h) ** 3) / 6))
    A = [[rows[k][q] for k in range(3)] for q in range(3)]
    b = [a1 - a0, v1 - v0 - a0 * T, p1 - p0 - v0 * T - a0 * T * T / 2]
    for c in range(3):   # elimination with exact pivots
        piv = next(r for r in range(c, 3) if A[r][c] != 0)
        A[c], A[piv], b[c], b[piv] = A[piv], A[c], b[piv], b[c]
        for r in range(3):
            if r != c and A[r][c] != 0:
                f = A[r][c] / A[c][c]
                A[r] = [x - f * y for x, y in zip(A[r], A[c])]
                b[r] -= f * b[c]
    return [b[c] / A[c][c] for c in range(3)], h


def _exact_ratio(start, end, limits, T, axis):
    """Largest |v| / v_max, |a| / a_max, |j| / j_max of the exact witness of one axis: the phase
    ends, and the velocity's vertex where the acceleration crosses zero inside a phase."""
    F = Fraction
    jerks, h = _exact_witness(*start, *end, T)
    vm, am, jm = (F(limits.field(q)[axis]) for q in ("v_max", "a_max", "j_max"))
    p, v, a = (F(x) for x in start)
    worst = max(abs(v) / vm, abs(a) / am)
    for j in jerks:
        worst = max(worst, abs(j) / jm)
        a2 = a + j * h
        v2 = v + a * h + j * h * h / 2
        p = p + v * h + a * h * h / 2 + j * h ** 3 / 6
        if a * a2 < 0:
            worst = max(worst, abs(v - a * a / (2 * j)) / vm)
        v, a = v2, a2
        worst = max(worst, abs(v) / vm, abs(a) / am)
    # the exact witness ends on the target: the elimination solved the end conditions exactly
    assert (p, v, a) == tuple(F(x) for x in end)
    return worst


def test_the_witness_inverse_is_the_inverse_of_the_phase_moments():
    from thrustvec_opt.planning.enforce import _WITNESS_INV

    M = [[Fraction(1), Fraction(1), Fraction(1)], [Fraction(5, 2), Fraction(3, 2), Fraction(1, 2)],
         [Fraction(19), Fraction(7), Fraction(1)]]
    inv = [[Fraction(2, 6), Fraction(-6, 6), Fraction(1, 6)], [Fraction(-7, 6), Fraction(18, 6), Fraction(-2, 6)],
           [Fraction(11, 6), Fraction(-12, 6), Fraction(1, 6)]]
    for i in range(3):
        for k in range(3):
            assert sum(M[i][q] * inv[q][k] for q in range(3)) == (1 if i == k else 0)
            assert _WITNESS_INV[i, k] == float(inv[i][k])


def test_the_witness_ratio_bounds_the_exact_witness_tightly():
    # random transitions of every scale (a cruise near v_max, jerk phases near j_max, rest):
    # the vectorised ratio is never below the exact one and exceeds it by its rounding bound only
    rng = np.random.default_rng(7)
    lim = ActuatorLimits((0.01, 0.0123), (0.2, 0.17), (2.0, 2.7))
    cases = []
    for _ in range(300):
        p0 = rng.uniform(-0.06, 0.12, 2)
        v0 = rng.uniform(-1, 1, 2) * np.asarray(lim.v_max) * rng.choice([1e-6, 0.5, 0.99999])
        a0 = rng.uniform(-1, 1, 2) * np.asarray(lim.a_max) * rng.choice([1e-6, 0.5, 0.999])
        j = rng.uniform(-1, 1, (3, 2)) * np.asarray(lim.j_max) * rng.choice([1e-3, 0.9, 1.2])
        h = DT / 3
        p, v, a = p0.copy(), v0.copy(), a0.copy()
        for jj in j:   # a three-phase motion from the start: its end is reachable by construction
            p, v, a = p + v * h + a * h * h / 2 + jj * h ** 3 / 6, v + a * h + jj * h * h / 2, a + jj * h
        cases.append((p0, v0, a0, p, v, a))
    pos = np.array([[c[0], c[3]] for c in cases])
    vel = np.array([[c[1], c[4]] for c in cases])
    acc = np.array([[c[2], c[5]] for c in cases])
    for k in range(len(cases)):
        got = witness_ratios(pos[k], vel[k], acc[k], lim, DT)[0]
        exact = max(float(_exact_ratio((pos[k, 0, ax], vel[k, 0, ax], acc[k, 0, ax]),
                                       (pos[k, 1, ax], vel[k, 1, ax], acc[k, 1, ax]), lim, DT, ax))
                    for ax in range(2))
        assert exact <= got <= exact * (1 + 1e-6) + 1e-9


def test_a_non_finite_state_is_never_proven():
    pos, vel, acc = np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2))
    vel[1, 0] = np.nan
    acc[2, 1] = np.inf
    r = witness_ratios(pos, vel, acc, LIM, DT)
    assert not np.any(r <= 1.0)


# ----------------------------------------------------------------------------- against ruckig
def _ruckig_verdict(start, end, limits, dt, last=False):
    """What the reference pass (``certify_ticks(..., ruckig_every=1)``) decides on one
    transition: ruckig computes it (retried with tightened limits on its own failures) and must
    land within the certificate's tolerances."""
    import ruckig

    otg, inp = _make_otg(limits, dt)
    out = ruckig.OutputParameter(2)
    inp.current_position, inp.current_velocity, inp.current_acceleration = (list(map(float, x)) for x in start)
    inp.target_position, inp.target_velocity, inp.target_acceleration = (list(map(float, x)) for x in end)
    inp.minimum_duration = None if last else dt
    try:
        res = otg.update(inp, out)
    except Exception:   # ruckig.RuckigError derives from Exception
        res = None
    if res not in (ruckig.Result.Working, ruckig.Result.Finished):
        res = _retry(inp, out, limits, dt, last)
        if res is None:
            return False
    dp = max(abs(x - y) for x, y in zip(out.new_position, end[0]))
    dv = max(abs(x - y) for x, y in zip(out.new_velocity, end[1]))
    da = max(abs(x - y) for x, y in zip(out.new_acceleration, end[2]))
    return (dp <= CERTIFY_TOLERANCE and dv <= 1e-5 * min(limits.v_max) + CERTIFY_TOLERANCE / dt
            and da <= 1e-3 * min(limits.a_max) + CERTIFY_TOLERANCE / dt ** 2)


def _adversarial(limits, dt, rng):
    """(start, end) transitions meant to break the witness: ruckig's own time-optimal motions
    (jerk phases at exactly j_max, cruises at v_max, a_max ramps), those states perturbed in
    position, velocity or acceleration by amounts from far below to far above one tick's
    reach, and states pushed to just below and just above each limit."""
    vmax, amax, jmax = (np.asarray(limits.field(q)) for q in ("v_max", "a_max", "j_max"))
    out = []
    # motions at the limits themselves and at 0.999 and 0.99 of them (a bump of 1e-3 of one
    # tick's reach stays inside the latter, one of 0.05 does not)
    for target, f in itertools.product(([0.012, -0.009], [0.0004, 0.0001], [-0.03, 0.02]), (1.0, 0.999, 0.99)):
        scaled = ActuatorLimits(*(tuple(x * f for x in limits.field(q)) for q in ("v_max", "a_max", "j_max")),
                                derived=True)
        m = ruckig_motion([0.05, 0.04], [0.0, 0.0], [0.0, 0.0], scaled, dt, target=np.add([0.05, 0.04], target),
                          dense=1)
        P, V, A = m.position, m.velocity, m.acceleration
        idx = rng.choice(P.shape[0] - 2, size=min(60, P.shape[0] - 2), replace=False)
        for k in idx:
            s, e = (P[k], V[k], A[k]), [P[k + 1].copy(), V[k + 1].copy(), A[k + 1].copy()]
            out.append((s, tuple(e)))
            for q, scale in ((0, jmax * dt ** 3), (1, jmax * dt ** 2), (2, jmax * dt)):
                for f in (1e-6, 1e-3, 0.05, 0.3, 1.0, 3.0):
                    bumped = [x.copy() for x in e]
                    bumped[q] = bumped[q] + rng.choice([-1.0, 1.0], 2) * f * scale
                    out.append((s, tuple(bumped)))
    # a cruise and a ramp at (1 +- eps) of each limit: a constant-jerk tick from a state at the limit
    for f in (1 - 1e-3, 1 - 1e-6, 1 - 1e-9, 1.0, 1 + 1e-9, 1 + 1e-6, 1 + 1e-3):
        for q in range(3):
            v0 = np.array([0.3, -0.2]) * vmax
            a0 = np.array([0.1, 0.2]) * amax
            j = np.array([0.1, -0.1]) * jmax
            if q == 0:
                v0 = vmax * f * np.array([1.0, -1.0])
                a0 = np.zeros(2)
                j = np.zeros(2)
            elif q == 1:
                a0 = amax * f * np.array([-1.0, 1.0])
                j = np.zeros(2)
            else:
                j = jmax * f * np.array([1.0, -1.0])
            p0 = np.array([0.07, 0.03])
            p1 = p0 + v0 * dt + a0 * dt ** 2 / 2 + j * dt ** 3 / 6
            out.append(((p0, v0, a0), (p1, v0 + a0 * dt + j * dt ** 2 / 2, a0 + j * dt)))
    return out


@pytest.mark.parametrize("rate", [1000.0, 5000.0])
def test_no_transition_the_witness_proves_is_refused_by_ruckig(rate):
    dt = 1.0 / rate
    rng = np.random.default_rng(int(rate))
    cases = _adversarial(LIM, dt, rng)
    proven = refused = 0
    for start, end in cases:
        r = witness_ratios(np.array([start[0], end[0]]), np.array([start[1], end[1]]),
                           np.array([start[2], end[2]]), LIM, dt)[0]
        ok = _ruckig_verdict(start, end, LIM, dt)
        if r <= 1.0 - NEAR_LIMIT:
            proven += 1
            assert ok, (start, end, r)
        if not ok:
            refused += 1
    # the campaign has both kinds in numbers: the witness proves many, ruckig refuses many
    # (measured: 1771 proven / 1898 refused of 10281 at 1 kHz, 1809 / 302 at 5 kHz)
    assert proven > 1000 and refused > 200, (proven, refused, len(cases))


def test_ruckigs_recorded_numerical_failure_is_a_transition_the_witness_proves():
    # the cruise tick of test_planning_enforce on which ruckig 0.19's step 1 fails with the
    # actuators' limits (and succeeds 1e-9 tighter): a feasible transition, proven directly
    from test_planning_enforce import CRUISE_FROM, CRUISE_LIM, CRUISE_TO

    r = witness_ratios(np.array([CRUISE_FROM[0], CRUISE_TO[0]]), np.array([CRUISE_FROM[1], CRUISE_TO[1]]),
                       np.array([CRUISE_FROM[2], CRUISE_TO[2]]), CRUISE_LIM, DT)[0]
    assert 0.9999 < r <= 1.0 - NEAR_LIMIT
    assert _ruckig_verdict(CRUISE_FROM, CRUISE_TO, CRUISE_LIM, DT)


# ----------------------------------------------------------------------------- the pass
def test_certifying_with_the_witness_gives_the_reference_passs_verdict():
    # a coning arc's plan: the pass with the witness and the reference pass (ruckig on every
    # tick) agree on the verdict; then a jump and a state over v_max are found by both at the
    # same tick (the witness never proves them, so ruckig decides)
    pl = Planner(Mechanism(Geometry.table1()), LIM)
    plan = pl.parameterise(ConingPath(math.radians(30.27), alpha0=math.radians(290.0), sweep=math.radians(241.5)))
    _, _, pos, vel, acc, _ = plan.ticks(pl.dt)
    n = pos.shape[0]
    fast = certify_ticks(pos, vel, acc, LIM, pl.dt)
    ref = certify_ticks(pos, vel, acc, LIM, pl.dt, ruckig_every=1)
    assert fast.ok(CERTIFY_TOLERANCE, LIM, pl.dt) and ref.ok(CERTIFY_TOLERANCE, LIM, pl.dt)
    assert ref.ruckig_ticks == n - 1
    # ruckig still computed a regular sample and the two ends
    assert n // RUCKIG_EVERY <= fast.ruckig_ticks < n // 4
    assert fast.position <= ref.position
    for k, bump in ((1234, (0, 1e-7)), (2345, (1, 2.0 * LIM.v_max[0]))):
        p, v = pos.copy(), vel.copy()
        if bump[0] == 0:
            p[k] += bump[1]
        else:
            v[k, 0] = bump[1]
        fast = certify_ticks(p, v, acc, LIM, pl.dt)
        ref = certify_ticks(p, v, acc, LIM, pl.dt, ruckig_every=1)
        assert not fast.ok(CERTIFY_TOLERANCE, LIM, pl.dt) and not ref.ok(CERTIFY_TOLERANCE, LIM, pl.dt)
        assert (fast.refused_tick, fast.refused_reason) == (ref.refused_tick, ref.refused_reason)
        if bump[0] == 0:
            # the jump and the tick after it (back from it) are ruckig's, and the worst landing
            assert fast.worst_tick == ref.worst_tick in (k, k + 1) and fast.position == ref.position > 1e-8


def test_at_a_high_rate_the_position_residual_rounding_is_counted():
    # at 50 kHz a tick moves v dt ~ 2e-7 m but its jerk term is j dt^3 / 6 ~ 3e-15 m: the position
    # residual p1 - p0 - v0 dt - a0 dt^2 / 2 keeps few digits, and its rounding (counted in the
    # ratio) is what keeps the ratio above the exact witness's
    rng = np.random.default_rng(50)
    lim = ActuatorLimits((0.01, 0.0123), (0.2, 0.17), (2.0, 2.7))
    dt = 2e-5
    h = dt / 3
    below = 0
    for _ in range(200):
        p0 = rng.uniform(0.03, 0.12, 2)
        v0 = rng.choice([-1, 1], 2) * np.asarray(lim.v_max) * rng.uniform(0.3, 0.6, 2)
        a0 = rng.uniform(-0.1, 0.1, 2) * np.asarray(lim.a_max)
        j = rng.choice([-1, 1], (3, 2)) * np.asarray(lim.j_max) * rng.uniform(0.85, 0.9, (3, 2))
        p, v, a = p0.copy(), v0.copy(), a0.copy()
        for jj in j:
            p, v, a = p + v * h + a * h * h / 2 + jj * h ** 3 / 6, v + a * h + jj * h * h / 2, a + jj * h
        got = witness_ratios(np.array([p0, p]), np.array([v0, v]), np.array([a0, a]), lim, dt)[0]
        exact = max(float(_exact_ratio((p0[ax], v0[ax], a0[ax]), (p[ax], v[ax], a[ax]), lim, dt, ax))
                    for ax in range(2))
        assert exact <= got <= exact + 1e-3
        below += got < 1.0 - NEAR_LIMIT
    assert below > 150   # and it still proves them: the bound is ~1e-5 of j_max here, not a refusal

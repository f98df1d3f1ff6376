"""The ruckig pass: vectorised sampling of ruckig's profiles, translated result codes, and the
measured reason for resynchronising to the plan each tick."""
from __future__ import annotations

import math

import numpy as np
import pytest
import ruckig

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, ConingPath, Planner, PlanningError
from thrustvec_opt.planning.enforce import (
    Certificate,
    certify_ticks,
    enforce_limits,
    ruckig_message,
    ruckig_motion,
    sample_ruckig,
)

LIM = ActuatorLimits.from_mm(50, 200, 2000)


def test_vectorised_sampling_equals_ruckig_at_time():
    otg, inp, tr = ruckig.Ruckig(2), ruckig.InputParameter(2), ruckig.Trajectory(2)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [0.05, 0.04], [0.2, 0.25], [2.0, 3.0]
    inp.current_velocity, inp.current_acceleration = [0.03, -0.01], [0.1, 0.05]
    inp.target_position = [0.1, -0.02]
    otg.calculate(inp, tr)
    t = np.linspace(0.0, tr.duration * 1.2, 777)
    P, V, A = sample_ruckig(tr, t)
    ref = np.array([tr.at_time(x) for x in t])
    np.testing.assert_allclose(P, ref[:, 0], atol=1e-15)
    np.testing.assert_allclose(V, ref[:, 1], atol=1e-15)
    np.testing.assert_allclose(A, ref[:, 2], atol=1e-15)


def test_ruckig_codes_become_sentences():
    assert "longer than" in ruckig_message(-101)
    with pytest.raises(PlanningError, match="longer than ruckig") as exc:
        # limits far below any actuator's (derived=True skips the input ranges): ruckig's own refusal
        ruckig_motion([0, 0], [0, 0], [0, 0], ActuatorLimits(1e-12, 0.2, 2.0, derived=True), 1e-3,
                      target=[0.01, 0.01])
    assert exc.value.constraint == "ruckig"


def test_motions_over_the_sample_budget_are_refused_before_sampling():
    with pytest.raises(PlanningError, match="ticks") as exc:
        ruckig_motion([0, 0], [0, 0], [0, 0], ActuatorLimits(1e-4, 0.2, 2.0), 1e-3, target=[0.01, 0.0],
                      max_samples=10_000)
    assert exc.value.constraint == "samples"


def test_resynchronising_each_tick_is_what_makes_ruckig_reproduce_the_plan():
    # the plan of a coning arc, at ruckig's margins: tracked open-loop, ruckig falls into a
    # blocked duration interval once and lags for good; resynchronised, it stays on the plan
    pl = Planner(Mechanism(Geometry.table1()), LIM)
    plan = pl.parameterise(ConingPath(math.radians(30.27), alpha0=math.radians(290.0), sweep=math.radians(241.5)))
    _, _, pos, vel, acc, _ = plan.ticks(pl.dt)
    n = pos.shape[0]
    open_loop = enforce_limits(pos, vel, acc, LIM, pl.dt)
    resync = certify_ticks(pos, vel, acc, LIM, pl.dt)
    lag = np.max(np.abs(open_loop.position[:n] - pos))
    assert lag > 1e-6 or open_loop.time.size > n + 1
    # from the plan's state every tick is reached (none refused, the last one at rest)
    assert resync.refused_tick is None and resync.position <= 5e-9 and resync.ok(5e-9, LIM, pl.dt)


def _rest_to_rest(dt=1e-3):
    """Tick states of a ruckig rest-to-rest motion (reachable tick to tick by construction)."""
    m = ruckig_motion([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], LIM, dt, target=[0.01, -0.008])
    assert m.time.size > 300
    return m.position.copy(), m.velocity.copy(), m.acceleration.copy()


def test_certificate_names_the_tick_ruckig_cannot_reach():
    pos, vel, acc = _rest_to_rest()
    clean = certify_ticks(pos, vel, acc, LIM, 1e-3)
    assert clean.refused_tick is None and clean.position < 1e-9
    # a 10 um jump at tick 123 is beyond one tick's jerk (j dt^3 / 6 ~ 3e-10 m): ruckig lands
    # off the plan there (and on the next tick, which starts from the plan again, it is back)
    pos[123] += 1e-5
    cert = certify_ticks(pos, vel, acc, LIM, 1e-3)
    assert cert.worst_tick == 123 and cert.position > 1e-6
    assert not cert.ok(5e-9, LIM, 1e-3)
    # a state beyond the limits is refused by ruckig, and the refusal names its tick
    vel[200] = [1.0, 0.0]
    cert = certify_ticks(pos, vel, acc, LIM, 1e-3)
    assert cert.refused_tick == 200 and "velocity" in cert.refused_reason


# ----------------------------------------------------------------------------- the certificate's verdict
def test_a_refused_tick_is_never_a_certificate_even_with_no_deviation_before_it():
    pos, vel, acc = _rest_to_rest()
    # a state over v_max (no position jump): ruckig refuses the transition into it, and every
    # deviation measured before it is ruckig's rounding
    vel[150] = [2.0 * LIM.v_max[0], 0.0]
    cert = certify_ticks(pos, vel, acc, LIM, 1e-3)
    assert cert.refused_tick == 150 and cert.position < 1e-9
    assert not cert.ok(5e-9, LIM, 1e-3)
    # the verdict by hand: the same numbers without the refusal pass, with it they do not
    assert Certificate(0.0, 0.0, 0.0, 0).ok(5e-9, LIM, 1e-3)
    assert not Certificate(0.0, 0.0, 0.0, 0, refused_tick=7, refused_reason="refused").ok(5e-9, LIM, 1e-3)


@pytest.mark.parametrize("field", ["position", "velocity", "acceleration"])
def test_the_certificate_tolerances_are_the_documented_ones(field):
    # Certificate.ok: position <= tol; velocity <= 1e-5 min(v_max) + tol / dt; acceleration
    # <= 1e-3 min(a_max) + tol / dt^2 (the smaller axis's limits), written out here
    lim = ActuatorLimits((0.05, 0.03), (0.2, 0.4), 2.0)
    tol, dt = 5e-9, 1e-3
    bound = {"position": tol, "velocity": 1e-5 * 0.03 + tol / dt, "acceleration": 1e-3 * 0.2 + tol / dt**2}[field]

    def cert(value):
        devs = {"position": 0.0, "velocity": 0.0, "acceleration": 0.0, field: value}
        return Certificate(devs["position"], devs["velocity"], devs["acceleration"], 0)

    assert cert(bound * (1 - 1e-6)).ok(tol, lim, dt)
    assert cert(bound).ok(tol, lim, dt)   # "within": the tolerance itself passes
    assert not cert(bound * (1 + 1e-3)).ok(tol, lim, dt)


def test_ruckig_motion_holds_each_axis_to_its_own_velocity_limit():
    # d3 alone moves 50 mm at v_max[d3] = 30 mm/s (d2's is 50 mm/s): a rest-to-rest double-S
    # move that reaches a_max and v_max lasts D/v + v/a + a/j (when v >= a^2/j and
    # D >= v (v/a + a/j)): 0.05/0.03 + 0.15 + 0.1 = 1.91667 s
    lim = ActuatorLimits((0.05, 0.03), 0.2, 2.0)
    dt = 1e-3
    m = ruckig_motion([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], lim, dt, target=[0.0, 0.05])
    T = 0.05 / 0.03 + 0.03 / 0.2 + 0.2 / 2.0
    # the first tick at or after the end: ceil(T / dt) ticks after the start
    assert m.time.size == math.ceil(T / dt) + 1 and m.time[-1] - dt < T <= m.time[-1]
    v = np.diff(m.position[:, 1]) / dt
    assert np.abs(v).max() <= 0.03 * (1 + 1e-6) and np.abs(v).max() >= 0.03 * (1 - 1e-3)
    assert np.abs(m.dense_velocity[:, 1]).max() <= 0.03 * (1 + 1e-9)
    # the same with the axes swapped: d2 at its own, larger limit
    m = ruckig_motion([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], lim, dt, target=[0.05, 0.0])
    assert m.time[-1] == pytest.approx(0.05 / 0.05 + 0.05 / 0.2 + 0.2 / 2.0, abs=dt)


def test_the_tick_budget_admits_exactly_max_samples_ticks():
    lim = ActuatorLimits((0.05, 0.03), 0.2, 2.0)
    n = math.ceil((0.05 / 0.03 + 0.03 / 0.2 + 0.2 / 2.0) / 1e-3) + 1     # the double-S move above
    m = ruckig_motion([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], lim, 1e-3, target=[0.0, 0.05], max_samples=n)
    assert m.time.size == n
    with pytest.raises(PlanningError, match=f"{n} ticks at 1000 Hz") as exc:
        ruckig_motion([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], lim, 1e-3, target=[0.0, 0.05], max_samples=n - 1)
    assert exc.value.constraint == "samples"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_start_state_over_a_limit_in_either_direction_is_refused(sign):
    # ruckig itself would brake from it (its brake pre-profile): the limits are the actuators'
    with pytest.raises(PlanningError, match=r"start velocity of d3 .* exceeds v_max\[d3\]") as exc:
        ruckig_motion([0.0, 0.0], [0.0, sign * 1.01 * LIM.v_max[1]], [0.0, 0.0], LIM, 1e-3, target=[0.01, 0.01])
    assert exc.value.constraint == "v_max[d3]"
    with pytest.raises(PlanningError, match=r"start acceleration of d2 .* exceeds a_max\[d2\]") as exc:
        ruckig_motion([0.0, 0.0], [0.0, 0.0], [sign * 1.01 * LIM.a_max[0], 0.0], LIM, 1e-3, target=[0.01, 0.01])
    assert exc.value.constraint == "a_max[d2]"


# ----------------------------------------------------------------------------- ruckig's own failures
# Two tick states of the plan of ``thrustvec plan --cone 30 --sweep 1440 --v-max 10`` (paper
# geometry, 10 mm/s, 200 mm/s^2, 2000 mm/s^3, 1 kHz), ticks 65795 and 65796: a cruise of d3 at
# 0.9999875 v_max on which ruckig 0.19's step 1 fails (the issue's "ruckig refused tick ...").
CRUISE_LIM = ActuatorLimits.from_mm(10, 200, 2000)
CRUISE_FROM = ([-0.04132131056676687, 0.00773069788105793], [-0.00506624506248817, -0.009999875031021772],
               [9.559472595591513e-05, 5.790588555992771e-08])
CRUISE_TO = ([-0.0413263767640383, 0.007720698006056015], [-0.005066149486642883, -0.009999874972518146],
             [9.555697064785797e-05, 5.909614406380062e-08])


def _ruckig_error(current, target, limits, dt=1e-3):
    """ruckig's exception for one tick from ``current`` to ``target`` (None if it succeeds)."""
    otg, inp, out = ruckig.Ruckig(2, dt), ruckig.InputParameter(2), ruckig.OutputParameter(2)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(limits.v_max), list(limits.a_max), list(limits.j_max)
    inp.synchronization = ruckig.Synchronization.Time
    inp.minimum_duration = dt
    inp.current_position, inp.current_velocity, inp.current_acceleration = current
    inp.target_position, inp.target_velocity, inp.target_acceleration = target
    try:
        otg.update(inp, out)
    except Exception as exc:   # ruckig.RuckigError derives from Exception
        return exc
    return None


def test_ruckig_errors_become_whole_sentences_never_cut_at_its_input_dump():
    # issue 24, item 7: "ruckig refused tick 38759 ... [ruckig] error in step 1, dof: 0 input:" -- ruckig's
    # text begins with a newline and ends with its input, and its first line was all that was kept
    failure = _ruckig_error(CRUISE_FROM, CRUISE_TO, CRUISE_LIM)
    if failure is None:
        pytest.skip("this ruckig computes the recorded tick (its step-1 failure was fixed)")
    assert str(failure).lstrip().startswith("[ruckig] error in step 1") and "input:" in str(failure)
    text = ruckig_message(failure)
    assert "axis d3" in text and "step 1" in text and "not a limit" in text
    assert "input" not in text and "inp." not in text and "\n" not in text and not text.endswith(":")
    # ruckig's input checks: its sentence kept whole, DoF 1 named d3
    over = _ruckig_error(([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]), ([0.001, 0.0], [0.0, 0.08], [0.0, 0.0]), LIM)
    assert str(over).strip() == ("[ruckig] target velocity 0.080000 of DoF 1 exceeds its maximum velocity limit "
                                 "0.050000.")
    assert ruckig_message(over) == ("ruckig rejected the state: target velocity 0.080000 of axis d3 exceeds its "
                                    "maximum velocity limit 0.050000.")
    # the sentences of the codes stay
    assert "longer than" in ruckig_message(-101) and "ErrorExecutionTimeCalculation" in ruckig_message(-110)


def test_a_tick_on_which_ruckig_itself_fails_is_certified_with_tighter_limits():
    # the same two states, followed by ruckig's own braking from the second (reachable tick to tick
    # by construction): the transition between them is feasible (the plan holds every limit between
    # its ticks) but ruckig's step 1 fails on it with the actuators' limits; with limits 1e-9 tighter
    # it succeeds, and a profile within tighter limits is within the actuators' own
    if _ruckig_error(CRUISE_FROM, CRUISE_TO, CRUISE_LIM) is None:
        pytest.skip("this ruckig computes the recorded tick (its step-1 failure was fixed)")
    brake = ruckig_motion(*CRUISE_TO, CRUISE_LIM, 1e-3)
    pos = np.vstack([CRUISE_FROM[0], brake.position])
    vel = np.vstack([CRUISE_FROM[1], brake.velocity])
    acc = np.vstack([CRUISE_FROM[2], brake.acceleration])
    cert = certify_ticks(pos, vel, acc, CRUISE_LIM, 1e-3)
    assert cert.refused_tick is None and cert.ok(5e-9, CRUISE_LIM, 1e-3)
    assert cert.retried == (1,) and "step 1" in cert.retry_reason
    # a state really over a limit is still refused (no tightening makes it reachable)
    vel[5] = [2.0 * CRUISE_LIM.v_max[0], 0.0]
    refused = certify_ticks(pos, vel, acc, CRUISE_LIM, 1e-3)
    assert refused.refused_tick == 5 and "exceeds" in refused.refused_reason and "input" not in refused.refused_reason


def test_the_ruckig_pass_stops_at_a_recorded_signal_between_its_chunks():
    # issue 24, item 6: a signal recorded while a long pass runs (a library swallowed its
    # KeyboardInterrupt) is acted on at the next chunk, not after the last tick
    import signal

    from thrustvec_opt.util import interrupt

    pos, vel, acc = _rest_to_rest()
    interrupt.received.append(signal.SIGTERM)
    try:
        with pytest.raises(KeyboardInterrupt):
            certify_ticks(pos, vel, acc, LIM, 1e-3)
    finally:
        interrupt.received.clear()

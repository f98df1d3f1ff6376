"""The ruckig pass: vectorised sampling of ruckig's profiles, translated result codes, and the
measured reason for resynchronising to the plan each tick."""
from __future__ import annotations

import math

import numpy as np
import pytest
import ruckig

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, ConingPath, Planner, PlanningError
from thrustvec_opt.planning.enforce import certify_ticks, enforce_limits, ruckig_message, ruckig_motion, sample_ruckig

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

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
        ruckig_motion([0, 0], [0, 0], [0, 0], ActuatorLimits(1e-12, 0.2, 2.0), 1e-3, target=[0.01, 0.01])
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
    _, _, pos, vel, acc, _ = pl._ticks_of(plan)
    n = pos.shape[0]
    open_loop = enforce_limits(pos, vel, acc, LIM, pl.dt)
    resync = certify_ticks(pos, vel, acc, LIM, pl.dt)
    lag = np.max(np.abs(open_loop.position[:n] - pos))
    assert lag > 1e-6 or open_loop.time.size > n + 1
    # from the plan's state every tick is reached (none refused, the last one at rest)
    assert resync.refused_tick is None and resync.position <= 5e-9 and resync.ok(5e-9, LIM, pl.dt)

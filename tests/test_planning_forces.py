"""planning.forces: the force model of a force limit, as coefficients along a path and at samples.

Independent check: along a path motion s(t), A s_ddot + B s_dot^2 + C s_dot + D must be the
inverse dynamics evaluated directly at the motion's chart points, stroke velocities d' s_dot and
accelerations d' s_ddot + d'' s_dot^2 (a second evaluation of the dynamics, not the coefficients).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import Payload, PropellerLoad
from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner, PlanningError
from thrustvec_opt.planning.forces import ForceModel

PAYLOAD = Payload(mass=0.6)
LOAD = PropellerLoad(thrust=3.0, torque=0.05, spin_rate=600.0, rotor_inertia=5e-5)


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


@pytest.mark.parametrize("gravity", [None, (0.0, -9.81, 0.0)])
def test_the_coefficients_give_the_inverse_dynamics_of_a_path_motion(mech, gravity):
    model = ForceModel(mech, PAYLOAD, LOAD, gravity)
    path = GreatCirclePath((0.3, math.radians(30)), (0.3 + math.pi * 0.8, math.radians(25)))
    P = path.bind(mech).sample(np.linspace(0.02, path.length - 0.02, 40))
    rng = np.random.default_rng(5)
    sd, sdd = rng.uniform(0.1, 2.0, 40), rng.uniform(-5.0, 5.0, 40)  # s_dot > 0: the Coulomb sign holds
    A, B, C, D = model.coefficients(P)
    direct = model.actuator_forces(P.u, P.dd * sd[:, None], P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None])
    np.testing.assert_allclose(A * sdd[:, None] + B * (sd**2)[:, None] + C * sd[:, None] + D, direct,
                               rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(direct)) > 1.0  # forces of newtons, not a vacuous comparison


def test_defaults_and_refusals(mech):
    model = ForceModel(mech)
    assert model.payload == Payload() and model.load == PropellerLoad() and model.gravity is None
    with pytest.raises(PlanningError, match="payload and load must be") as exc:
        ForceModel(mech, payload="heavy")
    assert exc.value.constraint == "payload"
    # the planner builds its model from the same arguments, only with a force limit
    lim = ActuatorLimits(0.25, 4.0, 100.0, f_max=(40.0, 40.0))
    pl = Planner(mech, lim, payload=PAYLOAD, gravity=[0.0, 0.0, -9.81])
    assert pl.force_model.payload is PAYLOAD and pl.payload is PAYLOAD
    np.testing.assert_array_equal(pl.gravity, [0.0, 0.0, -9.81])
    assert Planner(mech, ActuatorLimits(0.25, 4.0, 100.0), payload="ignored").force_model is None
    with pytest.raises(PlanningError, match="payload and load must be"):
        Planner(mech, lim, load=3.0)

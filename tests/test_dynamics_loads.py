"""Loads (:mod:`thrustvec_opt.dynamics.loads`): the open-water propeller, the disc's added mass,
gravity in a tilted vehicle, and the loads' checks and JSON round trip."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from thrustvec_opt.dynamics.loads import GRAVITY, Payload, PropellerLoad, disc_added_mass, vehicle_gravity
from thrustvec_opt.errors import InputError


def test_open_water_load():
    load = PropellerLoad.open_water(40.0, diameter=0.08, advance_speed=1.0, rotor_inertia=1e-5)
    J = 1.0 / (40.0 * 0.08)
    assert load.thrust == pytest.approx(1025 * 40.0**2 * 0.08**4 * (0.40 - 0.36 * J))
    assert load.torque == pytest.approx(1025 * 40.0**2 * 0.08**5 * (0.060 - 0.040 * J))
    assert load.spin_rate == pytest.approx(2 * math.pi * 40.0)
    with pytest.raises(InputError, match="advance ratio"):
        PropellerLoad.open_water(10.0, diameter=0.08, advance_speed=2.0)
    with pytest.raises(InputError, match="revolutions"):
        PropellerLoad.open_water(0.0, diameter=0.08)


def test_disc_added_mass_is_the_potential_flow_value():
    ma, ia = disc_added_mass(0.1, rho=1000.0)
    assert ma == pytest.approx(8 / 3 * 1000.0 * 0.05**3)
    assert ia == pytest.approx(16 / 45 * 1000.0 * 0.05**5)
    with pytest.raises(InputError, match="disc_added_mass.diameter"):
        disc_added_mass(0.0)


def test_vehicle_gravity_level_and_pitched():
    np.testing.assert_allclose(vehicle_gravity(), [-GRAVITY, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(vehicle_gravity(pitch=math.pi / 2, g=1.0), [0.0, 0.0, -1.0], atol=1e-15)
    assert np.linalg.norm(vehicle_gravity(0.3, -0.7)) == pytest.approx(GRAVITY)
    with pytest.raises(InputError, match="vehicle_gravity.g"):
        vehicle_gravity(g=-1.0)


def test_loads_round_trip_through_json():
    payload = Payload(mass=0.5, inertia=[[1e-4, 1e-5, 0], [1e-5, 2e-4, 0], [0, 0, 3e-4]])
    load = PropellerLoad.open_water(30.0, diameter=0.08, added_mass=True)
    assert Payload(**json.loads(json.dumps(payload.as_dict()))) == payload
    assert PropellerLoad(**json.loads(json.dumps(load.as_dict()))) == load
    assert all(v == 0.0 for k, v in Payload.massless().as_dict().items() if "offset" not in k and k != "inertia")

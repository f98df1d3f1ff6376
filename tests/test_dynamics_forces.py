"""Power and motor torque of the actuators (:mod:`thrustvec_opt.dynamics.forces`; the forces
themselves are checked against Lagrange's equations in test_dynamics.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt.dynamics.forces import mechanical_power, motor_torque
from thrustvec_opt.errors import InputError, ShapeError
from thrustvec_opt.model.drive import AxisDrive, DriveTrain


def test_motor_torque_balances_power_through_the_efficiency():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(50, 2)) * 20
    v = rng.normal(size=(50, 2)) * 0.05
    for kind in ("rack", "screw"):
        ax = AxisDrive(kind=kind, pitch_radius=0.012, lead=0.004, gear_ratio=3.0, direction=-1)
        drive = DriveTrain(ax, ax)
        tau = motor_torque(f, v, drive, efficiency=0.8)
        omega = v * ax.counts_per_metre / ax.counts_per_rev * 2 * math.pi  # motor rad/s, signed
        p_load = f * v
        p_motor = tau * omega
        # motoring: the motor supplies the load power / eta; braking: it receives eta times it
        np.testing.assert_allclose(p_motor, np.where(p_load >= 0, p_load / 0.8, p_load * 0.8), rtol=1e-12)
    with pytest.raises(InputError, match="efficiency"):
        motor_torque(f, v, DriveTrain(), efficiency=1.5)


def test_mechanical_power_is_force_times_stroke_velocity():
    f = np.array([[2.0, -3.0], [1.0, 4.0]])
    v = np.array([[0.1, 0.2], [-0.5, 0.0]])
    np.testing.assert_array_equal(mechanical_power(f, v), f * v)
    np.testing.assert_array_equal(mechanical_power(f[0], v[:1]), f[:1] * v[:1])  # one pair is one row
    with pytest.raises(ShapeError, match=r"velocity must have shape \[2, 2\]"):
        mechanical_power(f, v[:1])

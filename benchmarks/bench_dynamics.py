"""Dynamics (issue 16): actuator forces along a trajectory, and force-limited path planning.

* Force evaluation along a 10 s trajectory at 1 kHz (10 001 samples): the compiled kernel
  (``dynamics.actuator_forces``) against the same CasADi expressions in the CasADi VM, and
  against the issue's target of 20 ms.
* Force-limited ``Planner.follow`` against the kinematic ``follow`` of the same path (f_max at
  85 % of the kinematic plan's peak force): the issue's target is within 2x.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
from common import Row, best_time

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import Payload, PropellerLoad, actuator_forces, vehicle_gravity
from thrustvec_opt.dynamics.model import dynamics_functions, parameter_vector
from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner

NAME = "dynamics"
DESCRIPTION = "actuator forces along a trajectory; force-limited planning"

SAMPLES = {"tiny": 1001, "small": 10_001, "full": 10_001}
REPEAT = {"tiny": 2, "small": 5, "full": 7}


def _trajectory(n: int, mech: Mechanism):
    """A coning motion sampled at 1 kHz: beta = 30 deg, alpha turning once per 2.5 s."""
    t = np.arange(n) * 1e-3
    a = 2 * np.pi * t / 2.5
    b = np.full_like(t, math.radians(30.0))
    u = np.column_stack([np.cos(a) * np.sin(b), np.sin(a) * np.sin(b)])
    ud = np.column_stack([-np.sin(a), np.cos(a)]) * np.sin(b)[:, None] * (2 * np.pi / 2.5)
    udd = -u * (2 * np.pi / 2.5) ** 2
    J = mech.jacobian_chart(u)
    h = 1e-6
    Jd = (mech.jacobian_chart(u + h * ud) - mech.jacobian_chart(u - h * ud)) / (2 * h)
    v = np.einsum("nij,nj->ni", J, ud)
    acc = np.einsum("nij,nj->ni", J, udd) + np.einsum("nij,nj->ni", Jd, ud)
    return SimpleNamespace(chart=u, velocity=v, acceleration=acc)


def run(size: str) -> list[Row]:
    g = Geometry.paper()
    mech = Mechanism(g)
    payload = Payload()
    load = PropellerLoad.open_water(25.0, diameter=0.08, rotor_inertia=2e-5)
    grav = vehicle_gravity(0.1, 0.0)
    n = SAMPLES[size]
    traj = _trajectory(n, mech)
    actuator_forces(mech, payload, load, traj, gravity=grav)  # compile / load the kernel once
    t_ours = best_time(lambda: actuator_forces(mech, payload, load, traj, gravity=grav), repeat=REPEAT[size])
    fn = dynamics_functions(g)["strokes"]
    p = parameter_vector(payload, load, grav)

    def vm():
        return fn(traj.chart.T, traj.velocity.T, traj.acceleration.T, p)

    t_vm = best_time(vm, repeat=max(1, REPEAT[size] // 2))
    same = np.abs(np.asarray(vm()[0]).T - actuator_forces(mech, payload, load, traj, gravity=grav)).max()
    rows = [
        Row(
            NAME,
            f"forces along a {n / 1000:.0f} s trajectory at 1 kHz ({n} samples)",
            n,
            "dynamics.actuator_forces",
            t_ours / n,
            "the same expressions in the CasADi VM",
            t_vm / n,
            note=f"largest difference {same:.1e} N",
        ),
        Row(
            NAME,
            f"forces along a {n / 1000:.0f} s trajectory at 1 kHz, whole call",
            1,
            "dynamics.actuator_forces",
            t_ours,
            "issue target 20 ms",
            0.020 * (n / 10_001),
            goal=1.0 if n == 10_001 else None,
        ),
    ]
    # force-limited follow() vs kinematic follow() of the same path, in this process
    pl_payload = Payload(mass=0.6)
    pl_load = PropellerLoad(thrust=3.0, torque=0.05, spin_rate=600.0, rotor_inertia=5e-5)
    path = GreatCirclePath((0.3, math.radians(30)), (0.3 + math.pi * 0.8, math.radians(25)))
    lim = ActuatorLimits(0.25, 4.0, 100.0)
    kin_planner = Planner(mech, lim)
    kin = kin_planner.follow(path)  # builds the NLPs of this size once
    peak = np.abs(actuator_forces(mech, pl_payload, pl_load, kin)).max(axis=0)
    flim = dataclasses.replace(lim, f_max=tuple(0.85 * peak))
    f_planner = Planner(mech, flim, payload=pl_payload, load=pl_load)
    forced = f_planner.follow(path)
    t_kin = best_time(lambda: kin_planner.follow(path), repeat=max(1, REPEAT[size] // 2))
    t_f = best_time(lambda: f_planner.follow(path), repeat=max(1, REPEAT[size] // 2))
    ratio = max(forced.verification.ratios["f_max[d2]"], forced.verification.ratios["f_max[d3]"])
    rows.append(
        Row(
            NAME,
            f"force-limited follow() ({forced.duration:.3f} s) vs kinematic ({kin.duration:.3f} s)",
            1,
            "Planner.follow with f_max",
            t_f,
            "Planner.follow without (x 2, the issue's bound)",
            2.0 * t_kin,
            goal=1.0,
            note=f"f_max = 85 % of the kinematic peak; emitted max |f| / f_max = {ratio:.7f}",
        )
    )
    return rows

"""Independent references for the dynamics (issue 16): Lagrange's equations from the energies,
and the measurements quoted in docs/dynamics.md.

The energy model shares nothing with :mod:`thrustvec_opt.dynamics.model` but the closed-form pose
(``Mechanism.pose_chart``): every velocity Jacobian is a finite difference of positions and
rotations, the kinetic and potential energies are summed body by body, and Lagrange's
equations d/dt dT/du_dot - dT/du + dV/du = Q are formed by finite differences again.
"""

from __future__ import annotations

import math

import numpy as np

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import Payload, PropellerLoad, actuator_forces_chart, disc_added_mass

# 8th-order central first-derivative stencil
_OFF = np.arange(-4, 5)
_W = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def _fd(fun, x, direction, h=1e-3):
    vals = [fun(x + k * h * direction) for k in _OFF]
    return sum(w * v for w, v in zip(_W, vals)) / h


def _vee(W):
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


class EnergyModel:
    """Energies of the mechanism from its positions only (finite-difference Jacobians)."""

    def __init__(self, geometry, payload: Payload, load: PropellerLoad, gravity):
        self.mech = Mechanism(geometry)
        self.P, self.L, self.g = payload, load, np.asarray(gravity, float)

    def points(self, u):
        p = self.mech.pose_chart(np.asarray(u, float))
        n = p.axis
        out = {
            "c": p.origin + self.P.com_offset * n,
            "ct": p.origin + self.L.offset * n,
            "cb": p.origin + self.P.buoyancy_offset * n,
            "d": p.strokes,
        }
        for i in range(3):
            out[f"A{i}"] = p.bulkhead_joints[i]
            out[f"B{i}"] = p.spherical_joints[i]
        return out, p.rotation, n

    def jacobians(self, u):
        """Point Jacobians [3, 2] and Omega [3, 2] at u."""
        J = {}
        Om = np.zeros((3, 2))
        for j in range(2):
            e = np.eye(2)[j]
            d = _fd(
                lambda x: np.concatenate(
                    [np.concatenate(list(self.points(x)[0].values())), self.points(x)[1].ravel()]
                ),
                np.asarray(u, float),
                e,
            )
            pts, T, _ = self.points(u)
            k = 0
            for name, val in pts.items():
                J.setdefault(name, np.zeros((val.size, 2)))[:, j] = d[k : k + val.size]
                k += val.size
            Om[:, j] = _vee(d[k:].reshape(3, 3) @ T.T)
        return J, Om

    def kinetic(self, u, ud):
        J, Om = self.jacobians(u)
        _, T, n = self.points(u)
        P, L = self.P, self.L
        w = Om @ ud
        IS = T @ np.asarray(P.inertia) @ T.T
        v = {k: Jk @ ud for k, Jk in J.items()}
        E = 0.5 * P.mass * v["c"] @ v["c"] + 0.5 * w @ IS @ w
        E += L.rotor_inertia * L.spin_rate * (w @ n)  # cross term of 0.5 J_r (omega_p + omega.n)^2
        E += 0.5 * L.added_mass * (v["ct"] @ n) ** 2 + 0.5 * L.added_inertia * (w @ w - (w @ n) ** 2)
        for i in range(3):
            a, b = v[f"A{i}"], v[f"B{i}"]
            E += P.bar_mass / 6 * (a @ a + a @ b + b @ b)
        E += 0.5 * P.carriage_mass * v["d"] @ v["d"]
        return E

    def potential(self, u):
        pts, _, _ = self.points(u)
        P, L = self.P, self.L
        V = -P.mass * self.g @ pts["c"] + L.rho * P.volume * self.g @ pts["cb"]
        for i in range(3):
            V -= P.bar_mass * self.g @ (pts[f"A{i}"] + pts[f"B{i}"]) / 2
            if i:
                V -= P.carriage_mass * self.g @ pts[f"A{i}"]
        return V

    def momentum(self, u, ud):
        """dT/du_dot: exact for a T quadratic + linear in u_dot (central difference of step 1)."""
        return np.array([(self.kinetic(u, ud + e) - self.kinetic(u, ud - e)) / 2 for e in np.eye(2)])

    def forces(self, u, ud, udd):
        u, ud, udd = (np.asarray(x, float) for x in (u, ud, udd))
        # d/dt p(u(t), u_dot(t)) = dp/du u_dot + dp/du_dot u_ddot
        dpdt = _fd(lambda x: self.momentum(x, ud), u, ud) + _fd(lambda y: self.momentum(u, y), ud, udd)
        dTdu = np.array([_fd(lambda x: self.kinetic(x, ud), u, e) for e in np.eye(2)])
        dVdu = np.array([_fd(self.potential, u, e) for e in np.eye(2)])
        J, Om = self.jacobians(u)
        _, _, n = self.points(u)
        Qnc = self.L.thrust * J["ct"].T @ n - self.L.torque * Om.T @ n
        Ju = J["d"]
        dd = Ju @ ud
        friction = self.P.coulomb * np.sign(dd) + self.P.viscous * dd
        return np.linalg.solve(Ju.T, dpdt - dTdu + dVdu - Qnc) + friction


def _full_model():
    payload = Payload(
        mass=0.45,
        com_offset=-0.03,
        inertia=[[7e-4, 1e-5, 2e-5], [1e-5, 6e-4, -1e-5], [2e-5, -1e-5, 9e-4]],
        bar_mass=0.025,
        carriage_mass=0.07,
        coulomb=0.8,
        viscous=4.0,
        volume=3e-4,
        buoyancy_offset=-0.01,
    )
    ma, ia = disc_added_mass(0.08)
    load = PropellerLoad(
        thrust=40.0,
        torque=0.6,
        offset=-0.06,
        spin_rate=300.0,
        rotor_inertia=2e-5,
        added_mass=ma,
        added_inertia=ia,
    )
    return payload, load


def lagrange_errors(seeds=range(8)):
    """Largest |f - f_Lagrange| / max |f_Lagrange| per random state (full model, random gravity)."""
    g = Geometry.paper()
    payload, load = _full_model()
    out = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        grav = rng.normal(size=3)
        grav *= 9.81 / np.linalg.norm(grav)
        r, phi = 0.55 * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
        u = np.array([r * math.cos(phi), r * math.sin(phi)])
        ud = rng.normal(size=2) * 2.0
        udd = rng.normal(size=2) * 20.0
        f = actuator_forces_chart(Mechanism(g), payload, load, u, ud, udd, gravity=grav)[0]
        f_ref = EnergyModel(g, payload, load, grav).forces(u, ud, udd)
        out.append(float(np.max(np.abs(f - f_ref)) / np.max(np.abs(f_ref))))
    return out


class State:
    """Chart points, stroke velocities and accelerations in the shape of a Trajectory."""

    def __init__(self, chart, velocity, acceleration):
        self.chart, self.velocity, self.acceleration = chart, velocity, acceleration


def dynamic_case():
    """The MuJoCo comparison's manoeuvre: (geometry, mechanism, payload, load, gravity, trajectory)."""
    from thrustvec_opt.dynamics import vehicle_gravity
    from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner

    g = Geometry.paper()
    mech = Mechanism(g)
    # Coulomb friction is left out: MuJoCo's frictionloss is a soft constraint, not sign(v)
    payload = Payload(mass=0.6, coulomb=0.0)
    load = PropellerLoad(thrust=3.0, torque=0.05, offset=-0.05, spin_rate=600.0, rotor_inertia=5e-5)
    grav = vehicle_gravity(pitch=0.2, roll=0.1)
    traj = Planner(mech, ActuatorLimits(0.25, 4.0, 100.0)).follow(
        GreatCirclePath((0.3, math.radians(30)), (0.3 + math.pi * 0.8, math.radians(25)))
    )
    return g, mech, payload, load, grav, traj


def mujoco_dynamic(ff_scale=1.0):
    """(max |f_MuJoCo - f| / peak, peak [N], dynamic share) on :func:`dynamic_case`'s manoeuvre;
    the dynamic share is max |f - f_static| / peak."""
    from thrustvec_opt.dynamics import actuator_forces
    from thrustvec_opt.sim.mujoco_model import replay_forces

    g, mech, payload, load, grav, traj = dynamic_case()
    planned = actuator_forces(mech, payload, load, traj, gravity=grav)
    rp = replay_forces(
        g,
        traj.time,
        traj.strokes,
        payload=payload,
        load=load,
        gravity=grav,
        feedforward=ff_scale * planned,
        velocity=traj.velocity,
    )
    u = mech.forward(rp.strokes, guess=traj.chart).chart
    f = actuator_forces(mech, payload, load, State(u, rp.velocity, rp.acceleration), gravity=grav)
    peak = float(np.abs(f).max())
    still = Payload(**{**payload.as_dict(), "viscous": 0.0})
    static = actuator_forces(mech, still, load, State(u, 0 * rp.velocity, 0 * rp.velocity), gravity=grav)
    return (
        float(np.abs(rp.forces - f).max()) / peak,
        peak,
        float(np.abs(f - static).max()) / peak,
        rp.closure_error,
    )


def mujoco_static():
    """max |f_MuJoCo - f| / max |f| of a static hold (table1 geometry, 50 N, gravity, buoyancy)."""
    from thrustvec_opt.dynamics import actuator_forces, vehicle_gravity
    from thrustvec_opt.sim.mujoco_model import replay_forces

    g = Geometry.table1()
    mech = Mechanism(g)
    payload = Payload(coulomb=0.0)
    load = PropellerLoad(thrust=50.0, torque=0.8, offset=-0.05, spin_rate=300.0, rotor_inertia=2e-5)
    grav = vehicle_gravity(pitch=-0.4, roll=0.3)
    d0 = mech.inverse(math.radians(232.7), math.radians(30.0))
    t = np.linspace(0.0, 0.2, 5)
    rp = replay_forces(g, t, np.tile(d0, (t.size, 1)), payload=payload, load=load, gravity=grav, settle=1.0)
    u = mech.forward(rp.strokes).chart
    f = actuator_forces(mech, payload, load, State(u, rp.velocity, rp.acceleration), gravity=grav)
    return float(np.abs(rp.forces - f).max() / np.abs(f).max())

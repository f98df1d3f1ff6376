"""The vehicle's physical checks (issue 27, section 2) as measurements: one definition of each.

Every function runs the package on one scenario, and its independent reference
(``tests/oracles/vehicle_physics.py``) where it has one, and returns the figures as plain
numbers. The tests (``test_vehicle_simulate.py``, ``test_vehicle.py``) assert on them with the
tolerances of :data:`TOL`; ``docs/make_vehicle_checks.py`` quotes the same figures and tolerances
in docs/vehicle.md (``tests/test_docs_vehicle.py`` re-measures and compares). So the document
states what the tests check, measured by the same code.

Results are cached for the process (a pytest session measures each once): treat them as read-only.
"""
from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
from oracles.vehicle_physics import advance_ratio, impulse, steady_turn_linear, straight_speed

from thrustvec_opt import Mechanism
from thrustvec_opt.vehicle import Thruster, Vehicle
from thrustvec_opt.vehicle.simulate import simulate

#: The turning circle: tilt [deg] towards starboard at n_max, duration [s] (steady after ~60 s).
TILT_DEG, CIRCLE_S = 10.0, 120.0
#: Tilts [deg] of the comparison with the linearised sway-yaw model (small: its linear range).
LINEAR_TILTS_DEG = (0.005, 0.01)
#: The mirrored commands: chart (0.3 s, s), s = sin(MIRROR_TILT_DEG), and its mirror (0.3 s, -s).
MIRROR_TILT_DEG, MIRROR_S = 5.0, 20.0
#: The damping-free runs: start state (phi, theta, psi [rad], then nu), duration [s], step [s].
FREE_ATTITUDE = (0.2, -0.1, 0.4)
FREE_NU = (1.0, 0.3, -0.2, 0.5, -0.3, 0.4)
FREE_S, FREE_DT = 10.0, 0.005
#: Random body velocities for the Coriolis work check.
CORIOLIS_SAMPLES, CORIOLIS_SEED = 20, 27

#: The tests' tolerances (quoted in docs/vehicle.md with the measured figures).
TOL = {
    "speed_rel": 1e-6,          # straight line: simulated speed against the root find, relative
    "straight_track": 1e-9,     # straight line: largest |y| [m] and |psi| [rad]
    "straight_pitch": 1e-6,     # straight line: final |theta| [rad] (the transient settled)
    "circle_extent": 0.02,      # turning circle: the track's extent against 2 U / r, relative
    "linear_yaw": 0.01,         # linear model: yaw rate at the smallest tilt, relative
    "linear_diameter": 0.01,    # linear model: diameter 2 U / r at each small tilt, relative
    "linear_doubling": (1.6, 2.4),  # linear model: error ratio between the two tilts (2: quadratic)
    "steady": 1e-4,             # yaw rate change over the last 5 s, relative
    "mirror_eta": 1e-7,         # mirrored run: eta against the mirrored eta [m, rad]
    "mirror_nu": 1e-8,          # mirrored run: nu [m/s, rad/s]
    "energy": 1e-7,             # damping off: energy drift relative to the energy
    "impulse": 1e-7,            # damping off, Munk terms on: linear impulse drift [N s]
    "angular_impulse": 1e-7,    # ... vertical angular impulse drift relative to 1 + |h_z|
    "step_error": 1e-6,         # step halving of the 60 s turn (m, rad, m/s, rad/s)
    "halving_ratio": (8.0, 32.0),  # error ratio per halving of the step (RK4: 16)
    "coriolis": 1e-12,          # |nu^T C(nu) nu| relative to 1 + max |C nu| max |nu|
}


@cache
def remus() -> Vehicle:
    """The REMUS 100 preset."""
    return Vehicle.remus100()


@cache
def device() -> Mechanism:
    """The default (paper) device."""
    return Mechanism()


@cache
def quiet() -> Thruster:
    """The thruster without shaft torque and rotor inertia: the model is mirror-symmetric in y."""
    return dataclasses.replace(Thruster.for_vehicle(remus()), torque_factor=0.0, rotor_inertia=0.0)


def _tilt(deg: float) -> np.ndarray:
    """Strokes of a constant tilt towards starboard (chart (0, sin deg))."""
    return device().inverse_chart([0.0, math.sin(math.radians(deg))])


@cache
def straight_line() -> dict:
    """Zero tilt at n_max for 60 s (``quiet`` thruster): the speed where thrust equals drag."""
    th = quiet()
    run = simulate(remus(), device(), _tilt(0.0), 60.0, thruster=th)
    U = straight_speed(remus(), th)
    return {"speed": float(run.nu[-1, 0]), "reference": U, "rel_diff": abs(run.nu[-1, 0] / U - 1),
            "J": advance_ratio(th, U), "j_max": th.j_max, "rpm": th.n_max * 60.0,
            "track": float(max(np.max(np.abs(run.eta[:, 1])), np.max(np.abs(run.eta[:, 5])))),
            "pitch": float(abs(run.eta[-1, 4]))}


@cache
def turning_circle() -> dict:
    """A constant TILT_DEG tilt at n_max (full thruster) for CIRCLE_S s: the steady circle."""
    v = remus()
    run = simulate(v, device(), _tilt(TILT_DEG), CIRCLE_S)
    U, r = float(np.linalg.norm(run.nu[-1, :3])), float(run.nu[-1, 5])
    diameter = 2 * U / abs(r)
    tail = run.eta[run.t > 60.0]                 # the track's own extent once steady
    extent = float(max(np.ptp(tail[:, 0]), np.ptp(tail[:, 1])))
    return {"diameter": diameter, "lengths": diameter / v.length, "yaw_rate_deg": math.degrees(r), "speed": U,
            "extent": extent, "extent_rel": abs(extent / diameter - 1), "step_error": run.step_error}


@cache
def linear_model() -> dict:
    """Steady turns at LINEAR_TILTS_DEG (and TILT_DEG) against the linearised model, from the
    trimmed straight run (``quiet`` thruster, the state after 60 s with the position and
    attitude zeroed)."""
    v, th = remus(), quiet()
    start = simulate(v, device(), _tilt(0.0), 60.0, thruster=th, check_step=False)
    x0 = np.concatenate([start.eta[-1], start.nu[-1], [th.n_max]])
    x0[:6] = 0
    U = float(x0[6])
    out = {"tilts": [], "yaw_rel": [], "diameter_rel": [], "steady": [], "signs": []}
    for deg in (*LINEAR_TILTS_DEG, TILT_DEG):
        uy = math.sin(math.radians(deg))
        r_lin = steady_turn_linear(v, th, x0, uy)
        run = simulate(v, device(), _tilt(deg), 60.0 if deg < 1 else CIRCLE_S, thruster=th, x0=x0)
        r = float(run.nu[-1, 5])
        d_sim, d_lin = 2 * float(np.linalg.norm(run.nu[-1, :3])) / abs(r), 2 * U / abs(r_lin)
        if deg == TILT_DEG:
            out["wide"] = d_sim / d_lin          # how much wider than the linear model says
            continue
        out["tilts"].append(deg)
        out["yaw_rel"].append(abs(r / r_lin - 1))
        out["diameter_rel"].append(abs(d_sim / d_lin - 1))
        out["steady"].append(abs(run.nu[-1, 5] - run.nu[-500, 5]) / abs(r))
        out["signs"].append((int(np.sign(r)), int(np.sign(r_lin))))
    out["doubling"] = out["yaw_rel"][1] / out["yaw_rel"][0]
    return out


@cache
def mirror() -> dict:
    """Commands (0.3 s, s) and (0.3 s, -s) for MIRROR_S s (``quiet``; the first as a callable)."""
    s = math.sin(math.radians(MIRROR_TILT_DEG))
    u0 = np.array([0.3 * s, s])
    d, dm = device().inverse_chart(u0), device().inverse_chart(u0 * [1, -1])
    a = simulate(remus(), device(), lambda t: np.tile(d, (len(t), 1)), MIRROR_S, thruster=quiet())
    b = simulate(remus(), device(), dm, MIRROR_S, thruster=quiet())
    flip = np.array([1, -1, 1, -1, 1, -1])
    return {"eta": float(np.max(np.abs(b.eta - a.eta * flip))), "nu": float(np.max(np.abs(b.nu - a.nu * flip))),
            "heading_deg": math.degrees(a.eta[-1, 5])}


@cache
def conservation(munk: bool) -> dict:
    """Damping off, no thrust, from a tumbling start: energy drift, and with the Munk moments
    (the ideal-fluid body) the drift of the linear and the vertical angular impulse."""
    v = dataclasses.replace(remus(), damping=False, munk_moments=munk)
    x0 = np.zeros(13)
    x0[3:6], x0[6:12] = FREE_ATTITUDE, FREE_NU
    run = simulate(v, device(), _tilt(0.0), FREE_S, rpm=0.0, x0=x0, dt=FREE_DT)
    E = v.energy(np.column_stack([run.eta, run.nu]))
    out = {"energy": float(np.max(np.abs(E - E[0])) / abs(E[0])), "no_thrust": bool(np.all(run.rpm == 0)
                                                                                    and np.all(run.thrust == 0))}
    if munk:
        p, hz = impulse(v, run)
        out["impulse"] = float(np.max(np.abs(p - p[0])))
        out["angular_impulse"] = float(np.max(np.abs(hz - hz[0])) / (1 + abs(hz[0])))
    return out


@cache
def step_halving() -> dict:
    """The TILT_DEG turn: the step error of 60 s at dt = 0.01 s, and its ratio per halving
    (20 s at dt = 0.04 s against 0.02 s)."""
    d = _tilt(TILT_DEG)
    run = simulate(remus(), device(), d, 60.0)
    fine = simulate(remus(), device(), d, 20.0, dt=0.02)
    finer = simulate(remus(), device(), d, 20.0, dt=0.04)
    return {"step_error": run.step_error, "dt": run.dt, "samples": len(run.t), "end": float(run.t[-1]),
            "ratio": finer.step_error / fine.step_error}


@cache
def mass_matrix() -> dict:
    """M = M_RB + M_A: largest asymmetry and its eigenvalue range."""
    M = remus().mass_matrix
    eig = np.linalg.eigvalsh(M)
    return {"asymmetry": float(np.max(np.abs(M - M.T))), "eig_min": float(eig[0]), "eig_max": float(eig[-1])}


@cache
def coriolis(munk: bool) -> dict:
    """nu^T C(nu) nu at CORIOLIS_SAMPLES random nu (damping off): the largest relative to
    1 + max |C nu| max |nu|, and the largest damping term (zero with the damping off)."""
    v = dataclasses.replace(remus(), munk_moments=munk, damping=False)
    rng = np.random.default_rng(CORIOLIS_SEED)
    work, damping = 0.0, 0.0
    for _ in range(CORIOLIS_SAMPLES):
        nu = rng.normal(size=6)
        cor, damp = (np.asarray(o, float).ravel() for o in v.hydrodynamics(nu))
        work = max(work, abs(nu @ cor) / (1 + np.abs(cor).max() * np.abs(nu).max()))
        damping = max(damping, float(np.abs(damp).max()))
    return {"work": float(work), "damping": damping}

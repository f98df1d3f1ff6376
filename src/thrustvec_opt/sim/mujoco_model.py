"""MuJoCo (MJCF) model of the RS+2PRS mechanism and replay of stroke trajectories.

The MJCF is plain XML generated from a :class:`~thrustvec_opt.model.geometry.Geometry`; writing it
needs nothing beyond the standard library. Simulating it needs the optional ``mujoco``
package (``pip install thrustvec_opt[sim]``).

Model: the kinematic tree is opened at the spherical joints S2 and S3::

    world -- hinge(R1, axis y) -- bar1 -- ball(S1) -- platform
    world -- slide(P2, along -z) -- slider2 -- hinge(R2, tangential) -- bar2 ~~ connect(S2) ~~ platform
    world -- slide(P3, along -z) -- slider3 -- hinge(R3, tangential) -- bar3 ~~ connect(S3) ~~ platform

and closed by two ``connect`` equality constraints (ball-joint loop closures). Every body is
placed at its home pose, so qpos = 0 is the home pose and each slide joint's position *is*
the paper's stroke d_i (positive towards -z). The sliders are driven by ``position``
actuators whose control is the stroke [m]. The platform body's z-axis is the propeller axis.
Gravity is off by default: the model checks kinematics, and gravity would only add a
tracking error of the position servos.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..dynamics.loads import Payload, PropellerLoad
from ..errors import InputError, ShapeError, WorkspaceError
from ..kinematics.mechanism import Mechanism
from ..model.geometry import Geometry
from ..util.fileio import atomic_write_text
from ..util.resources import check_samples

__all__ = ["mjcf", "write_mjcf", "coning_trajectory", "Replay", "replay", "ForceReplay", "replay_forces"]

_ANGLES = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)


def _v(x) -> str:
    return " ".join(f"{float(c):.9g}" for c in x)


def _full_inertia(inertia) -> str:
    J = np.asarray(inertia, dtype=float)
    return _v([J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]])


def _rod_inertia(mass: float, vec) -> str:
    """Inertia about its centre of a uniform slender rod along ``vec``: m l^2 / 12 transversally;
    MuJoCo needs positive eigenvalues: 1e-9 of that axially, and at least 1e-12 kg m^2."""
    e = np.asarray(vec, dtype=float)
    length = float(np.linalg.norm(e))
    e = e / length
    it = mass * length**2 / 12.0
    return _full_inertia(it * (np.eye(3) - np.outer(e, e)) + 1e-9 * it * np.outer(e, e) + 1e-12 * np.eye(3))


def _home_joints(g: Geometry):
    """(S_i, bulkhead joints R_i, tangential hinge axes), three 3-vectors each, at the home pose."""
    r, R = g.r, g.R
    z1 = -math.sqrt(g.l1**2 - (R - r) ** 2)  # platform plane at home (S_i heights)
    rad = [np.array([math.cos(a), math.sin(a), 0.0]) for a in _ANGLES]
    tan = [np.array([-math.sin(a), math.cos(a), 0.0]) for a in _ANGLES]
    S = [r * e + np.array([0, 0, z1]) for e in rad]
    # Slider joint heights at home: l_i from S_i, on the bulkhead side (symbolic.py's convention).
    zR = [0.0] + [S[i][2] + math.sqrt((g.l1, g.l2, g.l3)[i] ** 2 - (R - r) ** 2) for i in (1, 2)]
    return S, [R * rad[i] + np.array([0, 0, zR[i]]) for i in range(3)], tan


def _connects(S, Rj, solref: str, solimp: str) -> list[str]:
    """The equality block closing the loops at S2 and S3."""
    return (['  </worldbody>', '  <equality>']
            + [f'    <connect name="S{i + 1}" body1="bar{i + 1}" body2="platform" '
               f'anchor="{_v(S[i] - Rj[i])}" '
               f'solref="{solref}" solimp="{solimp}"/>' for i in (1, 2)]
            + ['  </equality>'])


def mjcf(geometry: Geometry | None = None, *, kp: float = 2.0e4, damping: float = 5.0, timestep: float = 5e-4,
         gravity: bool = False, bar_mass: float = 0.02, platform_mass: float = 0.2, slider_mass: float = 0.05,
         payload=None, load=None, kv: float = 0.0, gravity_vector=None) -> str:
    """MJCF text of the mechanism (SI units: m, kg, s, N/m).

    Parameters
    ----------
    geometry : Geometry, optional
        Default the paper's.
    kp : float
        Position-actuator stiffness [N/m].
    damping : float
        Joint damping of the slide joints [N s/m] (the hinges get 1/100 of it per metre^2);
        ignored with ``payload`` (then no joint has damping: :func:`replay_forces` applies the
        guides' viscous friction as a force).
    timestep : float
        [s].
    gravity : bool
        Gravity 9.81 m/s^2 along -z in the kinematic model (ignored with ``payload``: then
        ``gravity_vector`` sets it).
    bar_mass, platform_mass, slider_mass : float
        Masses [kg] of the kinematic model (ignored with ``payload``).
    payload : thrustvec_opt.dynamics.Payload, optional
        The dynamics model's masses and inertias, as explicit ``inertial`` elements (bars as
        slender rods, the platform assembly with its centre of mass on the axis); with it a
        rotor body spins on a hinge about the platform axis at the propeller centre.
    load : thrustvec_opt.dynamics.PropellerLoad, optional
        Propeller centre (``offset``) and rotor polar inertia; the rotor is held at the spin rate
        by a velocity servo (actuator ``spin``). Thrust and torque are applied by
        :func:`replay_forces` as external wrenches.
    kv : float
        Velocity gain of the position actuators [N s/m] (>= 0).
    gravity_vector : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2] of the model with ``payload`` (default none);
        ignored without ``payload``.

    Returns
    -------
    str
        The MJCF document (XML, newline-terminated).

    Raises
    ------
    InputError
        If ``kp``, ``damping``, ``timestep`` or a mass is not finite and > 0, ``kv`` is not
        finite and >= 0; with ``payload``: a payload or load of the wrong type, a bad
        ``gravity_vector``, or a rotor inertia beyond the payload's inertia.
    """
    g = geometry if geometry is not None else Geometry.paper()
    for name, val in (("kp", kp), ("damping", damping), ("timestep", timestep), ("bar_mass", bar_mass),
                      ("platform_mass", platform_mass), ("slider_mass", slider_mass)):
        if not (math.isfinite(val) and val > 0):
            raise InputError(f"{name} must be finite and > 0, got {val!r}")
    if not (math.isfinite(kv) and kv >= 0):
        raise InputError(f"kv must be finite and >= 0, got {kv!r}")
    if payload is not None:
        return _mjcf_dynamic(g, payload, load, kp=kp, kv=kv, timestep=timestep, gravity_vector=gravity_vector)
    r, R = g.r, g.R
    S, Rj, tan = _home_joints(g)
    thick = 0.004
    hinge_damp = damping * 1e-2
    out = [
        f'<mujoco model={quoteattr("rs2prs_" + g.name)}>',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{timestep:.9g}" gravity="{"0 0 -9.81" if gravity else "0 0 0"}" '
        'integrator="implicitfast">',
        '    <flag contact="disable"/>',
        '  </option>',
        '  <default>',
        f'    <geom type="capsule" size="{thick}" rgba="0.7 0.7 0.75 1"/>',
        '  </default>',
        '  <worldbody>',
        f'    <geom name="bulkhead" type="cylinder" pos="0 0 {0.01:.9g}" size="{R * 1.2:.9g} 0.005" '
        'rgba="0.3 0.4 0.6 0.4"/>',
        # bar 1: revolute R1 about y, then the platform on the ball joint S1
        f'    <body name="bar1" pos="{_v(Rj[0])}">',
        f'      <joint name="R1" type="hinge" axis="0 1 0" damping="{hinge_damp:.9g}"/>',
        f'      <geom name="bar1" fromto="0 0 0 {_v(S[0] - Rj[0])}" mass="{bar_mass:.9g}"/>',
        f'      <body name="platform" pos="{_v(S[0] - Rj[0])}">',
        f'        <joint name="S1" type="ball" damping="{hinge_damp:.9g}"/>',
        f'        <geom name="platform" type="cylinder" pos="{-r:.9g} 0 0" size="{r:.9g} 0.003" '
        f'mass="{platform_mass:.9g}" rgba="0.8 0.5 0.2 1"/>',
        f'        <site name="centre" pos="{-r:.9g} 0 0"/>',
        f'        <site name="propeller" pos="{-r:.9g} 0 -0.05" size="0.01"/>',
        '      </body>',
        '    </body>',
    ]
    for i in (1, 2):
        k = i + 1
        out += [
            f'    <body name="slider{k}" pos="{_v(Rj[i])}">',
            f'      <joint name="P{k}" type="slide" axis="0 0 -1" damping="{damping:.9g}" '
            f'range="{g.stroke_min:.9g} {g.stroke_max:.9g}"/>',
            f'      <geom name="slider{k}" type="box" size="0.01 0.01 0.01" mass="{slider_mass:.9g}" '
            'rgba="0.2 0.6 0.3 1"/>',
            f'      <body name="bar{k}">',
            f'        <joint name="R{k}" type="hinge" axis="{_v(tan[i])}" damping="{hinge_damp:.9g}"/>',
            f'        <geom name="bar{k}" fromto="0 0 0 {_v(S[i] - Rj[i])}" mass="{bar_mass:.9g}"/>',
            '      </body>',
            '    </body>',
        ]
    out += _connects(S, Rj, "0.002 1", "0.99 0.999 0.001")
    out.append('  <actuator>')
    for k in (2, 3):
        out.append(f'    <position name="d{k}" joint="P{k}" kp="{kp:.9g}" '
                   f'ctrlrange="{g.stroke_min:.9g} {g.stroke_max:.9g}"/>')
    out.append('  </actuator>')
    out.append('</mujoco>')
    return "\n".join(out) + "\n"


def write_mjcf(geometry: Geometry | None, path, **options) -> Path:
    """Write :func:`mjcf` to ``path`` atomically (temporary file + os.replace).

    Parameters
    ----------
    geometry : Geometry or None
        The mechanism's geometry; None: the paper's.
    path : str or pathlib.Path
        Target file.
    **options
        Keyword arguments of :func:`mjcf` (``kp``, ``damping``, ``timestep``, ``payload``, ...).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    InputError
        Bad options (see :func:`mjcf`); nothing is written then.
    """
    return atomic_write_text(path, mjcf(geometry, **options))


def coning_trajectory(mechanism: Mechanism, beta: float, *, ramp: float = 1.0, period: float = 2.0,
                      revolutions: float = 1.0, rate: float = 200.0):
    """A simple test trajectory (not time-optimal): a ramp in beta, then a cone at constant beta.

    beta ramps 0 -> ``beta`` smoothly (quintic smoothstep: zero velocity and acceleration at
    both ends) at alpha = 0 in ``ramp``, then alpha turns ``revolutions`` times at constant
    beta, one per ``period``.

    Parameters
    ----------
    mechanism : Mechanism
        Gives the strokes (:meth:`Mechanism.inverse`).
    beta : float
        Tilt of the cone [rad], in [0, 90 deg).
    ramp : float, optional
        Duration of the ramp [s], > 0 (default 1).
    period : float, optional
        Duration of one revolution [s], > 0 (default 2).
    revolutions : float, optional
        Number of revolutions, > 0 (default 1).
    rate : float, optional
        Sample rate [Hz], > 0 (default 200).

    Returns
    -------
    times : ndarray [N]
        Sample times [s], from 0 to ramp + period * revolutions.
    strokes : ndarray [N, 2]
        (d2, d3) [m].
    attitudes : ndarray [N, 2]
        (alpha, beta) [rad].

    Raises
    ------
    InputError
        If ``ramp``, ``period``, ``revolutions`` or ``rate`` is not finite and > 0.
    WorkspaceError
        If ``beta`` is outside [0, 90) deg, or the cone leaves the workspace (from
        :meth:`Mechanism.inverse`).
    ResourceLimitError
        If the samples would not fit in memory.
    """
    for name, val in (("ramp", ramp), ("period", period), ("revolutions", revolutions), ("rate", rate)):
        if not (math.isfinite(val) and val > 0):
            raise InputError(f"{name} must be finite and > 0, got {val!r}")
    if not 0 <= beta < math.pi / 2:
        raise WorkspaceError(f"beta={math.degrees(beta):.6g} deg must be in [0, 90) deg")
    total = ramp + period * revolutions
    check_samples(total * rate, f"a {total:.6g} s coning trajectory at {rate:.6g} Hz")
    t = np.arange(0.0, total + 0.5 / rate, 1.0 / rate)
    s = np.clip(t / ramp, 0.0, 1.0)
    b = beta * s * s * s * (10 - 15 * s + 6 * s * s)  # smoothstep: zero velocity and acceleration at the ends
    a = 2 * math.pi * np.clip(t - ramp, 0.0, None) / period
    d = mechanism.inverse(a, b)
    return t, d, np.stack([a, b], axis=-1)


@dataclass(frozen=True)
class Replay:
    """Simulated replay of stroke set-points (:func:`replay`).

    The constructor's parameters are the attributes.

    Parameters
    ----------
    times : ndarray [N]
        Sample times [s] (those given to :func:`replay`).
    strokes : ndarray [N, 2]
        Simulated slider positions (d2, d3) [m].
    axis : ndarray [N, 3]
        Platform axis (its body z-axis) in the bulkhead frame.
    closure_error : float
        Largest connect-constraint (loop-closure) violation seen [m].
    """

    times: np.ndarray
    strokes: np.ndarray
    axis: np.ndarray
    closure_error: float


def _replay_inputs(times, strokes):
    """(times [N], strokes [N, 2]) as float arrays, checked: N >= 2, finite, times increasing."""
    t = np.asarray(times, dtype=float)
    d = np.asarray(strokes, dtype=float)
    if t.ndim != 1 or d.shape != (t.size, 2) or t.size < 2:
        raise ShapeError(f"need times [N] and strokes [N, 2] with N >= 2, got {t.shape} and {d.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d))) or np.any(np.diff(t) <= 0):
        raise InputError("times must be finite and strictly increasing and strokes finite")
    return t, d


def replay(geometry: Geometry | None, times, strokes, **options) -> Replay:
    """Drive the MuJoCo model with stroke set-points and record the simulated motion.

    The set-points are linearly interpolated between samples; the loops are first left to
    settle for 0.2 s at the first set-point. Needs ``mujoco``.

    Parameters
    ----------
    geometry : Geometry or None
        The mechanism's geometry; None: the paper's.
    times : array_like [N]
        Strictly increasing sample times [s], N >= 2.
    strokes : array_like [N, 2]
        Set-points (d2, d3) [m], within the geometry's stroke range.
    **options
        Keyword arguments of :func:`mjcf` (``kp``, ``damping``, ``timestep``, ...).

    Returns
    -------
    Replay
        The simulated strokes [m] and platform axis at each sample time, and the largest loop
        closure error [m].

    Raises
    ------
    ImportError
        Without the optional ``mujoco`` package.
    ShapeError, InputError
        Bad times or strokes, or bad options (see :func:`mjcf`).
    WorkspaceError
        If a set-point is outside [stroke_min, stroke_max].
    """
    try:
        import mujoco  # noqa: PLC0415 - optional dependency (the 'sim' extra)
    except ImportError as exc:  # pragma: no cover - exercised only without mujoco
        raise ImportError("replay needs the optional 'mujoco' package: pip install thrustvec_opt[sim]") from exc
    t, d = _replay_inputs(times, strokes)
    g = geometry if geometry is not None else Geometry.paper()
    if np.any(d < g.stroke_min) or np.any(d > g.stroke_max):
        raise WorkspaceError(f"strokes must lie in [{g.stroke_min}, {g.stroke_max}] m, got "
                             f"[{d.min():.6g}, {d.max():.6g}] m")
    model = mujoco.MjModel.from_xml_string(mjcf(g, **options))
    data = mujoco.MjData(model)
    dt = model.opt.timestep
    pid = model.body("platform").id
    adr = [model.joint(f"P{k}").qposadr[0] for k in (2, 3)]
    data.qpos[adr] = d[0]
    data.ctrl[:] = d[0]
    # Assemble the loops at the start strokes: let the constraints settle with the servos holding.
    for _ in range(int(0.2 / dt)):
        mujoco.mj_step(model, data)
    t_sim = 0.0
    out_d = np.empty_like(d)
    out_n = np.empty((t.size, 3))
    closure = 0.0
    t0 = t[0]
    for i, ti in enumerate(t):
        while t_sim < ti - t0 - 1e-12:
            data.ctrl[:] = [np.interp(t_sim + dt + t0, t, d[:, k]) for k in (0, 1)]
            mujoco.mj_step(model, data)
            t_sim += dt
            if data.nefc:
                eq = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
                if np.any(eq):
                    closure = max(closure, float(np.max(np.abs(data.efc_pos[eq]))))
        out_d[i] = data.qpos[adr]
        out_n[i] = data.xmat[pid].reshape(3, 3)[:, 2]
    return Replay(times=t, strokes=out_d, axis=out_n, closure_error=closure)


def _mjcf_dynamic(g: Geometry, payload, load, *, kp, kv, timestep, gravity_vector) -> str:
    """The MJCF of :func:`mjcf` with the dynamics model's masses (see its ``payload``)."""
    if not isinstance(payload, Payload):
        raise InputError(f"payload must be a thrustvec_opt.dynamics.Payload, got {type(payload).__name__}")
    load = load if load is not None else PropellerLoad()
    if not isinstance(load, PropellerLoad):
        raise InputError(f"load must be a thrustvec_opt.dynamics.PropellerLoad, got {type(load).__name__}")
    grav = np.zeros(3) if gravity_vector is None else np.asarray(gravity_vector, dtype=float).reshape(-1)
    if grav.shape != (3,) or not np.all(np.isfinite(grav)):
        raise InputError(f"gravity_vector must be a finite 3-vector [m/s^2], got {gravity_vector!r}")
    r = g.r
    S, Rj, tan = _home_joints(g)
    tiny = 1e-9
    mb = max(payload.bar_mass, tiny)
    mc = max(payload.carriage_mass, tiny)
    # the rotor body carries its polar inertia J_r (and J_r / 2 transversally, a disc) and a
    # negligible mass; the platform carries the rest of the payload's inertia
    Jr = load.rotor_inertia
    Ip = np.asarray(payload.inertia) - np.diag([Jr / 2, Jr / 2, Jr]) + 1e-12 * np.eye(3)
    Jr = max(Jr, 1e-12)
    if np.linalg.eigvalsh(Ip).min() <= 0:
        raise InputError(f"the rotor inertia {load.rotor_inertia:g} kg m^2 exceeds the payload's inertia "
                         f"{payload.inertia} (the payload's inertia includes the rotor)")
    ctr = np.array([-r, 0.0, 0.0])  # platform origin in the platform body frame (the body sits at S1)
    out = [
        f'<mujoco model={quoteattr("rs2prs_dyn_" + g.name)}>',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{timestep:.9g}" gravity="{_v(grav)}" integrator="implicitfast">',
        '    <flag contact="disable"/>',
        '  </option>',
        '  <default>',
        '    <geom type="capsule" size="0.004" rgba="0.7 0.7 0.75 1" mass="0"/>',
        '  </default>',
        '  <worldbody>',
        f'    <body name="bar1" pos="{_v(Rj[0])}">',
        '      <joint name="R1" type="hinge" axis="0 1 0"/>',
        f'      <inertial pos="{_v((S[0] - Rj[0]) / 2)}" mass="{mb:.12g}" '
        f'fullinertia="{_rod_inertia(mb, S[0] - Rj[0])}"/>',
        f'      <geom name="bar1" fromto="0 0 0 {_v(S[0] - Rj[0])}"/>',
        f'      <body name="platform" pos="{_v(S[0] - Rj[0])}">',
        '        <joint name="S1" type="ball"/>',
        f'        <inertial pos="{_v(ctr + [0, 0, payload.com_offset])}" '
        f'mass="{max(payload.mass, tiny):.12g}" '
        f'fullinertia="{_full_inertia(Ip)}"/>',
        f'        <geom name="platform" type="cylinder" pos="{_v(ctr)}" size="{r:.9g} 0.003" '
        'rgba="0.8 0.5 0.2 1"/>',
        f'        <site name="centre" pos="{_v(ctr)}"/>',
        f'        <site name="buoyancy" pos="{_v(ctr + [0, 0, payload.buoyancy_offset])}"/>',
        f'        <body name="rotor" pos="{_v(ctr + [0, 0, load.offset])}">',
        '          <joint name="spin" type="hinge" axis="0 0 1"/>',
        f'          <inertial pos="0 0 0" mass="{tiny:.3g}" diaginertia="{_v([Jr / 2, Jr / 2, Jr])}"/>',
        '          <geom name="rotor" type="cylinder" size="0.03 0.002" rgba="0.2 0.2 0.8 1"/>',
        '        </body>',
        '      </body>',
        '    </body>',
    ]
    for i in (1, 2):
        k = i + 1
        bar = S[i] - Rj[i]
        out += [
            f'    <body name="slider{k}" pos="{_v(Rj[i])}">',
            f'      <joint name="P{k}" type="slide" axis="0 0 -1" '
            f'range="{g.stroke_min:.9g} {g.stroke_max:.9g}"/>',
            f'      <inertial pos="0 0 0" mass="{mc:.12g}" diaginertia="{_v([1e-12] * 3)}"/>',
            f'      <geom name="slider{k}" type="box" size="0.01 0.01 0.01"/>',
            f'      <body name="bar{k}">',
            f'        <joint name="R{k}" type="hinge" axis="{_v(tan[i])}"/>',
            f'        <inertial pos="{_v(bar / 2)}" mass="{mb:.12g}" fullinertia="{_rod_inertia(mb, bar)}"/>',
            f'        <geom name="bar{k}" fromto="0 0 0 {_v(bar)}"/>',
            '      </body>',
            '    </body>',
        ]
    # stiffer loop closures than the kinematic model's: their softness shows in the forces
    out += _connects(S, Rj, "0.001 1", "0.9999 0.9999 0.001")
    out.append('  <actuator>')
    for k in (2, 3):
        out.append(f'    <position name="d{k}" joint="P{k}" kp="{kp:.9g}" kv="{kv:.9g}"/>')
    out.append('    <velocity name="spin" joint="spin" kv="1"/>')
    for k in (2, 3):
        out.append(f'    <motor name="ff{k}" joint="P{k}" gear="1"/>')
    out.append('  </actuator>')
    out.append('</mujoco>')
    return "\n".join(out) + "\n"


@dataclass(frozen=True)
class ForceReplay:
    """Simulated replay with the dynamics model's masses (:func:`replay_forces`).

    The constructor's parameters are the attributes, at the sample times.

    Parameters
    ----------
    times : ndarray [N]
        Sample times [s].
    strokes : ndarray [N, 2]
        Simulated slider positions (d2, d3) [m].
    velocity : ndarray [N, 2]
        Simulated slider velocities [m/s].
    acceleration : ndarray [N, 2]
        Simulated slider accelerations [m/s^2].
    forces : ndarray [N, 2]
        Slider forces the servos exert, servo + feed-forward [N] (f > 0 towards +d).
    axis : ndarray [N, 3]
        Platform axis (its body z-axis) in the bulkhead frame.
    closure_error : float
        Largest connect-constraint (loop-closure) violation seen [m].
    """

    times: np.ndarray
    strokes: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    forces: np.ndarray
    axis: np.ndarray
    closure_error: float


def replay_forces(geometry: Geometry | None, times, strokes, *, payload, load=None, gravity=None,
                  feedforward=None, velocity=None, kp: float = 2.0e4, kv: float = 4.0e2,
                  timestep: float = 2.5e-4,
                  settle: float = 0.3) -> ForceReplay:
    """Replay stroke set-points in the MuJoCo model of ``payload`` and ``load`` and record what the
    servos exert.

    Parameters
    ----------
    times : array_like [N]
        Strictly increasing sample times [s].
    strokes : array_like [N, 2]
        Set-points [m] (linearly interpolated between samples).
    geometry : Geometry, optional
        The mechanism's geometry; None: the paper's.
    payload : thrustvec_opt.dynamics.Payload
        Masses, inertias, buoyancy volume and viscous guide friction of the model.
    load : thrustvec_opt.dynamics.PropellerLoad, optional
        Thrust T n at the rotor, the water's torque -Q n on the rotor (the spin servo
        supplies +Q and the platform carries -Q), the spin rate held by the spin servo; the
        added mass is not modelled in MuJoCo.
    gravity : array_like [3], optional
        Gravity in the bulkhead frame [m/s^2]; the buoyancy -rho V g acts at the platform's
        centre of buoyancy.
    feedforward : array_like [N, 2], optional
        Feed-forward slider forces [N] (interpolated like the set-points) added to the servos'
        (motor actuators ``ff2``, ``ff3``); the recorded ``forces`` are servo + feed-forward.
        With the inverse dynamics as feed-forward the servos only correct what it misses, and
        the motion stays smooth (no servo ringing in the accelerations).
    velocity : array_like [N, 2], optional
        Reference stroke velocities [m/s] of the servos' damping term (default 0).
    kp, kv : float
        Servo gains [N/m], [N s/m]: f = kp (d_ref - d) + kv (v_ref - d_dot) + feed-forward. The
        damping term is applied explicitly through the motor actuators (an implicit integrator
        would evaluate a velocity gain at the end of the step, one step late, which biases the
        recorded force by kv a dt).
    timestep : float
        [s].
    settle : float
        Time [s] held at the first set-point before the replay, to let the loop constraints,
        the servos and the spin settle.

    Returns
    -------
    ForceReplay
        Simulated strokes, velocities, accelerations, the servo forces [N] and the platform axis
        at each sample time, and the largest loop closure error [m].

    Raises
    ------
    ImportError
        Without the optional ``mujoco`` package.
    ShapeError, InputError
        Bad times or strokes; ``feedforward`` or ``velocity`` not finite of the strokes' shape;
        bad model options (see :func:`mjcf`).
    ResourceLimitError
        If the number of simulation steps would not fit in memory.
    """
    try:
        import mujoco  # noqa: PLC0415 - optional dependency (the 'sim' extra)
    except ImportError as exc:  # pragma: no cover - exercised only without mujoco
        raise ImportError("replay_forces needs the optional 'mujoco' package: "
                          "pip install thrustvec_opt[sim]") from exc
    t, d = _replay_inputs(times, strokes)
    g = geometry if geometry is not None else Geometry.paper()
    load = load if load is not None else PropellerLoad()
    ff = np.zeros_like(d) if feedforward is None else np.asarray(feedforward, dtype=float)
    vref = np.zeros_like(d) if velocity is None else np.asarray(velocity, dtype=float)
    for name, arr in (("feedforward", ff), ("velocity", vref)):
        if arr.shape != d.shape or not np.all(np.isfinite(arr)):
            raise ShapeError(f"{name} must be finite with the strokes' shape {d.shape}, got {arr.shape}")
    check_samples((t[-1] - t[0] + settle) / timestep,
                  f"a {t[-1] - t[0]:.6g} s MuJoCo replay at {timestep:g} s steps")
    model = mujoco.MjModel.from_xml_string(mjcf(g, payload=payload, load=load, kp=kp, kv=0.0,
                                                timestep=timestep,
                                                gravity_vector=gravity))
    data = mujoco.MjData(model)
    grav = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float)
    pid, rid = model.body("platform").id, model.body("rotor").id
    bsite = model.site("buoyancy").id
    adr = [model.joint(f"P{k}").qposadr[0] for k in (2, 3)]
    vadr = [model.joint(f"P{k}").dofadr[0] for k in (2, 3)]
    sadr = model.joint("spin").dofadr[0]
    buoy = -load.rho * payload.volume * grav

    def apply_loads():
        data.xfrc_applied[:] = 0.0
        n = data.xmat[rid].reshape(3, 3)[:, 2]
        data.xfrc_applied[rid, :3] = load.thrust * n
        data.xfrc_applied[rid, 3:] = -load.torque * n
        # buoyancy at the centre of buoyancy: the force at the platform's centre of mass plus its moment
        arm = data.site_xpos[bsite] - data.xipos[pid]
        data.xfrc_applied[pid, :3] = buoy
        data.xfrc_applied[pid, 3:] = np.cross(arm, buoy)
        # viscous friction of the guides as an applied force: the implicit integrators treat
        # joint damping inside the step, outside the forces mj_forward reports
        data.qfrc_applied[vadr] = -payload.viscous * data.qvel[vadr]

    data.qpos[adr] = d[0]
    data.qvel[sadr] = load.spin_rate
    data.ctrl[:2] = d[0]
    data.ctrl[2] = load.spin_rate
    data.ctrl[3:5] = ff[0]
    mujoco.mj_forward(model, data)
    def command(tq):
        # the servos act on the state at the start of the step: give them the set-point of that
        # instant (the one of the step's end would bias the recorded force by kp v dt)
        data.ctrl[:2] = [np.interp(tq, t, d[:, k]) for k in (0, 1)]
        data.ctrl[3:5] = [np.interp(tq, t, ff[:, k])
                          + kv * (np.interp(tq, t, vref[:, k]) - data.qvel[vadr[k]]) for k in (0, 1)]
        apply_loads()

    for _ in range(int(settle / timestep)):
        command(t[0])
        mujoco.mj_step(model, data)
    n_out = t.size
    out = {k: np.empty((n_out, 2)) for k in ("d", "v", "a", "f")}
    axis = np.empty((n_out, 3))
    closure = 0.0
    t_sim = t[0]
    for i, ti in enumerate(t):
        while t_sim < ti - 1e-12:
            command(t_sim)
            mujoco.mj_step(model, data)
            t_sim += timestep
        command(ti)
        mujoco.mj_forward(model, data)  # qacc and actuator forces of the current state
        eq = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        if np.any(eq):
            closure = max(closure, float(np.max(np.abs(data.efc_pos[eq]))))
        out["d"][i] = data.qpos[adr]
        out["v"][i] = data.qvel[vadr]
        out["a"][i] = data.qacc[vadr]
        out["f"][i] = data.actuator_force[:2] + data.actuator_force[3:5]
        axis[i] = data.xmat[pid].reshape(3, 3)[:, 2]
    return ForceReplay(times=t, strokes=out["d"], velocity=out["v"], acceleration=out["a"], forces=out["f"],
                       axis=axis, closure_error=closure)

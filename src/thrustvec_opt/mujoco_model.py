"""MuJoCo (MJCF) model of the RS+2PRS mechanism and replay of stroke trajectories.

The MJCF is plain XML generated from a :class:`~thrustvec_opt.geometry.Geometry`; writing it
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

from .errors import InputError, ShapeError, WorkspaceError
from .fileio import atomic_write_text
from .geometry import Geometry
from .kinematics import Mechanism
from .resources import check_samples

__all__ = ["mjcf", "write_mjcf", "coning_trajectory", "Replay", "replay"]

_ANGLES = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)


def _v(x) -> str:
    return " ".join(f"{float(c):.9g}" for c in x)


def mjcf(geometry: Geometry | None = None, *, kp: float = 2.0e4, damping: float = 5.0, timestep: float = 5e-4,
         gravity: bool = False, bar_mass: float = 0.02, platform_mass: float = 0.2, slider_mass: float = 0.05) -> str:
    """MJCF text of the mechanism (SI units: m, kg, s, N/m).

    ``kp`` is the position-actuator stiffness [N/m], ``damping`` the joint damping of the
    slide joints [N s/m] (the hinges get 1/100 of it per metre^2), ``timestep`` [s].
    """
    g = geometry if geometry is not None else Geometry.paper()
    for name, val in (("kp", kp), ("damping", damping), ("timestep", timestep), ("bar_mass", bar_mass),
                      ("platform_mass", platform_mass), ("slider_mass", slider_mass)):
        if not (math.isfinite(val) and val > 0):
            raise InputError(f"{name} must be finite and > 0, got {val!r}")
    lengths = (g.l1, g.l2, g.l3)
    r, R = g.r, g.R
    z1 = -math.sqrt(g.l1**2 - (R - r) ** 2)  # platform plane at home (S_i heights)
    rad = [np.array([math.cos(a), math.sin(a), 0.0]) for a in _ANGLES]
    tan = [np.array([-math.sin(a), math.cos(a), 0.0]) for a in _ANGLES]
    S = [r * e + np.array([0, 0, z1]) for e in rad]
    # Slider joint heights at home: l_i from S_i, on the bulkhead side (symbolic.py's convention).
    zR = [0.0] + [S[i][2] + math.sqrt(lengths[i] ** 2 - (R - r) ** 2) for i in (1, 2)]
    Rj = [R * rad[i] + np.array([0, 0, zR[i]]) for i in range(3)]
    thick = 0.004
    hinge_damp = damping * 1e-2
    out = [
        f'<mujoco model={quoteattr("rs2prs_" + g.name)}>',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{timestep:.9g}" gravity="{"0 0 -9.81" if gravity else "0 0 0"}" integrator="implicitfast">',
        '    <flag contact="disable"/>',
        '  </option>',
        '  <default>',
        f'    <geom type="capsule" size="{thick}" rgba="0.7 0.7 0.75 1"/>',
        '  </default>',
        '  <worldbody>',
        f'    <geom name="bulkhead" type="cylinder" pos="0 0 {0.01:.9g}" size="{R * 1.2:.9g} 0.005" rgba="0.3 0.4 0.6 0.4"/>',
        # bar 1: revolute R1 about y, then the platform on the ball joint S1
        f'    <body name="bar1" pos="{_v(Rj[0])}">',
        '      <joint name="R1" type="hinge" axis="0 1 0" damping="%.9g"/>' % hinge_damp,
        f'      <geom name="bar1" fromto="0 0 0 {_v(S[0] - Rj[0])}" mass="{bar_mass:.9g}"/>',
        f'      <body name="platform" pos="{_v(S[0] - Rj[0])}">',
        '        <joint name="S1" type="ball" damping="%.9g"/>' % hinge_damp,
        f'        <geom name="platform" type="cylinder" pos="{-r:.9g} 0 0" size="{r:.9g} 0.003" mass="{platform_mass:.9g}" rgba="0.8 0.5 0.2 1"/>',
        f'        <site name="centre" pos="{-r:.9g} 0 0"/>',
        f'        <site name="propeller" pos="{-r:.9g} 0 -0.05" size="0.01"/>',
        '      </body>',
        '    </body>',
    ]
    for i in (1, 2):
        k = i + 1
        out += [
            f'    <body name="slider{k}" pos="{_v(Rj[i])}">',
            f'      <joint name="P{k}" type="slide" axis="0 0 -1" damping="{damping:.9g}" range="{g.stroke_min:.9g} {g.stroke_max:.9g}"/>',
            f'      <geom name="slider{k}" type="box" size="0.01 0.01 0.01" mass="{slider_mass:.9g}" rgba="0.2 0.6 0.3 1"/>',
            f'      <body name="bar{k}">',
            f'        <joint name="R{k}" type="hinge" axis="{_v(tan[i])}" damping="{hinge_damp:.9g}"/>',
            f'        <geom name="bar{k}" fromto="0 0 0 {_v(S[i] - Rj[i])}" mass="{bar_mass:.9g}"/>',
            '      </body>',
            '    </body>',
        ]
    out.append('  </worldbody>')
    out.append('  <equality>')
    for i in (1, 2):
        k = i + 1
        out.append(f'    <connect name="S{k}" body1="bar{k}" body2="platform" anchor="{_v(S[i] - Rj[i])}" '
                   'solref="0.002 1" solimp="0.99 0.999 0.001"/>')
    out.append('  </equality>')
    out.append('  <actuator>')
    for k in (2, 3):
        out.append(f'    <position name="d{k}" joint="P{k}" kp="{kp:.9g}" ctrlrange="{g.stroke_min:.9g} {g.stroke_max:.9g}"/>')
    out.append('  </actuator>')
    out.append('</mujoco>')
    return "\n".join(out) + "\n"


def write_mjcf(path, geometry: Geometry | None = None, **options) -> Path:
    """Write :func:`mjcf` to ``path`` atomically (temporary file + os.replace); returns the path."""
    return atomic_write_text(path, mjcf(geometry, **options))


def coning_trajectory(mechanism: Mechanism, beta: float, *, ramp: float = 1.0, period: float = 2.0,
                      revolutions: float = 1.0, rate: float = 200.0):
    """A simple test trajectory (not time-optimal): beta ramps 0 -> ``beta`` [rad] smoothly at
    alpha = 0 in ``ramp`` [s], then alpha turns ``revolutions`` times at constant beta, one per
    ``period`` [s]. Returns (times [N] s, strokes [N, 2] m, attitudes (alpha, beta) [N, 2] rad)
    sampled at ``rate`` [Hz], strokes from :meth:`Mechanism.inverse`."""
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
    """Simulated replay: ``times`` [s], simulated slider positions ``strokes`` [N, 2] [m] and
    platform ``axis`` [N, 3] (its body z-axis), and the largest connect-constraint violation
    ``closure_error`` [m] seen."""

    times: np.ndarray
    strokes: np.ndarray
    axis: np.ndarray
    closure_error: float


def replay(times, strokes, geometry: Geometry | None = None, **options) -> Replay:
    """Drive the MuJoCo model with stroke set-points (linearly interpolated between samples)
    and record the simulated strokes and propeller axis at each sample time. Needs ``mujoco``."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - exercised only without mujoco
        raise ImportError("replay needs the optional 'mujoco' package: pip install thrustvec_opt[sim]") from exc
    t = np.asarray(times, dtype=float)
    d = np.asarray(strokes, dtype=float)
    if t.ndim != 1 or d.shape != (t.size, 2) or t.size < 2:
        raise ShapeError(f"need times [N] and strokes [N, 2] with N >= 2, got {t.shape} and {d.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d))) or np.any(np.diff(t) <= 0):
        raise InputError("times must be finite and strictly increasing and strokes finite")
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

"""Figures of the vehicle (issue 27, section 5): a simulated run, and its plan when there is one.

:func:`vehicle_figure` draws a :class:`~thrustvec_opt.vehicle.simulate.VehicleRun` (and, given,
the :class:`~thrustvec_opt.vehicle.manoeuvre.ManoeuvrePlan` it simulates) on eight panels: the
track in top view (east y against north x, equal axes [m]) and in side view (north x against
depth z, depth down [m]), heading, pitch and roll [deg], depth [m] and speed [m/s] against time,
the thrust direction inside the device's workspace boundary (the tilt vector
beta (cos alpha, sin alpha) of the device's axis [deg]), the strokes [mm] and the actuator
forces [N]. :func:`animate_vehicle` writes a GIF of the vehicle -- its hull outline with the
tilted propeller axis at the stern -- moving along its track in top and side view.

The actuator forces are those of :func:`~thrustvec_opt.dynamics.forces.actuator_forces`
along the run's strokes (:func:`run_actuator_forces`): the device's default
:class:`~thrustvec_opt.dynamics.loads.Payload`, the run's propeller thrust as the load, no shaft
torque and no gravity (the inverse dynamics is affine in the thrust, so two evaluations give the
forces at every sample's thrust exactly).

May import: what :mod:`thrustvec_opt.plotting` may (runs and plans arrive as arguments).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from PIL import Image

from ..dynamics.forces import actuator_forces
from ..dynamics.loads import Payload, PropellerLoad
from ..errors import InputError, InputTypeError
from ..model.attitude import chart_to_euler, euler_to_tilt
from ..util.fileio import OutputPathError, atomic_write
from ..util.resources import progress_bar
from .animation import MAX_FRAMES, animation_frames, check_animation_target
from .style import LIMIT_STYLE, min_yrange, new_figure, styled

__all__ = ["vehicle_figure", "animate_vehicle", "run_actuator_forces", "hull_outline", "thrust_tilt_deg",
           "VEHICLE_PANELS", "SECONDS_PER_VEHICLE_FRAME"]

#: The panels of :func:`vehicle_figure`, by their axes label (``Axes.get_label()``).
VEHICLE_PANELS = ("top view", "side view", "thrust direction", "attitude", "depth", "speed", "strokes", "forces")
#: Drawing time per frame of :func:`animate_vehicle` [s] (measured ~0.03 s at 72 dpi), for the progress bar.
SECONDS_PER_VEHICLE_FRAME = 0.05
_PLAN_STYLE = {"color": "C1", "ls": "--", "lw": 1.0}


def _check_run(run) -> None:
    for name in ("t", "eta", "nu", "strokes", "chart", "thrust"):
        if not hasattr(run, name):
            raise InputTypeError(f"run must be a VehicleRun (t, eta, nu, strokes, chart, thrust), got "
                                 f"{type(run).__name__} without {name!r}")


def thrust_tilt_deg(chart) -> np.ndarray:
    """The device's thrust direction as the tilt vector beta (cos alpha, sin alpha) [deg].

    Parameters
    ----------
    chart : array_like, shape (N, 2)
        Chart points u = (n_x, n_y) of the device's axis (e.g. ``VehicleRun.chart``).

    Returns
    -------
    ndarray, shape (N, 2)
        The tilt vector [deg] (the coordinates of the workspace panel).
    """
    alpha, beta = chart_to_euler(np.asarray(chart, dtype=float))
    return np.degrees(euler_to_tilt(alpha, beta))


def run_actuator_forces(device, run, *, payload: Payload | None = None) -> np.ndarray:
    """Actuator forces (f2, f3) [N] along a run's strokes, with the run's thrust as the load.

    The stroke velocities and accelerations are central differences of ``run.strokes`` over
    ``run.t`` (the strokes are the commands themselves, free of the forward kinematics' round-off);
    the load is the propeller's thrust |T a| at each sample (no shaft torque, no rotor, no
    gravity). The inverse dynamics is affine in the thrust, so the forces are
    f(T) = f(0) + T (f(1 N) - f(0)) from two evaluations of
    :func:`~thrustvec_opt.dynamics.forces.actuator_forces`.

    Parameters
    ----------
    device : Mechanism or Geometry
        The device of the run.
    run : VehicleRun
        The run (``t`` [s], ``chart``, ``thrust`` [N]).
    payload : Payload, optional
        The moving parts (default ``Payload()``, the assumed prototype's).

    Returns
    -------
    ndarray, shape (N, 2)
        f_i > 0: the force actuator i exerts on its carriage in +d [N].

    Raises
    ------
    InputTypeError
        ``run`` is not a VehicleRun.
    WorkspaceError
        A chart point outside the workspace (never for a run of reachable strokes).
    """
    _check_run(run)
    payload = Payload() if payload is None else payload
    t = np.asarray(run.t, dtype=float)
    d = np.asarray(run.strokes, dtype=float)
    if t.size < 3:
        v = np.zeros_like(d)
        acc = np.zeros_like(d)
    else:
        v = np.gradient(d, t, axis=0)
        acc = np.gradient(v, t, axis=0)
    motion = _Motion(np.asarray(run.chart, dtype=float), v, acc)
    thrust = np.linalg.norm(np.asarray(run.thrust, dtype=float), axis=1)
    f0 = actuator_forces(device, payload, PropellerLoad(thrust=0.0), motion)
    f1 = actuator_forces(device, payload, PropellerLoad(thrust=1.0), motion)
    return f0 + thrust[:, None] * (f1 - f0)


@dataclass(frozen=True)
class _Motion:
    """A motion in the form :func:`~thrustvec_opt.dynamics.forces.actuator_forces` takes."""

    chart: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def _plan_columns(plan):
    """(times, positions (N, 3), euler (N, 3), speed (N,), chart (N, 2)) of a ManoeuvrePlan."""
    X = np.asarray(plan.states, dtype=float)
    return (np.asarray(plan.times, dtype=float), X[:, 0:3], X[:, 3:6], np.linalg.norm(X[:, 6:9], axis=1),
            np.asarray(plan.chart, dtype=float))


def _boundary_tilt_deg(boundary) -> np.ndarray:
    q = np.degrees(euler_to_tilt(boundary.alpha, boundary.beta_max))
    return np.vstack([q, q[:1]])


@styled
def vehicle_figure(run, device, boundary, *, plan=None, forces=None, title: str | None = None) -> Figure:
    """The run on eight panels (see the module docstring); units on every axis.

    Parameters
    ----------
    run : VehicleRun
        The simulated run (SI: ``t`` [s], ``eta`` [m, rad], ``nu`` [m/s, rad/s], ``strokes`` [m],
        ``chart``, ``thrust`` [N]).
    device : Mechanism or Geometry
        The device of the run (its stroke range is drawn; forces are computed with it).
    boundary : WorkspaceBoundary
        The device's workspace boundary (:func:`~thrustvec_opt.analysis.workspace.workspace_boundary`),
        drawn around the thrust direction.
    plan : ManoeuvrePlan, optional
        The plan the run simulates: its predicted track, attitude, speed and chart are drawn
        dashed ("planned (OCP)").
    forces : array_like, shape (N, 2), optional
        Actuator forces [N] at the run's samples (default :func:`run_actuator_forces`).
    title : str, optional
        The figure's title (say the manoeuvre).

    Returns
    -------
    Figure
        Axes labelled by :data:`VEHICLE_PANELS` (``Axes.get_label()``): "top view" (east y [m]
        horizontal, north x [m] vertical, equal axes), "side view" (north x [m], depth z [m]
        downwards), "thrust direction" (tilt [deg], equal axes, the boundary and the run's path),
        "attitude" (heading psi, pitch theta, roll phi [deg]), "depth" (z [m], downwards), "speed"
        (over ground [m/s]), "strokes" (d2, d3 [mm]) and "forces" (f2, f3 [N]), the last five
        against time [s].
    """
    _check_run(run)
    t = np.asarray(run.t, dtype=float)
    eta, nu = np.asarray(run.eta, dtype=float), np.asarray(run.nu, dtype=float)
    fig = new_figure((14.0, 10.0))
    gs = fig.add_gridspec(3, 6, height_ratios=(1.35, 1.0, 1.0))
    ax = {name: fig.add_subplot(gs[r, c0:c1], label=name) for name, (r, c0, c1) in {
        "top view": (0, 0, 2), "side view": (0, 2, 4), "thrust direction": (0, 4, 6), "attitude": (1, 0, 3),
        "depth": (1, 3, 6), "speed": (2, 0, 2), "strokes": (2, 2, 4), "forces": (2, 4, 6)}.items()}
    p = _plan_columns(plan) if plan is not None else None

    a = ax["top view"]
    a.plot(eta[:, 1], eta[:, 0], color="C0", lw=1.2, label="simulated")
    a.plot(eta[:1, 1], eta[:1, 0], "o", color="k", ms=4, label="start")
    if p is not None:
        a.plot(p[1][:, 1], p[1][:, 0], **_PLAN_STYLE, label="planned (OCP)")
    a.set(xlabel="east y [m]", ylabel="north x [m]", title="track, top view", aspect="equal")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=7, loc="best")

    a = ax["side view"]
    a.plot(eta[:, 0], eta[:, 2], color="C0", lw=1.2, label="simulated")
    if p is not None:
        a.plot(p[1][:, 0], p[1][:, 2], **_PLAN_STYLE, label="planned (OCP)")
    a.set(xlabel="north x [m]", ylabel="depth z [m]", title="track, side view (depth down)")
    min_yrange(a, 0.5)
    a.invert_yaxis()

    a = ax["thrust direction"]
    qb = _boundary_tilt_deg(boundary)
    a.plot(qb[:, 0], qb[:, 1], color="k", lw=1.0, label="workspace boundary")
    cone = math.degrees(boundary.inscribed_cone)
    c = np.linspace(0, 2 * np.pi, 181)
    a.plot(cone * np.cos(c), cone * np.sin(c), "C2:", lw=0.8, label=f"inscribed cone {cone:.1f} deg")
    q = thrust_tilt_deg(run.chart)
    a.plot(q[:, 0], q[:, 1], color="C0", lw=1.5, label="thrust direction (run)")
    a.plot(q[-1:, 0], q[-1:, 1], "o", color="C3", ms=4, label="at the end")
    if p is not None:
        qp = thrust_tilt_deg(p[4])
        a.plot(qp[:, 0], qp[:, 1], **_PLAN_STYLE, label="planned (OCP)")
    a.set(xlabel="tilt beta cos(alpha) [deg]", ylabel="tilt beta sin(alpha) [deg]",
          title="thrust direction in the workspace")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)

    a = ax["attitude"]
    for k, (col, name) in enumerate(((5, "heading psi"), (4, "pitch theta"), (3, "roll phi"))):
        a.plot(t, np.degrees(eta[:, col]), color=f"C{k}", label=name)
        if p is not None:
            a.plot(p[0], np.degrees(p[2][:, col - 3]), color=f"C{k}", ls="--", lw=0.9,
                   label=f"{name}, planned" if k == 0 else None)
    a.set(xlabel="time [s]", ylabel="angle [deg]", title="heading, pitch, roll")
    a.legend(fontsize=7, loc="best")

    a = ax["depth"]
    a.plot(t, eta[:, 2], color="C0", label="simulated")
    if p is not None:
        a.plot(p[0], p[1][:, 2], **_PLAN_STYLE, label="planned (OCP)")
    a.set(xlabel="time [s]", ylabel="depth z [m]", title="depth (down)")
    min_yrange(a, 0.5)
    a.invert_yaxis()
    if p is not None:
        a.legend(fontsize=7, loc="best")

    a = ax["speed"]
    a.plot(t, np.linalg.norm(nu[:, :3], axis=1), color="C0", label="simulated")
    if p is not None:
        a.plot(p[0], p[3], **_PLAN_STYLE, label="planned (OCP)")
    a.set(xlabel="time [s]", ylabel="speed [m/s]", title="speed over ground")
    min_yrange(a, 0.1)

    a = ax["strokes"]
    d = np.asarray(run.strokes, dtype=float) * 1000.0
    for k in range(2):
        a.plot(t, d[:, k], color=f"C{k}", label=f"d{k + 2}")
    geom = getattr(device, "geometry", device)
    lo, hi = getattr(geom, "stroke_min", None), getattr(geom, "stroke_max", None)
    if lo is not None and hi is not None and (d.min() < 0.5 * lo * 1000 or d.max() > 0.5 * hi * 1000):
        a.axhline(lo * 1000, **LIMIT_STYLE, label="stroke range")
        a.axhline(hi * 1000, **LIMIT_STYLE)
    a.set(xlabel="time [s]", ylabel="stroke [mm]", title="strokes")
    min_yrange(a, 1.0)
    a.legend(fontsize=7, loc="best")

    a = ax["forces"]
    f = run_actuator_forces(device, run) if forces is None else np.asarray(forces, dtype=float)
    for k in range(2):
        a.plot(t, f[:, k], color=f"C{k}", label=f"f{k + 2}")
    a.set(xlabel="time [s]", ylabel="force [N]", title="actuator forces (thrust load)")
    min_yrange(a, 1.0)
    a.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    return fig


def hull_outline(length: float, diameter: float, n: int = 40) -> np.ndarray:
    """A torpedo hull's outline in its body x-y plane [m]: an ellipsoidal nose, a cylinder, a
    tapered tail (Myring-like), closed.

    Parameters
    ----------
    length, diameter : float
        Hull length L and diameter D [m] (L > D > 0).
    n : int
        Points per side (>= 8).

    Returns
    -------
    ndarray, shape (2 n, 2)
        (x, y) of the outline, x forward from the hull centre (-L/2 at the stern).

    Raises
    ------
    InputError
        Unless length > diameter > 0 (finite).
    """
    if not (math.isfinite(length) and math.isfinite(diameter) and length > diameter > 0):
        raise InputError(f"hull outline needs length > diameter > 0 [m], got {length!r}, {diameter!r}")
    x = np.linspace(-0.5, 0.5, int(max(n, 8))) * length
    s = (x + 0.5 * length) / length  # 0 at the stern, 1 at the nose
    nose = np.sqrt(np.clip(1.0 - ((s - 0.8) / 0.2) ** 2, 0.0, 1.0))
    tail = 0.25 + 0.75 * np.sin(0.5 * np.pi * np.clip(s / 0.3, 0.0, 1.0))
    r = 0.5 * diameter * np.where(s > 0.8, nose, np.where(s < 0.3, tail, 1.0))
    return np.vstack([np.column_stack([x, r]), np.column_stack([x[::-1], -r[::-1]])])


def _rotation(phi, theta, psi) -> np.ndarray:
    """ZYX rotation body -> NED, (N, 3, 3)."""
    cf, sf, ct, st, cp, sp = (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi))
    return np.stack([np.stack([cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st], -1),
                     np.stack([sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf], -1),
                     np.stack([-st, ct * sf, ct * cf], -1)], -2)


def _write_gif(path: Path, images, fps: float) -> None:
    frames = [Image.fromarray(im).quantize(colors=64, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
              for im in images]
    with atomic_write(path, "wb") as fh:
        frames[0].save(fh, format="GIF", save_all=True, append_images=frames[1:],
                       duration=int(round(1000.0 / fps)), loop=0, optimize=False)


@styled
def animate_vehicle(run, path, *, length: float = 1.6, diameter: float = 0.19, frames: int = 60, dpi: int = 72,
                    progress=None) -> Path:
    """Write a GIF of the vehicle moving along its track: top view (east, north) and side view
    (north, depth), the hull outline with the propeller axis at the stern, tilted as the thrust.

    The hull is drawn enlarged (by the factor in the title) when it would be smaller than a
    twelfth of the track; the propeller axis is drawn behind the stern, opposite to the thrust
    (the jet's direction). Frames: :func:`~thrustvec_opt.plotting.animation.animation_frames`
    (evenly spaced samples, at most ``frames``); playback at the run's pace where that needs at
    most 25 frames per second, slower otherwise. The target is checked before any drawing and
    written atomically.

    Parameters
    ----------
    run : VehicleRun
        The run (``t``, ``eta``, ``thrust`` in the body frame).
    path : str or Path
        Target ``.gif`` file.
    length, diameter : float
        Hull length and diameter [m] (default the REMUS 100's; pass ``vehicle.length``,
        ``vehicle.diameter``).
    frames : int
        Most frames, in [2, :data:`~thrustvec_opt.plotting.animation.MAX_FRAMES`].
    dpi : int
        Resolution [dots per inch], in [30, 200].
    progress : bool, optional
        Force the progress on or off (default: when expected to take > 2 s).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        ``frames`` or ``dpi`` out of range, or a hull with length <= diameter.
    OutputPathError
        A suffix other than .gif, or a path that cannot be written.
    """
    _check_run(run)
    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise OutputPathError(f"animation file {str(path)!r}: the vehicle animation is a .gif, got "
                              f"{path.suffix or 'no suffix'!r}")
    check_animation_target(path)
    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) or not 30 <= dpi <= 200:
        raise InputError(f"dpi must be an integer in [30, 200], got {dpi!r}")
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or not 2 <= frames <= MAX_FRAMES:
        raise InputError(f"frames must be an integer in [2, {MAX_FRAMES}] (the animation's bound), got {frames!r}")
    outline = hull_outline(length, diameter)
    t = np.asarray(run.t, dtype=float)
    eta = np.asarray(run.eta, dtype=float)
    idx = animation_frames(t.size, frames)
    extent = float(max(np.ptp(eta[:, 0]), np.ptp(eta[:, 1]), np.ptp(eta[:, 2]), length))
    scale = max(1.0, 0.08 * extent / length)
    R = _rotation(eta[idx, 3], eta[idx, 4], eta[idx, 5])
    body = np.column_stack([outline, np.zeros(len(outline))]) * scale               # hull in the x-y plane
    side_body = np.column_stack([outline[:, 0], np.zeros(len(outline)), outline[:, 1]]) * scale
    thrust = np.asarray(run.thrust, dtype=float)[idx]
    norm = np.linalg.norm(thrust, axis=1, keepdims=True)
    axis = np.where(norm > 1e-12, thrust / np.where(norm > 0, norm, 1.0), [1.0, 0.0, 0.0])
    stern = np.array([-0.5 * length, 0.0, 0.0]) * scale
    jet = stern[None, :] - 0.45 * length * scale * axis                               # behind the stern

    fig = new_figure((10.0, 4.8))
    ax_top, ax_side = fig.subplots(1, 2)
    pad = 0.7 * length * scale
    ax_top.plot(eta[:, 1], eta[:, 0], color="0.6", lw=0.8, label="track")
    ax_top.set(xlabel="east y [m]", ylabel="north x [m]", aspect="equal",
               xlim=(eta[:, 1].min() - pad, eta[:, 1].max() + pad), ylim=(eta[:, 0].min() - pad, eta[:, 0].max() + pad))
    ax_side.plot(eta[:, 0], eta[:, 2], color="0.6", lw=0.8, label="track")
    ax_side.set(xlabel="north x [m]", ylabel="depth z [m]")
    ax_side.update_datalim([[eta[:, 0].min() - pad, eta[:, 2].min() - pad],
                            [eta[:, 0].max() + pad, eta[:, 2].max() + pad]])
    ax_side.set_aspect("equal", adjustable="datalim")   # the hull and its pitch undistorted
    ax_side.autoscale_view()
    ax_side.invert_yaxis()                              # depth down
    top_hull = Polygon(np.zeros((len(outline), 2)), closed=True, fc="C0", ec="k", lw=0.8, alpha=0.8)
    side_hull = Polygon(np.zeros((len(outline), 2)), closed=True, fc="C0", ec="k", lw=0.8, alpha=0.8)
    ax_top.add_patch(top_hull)
    ax_side.add_patch(side_hull)
    (top_axis,) = ax_top.plot([], [], color="C3", lw=2.0, label="propeller axis (jet)")
    (side_axis,) = ax_side.plot([], [], color="C3", lw=2.0)
    (top_done,) = ax_top.plot([], [], color="C0", lw=1.2)
    (side_done,) = ax_side.plot([], [], color="C0", lw=1.2)
    ax_top.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    size = f" (hull drawn x{scale:.3g})" if scale > 1.0 else ""
    title = fig.suptitle(f"t = {t[-1]:.1f} s: heading -000.0 deg, pitch -00.0 deg, depth -000.00 m{size}")
    span = float(t[idx[-1]] - t[idx[0]])
    fps = float(np.clip((idx.size - 1) / span if span > 0 else 10.0, 2.0, 25.0))
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    fig.set_layout_engine("none")  # the frames must not shift
    images = []
    for k in progress_bar(range(idx.size), desc="vehicle animation", unit="frame", progress=progress,
                          expected_seconds=idx.size * SECONDS_PER_VEHICLE_FRAME * (dpi / 72.0) ** 2):
        i = idx[k]
        pos = eta[i, :3]
        hull = pos + body @ R[k].T
        hull_side = pos + side_body @ R[k].T
        stern_n, jet_n = pos + R[k] @ stern, pos + R[k] @ jet[k]
        top_hull.set_xy(hull[:, [1, 0]])
        side_hull.set_xy(hull_side[:, [0, 2]])
        top_axis.set_data([stern_n[1], jet_n[1]], [stern_n[0], jet_n[0]])
        side_axis.set_data([stern_n[0], jet_n[0]], [stern_n[2], jet_n[2]])
        top_done.set_data(eta[: i + 1, 1], eta[: i + 1, 0])
        side_done.set_data(eta[: i + 1, 0], eta[: i + 1, 2])
        title.set_text(f"t = {t[i]:.1f} s: heading {math.degrees(eta[i, 5]):.1f} deg, pitch "
                       f"{math.degrees(eta[i, 4]):.1f} deg, depth {eta[i, 2]:.2f} m{size}")
        canvas.draw()
        images.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    _write_gif(path, images, fps)
    return path

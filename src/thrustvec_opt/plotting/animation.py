"""A planned manoeuvre animated: the 3-D mechanism moving beside its stroke and velocity traces
(with a moving cursor) and the attitude on the thrust-direction disc.

Written as GIF (through Pillow, matplotlib's own dependency) or, when ``ffmpeg`` is on the PATH,
MP4. The number
of frames is bounded (:data:`MAX_FRAMES`); frames are taken at evenly spaced samples of the
trajectory (the first and the last included). The file is written atomically.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib import animation as mpl_animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from ..analysis.constraints import ConstraintSet, DeviceLimits
from ..errors import InputError
from ..kinematics.mechanism import Mechanism
from ..model.attitude import euler_to_tilt
from ..util.fileio import OutputPathError, atomic_files, atomic_write, check_writable
from ..util.resources import progress_bar
from .mechanism3d import draw_mechanism, scene_states, set_scene_limits
from .planning import STROKE_NAMES
from .style import LIMIT_STYLE, legend_right, new_figure, styled

__all__ = ["animate_trajectory", "manoeuvre_figure", "animation_frames", "check_animation_target",
           "MAX_FRAMES", "SECONDS_PER_FRAME"]

#: Most frames an animation may have (a GIF of 200 frames at 80 dpi is ~5 MB and ~40 s to draw).
MAX_FRAMES = 200
#: Drawing time per frame [s] (measured ~0.15-0.2 s at 80 dpi), for the progress bar.
SECONDS_PER_FRAME = 0.2
_WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}


def animation_frames(n_samples: int, frames: int) -> np.ndarray:
    """Indices of the trajectory samples shown as frames: ``frames`` evenly spaced samples
    (first and last included; fewer when the trajectory has fewer samples).

    Parameters
    ----------
    n_samples : int
        Samples of the trajectory (>= 1).
    frames : int
        Requested frames, 2 <= frames <= :data:`MAX_FRAMES`.

    Returns
    -------
    ndarray of int, shape (F,)
        Increasing sample indices, F <= frames.

    Raises
    ------
    InputError
        ``frames`` outside [2, MAX_FRAMES] or not an integer.
    """
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or not 2 <= frames <= MAX_FRAMES:
        raise InputError(f"frames must be an integer in [2, {MAX_FRAMES}] (the animation's bound), "
                         f"got {frames!r}")
    return np.unique(np.round(np.linspace(0, max(int(n_samples) - 1, 0), int(frames))).astype(int))


def _scale_bar(ax, mech: Mechanism) -> None:
    """A 100 mm bar along x on the bulkhead's edge, labelled (the moving scene has no ticks)."""
    x0, y0 = -1.2 * mech.geometry.R * 1000, -1.2 * mech.geometry.R * 1000
    ax.plot([x0, x0 + 100.0], [y0, y0], [0.0, 0.0], color="k", lw=2)
    ax.text(x0, y0, 12.0, "100 mm", fontsize=7)


def _write_gif(path: Path, images, fps: float) -> None:
    """GIF through Pillow (matplotlib's own dependency), one adaptive palette per frame."""
    frames = [Image.fromarray(im).quantize(colors=64, method=Image.Quantize.FASTOCTREE,
                                                 dither=Image.Dither.NONE) for im in images]
    with atomic_write(path, "wb") as fh:
        frames[0].save(fh, format="GIF", save_all=True, append_images=frames[1:],
                       duration=int(round(1000.0 / fps)), loop=0, optimize=False)


def _write_mp4(path: Path, images, fps: float, dpi: int) -> None:
    """MP4 through matplotlib's FFMpegWriter (ffmpeg needs a file name: written in a temporary
    folder beside the target, then moved into place)."""
    h, w = images[0].shape[:2]
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    shown = ax.imshow(images[0])
    writer = mpl_animation.FFMpegWriter(fps=fps)
    with atomic_files(path.parent, [path.name]) as tmp, writer.saving(fig, str(tmp / path.name), dpi):
        for im in images:
            shown.set_data(im)
            writer.grab_frame()


def check_animation_target(path) -> tuple[Path, str]:
    """Check before any work that ``path`` can take an animation.

    Parameters
    ----------
    path : str or Path
        Target ``.gif`` or ``.mp4`` file.

    Returns
    -------
    (Path, str)
        The path and the writer (``"pillow"`` or ``"ffmpeg"``).

    Raises
    ------
    OutputPathError
        Another suffix, MP4 without ffmpeg on the PATH, or a path that cannot be written.
    """
    path = Path(path)
    writer = _WRITERS.get(path.suffix.lower())
    if writer is None:
        raise OutputPathError(f"animation file {str(path)!r}: the suffix must be .gif or .mp4, "
                              f"got {path.suffix or 'none'!r}")
    if writer == "ffmpeg" and not mpl_animation.writers.is_available("ffmpeg"):
        raise OutputPathError(f"animation file {str(path)!r}: MP4 needs ffmpeg on the PATH, which is not "
                              f"installed here; write a .gif instead")
    check_writable(path)
    return path, writer


class _Scene:
    """The manoeuvre's figure: the 3-D mechanism (left), the stroke and velocity traces with a
    time cursor and the thrust-direction disc with a marker (right); ``show(k)`` moves it all
    to frame k."""

    def __init__(self, traj, mech: Mechanism, idx, states, *, cone, limits, still: bool):
        self.traj, self.mech, self.idx, self.states = traj, mech, idx, states
        self.cone, self.limits, self.still = cone, limits, still
        fig = self.fig = new_figure((12.5, 6.6))
        gs = fig.add_gridspec(3, 2, width_ratios=(1.25, 1.0))
        self.ax3 = fig.add_subplot(gs[:, 0], projection="3d")
        ax_s, ax_v, ax_d = (fig.add_subplot(gs[k, 1]) for k in range(3))
        t = traj.time
        self.cursors = []
        for ax, q, lim, label in ((ax_s, traj.strokes, None, "stroke [mm]"),
                                  (ax_v, traj.velocity, traj.limits.v_max, "velocity [mm/s]")):
            for k, name in enumerate(STROKE_NAMES):
                ax.plot(t, q[:, k] * 1000, color=f"C{k}", lw=1.0, label=name)
            if lim is not None:
                ax.axhline(lim[0] * 1000, **LIMIT_STYLE, label=f"speed limit +-{lim[0] * 1000:g}")
                ax.axhline(-lim[0] * 1000, **LIMIT_STYLE)
            self.cursors.append(ax.axvline(t[idx[0]], color="k", lw=0.8))
            ax.set(ylabel=label, xlim=(t[0], t[-1]), xlabel="time [s]")
            legend_right(ax)
        self.q = np.degrees(euler_to_tilt(traj.alpha, traj.beta))
        ax_d.plot(self.q[:, 0], self.q[:, 1], color="0.5", lw=1.0, label="thrust direction, whole path")
        if cone is not None:
            c = np.linspace(0, 2 * np.pi, 181)
            ax_d.plot(math.degrees(cone) * np.cos(c), math.degrees(cone) * np.sin(c), "C2--", lw=0.8,
                      label=f"inscribed cone {math.degrees(cone):.1f} deg")
        (self.marker,) = ax_d.plot(*self.q[idx[0]], "o", color="C3", label="now")
        r = max(float(np.max(np.abs(self.q))), math.degrees(cone or 0.0)) * 1.15 + 1.0
        ax_d.set(xlim=(-r, r), ylim=(-r, r), aspect="equal", xlabel="tilt beta cos(alpha) [deg]",
                 ylabel="beta sin(alpha) [deg]")
        legend_right(ax_d)

    def show(self, k: int) -> list:
        """Draw frame k; returns the 3-D scene's legend handles."""
        traj, i, st, ax3 = self.traj, self.idx[k], self.states[k], self.ax3
        ax3.cla()
        handles = draw_mechanism(ax3, self.mech, st, limits=self.limits, cone=self.cone)
        set_scene_limits(ax3, self.mech, zoom=1.0 if self.still else 1.45)
        if not self.still:
            # no ticks or panes in the moving scene: they would be rebuilt every frame (half the
            # drawing time); the 100 mm bar gives the scale
            ax3.set_axis_off()
            _scale_bar(ax3, self.mech)
        ax3.view_init(elev=18.0, azim=-62.0)
        flag = f"; violated: {', '.join(st.violated)}" if st.violated else ""
        ax3.set_title(f"t = {traj.time[i]:.2f} s: alpha = {math.degrees(traj.alpha[i]) % 360:.1f} deg, "
                      f"beta = {math.degrees(traj.beta[i]):.1f} deg, mu = {st.mu:.2f}{flag}", fontsize=8)
        for c in self.cursors:
            c.set_xdata([traj.time[i], traj.time[i]])
        self.marker.set_data([self.q[i, 0]], [self.q[i, 1]])
        return handles


def _scene(traj, mech, idx, cone, limits, still) -> _Scene:
    limits = limits or DeviceLimits()
    states = scene_states(mech, traj.alpha[idx], traj.beta[idx], ConstraintSet(mech.geometry, limits))
    scene = _Scene(traj, mech, idx, states, cone=cone, limits=limits, still=still)
    handles = scene.show(0)
    scene.fig.legend(handles=handles, loc="outside lower left", ncol=3, frameon=False, fontsize=7)
    return scene


@styled
def manoeuvre_figure(traj, mech: Mechanism, at: float | None = None, *, cone: float | None = None,
                     limits: DeviceLimits | None = None) -> Figure:
    """One still of :func:`animate_trajectory`: the mechanism at time ``at`` beside the traces.

    Parameters
    ----------
    traj : Trajectory
        The manoeuvre (``time`` [s], ``strokes`` [m], ``velocity`` [m/s], ``alpha``, ``beta`` [rad],
        ``limits.v_max`` [m/s]), e.g. from :meth:`~thrustvec_opt.planning.Planner.follow`.
    mech : Mechanism
        Its mechanism (same geometry as the trajectory): drawn, and its constraints checked.
    at : float, optional
        Time [s] of the still (default: the middle of the manoeuvre); the first sample at or after
        ``at`` is shown (the first or last sample when ``at`` is outside the manoeuvre).
    cone : float, optional
        Half-angle [rad] of the inscribed workspace cone to draw.
    limits : DeviceLimits, optional
        Constraints whose violations are highlighted (default: the defaults).

    Returns
    -------
    Figure
        The 3-D scene (x, y, z in mm) with its legend below, stroke [mm] and velocity [mm/s] over
        time [s] with a cursor, and the thrust direction on the tilt disc [deg].
    """
    at = 0.5 * float(traj.time[-1]) if at is None else float(at)
    i = int(np.clip(np.searchsorted(traj.time, at), 0, traj.time.size - 1))
    return _scene(traj, mech, np.array([i]), cone, limits, still=True).fig


@styled
def animate_trajectory(traj, mech: Mechanism, path, *, frames: int = 80, dpi: int = 80,
                       limits: DeviceLimits | None = None, cone: float | None = None, progress=None) -> Path:
    """Write an animation of a planned manoeuvre to ``path`` (``.gif``, or ``.mp4`` with ffmpeg).

    Frames: :func:`animation_frames` (evenly spaced samples, at most ``frames``); playback at the
    trajectory's own pace where that needs at most 25 frames per second, slower otherwise (at
    least 2 frames per second). The target is checked before any drawing; the file is written
    atomically (a temporary beside it, then renamed).

    Parameters
    ----------
    traj : Trajectory
        The manoeuvre (``time`` [s], ``strokes`` [m], ``velocity`` [m/s], ``alpha``, ``beta`` [rad]).
    mech : Mechanism
        Its mechanism (same geometry as the trajectory).
    path : str or Path
        Target file.
    frames : int
        Most frames, in [2, :data:`MAX_FRAMES`].
    dpi : int
        Resolution of the frames [dots per inch], in [30, 200].
    limits : DeviceLimits, optional
        Constraints whose violations are highlighted (default: the defaults).
    cone : float, optional
        Half-angle [rad] of the inscribed workspace cone to draw.
    progress : bool, optional
        Force the progress on or off (default: when the drawing is expected to take > 2 s;
        :func:`~thrustvec_opt.util.resources.progress_bar`).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        ``frames`` or ``dpi`` out of range.
    OutputPathError
        A suffix other than .gif/.mp4, MP4 without ffmpeg, or a path that cannot be written.
    """
    path, writer_name = check_animation_target(path)
    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) or not 30 <= dpi <= 200:
        raise InputError(f"dpi must be an integer in [30, 200], got {dpi!r}")
    idx = animation_frames(traj.time.size, frames)
    scene = _scene(traj, mech, idx, cone, limits, still=False)
    fig = scene.fig
    span = float(traj.time[idx[-1]] - traj.time[idx[0]])
    fps = float(np.clip((idx.size - 1) / span if span > 0 else 10.0, 2.0, 25.0))
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    fig.set_layout_engine("none")  # freeze the layout: the frames must not shift
    # Blitting: the traces are drawn once; per frame only the 3-D scene, the cursors and the
    # marker are redrawn on that background (a full redraw per frame, as matplotlib's writers
    # do through savefig, costs 3-4 times as much).
    moving = [scene.ax3, *scene.cursors, scene.marker]
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    images = []
    for k in progress_bar(range(idx.size), desc="animation", unit="frame", progress=progress,
                          expected_seconds=idx.size * SECONDS_PER_FRAME * (dpi / 80.0) ** 2):
        scene.show(k)
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        images.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    if writer_name == "pillow":
        _write_gif(path, images, fps)
    else:
        _write_mp4(path, images, fps, dpi)
    return path

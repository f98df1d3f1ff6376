"""Figure of a planned :class:`~thrustvec_opt.planning.Trajectory` (mm, degrees, seconds)."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from .style import LIMIT_STYLE, alpha_deg_unwrapped, legend_right, min_yrange, new_figure, styled

__all__ = ["trajectory_figure", "STROKE_NAMES", "ALPHA_VALID_BETA"]

#: Human names of the two actuated strokes (d2, d3).
STROKE_NAMES = ("slider 2 (d2)", "slider 3 (d3)")
#: Below this nutation [rad] alpha is not drawn: it is undefined at beta = 0 (home).
ALPHA_VALID_BETA = math.radians(0.05)
#: Smallest y-range of the attitude panel [deg], so that a constant beta shows as a flat line.
_MIN_ANGLE_SPAN_DEG = 2.0


@styled
def trajectory_figure(traj) -> Figure:
    """Strokes, their velocity, acceleration and jerk (each with its limits) and the attitude.

    Parameters
    ----------
    traj : Trajectory
        Uses ``time`` [s], ``strokes``, ``velocity``, ``acceleration``, ``jerk`` [m, m/s, ...],
        ``alpha``, ``beta`` [rad], ``limits`` and the verification fields.

    Returns
    -------
    Figure
        Five panels over time [s]; lengths in mm, angles in degrees; each legend to the right of
        its panel; limit lines labelled; alpha unwrapped (broken where beta < 0.05 deg).
    """
    fig = new_figure((9.5, 10.5))
    axs = fig.subplots(5, 1, sharex=True)
    t = traj.time
    rows = (("stroke [mm]", traj.strokes, None, "stroke"),
            ("velocity [mm/s]", traj.velocity, traj.limits.v_max, "speed"),
            ("acceleration [mm/s^2]", traj.acceleration, traj.limits.a_max, "acceleration"),
            ("jerk [mm/s^3]", traj.jerk, traj.limits.j_max, "jerk"))
    for ax, (label, q, lim, what) in zip(axs, rows):
        for k, name in enumerate(STROKE_NAMES):
            ax.plot(t, q[:, k] * 1000, color=f"C{k}", lw=1.0 if what != "jerk" else 0.7, label=name)
        if lim is not None:
            same = lim[0] == lim[1]
            for k in range(1 if same else 2):
                style = dict(LIMIT_STYLE, color="0.25" if same else f"C{k}")
                who = "both sliders" if same else STROKE_NAMES[k]
                ax.axhline(lim[k] * 1000, **style, label=f"{what} limit +-{lim[k] * 1000:g}, {who}")
                ax.axhline(-lim[k] * 1000, **style)
        ax.set_ylabel(label)
        legend_right(ax)
    axs[3].set_title("jerk of the emitted ticks (finite differences; on velocity-limited arcs the time "
                     "optimum does not fix it, see docs/planning.md)", fontsize=8)
    ax = axs[4]
    beta = np.degrees(traj.beta)
    ax.plot(t, beta, color="C2", label="nutation beta")
    min_yrange(ax, _MIN_ANGLE_SPAN_DEG)
    ax.set_ylabel("beta [deg]")
    ax2 = ax.twinx()
    alpha = alpha_deg_unwrapped(traj.alpha, traj.beta > ALPHA_VALID_BETA)
    ax2.plot(t, alpha, label="precession alpha (unwrapped; not drawn at home)", color="C3", lw=0.8)
    min_yrange(ax2, _MIN_ANGLE_SPAN_DEG)
    ax2.set_ylabel("alpha [deg]")
    ax2.grid(False)
    lines = ax.get_lines() + ax2.get_lines()
    legend_right(ax2, lines, [ln.get_label() for ln in lines], bbox_to_anchor=(1.1, 1.0))
    ax.set_xlabel("time [s]")
    fig.suptitle(f"{traj.route}: {traj.duration:.3f} s, largest limit ratio "
                 f"{traj.verification.max_ratio:.4f}, "
                 f"path deviation {traj.path_deviation_deg:.2g} deg")
    return fig

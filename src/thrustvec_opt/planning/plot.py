"""Figure of a planned :class:`~thrustvec_opt.planning.trajectory.Trajectory` (mm and degrees)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["trajectory_figure"]


def trajectory_figure(traj) -> Figure:
    """Strokes, their velocity, acceleration and jerk (each over its limit band) and the attitude
    (alpha, beta) over time [s]; lengths in mm, angles in degrees."""
    fig = Figure(figsize=(9, 10), constrained_layout=True)
    axs = fig.subplots(5, 1, sharex=True)
    t = traj.time
    rows = (("strokes [mm]", traj.strokes, None), ("velocity [mm/s]", traj.velocity, traj.limits.v_max),
            ("acceleration [mm/s^2]", traj.acceleration, traj.limits.a_max),
            ("jerk [mm/s^3]", traj.jerk, traj.limits.j_max))
    for ax, (label, q, lim) in zip(axs, rows):
        for k, name in enumerate(("d2", "d3")):
            ax.plot(t, q[:, k] * 1000, label=name)
            if lim is not None:
                ax.axhline(lim[k] * 1000, color=f"C{k}", ls=":", lw=0.8)
                ax.axhline(-lim[k] * 1000, color=f"C{k}", ls=":", lw=0.8)
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=8)
    ax = axs[4]
    ax.plot(t, np.degrees(traj.beta), label="beta", color="C2")
    ax.set_ylabel("beta [deg]")
    ax2 = ax.twinx()
    # alpha is undefined at beta = 0: hide it there instead of drawing a jump
    alpha = np.where(traj.beta > np.radians(0.05), np.degrees(traj.alpha), np.nan)
    ax2.plot(t, alpha, label="alpha", color="C3", lw=0.8)
    ax2.set_ylabel("alpha [deg]")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=8)
    ax.set_xlabel("time [s]")
    fig.suptitle(f"{traj.route}: {traj.duration:.3f} s, max limit ratio {traj.verification.max_ratio:.4f}, "
                 f"path deviation {traj.path_deviation_deg:.2g} deg", fontsize=10)
    return fig

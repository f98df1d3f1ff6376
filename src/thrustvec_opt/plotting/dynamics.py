"""Figures of the dynamics: force maps over the workspace and actuator forces along a manoeuvre.

Forces in N, angles in degrees, time in s on the axes; the data come from
:func:`thrustvec_opt.dynamics.statics.force_map` / :func:`thrustvec_opt.dynamics.dynamic_force_map` and
:func:`thrustvec_opt.dynamics.actuator_forces`.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..dynamics.statics import ForceMap
from .style import LIMIT_STYLE, legend_right, new_figure, styled

__all__ = ["force_map_figure", "force_history_figure"]


@styled
def force_map_figure(fm: ForceMap, *, title: str | None = None) -> Figure:
    """Polar maps of the two actuator forces over the thrust directions.

    Parameters
    ----------
    fm : ForceMap
        Forces ``fm.forces`` [N], shape (n_beta, n_alpha, 2), on the grid ``fm.alpha``,
        ``fm.beta`` [rad] (see :func:`thrustvec_opt.dynamics.statics.force_map`).
    title : str, optional
        Figure title (say the geometry and the load).

    Returns
    -------
    matplotlib.figure.Figure
        Two polar panels (angle: alpha, radius: beta [deg]) on one symmetric colour scale [N];
        positive: the force pushes the carriage away from the bulkhead.
    """
    fig = new_figure((10, 4.8))
    axes = fig.subplots(1, 2, subplot_kw={"projection": "polar"})
    lim = float(np.abs(fm.forces).max())
    for k, ax in enumerate(axes):
        A = np.concatenate([fm.alpha, fm.alpha[:, :1] + 2 * np.pi], axis=1)
        B = np.concatenate([fm.beta, fm.beta[:, :1]], axis=1)
        V = np.concatenate([fm.forces[..., k], fm.forces[:, :1, k]], axis=1)
        pc = ax.pcolormesh(A, np.degrees(B), V, shading="auto", cmap="coolwarm", vmin=-lim, vmax=lim)
        ax.set_title(f"slider {k + 2}: force f{k + 2}")
        ax.set_xlabel("angle: precession alpha [deg]; radius: nutation beta [deg]")
        ax.set_rlabel_position(60)
        ax.grid(False)
        fig.colorbar(pc, ax=ax, shrink=0.75, pad=0.1, label=f"f{k + 2} [N]")
    if title:
        fig.suptitle(title)
    return fig


@styled
def force_history_figure(time, forces, *, limit=None, title: str = "actuator forces") -> Figure:
    """Actuator forces along a manoeuvre.

    Parameters
    ----------
    time : array_like, shape (n,)
        Sample times [s].
    forces : array_like, shape (n, 2)
        Forces of sliders 2 and 3 [N] (e.g. :attr:`thrustvec_opt.planning.Trajectory.forces`).
    limit : float or pair of float, optional
        f_max [N] (one for both sliders, or one per slider), drawn as +-f_max lines.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        Force [N] over time [s], the limits dashed and in the legend (right of the axes).
    """
    t = np.asarray(time, dtype=float)
    f = np.asarray(forces, dtype=float)
    fig = new_figure((8.5, 3.6))
    ax = fig.add_subplot()
    for k in range(2):
        ax.plot(t, f[:, k], color=f"C{k}", label=f"f{k + 2}, slider {k + 2}")
    if limit is not None:
        lims = np.broadcast_to(np.asarray(limit, dtype=float), (2,))
        for k in range(2):
            style = dict(LIMIT_STYLE, color=f"C{k}")
            ax.axhline(lims[k], **style, label=f"f_max, slider {k + 2} ({lims[k]:.4g} N)")
            ax.axhline(-lims[k], **style)
    ax.set(xlabel="time [s]", ylabel="force [N]", title=title)
    legend_right(ax)
    return fig

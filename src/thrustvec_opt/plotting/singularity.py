"""The singularity measure map over the tilt disc (q_x, q_y in degrees)."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ..studies import paper
from .style import legend_right, new_figure, save, styled

__all__ = ["measure_map_figure", "plot_measure_map"]


@styled
def measure_map_figure(mmap, *, beta_max: float = math.radians(paper.BETA_MAX_DEG), minimum=None,
                       stroke_limit: float | None = None, ax=None) -> Figure:
    """Draw a :class:`~thrustvec_opt.analysis.singularity.MeasureMap` over the tilt disc.

    Colour = mu (unreachable region masked, white); red lines: type-2 singular curves
    (det J = 0); the black line: closure boundary (type 1 / bar-1 fold); dashed circle:
    ``beta_max``; optional dotted contour |d_i| = ``stroke_limit`` and a star at ``minimum``.
    Never changes matplotlib's backend.

    Parameters
    ----------
    mmap : MeasureMap
        The sampled measure (``q`` [rad], ``mu`` [-], ``det_sign``, ``strokes`` [m], ``geometry``),
        from :func:`~thrustvec_opt.analysis.singularity.measure_map`.
    beta_max : float
        Radius of the reference circle [rad] (default: the paper's 36.6 deg).
    minimum : MinimumResult, optional
        From :func:`~thrustvec_opt.analysis.singularity.minimum_in_disc`: marked with a star at its
        (alpha, beta), its mu in the legend.
    stroke_limit : float, optional
        Stroke magnitude [m] whose contour is drawn.
    ax : Axes, optional
        Draw into this axes (its figure is returned); default: a new figure.

    Returns
    -------
    Figure
        The map over the tilt q_x, q_y [deg] (equal aspect), a colour bar of mu [-] below it and
        the legend to its right; ``ax.figure`` when ``ax`` is given.
    """
    if ax is None:
        fig = new_figure((8.4, 6.4))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    deg = np.degrees(mmap.q)
    im = ax.pcolormesh(deg, deg, mmap.mu, vmin=0.0, vmax=1.0, cmap="viridis", shading="nearest")
    fig.colorbar(im, ax=ax, location="bottom", shrink=0.6, pad=0.02,
                 label=r"singularity measure $\mu = 2|\det J_t| / \|J_t\|_F^2$ [-]")
    reach = ~np.ma.getmaskarray(mmap.mu)
    if np.any(mmap.det_sign < 0):
        # The signed measure is continuous, so its zero line is drawn smoothly (unlike the sign).
        signed = np.where(reach, mmap.det_sign * np.ma.filled(mmap.mu, 0.0), np.nan)
        ax.contour(deg, deg, signed, [0.0], colors="red", linewidths=1.5)
        ax.plot([], [], color="red", label="type-2 singularity (det J = 0)")
    ax.contour(deg, deg, reach.astype(float), [0.5], colors="black", linewidths=1.0)
    ax.plot([], [], color="black", label="closure boundary (type 1 / bar-1 fold)")
    if stroke_limit is not None:
        big = np.ma.filled(np.max(np.abs(mmap.strokes), axis=-1), np.nan)
        ax.contour(deg, deg, big, [stroke_limit], colors="cyan", linewidths=1.0, linestyles=":")
        ax.plot([], [], color="cyan", ls=":", label=f"|stroke| = {stroke_limit * 1e3:g} mm")
    t = np.linspace(0.0, 2 * np.pi, 361)
    bm = math.degrees(beta_max)
    # white on the map; a grey stand-in in the (white) legend so that the entry stays visible
    ax.plot(bm * np.cos(t), bm * np.sin(t), "w--", lw=1.2)
    ax.plot([], [], "--", color="0.5", lw=1.2, label=rf"nutation $\beta$ = {bm:g} deg")
    if minimum is not None:
        q = np.degrees(minimum.beta) * np.array([np.cos(minimum.alpha), np.sin(minimum.alpha)])
        ax.plot(*q, "r*", ms=12, label=rf"smallest $\mu$ within $\beta \leq$ {bm:g} deg: {minimum.mu:.3f}")
    ax.set_aspect("equal")
    ax.grid(False)  # grid lines would cross the colour map
    ax.set_xlabel(r"tilt $q_x = \beta\cos\alpha$ [deg]")
    ax.set_ylabel(r"tilt $q_y = \beta\sin\alpha$ [deg]")
    ax.set_title(f"singularity map, geometry {mmap.geometry.name}")
    legend_right(ax)
    return fig


def plot_measure_map(mmap, path=None, *, beta_max: float = math.radians(paper.BETA_MAX_DEG), minimum=None,
                     stroke_limit: float | None = None, ax=None) -> Figure:
    """:func:`measure_map_figure`, written atomically to ``path`` when given.

    Parameters
    ----------
    mmap : MeasureMap
        As for :func:`measure_map_figure`.
    path : str or Path, optional
        PNG (or any suffix matplotlib writes) to save the figure to; default: not saved.
    beta_max : float
        Radius of the reference circle [rad] (default: the paper's 36.6 deg).
    minimum : MinimumResult, optional
        As for :func:`measure_map_figure`.
    stroke_limit : float, optional
        Stroke magnitude [m] whose contour is drawn.
    ax : Axes, optional
        As for :func:`measure_map_figure`.

    Returns
    -------
    Figure
        The figure of :func:`measure_map_figure` (also when it was saved).

    Raises
    ------
    OutputPathError
        From :func:`~thrustvec_opt.plotting.style.save`, if ``path`` cannot be written.
    """
    fig = measure_map_figure(mmap, beta_max=beta_max, minimum=minimum, stroke_limit=stroke_limit, ax=ax)
    if path is not None:
        save(fig, path)
    return fig

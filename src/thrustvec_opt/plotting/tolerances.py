"""Figures of the tolerance study (:func:`thrustvec_opt.studies.sensitivity.tolerance_study`).

Angles in degrees on the axes; the figures are returned, saving is the caller's
(:func:`thrustvec_opt.util.fileio.atomic_savefig`).
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..studies.extended_model import EXTENDED_PARAMETER_NAMES
from ..studies.sensitivity import PROTOTYPE_MISSES, ErrorBudget
from .style import legend_below, legend_right, new_figure, styled

__all__ = ["error_budget_figure", "contributions_figure"]


@styled
def error_budget_figure(budget: ErrorBudget) -> Figure:
    """Polar maps of the worst-case and RMS attitude error over a grid of attitudes.

    Parameters
    ----------
    budget : ErrorBudget
        An error budget on a 2-D (alpha, beta) grid (``budget.alpha``, ``budget.beta`` [rad]).

    Returns
    -------
    matplotlib.figure.Figure
        Two polar panels (angle: alpha, radius: beta [deg]); the prototype's commanded attitudes
        of the two measured misses are marked.
    """
    fig = new_figure((10, 5.0))
    axes = [fig.add_subplot(1, 2, k + 1, projection="polar") for k in range(2)]
    for ax, val, title in ((axes[0], budget.worst_angle, "worst-case attitude error"),
                           (axes[1], budget.rms_angle, "RMS attitude error")):
        pc = ax.pcolormesh(budget.alpha, np.degrees(budget.beta), val, shading="auto", cmap="viridis")
        ax.set_title(title)
        ax.set_xlabel("angle: precession alpha [deg]; radius: nutation beta [deg]")
        ax.set_rlabel_position(60)
        ax.grid(False)
        fig.colorbar(pc, ax=ax, shrink=0.75, pad=0.1, label="attitude error [deg]")
        for k, (cmd, _meas) in enumerate(PROTOTYPE_MISSES):
            ax.plot(np.radians(cmd[0]), cmd[1], "r+", ms=10,
                    label="commanded attitudes of the prototype's two measured misses" if k == 0 else None)
    legend_below(axes[0])
    return fig


@styled
def contributions_figure(budget: ErrorBudget) -> Figure:
    """Bar chart of each parameter's RMS attitude-error contribution, max and RMS over the grid.

    Parameters
    ----------
    budget : ErrorBudget
        An error budget over any grid of attitudes.

    Returns
    -------
    matplotlib.figure.Figure
        One pair of bars per parameter, in degrees.
    """
    fig = new_figure((9, 4.0))
    ax = fig.add_subplot()
    c = budget.contributions.reshape(-1, len(EXTENDED_PARAMETER_NAMES))
    x = np.arange(c.shape[1])
    ax.bar(x - 0.2, c.max(axis=0), 0.4, label="max over the grid")
    ax.bar(x + 0.2, np.sqrt(np.mean(c**2, axis=0)), 0.4, label="RMS over the grid")
    ax.set_xticks(x, EXTENDED_PARAMETER_NAMES, rotation=45)
    ax.set_xlabel("parameter (lengths and offsets [mm], angles [deg] of tolerance)")
    ax.set_ylabel("RMS attitude-error contribution [deg]")
    legend_right(ax)
    return fig

"""The workspace boundary beta_max(alpha) as a polar plot, coloured by the active constraint."""
from __future__ import annotations

import math

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from .style import constraint_label, new_figure, save, styled

__all__ = ["workspace_figure", "plot_workspace"]


@styled
def workspace_figure(wb) -> Figure:
    """Polar plot of a :class:`~thrustvec_opt.analysis.workspace.WorkspaceBoundary`.

    Angle: precession alpha [deg]; radius: beta_max(alpha) [deg]. Each sample is coloured by the
    constraint active there (human names: "cone limit at S3", ...); the inscribed cone is a dashed
    circle. The legend sits to the right of the disc.

    Parameters
    ----------
    wb : WorkspaceBoundary
        Uses ``alpha``, ``beta_max`` [rad], ``active``, ``inscribed_cone`` [rad],
        ``solid_angle`` [sr] and ``geometry.name``.

    Returns
    -------
    Figure
        One polar axes: angle alpha [deg], radius beta_max [deg], a legend of the active
        constraints to its right.
    """
    fig = new_figure((8.2, 5.6))
    ax = fig.add_subplot(projection="polar")
    names = list(dict.fromkeys(wb.active))
    cmap = mpl.colormaps["tab10" if len(names) <= 10 else "tab20"]
    active = np.asarray(wb.active, dtype=object)
    deg = np.degrees(wb.beta_max)
    for c, name in enumerate(names):
        mask = active == name
        ax.scatter(wb.alpha[mask], deg[mask], s=3, color=cmap(c % cmap.N), label=constraint_label(name))
    t = np.linspace(0, 2 * np.pi, 721)
    cone = math.degrees(wb.inscribed_cone)
    ax.plot(t, np.full_like(t, cone), "k--", lw=0.8, label=f"inscribed cone, beta = {cone:.2f} deg")
    rmax = 10.0 * math.ceil(float(np.max(deg)) / 10.0 + 0.05)
    ax.set_rlim(0.0, rmax)
    ax.set_rticks(np.arange(10.0, rmax, 10.0))
    # radial labels on the 112.5 deg spoke, on a white box so that no boundary point hides them
    ax.set_rlabel_position(112.5)
    for label in ax.get_yticklabels():
        label.set_bbox(dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))
        label.set_fontsize(7)
    ax.set_xlabel("angle: precession alpha [deg]; radius: largest nutation beta_max [deg]")
    ax.set_title(f"workspace boundary, geometry {wb.geometry.name}: solid angle {wb.solid_angle:.3f} sr")
    ax.legend(loc="upper left", bbox_to_anchor=(1.08, 1.0), markerscale=3, frameon=False,
              title="active constraint")
    return fig


def plot_workspace(wb, path):
    """Write :func:`workspace_figure` of ``wb`` to ``path`` atomically (format from the suffix).

    Parameters
    ----------
    wb : WorkspaceBoundary
        The boundary drawn, as for :func:`workspace_figure`.
    path : str or Path
        Target file (``.png``, ``.svg``, ``.pdf``, ...), replaced atomically.

    Returns
    -------
    Path
        The written path.

    Raises
    ------
    OutputPathError
        From :func:`~thrustvec_opt.plotting.style.save`, if ``path`` cannot be written.
    """
    return save(workspace_figure(wb), path)

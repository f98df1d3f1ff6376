"""The paper's figures (Figs. 6-8) and the stroke-convention sketch, in mm and degrees.

Every function returns a :class:`matplotlib.figure.Figure`; save it with
:func:`thrustvec_opt.plotting.style.save`.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..kinematics.mechanism import Mechanism
from ..studies import paper
from .style import LIMIT_STYLE, legend_below, legend_right, new_figure, styled

__all__ = ["figure6_sweep", "figure7_drift", "figure8_stroke_extremes", "stroke_convention_sketch"]


@styled
def figure6_sweep(mech: Mechanism, step_deg: float = 0.1) -> Figure:
    """Fig. 6: nutation beta following precession alpha for the paper's sweep, with its error.

    The commanded attitudes are turned into strokes (inverse kinematics) and the strokes back
    into attitudes (forward kinematics), as the paper's ADAMS run did with its model. The two
    curves coincide, so a second panel shows the recovered minus the commanded beta.

    Parameters
    ----------
    mech : Mechanism
        The mechanism whose inverse and forward kinematics are run (its geometry's name is in
        the title).
    step_deg : float
        Step of the paper's precession sweep [deg].

    Returns
    -------
    Figure
        Top: beta [deg] over alpha [deg]; bottom: the error [deg].
    """
    alpha, beta = paper.sweep_attitudes(step_deg=step_deg)
    strokes = mech.inverse(alpha, beta)
    recovered = mech.forward(strokes)
    fig = new_figure((7, 5.2))
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    a_deg = np.degrees(alpha)
    top.plot(a_deg, np.degrees(beta), lw=3, color="0.75", label="commanded")
    top.plot(a_deg, np.degrees(recovered.beta), lw=1, color="C0",
             label="recovered from the strokes (forward kinematics)")
    top.set(ylabel="nutation beta [deg]", xlim=(0, 360),
            title=f"Fig. 6: beta following alpha (geometry {mech.geometry.name})")
    legend_right(top)
    err = np.degrees(recovered.beta - beta)
    bottom.plot(a_deg, err, lw=0.8, color="C3", label="recovered - commanded")
    bottom.set(xlabel="precession alpha [deg]", ylabel="beta error [deg]")
    bottom.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    legend_right(bottom, title=f"max |error| {np.max(np.abs(err)):.1e} deg")
    return fig


@styled
def figure7_drift(mech: Mechanism, betas_deg=None) -> Figure:
    """Fig. 7: X and Y drift [mm] of the platform origin over alpha, one curve per beta.

    Parameters
    ----------
    mech : Mechanism
        The mechanism whose platform origin is evaluated over a precession cycle.
    betas_deg : sequence of float, optional
        Nutations [deg], one curve each (default 0, 5, ..., 35 and the paper's 36.6).

    Returns
    -------
    Figure
        Panels a (X) and b (Y); the legend (one entry per beta and the paper's +-10 mm band) to
        the right, outside the data.
    """
    if betas_deg is None:
        betas_deg = [*range(0, 36, 5), paper.BETA_MAX_DEG]
    alpha, origin = paper.origin_drift(mech, np.radians(betas_deg))
    fig = new_figure((11, 4))
    axes = fig.subplots(1, 2, sharey=True)
    for k, (ax, comp) in enumerate(zip(axes, "XY")):
        for j, b in enumerate(betas_deg):
            ax.plot(np.degrees(alpha), origin[j, :, k] * 1000, label=f"beta = {b:g} deg")
        ax.axhline(paper.DRIFT_LIMIT_MM, **LIMIT_STYLE, label=f"paper's bound +-{paper.DRIFT_LIMIT_MM:g} mm")
        ax.axhline(-paper.DRIFT_LIMIT_MM, **LIMIT_STYLE)
        ax.set(xlabel="precession alpha [deg]", ylabel=f"{comp} drift of the platform origin [mm]",
               xlim=(0, 360), xticks=range(0, 361, 45), title=f"Fig. 7{'ab'[k]}: {comp} drift")
    legend_right(axes[1])
    fig.suptitle(f"geometry {mech.geometry.name}: max |X|, |Y| = "
                 f"{np.max(np.abs(origin[..., :2])) * 1000:.3f} mm (paper: within +-10 mm)")
    return fig


@styled
def figure8_stroke_extremes(mech: Mechanism, betas_deg=None) -> Figure:
    """Fig. 8: maximum D and minimum d of each stroke [mm] over a precession cycle, per beta.

    Parameters
    ----------
    mech : Mechanism
        The mechanism whose strokes are evaluated over a precession cycle.
    betas_deg : array-like, optional
        Nutations [deg], the x samples (default 367 samples from 0 to the paper's 36.6).

    Returns
    -------
    Figure
        Panels a (maximum D) and b (minimum d) of the strokes of sliders 2 and 3 [mm] over beta
        [deg], with the paper's +-D_max at 36.6 deg marked; legends below the panels.
    """
    if betas_deg is None:
        betas_deg = np.linspace(0.0, paper.BETA_MAX_DEG, 367)
    D, d = paper.stroke_extremes(mech, np.radians(betas_deg))
    fig = new_figure((10, 4.4))
    axes = fig.subplots(1, 2)
    for k, (ax, vals, label) in enumerate(zip(axes, (D, d), ("maximum D", "minimum d"))):
        ax.plot(betas_deg, vals[:, 0] * 1000, label="slider 2 (P2R2)")
        ax.plot(betas_deg, vals[:, 1] * 1000, "--", label="slider 3 (P3R3)")
        sign = 1 if k == 0 else -1
        ax.plot([paper.BETA_MAX_DEG], [sign * paper.D_MAX_MM], "kx", ms=8,
                label=f"paper: {sign * paper.D_MAX_MM:+.3f} mm at {paper.BETA_MAX_DEG:g} deg")
        ax.set(xlabel="nutation beta [deg]", ylabel=f"{label} of the stroke [mm]",
               title=f"Fig. 8{'ab'[k]}: {label} per beta ({mech.geometry.name})")
        legend_below(ax, ncol=2)
    return fig


@styled
def stroke_convention_sketch(mech: Mechanism, alpha: float = np.radians(120),
                             beta: float = np.radians(25)) -> Figure:
    """Side view (radial plane of slider 2) of the home pose and a tilted pose, with d2 marked.

    Parameters
    ----------
    mech : Mechanism
        The mechanism drawn at home and at (alpha, beta).
    alpha, beta : float
        The tilted attitude: precession and nutation [rad].

    Returns
    -------
    Figure
        Radial coordinate towards P2 [mm] against z [mm], equal aspect; the stroke d2 drawn as a
        labelled arrow along the slider line, the thrust axes as labelled arrows.
    """
    g = mech.geometry
    fig = new_figure((7.5, 5.5))
    ax = fig.add_subplot()
    e = np.array([np.cos(np.radians(120)), np.sin(np.radians(120)), 0.0])  # radial direction of slider 2
    poses = {"home": mech.pose(0.0, 0.0), "tilted": mech.pose(alpha, beta)}

    def rz(x):
        return np.array([x @ e, x[2]]) * 1000  # (radial, z) [mm]

    for (name, p), colour in zip(poses.items(), ("0.55", "C0")):
        S, B, o = rz(p.spherical_joints[1]), rz(p.bulkhead_joints[1]), rz(p.origin)
        ax.plot(*np.c_[B, S], "-o", color=colour, label=f"bar 2 (R2 to S2), {name}")
        ax.plot(*np.c_[S, o], ":", color=colour, label=f"platform, S2 to origin, {name}")
        tip = rz(p.origin + 0.04 * p.axis)
        ax.annotate("", xy=tip, xytext=o, arrowprops=dict(arrowstyle="->", color=colour, lw=1.5))
        ax.annotate(f"thrust axis n, {name}", xy=tip, xytext=(6, 0), textcoords="offset points",
                    fontsize=7, color=colour, va="center")
    d2 = mech.inverse(alpha, beta)[0] * 1000
    b_home, b_tilt = rz(poses["home"].bulkhead_joints[1]), rz(poses["tilted"].bulkhead_joints[1])
    # the stroke: from the home slider joint to the tilted one, beside the slider line
    x_arrow = g.R * 1000 + 12
    ax.annotate("", xy=(x_arrow, b_tilt[1]), xytext=(x_arrow, b_home[1]),
                arrowprops=dict(arrowstyle="->", color="C3", lw=1.5))
    ax.text(x_arrow + 3, 0.5 * (b_home[1] + b_tilt[1]), f"d2 = {d2:.1f} mm", color="C3", fontsize=8,
            va="center")
    ax.axhline(0, color="k", lw=2, label="bulkhead (z = 0)")
    ax.axvline(g.R * 1000, color="k", lw=0.6, ls="--", label="slider P2 line (moves along z)")
    ax.set(xlabel="radial coordinate towards P2 [mm]", ylabel="z [mm]", aspect="equal",
           title=f"stroke convention: d = 0 at home, d > 0 moves the slider joint to -z\n"
                 f"(alpha = {np.degrees(alpha):.0f} deg, beta = {np.degrees(beta):.0f} deg)")
    lo, hi = ax.get_xlim()
    ax.set_xlim(lo, max(hi, x_arrow + 60))
    legend_below(ax, ncol=2)
    return fig

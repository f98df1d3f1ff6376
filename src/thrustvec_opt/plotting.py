"""Matplotlib figures. Axes are labelled in millimetres and degrees (the API itself is SI).

Every function returns the :class:`matplotlib.figure.Figure`; save it with
:func:`thrustvec_opt.fileio.atomic_savefig`.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from . import paper
from .kinematics import Mechanism

__all__ = ["figure6_sweep", "figure7_drift", "figure8_stroke_extremes", "stroke_convention_sketch"]


def figure6_sweep(mech: Mechanism, step_deg: float = 0.1) -> Figure:
    """Fig. 6: nutation beta following precession alpha for the paper's sweep.

    The commanded attitudes are turned into strokes (inverse kinematics) and the strokes back
    into attitudes (forward kinematics), as the paper's ADAMS run did with its model.
    """
    alpha, beta = paper.sweep_attitudes(step_deg=step_deg)
    strokes = mech.inverse(alpha, beta)
    recovered = mech.forward(strokes)
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    ax.plot(np.degrees(alpha), np.degrees(beta), lw=3, color="0.8", label="commanded")
    ax.plot(np.degrees(alpha), np.degrees(recovered.beta), lw=1, color="C0",
            label="recovered from the strokes (forward kinematics)")
    err = np.degrees(np.max(np.abs(recovered.beta - beta)))
    ax.set(xlabel="precession alpha [deg]", ylabel="nutation beta [deg]", xlim=(0, 360),
           title=f"Fig. 6: beta following alpha ({mech.geometry.name}); max |error| = {err:.1e} deg")
    ax.legend(loc="lower center")
    ax.grid(alpha=0.3)
    return fig


def figure7_drift(mech: Mechanism, betas_deg=None) -> Figure:
    """Fig. 7: X and Y drift [mm] of the platform origin over alpha, one curve per beta."""
    if betas_deg is None:
        betas_deg = [*range(0, 36, 5), paper.BETA_MAX_DEG]
    alpha, origin = paper.origin_drift(mech, np.radians(betas_deg))
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2, sharey=True)
    for k, (ax, comp) in enumerate(zip(axes, "XY")):
        for j, b in enumerate(betas_deg):
            ax.plot(np.degrees(alpha), origin[j, :, k] * 1000, label=f"beta = {b:g} deg")
        ax.axhline(paper.DRIFT_LIMIT_MM, color="k", ls="--", lw=0.8)
        ax.axhline(-paper.DRIFT_LIMIT_MM, color="k", ls="--", lw=0.8)
        ax.set(xlabel="precession alpha [deg]", ylabel=f"{comp} drift of the platform origin [mm]", xlim=(0, 360),
               title=f"Fig. 7{'ab'[k]}: {comp} drift (paper: within +-10 mm)")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"geometry {mech.geometry.name}: max |X|, |Y| = "
                 f"{np.max(np.abs(origin[..., :2])) * 1000:.3f} mm")
    return fig


def figure8_stroke_extremes(mech: Mechanism, betas_deg=None) -> Figure:
    """Fig. 8: maximum D and minimum d of each stroke [mm] over a precession cycle, per beta."""
    if betas_deg is None:
        betas_deg = np.linspace(0.0, paper.BETA_MAX_DEG, 367)
    D, d = paper.stroke_extremes(mech, np.radians(betas_deg))
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2)
    for k, (ax, vals, label) in enumerate(zip(axes, (D, d), ("maximum D", "minimum d"))):
        ax.plot(betas_deg, vals[:, 0] * 1000, label="slider 2 (P2R2)")
        ax.plot(betas_deg, vals[:, 1] * 1000, "--", label="slider 3 (P3R3)")
        sign = 1 if k == 0 else -1
        ax.plot([paper.BETA_MAX_DEG], [sign * paper.D_MAX_MM], "kx", ms=8, label="paper: +-80.063 mm")
        ax.set(xlabel="nutation beta [deg]", ylabel=f"{label} of the stroke [mm]",
               title=f"Fig. 8{'ab'[k]}: {label} per beta ({mech.geometry.name})")
        ax.grid(alpha=0.3)
        ax.legend()
    return fig


def stroke_convention_sketch(mech: Mechanism, alpha: float = np.radians(120), beta: float = np.radians(25)) -> Figure:
    """Side view (radial plane of slider 2) of the home pose and a tilted pose, with d2 marked."""
    g = mech.geometry
    fig = Figure(figsize=(6, 5))
    ax = fig.add_subplot()
    e = np.array([np.cos(np.radians(120)), np.sin(np.radians(120)), 0.0])  # radial direction of slider 2
    for p, style, name in ((mech.pose(0.0, 0.0), "0.6", "home"), (mech.pose(alpha, beta), "C0", "tilted")):
        S, B = p.spherical_joints, p.bulkhead_joints
        rad = lambda x: x @ e * 1000  # noqa: E731 - local projection helper
        ax.plot([rad(B[1]), rad(S[1])], [B[1, 2] * 1000, S[1, 2] * 1000], "-o", color=style, label=f"bar 2, {name}")
        ax.plot([rad(S[1]), rad(p.origin)], [S[1, 2] * 1000, p.origin[2] * 1000], ":", color=style)
        ax.annotate("", xy=(rad(p.origin + 0.04 * p.axis), (p.origin[2] + 0.04 * p.axis[2]) * 1000),
                    xytext=(rad(p.origin), p.origin[2] * 1000), arrowprops=dict(arrowstyle="->", color=style))
    d2 = mech.inverse(alpha, beta)[0] * 1000
    ax.axhline(0, color="k", lw=2)
    ax.axvline(g.R * 1000, color="k", lw=0.5, ls="--")
    ax.text(g.R * 1000 - 3, -8, "slider P2 line\n(moves along z)", fontsize=8, ha="right")
    ax.text(5, 3, "bulkhead z = 0", fontsize=8)
    ax.set(xlabel="radial coordinate towards P2 [mm]", ylabel="z [mm]", aspect="equal",
           title=f"stroke convention: d = 0 at home, d > 0 moves the slider joint to -z\n"
                 f"(alpha={np.degrees(alpha):.0f} deg, beta={np.degrees(beta):.0f} deg: d2 = {d2:.2f} mm)")
    ax.legend(fontsize=8, loc="lower left")
    return fig

"""A 3-D drawing of the RS+2PRS mechanism at any attitude (matplotlib mplot3d), in mm.

Everything drawn comes from the kinematics API (:meth:`Mechanism.pose`), the constraint set
(:class:`~thrustvec_opt.analysis.constraints.ConstraintSet`) and the singularity measure; nothing is
recomputed here. Drawn: the bulkhead (a disc at z = 0), the fixed joint R1, the two sliders' rails
over their stroke range with the slider joints R2, R3, the three bars R_i S_i, the platform
triangle S1 S2 S3, the platform bodies (spindle, motor, hub capsules of the device limits), the
propeller axis and an illustrative propeller disc (radius r: the paper gives no propeller size),
and optionally the inscribed cone of reachable thrust directions around home. Bars, sliders or
bodies in a violated constraint are red; a near-singular pose colours the platform orange.

The axes of a 3-D scene are all lengths in mm, so the scene's x, y, z labels carry "[mm]" like
every other axis of the package.
"""
from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from ..analysis.constraints import ConstraintSet, DeviceLimits
from ..analysis.singularity import singularity_measure
from ..kinematics.mechanism import Mechanism
from ..kinematics.pose import Pose
from ..model import attitude
from .style import constraint_label, new_figure, styled

__all__ = ["SceneState", "scene_state", "scene_states", "draw_mechanism", "mechanism_figure",
           "NEAR_SINGULAR_MU", "set_scene_limits"]

#: A pose is flagged near-singular below this singularity measure (twice the default
#: ``DeviceLimits.singularity_margin``).
NEAR_SINGULAR_MU = 0.1
#: A constraint counts as violated below -VIOLATION_TOL (its units: m, rad or 1): on the workspace
#: boundary the active constraint is zero to the root finder's ~1e-13, not exactly.
VIOLATION_TOL = 1e-9
_OK, _BAD, _WARN = "C0", "red", "darkorange"


@dataclasses.dataclass(frozen=True)
class SceneState:
    """What one drawing shows, gathered from the kinematics and constraint APIs (SI).

    The constructor's parameters are the attributes (a frozen record, filled by
    :func:`scene_states`).

    Parameters
    ----------
    pose : Pose
        The pose drawn, a single one (no leading dimensions; lengths [m], angles [rad]).
    violated : tuple of str
        Names of the constraints with g < -:data:`VIOLATION_TOL` there (empty when none is).
    mu : float
        Singularity measure [-] at the pose (0 at a type-2 singularity).
    home : Pose
        The home pose, alpha = beta = 0 (for the rails' home positions and the cone's apex).
    """

    pose: Pose
    violated: tuple
    mu: float
    home: Pose


def _pose_at(pose: Pose, i: int) -> Pose:
    return Pose(**{f.name: np.asarray(getattr(pose, f.name))[i] for f in dataclasses.fields(Pose)})


def scene_states(mech: Mechanism, alpha, beta, constraints: ConstraintSet | None = None) -> list[SceneState]:
    """The :class:`SceneState` of each attitude of a batch (one pose call for all of them).

    Parameters
    ----------
    mech : Mechanism
        The mechanism whose poses, constraints and singularity measure are evaluated.
    alpha, beta : array-like, shape (N,)
        Precession and nutation [rad] (scalars are taken as N = 1); each must be reachable
        (bars closed).
    constraints : ConstraintSet, optional
        Constraints to check (default: :class:`DeviceLimits` defaults for ``mech.geometry``).

    Returns
    -------
    list of SceneState
        One per attitude (N entries, in input order), each with a single pose [m, rad], the
        violated constraints' names, the singularity measure [-] and the home pose.

    Raises
    ------
    WorkspaceError
        An attitude where a bar cannot close (names it).
    """
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    beta = np.atleast_1d(np.asarray(beta, dtype=float))
    cs = constraints if constraints is not None else ConstraintSet(mech.geometry, DeviceLimits())
    poses = mech.pose(alpha, beta)
    g = cs.evaluate(alpha, beta)
    mu = singularity_measure(mech, attitude.euler_to_chart(alpha, beta))
    home = mech.pose(0.0, 0.0)
    names = np.asarray(cs.names, dtype=object)
    return [SceneState(pose=_pose_at(poses, i), violated=tuple(names[g[i] < -VIOLATION_TOL]), mu=float(mu[i]),
                       home=home) for i in range(alpha.size)]


def scene_state(mech: Mechanism, alpha: float, beta: float,
                constraints: ConstraintSet | None = None) -> SceneState:
    """:func:`scene_states` of one attitude.

    Parameters
    ----------
    mech : Mechanism
        The mechanism whose poses, constraints and singularity measure are evaluated.
    alpha, beta : float
        Precession and nutation [rad].
    constraints : ConstraintSet, optional
        As for :func:`scene_states`.

    Returns
    -------
    SceneState
        The pose at (alpha, beta) [m, rad], the constraints violated there, its singularity
        measure [-] and the home pose.

    Raises
    ------
    WorkspaceError
        If a bar cannot close at (alpha, beta).
    """
    return scene_states(mech, [alpha], [beta], constraints)[0]


def _bad_parts(violated) -> dict:
    """Which drawn parts a violated constraint names: bars 1-3, sliders 2-3, bodies by name."""
    bars, sliders, bodies = set(), set(), set()
    for name in violated:
        if m := re.fullmatch(r"(?:assembly_bar|cone_S)(\d)", name):
            bars.add(int(m[1]))
        elif m := re.fullmatch(r"stroke_(?:min|max)_d(\d)", name):
            sliders.add(int(m[1]))
        elif m := re.fullmatch(r"clearance_bar(\d)_bar(\d)", name):
            bars |= {int(m[1]), int(m[2])}
        elif m := re.fullmatch(r"clearance_bar(\d)_(\w+)", name):
            bars.add(int(m[1]))
            bodies.add(m[2])
    return {"bars": bars, "sliders": sliders, "bodies": bodies}


def _circle(centre, e1, e2, radius, n=72):
    t = np.linspace(0.0, 2 * np.pi, n)
    return centre + radius * (np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2))


def draw_mechanism(ax, mech: Mechanism, state: SceneState, *, limits: DeviceLimits | None = None,
                   cone: float | None = None, near_singular: float = NEAR_SINGULAR_MU) -> list:
    """Draw the mechanism of ``state`` into a 3-D axes (coordinates in mm).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The 3-D axes drawn into (artists are added; limits and view are left to the caller, see
        :func:`set_scene_limits`).
    mech : Mechanism
        Its geometry gives the bulkhead size, the stroke range and the platform radius.
    state : SceneState
        From :func:`scene_state`.
    limits : DeviceLimits, optional
        The platform bodies to draw (default :class:`DeviceLimits` defaults).
    cone : float, optional
        Half-angle [rad] of the inscribed cone of thrust directions, drawn around home.
    near_singular : float
        Below this singularity measure [-] the platform is drawn orange.

    Returns
    -------
    list
        Legend handles (proxies) for the parts drawn.
    """
    g = mech.geometry
    p, home = state.pose, state.home
    bodies = (limits or DeviceLimits()).bodies
    mm = 1000.0
    bad = _bad_parts(state.violated)
    handles = []
    # bulkhead: the plane z = 0 holding R1 and the sliders' rails
    disc = _circle(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), 1.2 * g.R) * mm
    ax.add_collection3d(Poly3DCollection([disc], facecolor="0.6", alpha=0.25, edgecolor="0.4", lw=0.5))
    handles.append(Patch(facecolor="0.6", alpha=0.4, edgecolor="0.4", label="bulkhead (z = 0)"))
    B, S = p.bulkhead_joints * mm, p.spherical_joints * mm
    ax.plot(*B[0], "ks", ms=5)
    handles.append(Line2D([], [], color="k", marker="s", ls="", label="fixed joint R1"))
    for i in (1, 2):
        z0 = home.bulkhead_joints[i, 2]
        # d > 0 moves the slider joint towards -z: the rail covers z0 - stroke_max .. z0 - stroke_min
        rail = np.array([[*B[i, :2], (z0 - g.stroke_max) * mm], [*B[i, :2], (z0 - g.stroke_min) * mm]])
        colour = _BAD if (i + 1) in bad["sliders"] else "0.35"
        ax.plot(*rail.T, color=colour, lw=4, alpha=0.45, solid_capstyle="butt")
        ax.plot(*B[i], "o", color=colour, ms=6, mec="k")
    handles.append(Line2D([], [], color="0.35", lw=4, alpha=0.45, label="slider rails (stroke range)"))
    for i in range(3):
        colour = _BAD if (i + 1) in bad["bars"] else _OK
        ax.plot(*np.c_[B[i], S[i]], color=colour, lw=2.5)
    handles.append(Line2D([], [], color=_OK, lw=2.5, label="bars R_i S_i"))
    plat_colour = _WARN if state.mu < near_singular else "0.2"
    tri = S[[0, 1, 2, 0]]
    ax.add_collection3d(Poly3DCollection([S], facecolor=plat_colour, alpha=0.35, edgecolor=plat_colour))
    ax.plot(*tri.T, color=plat_colour, lw=1.2)
    handles.append(Patch(facecolor=plat_colour, alpha=0.5, label="platform S1 S2 S3"
                         + (f" (near-singular, mu = {state.mu:.3f})" if state.mu < near_singular else "")))
    o, rot, n = p.origin * mm, p.rotation, p.axis
    for body in bodies:
        ends = np.array([o + rot @ np.asarray(body.start) * mm, o + rot @ np.asarray(body.end) * mm])
        ax.plot(*ends.T, color=_BAD if body.name in bad["bodies"] else "0.45", lw=max(1.0, body.radius * 400),
                alpha=0.7, solid_capstyle="round")
    handles.append(Line2D([], [], color="0.45", lw=3, alpha=0.7,
                          label="platform bodies (spindle, motor, hub)"))
    # propeller on the far side of the platform, along -n
    reach = max(g.r, 0.5 * g.R) * mm
    hub = o - n * reach
    ax.plot(*np.c_[o + n * 0.3 * reach, hub - n * 0.2 * reach], color="k", lw=1.0, ls="-.")
    e1 = rot[:, 0]
    e2 = np.cross(n, e1)
    prop = _circle(hub, e1, e2, g.r * mm)
    ax.add_collection3d(Poly3DCollection([prop], facecolor="C1", alpha=0.15, edgecolor="C1"))
    handles.append(Line2D([], [], color="k", lw=1.0, ls="-.", label="propeller axis (thrust direction)"))
    handles.append(Patch(facecolor="C1", alpha=0.4, label="propeller disc (radius r, illustrative)"))
    if cone is not None:
        apex = home.origin * mm
        h = 1.3 * reach
        rim = _circle(apex + np.array([0, 0, -h]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]),
                      h * math.tan(cone), n=48)
        ax.add_collection3d(Poly3DCollection([[apex, rim[k], rim[k + 1]] for k in range(len(rim) - 1)],
                                             facecolor="C2", alpha=0.08, edgecolor="none"))
        ax.plot(*rim.T, color="C2", lw=0.8)
        handles.append(Patch(facecolor="C2", alpha=0.3,
                             label=f"inscribed workspace cone ({math.degrees(cone):.1f} deg)"))
    if state.violated:
        handles.append(Line2D([], [], color=_BAD, lw=2.5, label="violated: " + "; ".join(
            constraint_label(v) for v in state.violated[:4]) + (" ..." if len(state.violated) > 4 else "")))
    return handles


def set_scene_limits(ax, mech: Mechanism, zoom: float = 1.0) -> None:
    """Fixed, equal-aspect limits [mm] that hold the mechanism at any attitude (for animations too).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        The 3-D axes: its x, y, z limits [mm], labels and box aspect are set.
    mech : Mechanism
        Its geometry (R, r, bar lengths, stroke range [m]) sizes the box.
    zoom : float
        Magnification of the scene within its axes (matplotlib's ``set_box_aspect`` zoom).
    """
    g = mech.geometry
    half = 1.25 * g.R * 1000
    # the lowest parts: the cone's rim / propeller below the platform, and the rails' lower ends
    z_lo = min(-(max(g.l1, g.l2, g.l3) + max(g.r, 0.5 * g.R) * 1.5), -g.stroke_max) * 1000 - 10.0
    z_hi = max(0.05, -g.stroke_min) * 1000
    ax.set(xlim=(-half, half), ylim=(-half, half), zlim=(z_lo, z_hi),
           xlabel="x [mm]", ylabel="y [mm]", zlabel="z [mm]")
    ax.set_box_aspect((2 * half, 2 * half, z_hi - z_lo), zoom=zoom)


@styled
def mechanism_figure(mech: Mechanism, alpha: float, beta: float, *, limits: DeviceLimits | None = None,
                     cone: float | None = None, elev: float = 18.0, azim: float | None = None) -> Figure:
    """The mechanism at attitude (alpha, beta) [rad], in 3-D, true to the geometry's proportions.

    Parameters
    ----------
    mech : Mechanism
        The mechanism drawn (its geometry's name, strokes and measure are in the title).
    alpha, beta : float
        Precession and nutation [rad].
    limits : DeviceLimits, optional
        Constraints checked and bodies drawn (default: the defaults).
    cone : float, optional
        Half-angle [rad] of the inscribed workspace cone to draw (e.g. ``wb.inscribed_cone``).
    elev, azim : float
        View angles [deg]; by default the view looks across the tilt (azimuth alpha - 90 deg; -62 deg
        at home, beta <= 1e-6 rad), so that the tilt of the platform shows in the picture plane.

    Returns
    -------
    Figure
        One 3-D axes (x, y, z in mm), the legend to its right.

    Raises
    ------
    WorkspaceError
        If a bar cannot close at (alpha, beta).
    """
    limits = limits or DeviceLimits()
    state = scene_state(mech, alpha, beta, ConstraintSet(mech.geometry, limits))
    fig = new_figure((9.0, 6.4))
    ax = fig.add_subplot(projection="3d")
    handles = draw_mechanism(ax, mech, state, limits=limits, cone=cone)
    set_scene_limits(ax, mech)
    if azim is None:
        azim = math.degrees(alpha) - 90.0 if beta > 1e-6 else -62.0
    ax.view_init(elev=elev, azim=azim)
    d2, d3 = state.pose.strokes * 1000
    ax.set_title(f"geometry {mech.geometry.name}: alpha = {math.degrees(alpha):.1f} deg, "
                 f"beta = {math.degrees(beta):.1f} deg\nstrokes d2 = {d2:.1f} mm, d3 = {d3:.1f} mm; "
                 f"singularity measure mu = {state.mu:.3f}")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.05, 0.95), frameon=False)
    return fig

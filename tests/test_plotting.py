"""Every figure kind rendered with Agg: units on the axes, legends clear of the data, the fixes of
issue 15 (human labels, no autoscaled noise, no alpha jump, an error panel), the 3-D drawing's
proportions and highlights, and the animation's bounds and files."""
import ast
import math
import pathlib
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest
from figure_checks import check_figure
from matplotlib.figure import Figure
from PIL import Image

from thrustvec_opt import Geometry, Mechanism, plotting
from thrustvec_opt.analysis import singularity
from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.errors import InputError
from thrustvec_opt.model import attitude
from thrustvec_opt.planning import ActuatorLimits, Planner
from thrustvec_opt.plotting import mechanism3d, style
from thrustvec_opt.plotting.animation import MAX_FRAMES, animation_frames
from thrustvec_opt.util.fileio import OutputPathError

ROOT = pathlib.Path(__file__).resolve().parents[1]
RAD = math.radians


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.table1())


@pytest.fixture(scope="module")
def slew(mech):
    # ruckig direct: ~0.1 s to plan, a real Trajectory with every field the figures read
    planner = Planner(mech, ActuatorLimits.from_mm(50, 200, 2000))
    return planner.point_to_point((RAD(40), RAD(30)), (RAD(220), RAD(30)))


@pytest.fixture(scope="module")
def boundary(mech):
    return workspace_boundary(mech.geometry, resolution=RAD(1.0))


def _legend_texts(fig):
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for leg in legends for t in leg.get_texts()]


# ---------------------------------------------------------------------------- the checks themselves
def test_check_figure_fails_on_a_legend_over_the_data_and_on_a_missing_unit():
    fig = Figure()
    ax = fig.add_subplot()
    x = np.linspace(0, 1, 200)
    ax.plot(x, np.ones_like(x) * 0.5, label="flat line through the middle")
    ax.set(xlabel="time [s]", ylabel="stroke [mm]", ylim=(0, 1))
    ax.legend(loc="center")
    with pytest.raises(AssertionError, match="legend covers"):
        check_figure(fig)
    ax.get_legend().remove()
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
    assert check_figure(fig)["points"] > 0
    ax.set_ylabel("stroke")
    with pytest.raises(AssertionError, match="no unit"):
        check_figure(fig)


def test_check_figure_sees_projected_3d_lines(mech):
    fig = plotting.mechanism_figure(mech, RAD(120), RAD(20))
    ax = fig.axes[0]
    leg = ax.get_legend()
    leg.set_bbox_to_anchor(None)
    leg.set_loc("center")  # over the middle of the scene, where the bars are
    with pytest.raises(AssertionError, match="legend covers"):
        check_figure(fig)


# ---------------------------------------------------------------------------- paper figures
def test_figure6_has_an_error_panel_with_the_forward_kinematics_error(mech):
    fig = plotting.figure6_sweep(mech, step_deg=1.0)
    info = check_figure(fig)
    assert info["axes"] == 2 and info["legends"] == 2
    err_line = fig.axes[1].get_lines()[0]
    err = np.asarray(err_line.get_ydata())
    assert err.size > 300 and 0 < np.max(np.abs(err)) < 1e-6  # forward kinematics to ~1e-10 deg


@pytest.mark.parametrize("make", [plotting.figure7_drift, plotting.figure8_stroke_extremes,
                                  plotting.stroke_convention_sketch])
def test_paper_figures_are_labelled_and_their_legends_clear(mech, make):
    fig = make(mech) if make is not plotting.figure8_stroke_extremes else make(mech, np.linspace(0, 36.6, 40))
    info = check_figure(fig)
    assert info["legends"] >= 1 and info["points"] > 0


def test_figure7_limit_lines_are_in_the_legend(mech):
    fig = plotting.figure7_drift(mech, betas_deg=[0, 20, 36.6])
    assert any("bound +-10 mm" in t for t in _legend_texts(fig))


# ---------------------------------------------------------------------------- workspace, singularity
def test_workspace_figure_uses_human_constraint_names(boundary):
    fig = plotting.workspace_figure(boundary)
    check_figure(fig)
    texts = _legend_texts(fig)
    assert "cone limit at S3" in texts and any(t.startswith("stroke max, slider") for t in texts)
    assert not [t for t in texts if "_" in t], texts  # no code names such as cone_S3 or stroke_min_d2


def test_constraint_labels_cover_every_constraint_name():
    from thrustvec_opt.analysis.constraints import constraint_names

    for name in constraint_names(include_disabled=True):
        assert style.constraint_label(name) != name, name
    assert style.constraint_label("cone_S1+stroke_max_d2") == "cone limit at S1 + stroke max, slider 2"


def test_workspace_figure_is_written_at_the_one_dpi(boundary, tmp_path):
    plotting.plot_workspace(boundary, tmp_path / "w.png")
    assert Image.open(tmp_path / "w.png").info["dpi"][0] == pytest.approx(style.DPI, abs=1)

def test_measure_map_never_changes_the_backend(mech, monkeypatch, tmp_path):
    def refuse(*_a, **_k):
        raise AssertionError("matplotlib.use called by a plotting function")

    monkeypatch.setattr(matplotlib, "use", refuse)
    mmap = singularity.measure_map(mech, n=41)
    fig = plotting.plot_measure_map(mmap, tmp_path / "m.png", stroke_limit=0.08)
    check_figure(fig)
    assert any("80 mm" in t for t in _legend_texts(fig))


# ---------------------------------------------------------------------------- trajectories
def test_trajectory_figure_of_a_real_plan(slew):
    fig = plotting.trajectory_figure(slew)
    info = check_figure(fig)
    assert info["legends"] == 5
    texts = _legend_texts(fig)
    assert any(t.startswith("speed limit") for t in texts) and any(t.startswith("jerk limit") for t in texts)


def _coning_like(n=2001):
    """A coning manoeuvre's shape: constant beta with rounding noise, alpha through 360 -> 0."""
    t = np.linspace(0.0, 4.0, n)
    alpha = np.mod(np.linspace(0.0, 2 * np.pi * 1.25, n), 2 * np.pi)
    beta = RAD(30.0) + 1e-11 * np.sin(37 * t)
    zeros = np.zeros((n, 2))
    lim = (0.05, 0.05)
    return SimpleNamespace(time=t, strokes=zeros, velocity=zeros, acceleration=zeros, jerk=zeros, alpha=alpha,
                           beta=beta, limits=SimpleNamespace(v_max=lim, a_max=(0.2, 0.2), j_max=(2.0, 2.0)),
                           route="coning", duration=4.0, verification=SimpleNamespace(max_ratio=1.0),
                           path_deviation_deg=0.0)


def test_constant_beta_is_not_autoscaled_to_its_noise_and_alpha_does_not_jump():
    fig = plotting.trajectory_figure(_coning_like())
    ax_beta = fig.axes[4]
    lo, hi = ax_beta.get_ylim()
    assert hi - lo >= 2.0 and lo < 30.0 < hi
    ax_alpha = fig.axes[5]
    alpha = np.asarray(ax_alpha.get_lines()[0].get_ydata())
    assert np.nanmax(alpha) > 400  # unwrapped past 360
    assert np.nanmax(np.abs(np.diff(alpha))) < 5.0  # no vertical 360 -> 0 line


def test_alpha_unwrapping_breaks_where_alpha_is_undefined():
    a = np.r_[np.linspace(5.9, 6.3, 5), np.zeros(3), np.linspace(3.0, 3.2, 4)]
    valid = np.r_[np.ones(5, bool), np.zeros(3, bool), np.ones(4, bool)]
    out = style.alpha_deg_unwrapped(a, valid)
    assert np.isnan(out[5:8]).all()
    assert np.all(np.diff(out[:5]) > 0) and 0 <= out[0] < 360 and out[4] > 360
    np.testing.assert_allclose(out[8:], np.degrees(a[8:]))


# ---------------------------------------------------------------------------- the 3-D mechanism
def _segments_3d(ax):
    return [np.asarray(line.get_data_3d()).T for line in ax.get_lines()]


def test_mechanism_drawing_has_the_geometry_s_proportions(mech):
    a, b = RAD(200), RAD(25)
    fig = plotting.mechanism_figure(mech, a, b)
    check_figure(fig)
    pose = mech.pose(a, b)
    g = mech.geometry
    segs = _segments_3d(fig.axes[0])
    # every bar R_i S_i is drawn as a segment of its length l_i [mm], from the pose's own joints
    for i, length in enumerate((g.l1, g.l2, g.l3)):
        want = np.vstack([pose.bulkhead_joints[i], pose.spherical_joints[i]]) * 1000
        match = [s for s in segs if s.shape == (2, 3) and np.allclose(s, want)]
        assert match and math.isclose(np.linalg.norm(match[0][1] - match[0][0]), length * 1000, rel_tol=1e-9)
    # each rail spans the stroke range
    rails = [s for s in segs if s.shape == (2, 3) and np.allclose(s[:, :2], s[0, :2]) and s[0, 2] != s[1, 2]]
    assert any(math.isclose(abs(s[1, 2] - s[0, 2]), (g.stroke_max - g.stroke_min) * 1000) for s in rails)


def test_mechanism_drawing_highlights_violations_and_near_singular_poses(mech):
    fig = plotting.mechanism_figure(mech, RAD(300), RAD(45))
    texts = _legend_texts(fig)
    assert any(t.startswith("violated: cone limit at S2") for t in texts)
    reds = [ln for ln in fig.axes[0].get_lines() if ln.get_color() == "red"]
    assert reds, "the bar at the violated cone limit is drawn red"
    home = plotting.mechanism_figure(mech, 0.0, 0.0)
    assert not [t for t in _legend_texts(home) if t.startswith("violated")]
    # alpha = 180, beta = 41 deg: mu = 0.04, next to a type-2 singular curve
    mu = float(singularity.singularity_measure(mech, attitude.euler_to_chart(np.pi, RAD(41))))
    assert mu < mechanism3d.NEAR_SINGULAR_MU
    near = plotting.mechanism_figure(mech, np.pi, RAD(41))
    assert any("near-singular" in t for t in _legend_texts(near))


def test_mechanism_drawing_refuses_an_attitude_where_a_bar_cannot_close(mech):
    from thrustvec_opt.errors import WorkspaceError

    with pytest.raises(WorkspaceError):
        plotting.mechanism_figure(mech, 0.0, RAD(85))


# ---------------------------------------------------------------------------- animation
def test_frames_are_bounded_and_evenly_spaced():
    idx = animation_frames(2001, 5)
    np.testing.assert_array_equal(idx, [0, 500, 1000, 1500, 2000])
    assert animation_frames(3, 10).tolist() == [0, 1, 2]
    for bad in (1, MAX_FRAMES + 1, 2.5, True):
        with pytest.raises(InputError, match="frames"):
            animation_frames(100, bad)


def test_animation_gif_is_written_atomically_with_the_frames_asked(mech, slew, boundary, tmp_path):
    out = plotting.animate_trajectory(slew, mech, tmp_path / "m.gif", frames=3, dpi=40,
                                      cone=boundary.inscribed_cone, progress=False)
    im = Image.open(out)
    assert im.n_frames == 3 and im.size == (500, 264)  # 12.5 x 6.6 inch at 40 dpi
    frames = []
    for k in range(3):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[2]).sum() > 0  # the mechanism moved
    assert [p.name for p in tmp_path.iterdir()] == ["m.gif"]


def test_animation_refuses_bad_targets_before_drawing(mech, slew, tmp_path):
    with pytest.raises(OutputPathError, match=r"\.gif or \.mp4"):
        plotting.animate_trajectory(slew, mech, tmp_path / "m.avi")
    if not matplotlib.animation.writers.is_available("ffmpeg"):
        with pytest.raises(OutputPathError, match="ffmpeg"):
            plotting.animate_trajectory(slew, mech, tmp_path / "m.mp4")
    with pytest.raises(InputError, match="dpi"):
        plotting.animate_trajectory(slew, mech, tmp_path / "m.gif", dpi=1000)
    assert list(tmp_path.iterdir()) == []


def test_manoeuvre_still_is_labelled(mech, slew, boundary):
    fig = plotting.manoeuvre_figure(slew, mech, 0.5, cone=boundary.inscribed_cone)
    info = check_figure(fig)
    assert info["axes"] == 4 and info["legends"] == 4


# ---------------------------------------------------------------------------- one importer of matplotlib
def test_only_the_plotting_package_imports_matplotlib():
    # statics.py and sensitivity.py keep their own figures until they move into plotting/
    allowed = {"statics.py", "sensitivity.py"}
    offenders = []
    for path in (ROOT / "src" / "thrustvec_opt").rglob("*.py"):
        rel = path.relative_to(ROOT / "src" / "thrustvec_opt")
        if rel.parts[0] == "plotting" or rel.name in allowed:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n == "matplotlib" or n.startswith("matplotlib.") or n == "mpl_toolkits" for n in names):
                offenders.append(str(rel))
    assert offenders == []


# ---------------------------------------------------------------------------- tolerance and force figures
def test_tolerance_and_force_figures_have_units_and_clear_legends():
    from thrustvec_opt.dynamics import statics
    from thrustvec_opt.studies import sensitivity

    a, b = np.meshgrid(np.radians(np.arange(0, 360, 30.0)), np.radians([5.0, 20.0, 36.6]))
    eb = sensitivity.error_budget(Geometry.paper(), a, b, sensitivity.PLAUSIBLE_TOLERANCES)
    assert check_figure(plotting.error_budget_figure(eb))["axes"] >= 2  # two polar maps
    assert check_figure(plotting.contributions_figure(eb))["legends"] == 1  # bars: no line points
    fm = statics.force_map(Geometry.paper(), thrust=50.0, n_alpha=13, n_beta=4)
    assert check_figure(plotting.force_map_figure(fm, title="paper, 50 N"))["axes"] >= 2
    t = np.linspace(0.0, 1.0, 50)
    f = np.stack([np.sin(6 * t), np.cos(6 * t)], axis=-1) * 10.0
    seen = check_figure(plotting.force_history_figure(t, f, limit=12.0))
    assert seen["legends"] == 1 and seen["points"] > 0

"""plotting/vehicle.py: the panels of a vehicle run (labels, units, the run's data in deg/mm) and
its animation."""
from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from thrustvec_opt import Mechanism
from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.dynamics.forces import actuator_forces_chart
from thrustvec_opt.dynamics.loads import Payload, PropellerLoad
from thrustvec_opt.errors import InputError
from thrustvec_opt.plotting.vehicle import (
    VEHICLE_PANELS,
    animate_vehicle,
    hull_outline,
    run_actuator_forces,
    thrust_tilt_deg,
    vehicle_figure,
)
from thrustvec_opt.util.fileio import OutputPathError
from thrustvec_opt.vehicle import Vehicle
from thrustvec_opt.vehicle.simulate import simulate


@pytest.fixture(scope="module")
def mech():
    return Mechanism()


@pytest.fixture(scope="module")
def run(mech):
    s = math.sin(math.radians(10))
    # a moving command (strokes change with time) so that strokes and forces vary
    d0, d1 = mech.inverse_chart([0.0, 0.0]), mech.inverse_chart([0.0, s])

    def strokes(t):
        w = np.clip(np.asarray(t) / 2.0, 0.0, 1.0)[:, None]
        return d0 + (d1 - d0) * (3 * w**2 - 2 * w**3)

    return simulate(Vehicle.remus100(), mech, strokes, 8.0, dt=0.05, check_step=False)


@pytest.fixture(scope="module")
def boundary(mech):
    return workspace_boundary(mech, resolution=math.radians(3.0))


@pytest.fixture(scope="module")
def figure(run, mech, boundary):
    return vehicle_figure(run, mech, boundary, title="10 deg tilt")


def _axes(fig):
    return {ax.get_label(): ax for ax in fig.axes if ax.get_label() in VEHICLE_PANELS}


def _line(ax, label):
    return next(line for line in ax.get_lines() if line.get_label() == label)


def test_panels_labels_and_units(figure):
    ax = _axes(figure)
    assert set(ax) == set(VEHICLE_PANELS)
    units = {"top view": ("east y [m]", "north x [m]"), "side view": ("north x [m]", "depth z [m]"),
             "thrust direction": ("tilt beta cos(alpha) [deg]", "tilt beta sin(alpha) [deg]"),
             "attitude": ("time [s]", "angle [deg]"), "depth": ("time [s]", "depth z [m]"),
             "speed": ("time [s]", "speed [m/s]"), "strokes": ("time [s]", "stroke [mm]"),
             "forces": ("time [s]", "force [N]")}
    for name, (x, y) in units.items():
        assert (ax[name].get_xlabel(), ax[name].get_ylabel()) == (x, y), name
    assert ax["top view"].get_aspect() == 1.0 and ax["thrust direction"].get_aspect() == 1.0
    for name in ("side view", "depth"):   # depth downwards
        lo, hi = ax[name].get_ylim()
        assert lo > hi
    assert figure.get_suptitle() == "10 deg tilt"


def test_plotted_data_are_the_run_in_deg_and_mm(figure, run, boundary, mech):
    ax = _axes(figure)
    top = _line(ax["top view"], "simulated")
    assert np.array_equal(top.get_xdata(), run.eta[:, 1]) and np.array_equal(top.get_ydata(), run.eta[:, 0])
    side = _line(ax["side view"], "simulated")
    assert np.array_equal(side.get_ydata(), run.eta[:, 2])
    assert np.allclose(_line(ax["attitude"], "heading psi").get_ydata(), np.degrees(run.eta[:, 5]))
    assert np.allclose(_line(ax["attitude"], "pitch theta").get_ydata(), np.degrees(run.eta[:, 4]))
    assert np.allclose(_line(ax["speed"], "simulated").get_ydata(), np.linalg.norm(run.nu[:, :3], axis=1))
    for k in range(2):
        assert np.allclose(_line(ax["strokes"], f"d{k + 2}").get_ydata(), run.strokes[:, k] * 1000)
    # the thrust direction: tilt beta (cos alpha, sin alpha) [deg]; the last at beta = 10 deg, alpha = 90 deg
    q = _line(ax["thrust direction"], "thrust direction (run)").get_xydata()
    assert np.allclose(q, thrust_tilt_deg(run.chart))
    assert np.allclose(q[-1], [0.0, 10.0], atol=1e-6)
    b = _line(ax["thrust direction"], "workspace boundary").get_xydata()
    r = np.hypot(b[:-1, 0], b[:-1, 1])
    assert np.allclose(r, np.degrees(boundary.beta_max))
    f = run_actuator_forces(mech, run)
    assert np.allclose(_line(ax["forces"], "f2").get_ydata(), f[:, 0])


def test_forces_affine_in_thrust(run, mech):
    f = run_actuator_forces(mech, run)
    i = len(run.t) - 1           # at rest on the strokes: the statics with that sample's thrust
    T = float(np.linalg.norm(run.thrust[i]))
    direct = actuator_forces_chart(mech, Payload(), PropellerLoad(thrust=T), run.chart[i])
    assert np.allclose(f[i], direct[0], rtol=1e-9, atol=1e-9)
    assert np.all(np.isfinite(f)) and np.ptp(f[:, 0]) > 0.1


def test_plan_is_drawn_dashed(run, mech, boundary):
    class Plan:   # the ManoeuvrePlan attributes the figure reads
        times = run.t[::10]
        states = np.column_stack([run.eta[::10], run.nu[::10]])
        chart = run.chart[::10]

    fig = vehicle_figure(run, mech, boundary, plan=Plan())
    ax = _axes(fig)
    planned = _line(ax["top view"], "planned (OCP)")
    assert planned.get_linestyle() == "--" and np.array_equal(planned.get_ydata(), run.eta[::10, 0])
    assert _line(ax["thrust direction"], "planned (OCP)").get_xydata().shape == (len(Plan.times), 2)


def test_animation_gif(run, tmp_path):
    out = animate_vehicle(run, tmp_path / "v.gif", frames=5, dpi=40)
    with Image.open(out) as im:
        assert im.n_frames == 5
    with pytest.raises(OutputPathError, match=r"\.gif"):
        animate_vehicle(run, tmp_path / "v.mp4", frames=5)
    with pytest.raises(InputError, match="frames"):
        animate_vehicle(run, tmp_path / "w.gif", frames=1)
    assert not (tmp_path / "w.gif").exists()


def test_hull_outline():
    h = hull_outline(1.6, 0.19)
    assert h[:, 0].min() == pytest.approx(-0.8) and h[:, 0].max() == pytest.approx(0.8)
    assert h[:, 1].max() == pytest.approx(0.095)
    with pytest.raises(InputError):
        hull_outline(0.1, 0.19)

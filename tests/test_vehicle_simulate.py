"""The vehicle simulation (issue 27, section 2): the physical checks.

Every expected value is computed independently (``tests/oracles/vehicle_physics.py``): a scalar
root find of the thrust-drag balance, a finite-difference linearisation of the CasADi model
solved for its steady turn, energy and momentum integrals, the mirror image of a run. The
scenarios and tolerances are defined once in ``tests/vehicle_checks.py``, which docs/vehicle.md
quotes (``docs/make_vehicle_checks.py``); these tests assert on its measurements.
"""
from __future__ import annotations

import dataclasses
import math
import time
import warnings

import numpy as np
import pytest
import vehicle_checks
from oracles.vehicle_physics import straight_speed
from vehicle_checks import TOL

from thrustvec_opt.errors import CompiledFallbackWarning, ConvergenceError, InputError, InputTypeError, ShapeError
from thrustvec_opt.native import toolchain
from thrustvec_opt.native.toolchain import find_compiler
from thrustvec_opt.vehicle import Thruster, rk4
from thrustvec_opt.vehicle.simulate import simulate


@pytest.fixture(scope="module")
def remus():
    return vehicle_checks.remus()


@pytest.fixture(scope="module")
def mech():
    return vehicle_checks.device()


@pytest.fixture(scope="module")
def quiet():
    """No shaft torque and no rotor inertia: the model is mirror-symmetric in y."""
    return vehicle_checks.quiet()


def test_straight_line_speed():
    m = vehicle_checks.straight_line()
    assert m["rel_diff"] < TOL["speed_rel"]
    assert m["track"] < TOL["straight_track"]
    assert m["pitch"] < TOL["straight_pitch"]               # pitch transient settled
    assert 2.4 < m["reference"] < 2.7                      # remus100.m: ~2.5 m/s at 1525 rpm
    print(f"\nstraight-line speed at n_max: {m['speed']:.6f} m/s (root find {m['reference']:.6f} m/s)")


def test_mirrored_commands_mirror_track():
    m = vehicle_checks.mirror()
    assert m["eta"] < TOL["mirror_eta"] and m["nu"] < TOL["mirror_nu"]
    assert abs(m["heading_deg"]) > math.degrees(0.3)        # it did turn


def test_turning_circle_matches_linear_model():
    m = vehicle_checks.linear_model()
    for steady, signs, d_rel in zip(m["steady"], m["signs"], m["diameter_rel"]):
        assert steady < TOL["steady"]
        assert signs == (1, 1)                              # thrust to -y_b at the stern: starboard
        assert d_rel < TOL["linear_diameter"]               # diameter over ground 2 U / |r|
    # stated tolerance: yaw rate within 1 % at 0.005 deg; the difference is the quadratic
    # cross-flow drag (no linear part), so it doubles with the tilt: the linear range of this
    # hull is small (at 10 deg the turn is about 3x wider)
    assert m["yaw_rel"][0] < TOL["linear_yaw"]
    lo, hi = TOL["linear_doubling"]
    assert lo < m["doubling"] < hi
    assert m["wide"] > 2


def test_turning_circle_at_10_degrees():
    m = vehicle_checks.turning_circle()
    # the track's own extent agrees with 2 U / r once steady
    assert m["extent_rel"] < TOL["circle_extent"]
    print(f"\nturning diameter at 10 deg tilt: {m['diameter']:.3f} m ({m['lengths']:.2f} L), "
          f"yaw rate {m['yaw_rate_deg']:.3f} deg/s, speed {m['speed']:.4f} m/s")


@pytest.mark.parametrize("munk", [True, False])
def test_energy_and_momentum_without_damping(munk):
    m = vehicle_checks.conservation(munk)
    assert m["no_thrust"]
    assert m["energy"] < TOL["energy"]
    if munk:   # the ideal-fluid (Kirchhoff) model: impulse conserved
        assert m["impulse"] < TOL["impulse"]
        assert m["angular_impulse"] < TOL["angular_impulse"]


def test_step_halving_and_timing(remus, mech):
    d = mech.inverse_chart([0.0, math.sin(math.radians(10))])
    simulate(remus, mech, d, 1.0)   # builds (cached)
    t0 = time.perf_counter()
    simulate(remus, mech, d, 60.0, check_step=False)
    plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate(remus, mech, d, 60.0)
    checked = time.perf_counter() - t0
    m = vehicle_checks.step_halving()
    assert m["samples"] == 6001 and m["end"] == pytest.approx(60.0)
    assert 0 < m["step_error"] < TOL["step_error"]
    print(f"\nsimulate 60 s @ 100 Hz: {plain:.3f} s (with the dt/2 check {checked:.3f} s); "
          f"step error {m['step_error']:.3g}")
    assert plain < 1.0   # generous for a loaded CI machine (the benchmark measures the speed)
    # halving the step again: RK4 error falls ~16x
    lo, hi = TOL["halving_ratio"]
    assert lo < m["ratio"] < hi
    with pytest.raises(ConvergenceError) as info:
        simulate(remus, mech, d, 5.0, dt=0.2, step_tol=1e-9)
    assert info.value.residual > 1e-9


def test_trajectory_commands(remus, mech, tmp_path):
    from thrustvec_opt.planning import ActuatorLimits, Planner
    traj = Planner(mech, ActuatorLimits(v_max=0.05, a_max=0.5, j_max=10.0)).point_to_point(
        (0.0, 0.0), (0.5, math.radians(8)))
    run = simulate(remus, mech, traj, traj.duration + 2.0)
    k = np.searchsorted(run.t, traj.time[-1] * 0.5)
    j = np.searchsorted(traj.time, run.t[k])
    assert np.allclose(run.strokes[np.searchsorted(run.t, traj.time[-1])], traj.strokes[-1], atol=1e-9)
    assert np.allclose(run.chart[-1], traj.chart[-1], atol=1e-7)
    assert np.abs(run.strokes[k] - traj.strokes[j]).max() < 1e-3
    p = run.to_csv(tmp_path / "run.csv")
    data = np.loadtxt(p, delimiter=",", skiprows=3)
    assert data.shape == (len(run.t), 21) and np.allclose(data[:, 1:7], run.eta)
    z = np.load(run.to_npz(tmp_path / "run.npz"))
    assert np.allclose(z["nu"], run.nu) and float(z["step_error"]) == run.step_error


def test_rpm_ramp_and_current(remus, mech):
    d = mech.inverse_chart([0.0, 0.0])
    x0 = np.zeros(13)
    run = simulate(remus, mech, d, 5.0, rpm=600.0, x0=x0)
    rate = Thruster().ndot_max * 60
    assert run.rpm[100] == pytest.approx(min(rate * 1.0, 600.0))
    assert run.rpm[-1] == pytest.approx(600.0)
    # at rest in the water, a current carries the vehicle along
    drift = simulate(remus, mech, d, 10.0, rpm=0.0, current=(0.2, 0.0, 0.0), x0=np.r_[np.zeros(6), 0.2, 0, 0, 0, 0, 0])
    assert drift.eta[-1, 0] == pytest.approx(2.0, rel=1e-9)


def test_rpm_profile_equals_the_same_ramp_as_a_command(remus, mech):
    # the ramp to 600 rpm from rest, given as a profile, is the constant command's own ramp
    d = mech.inverse_chart([0.05, 0.1])
    rate = Thruster().ndot_max * 60
    command = simulate(remus, mech, d, 5.0, rpm=600.0, x0=np.zeros(13))
    profile = simulate(remus, mech, d, 5.0, rpm=lambda t: np.minimum(rate * t, 600.0), x0=np.zeros(13))
    np.testing.assert_allclose(profile.rpm, command.rpm, rtol=0, atol=1e-9)
    np.testing.assert_allclose(profile.eta, command.eta, rtol=0, atol=1e-9)


def test_rpm_profile_followed_and_checked(remus, mech):
    d = mech.inverse_chart([0.0, 0.0])
    n_max = Thruster().n_max * 60
    # a slow sine about 80 % of n_max, its rate well below ndot_max: followed at the steps
    run = simulate(remus, mech, d, 4.0, rpm=lambda t: 0.8 * n_max + 50.0 * np.sin(t))
    np.testing.assert_allclose(run.rpm, 0.8 * n_max + 50.0 * np.sin(run.t), atol=1e-9)
    with pytest.raises(InputError, match="ndot_max"):
        simulate(remus, mech, d, 0.2, rpm=lambda t: 0.5 * n_max + 2000.0 * t)
    with pytest.raises(InputError, match="n_max"):
        simulate(remus, mech, d, 2.0, rpm=lambda t: 1.5 * n_max + 0 * t)
    with pytest.raises(InputError, match="t = 0"):
        simulate(remus, mech, d, 2.0, rpm=lambda t: 0.5 * n_max + 0 * t, x0=np.zeros(13))


@pytest.mark.parametrize("kw, err", [
    (dict(duration=-1.0), InputError), (dict(duration="5"), InputTypeError), (dict(dt=0.0), InputError),
    (dict(rpm=5000.0), InputError), (dict(current=(0, 0)), InputError), (dict(x0=np.zeros(5)), ShapeError),
    (dict(fins=(0.5, 0.0)), InputError), (dict(commands=np.zeros(3)), ShapeError),
    (dict(commands="up"), InputTypeError), (dict(vehicle="remus"), InputTypeError),
])
def test_simulate_refuses(remus, mech, kw, err):
    args = dict(vehicle=remus, device=mech, commands=mech.inverse_chart([0.0, 0.0]), duration=1.0)
    args.update(kw)
    with pytest.raises(err) as info:
        simulate(args.pop("vehicle"), args.pop("device"), args.pop("commands"), args.pop("duration"), **args)
    assert isinstance(info.value, ValueError)


def test_too_large_is_refused(remus, mech):
    from thrustvec_opt.errors import ResourceLimitError
    with pytest.raises(ResourceLimitError):
        simulate(remus, mech, mech.inverse_chart([0.0, 0.0]), 4.0e5, dt=1e-5)


def test_interrupt_stops_between_chunks(remus, mech, monkeypatch):
    # a signal on record (as the CLI's handlers leave it when a library swallowed the
    # KeyboardInterrupt) stops the run at the next chunk, with nothing returned
    import signal

    from thrustvec_opt.util import interrupt
    monkeypatch.setattr(interrupt, "received", [signal.SIGINT])
    with pytest.raises(KeyboardInterrupt):
        simulate(remus, mech, mech.inverse_chart([0.0, 0.0]), 1.0, check_step=False)


# ----------------------------------------------------------------------------- the compiled roll
needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc/clang, $CC or $THRUSTVEC_CC)")


def _vm_run(monkeypatch, *args, **kwargs):
    """simulate without a compiler (THRUSTVEC_CC=none): the CasADi VM, after one warning."""
    monkeypatch.setenv("THRUSTVEC_CC", "none")
    monkeypatch.setattr(toolchain, "_warned", False)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        run = simulate(*args, **kwargs)
        again = simulate(*args, **kwargs)
    msgs = [w for w in rec if issubclass(w.category, CompiledFallbackWarning)]
    assert len(msgs) == 1 and "no C compiler" in str(msgs[0].message)
    monkeypatch.delenv("THRUSTVEC_CC")
    return run, again


@needs_cc
def test_compiled_roll_equals_the_vm(remus, mech, monkeypatch):
    # a turn with fins, a current and an rpm ramp over three chunks (6000 steps + the dt/2 run):
    # the compiled step runs CasADi's operations in the VM's order, so the same numbers
    # (measured bit-identical; stated tolerance 1e-12 relative)
    d = mech.inverse_chart([0.0, math.sin(math.radians(10))])
    kw = dict(fins=(0.1, -0.05), current=(0.1, 0.2, 0.0), rpm=1200.0, x0=np.zeros(12))
    c = simulate(remus, mech, d, 60.0, **kw)
    vm, again = _vm_run(monkeypatch, remus, mech, d, 60.0, **kw)
    assert "compiled C" in c.notes[1] and "CasADi VM" in vm.notes[1]
    for f in ("eta", "nu", "rpm", "thrust", "chart"):
        x, y = getattr(c, f), getattr(vm, f)
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(y)), f
        np.testing.assert_array_equal(getattr(again, f), y)
    assert c.step_error == pytest.approx(vm.step_error, rel=1e-12)


def test_vm_fallback_passes_the_physical_check(remus, mech, quiet, monkeypatch):
    # the fallback alone (also where there is no compiler): the straight-line speed
    run, _ = _vm_run(monkeypatch, remus, mech, mech.inverse_chart([0.0, 0.0]), 60.0, thruster=quiet,
                     check_step=False)
    assert "CasADi VM" in run.notes[1]
    assert run.nu[-1, 0] == pytest.approx(straight_speed(remus, quiet), rel=1e-6)


@needs_cc
def test_roll_library_cached_per_vehicle(remus, tmp_path):
    th = Thruster.for_vehicle(remus)
    lib = rk4.roll_library(remus, th, None, cache_dir=tmp_path)
    assert lib is not None and rk4.roll_library(remus, th, None, cache_dir=tmp_path) is lib
    assert len(list(tmp_path.rglob("thrustvec_rk4_*.so"))) == 1
    # another hull is other numbers in the code: another library; the step is an input
    heavier = dataclasses.replace(remus, mass=remus.mass * 1.01)
    other = rk4.roll_library(heavier, Thruster.for_vehicle(heavier), None, cache_dir=tmp_path)
    assert other is not None and other is not lib
    assert len(list(tmp_path.rglob("thrustvec_rk4_*.so"))) == 2
    x0, W = np.r_[np.zeros(12), 20.0], np.zeros((3, 10, 7))
    for h in (0.01, 0.005):
        np.testing.assert_array_equal(rk4.roll(remus, th, None, h, x0, W, np.zeros(3), library=lib),
                                      rk4.roll(remus, th, None, h, x0, W, np.zeros(3), library=None))


def test_interrupt_stops_the_vm_roll(remus, mech, monkeypatch):
    import signal

    from thrustvec_opt.util import interrupt
    monkeypatch.setenv("THRUSTVEC_CC", "none")
    monkeypatch.setattr(toolchain, "_warned", True)
    monkeypatch.setattr(interrupt, "received", [signal.SIGINT])
    with pytest.raises(KeyboardInterrupt):
        simulate(remus, mech, mech.inverse_chart([0.0, 0.0]), 1.0, check_step=False)

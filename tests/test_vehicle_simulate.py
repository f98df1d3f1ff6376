"""The vehicle simulation (issue 27, section 2): the physical checks.

Every expected value is computed here independently: a scalar root find of the thrust-drag
balance, a finite-difference linearisation of the CasADi model solved for its steady turn,
energy and momentum integrals, the mirror image of a run.
"""
from __future__ import annotations

import dataclasses
import math
import time
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

from thrustvec_opt import Mechanism
from thrustvec_opt.errors import CompiledFallbackWarning, ConvergenceError, InputError, InputTypeError, ShapeError
from thrustvec_opt.native import toolchain
from thrustvec_opt.native.toolchain import find_compiler
from thrustvec_opt.vehicle import Thruster, Vehicle, auv_system, rk4
from thrustvec_opt.vehicle.simulate import VehicleRun, simulate


@pytest.fixture(scope="module")
def remus():
    return Vehicle.remus100()


@pytest.fixture(scope="module")
def mech():
    return Mechanism()


@pytest.fixture(scope="module")
def quiet(remus):
    """No shaft torque and no rotor inertia: the model is mirror-symmetric in y."""
    return dataclasses.replace(Thruster.for_vehicle(remus), torque_factor=0.0, rotor_inertia=0.0)


def straight_speed(v: Vehicle, th: Thruster) -> float:
    """U with (1 - t) T(U) = X_drag(U) from the published coefficients (remus100.m)."""
    rho, D, n = v.rho, th.diameter, th.n_max
    b = v.diameter / 2
    S = 0.7 * v.length * v.diameter
    cd0 = 0.42 * math.pi * b * b / S

    slope = (0.1798 - 0.4566) / 0.6632

    def thrust(U):
        J = 0.944 * U / (n * D)
        # the published line up to J_max, the documented exponential continuation beyond
        kt = 0.4566 + slope * J if J <= 0.6632 else 0.1798 * math.exp(slope * (J - 0.6632) / 0.1798)
        return rho * n * n * D**4 * kt

    m11 = v.mass + np.asarray(v.added_mass)[0, 0]

    def drag(U):
        return 0.5 * rho * S * cd0 * U * U + m11 / 20.0 * math.exp(-3 * U) * U

    return brentq(lambda U: 0.9 * thrust(U) - drag(U), 0.1, 3.5, xtol=1e-14)


def test_straight_line_speed(remus, mech, quiet):
    run = simulate(remus, mech, mech.inverse_chart([0.0, 0.0]), 60.0, thruster=quiet)
    U = straight_speed(remus, quiet)
    assert run.nu[-1, 0] == pytest.approx(U, rel=1e-6)
    assert np.max(np.abs(run.eta[:, 1])) < 1e-9 and np.max(np.abs(run.eta[:, 5])) < 1e-9
    assert abs(run.eta[-1, 4]) < 1e-6                      # pitch transient settled
    assert 2.4 < U < 2.7                                   # remus100.m: ~2.5 m/s at 1525 rpm
    print(f"\nstraight-line speed at n_max: {run.nu[-1, 0]:.6f} m/s (root find {U:.6f} m/s)")


def test_mirrored_commands_mirror_track(remus, mech, quiet):
    s = math.sin(math.radians(5))
    u0 = np.array([0.3 * s, s])
    d = mech.inverse_chart(u0)
    dm = mech.inverse_chart(u0 * [1, -1])
    a = simulate(remus, mech, lambda t: np.tile(d, (len(t), 1)), 20.0, thruster=quiet)   # a callable
    b = simulate(remus, mech, dm, 20.0, thruster=quiet)
    flip = np.array([1, -1, 1, -1, 1, -1])
    assert np.allclose(b.eta, a.eta * flip, atol=1e-7)
    assert np.allclose(b.nu, a.nu * flip, atol=1e-8)
    assert abs(a.eta[-1, 5]) > 0.3                          # it did turn


def steady_turn_linear(remus, th, x0, uy):
    """Steady yaw rate of the model linearised (central differences) about straight motion."""
    f = auv_system(remus, th)

    def F(x, u):
        return np.asarray(f(x, [0, u], [0, 0], 0, [0, 0], [0, 0, 0]), float).ravel()

    idx = [3, 4, 6, 7, 8, 9, 10, 11]                        # phi, theta, u ... r
    h = 1e-6
    A = np.zeros((8, 8))
    for j, c in enumerate(idx):
        e = np.zeros(13)
        e[c] = h
        A[:, j] = (F(x0 + e, 0) - F(x0 - e, 0))[idx] / (2 * h)
    B = (F(x0, h) - F(x0, -h))[idx] / (2 * h)
    assert np.all(np.linalg.eigvals(A).real < 0)            # straight motion is stable
    return np.linalg.solve(A, -B * uy)[7]


def test_turning_circle_matches_linear_model(remus, mech, quiet):
    start = simulate(remus, mech, mech.inverse_chart([0.0, 0.0]), 60.0, thruster=quiet, check_step=False)
    x0 = np.concatenate([start.eta[-1], start.nu[-1], [quiet.n_max]])
    x0[:6] = 0
    U = x0[6]
    errors = []
    for deg in (0.005, 0.01):
        uy = math.sin(math.radians(deg))
        r_lin = steady_turn_linear(remus, quiet, x0, uy)
        run = simulate(remus, mech, mech.inverse_chart([0.0, uy]), 60.0, thruster=quiet, x0=x0)
        r = run.nu[-1, 5]
        assert abs(run.nu[-1, 5] - run.nu[-500, 5]) < 1e-4 * abs(r)      # steady
        assert np.sign(r) == np.sign(r_lin) == 1                        # thrust to -y_b at the stern: starboard
        errors.append(abs(r / r_lin - 1))
        # diameter over ground 2 U / |r| against the linear model's
        assert 2 * np.linalg.norm(run.nu[-1, :3]) / abs(r) == pytest.approx(2 * U / abs(r_lin), rel=0.01)
    # stated tolerance: yaw rate within 1 % at 0.005 deg (measured 0.39 %); the difference is
    # the quadratic cross-flow drag (no linear part), so it doubles with the tilt: the linear
    # range of this hull is small (0.8 % per 0.01 deg; at 10 deg the turn is 3x wider)
    assert errors[0] < 0.01
    assert 1.6 < errors[1] / errors[0] < 2.4


def test_turning_circle_at_10_degrees(remus, mech):
    run = simulate(remus, mech, mech.inverse_chart([0.0, math.sin(math.radians(10))]), 120.0)
    U, r = np.linalg.norm(run.nu[-1, :3]), run.nu[-1, 5]
    diameter = 2 * U / abs(r)
    # the track's own extent agrees with 2 U / r once steady
    tail = run.eta[run.t > 60.0]
    extent = max(np.ptp(tail[:, 0]), np.ptp(tail[:, 1]))
    assert extent == pytest.approx(diameter, rel=0.02)
    print(f"\nturning diameter at 10 deg tilt: {diameter:.3f} m ({diameter / 1.6:.2f} L), "
          f"yaw rate {math.degrees(r):.3f} deg/s, speed {U:.4f} m/s")


def _momentum(v: Vehicle, run: VehicleRun):
    """Linear impulse (NED) and its vertical angular impulse about the NED origin."""
    M = v.mass_matrix
    out_p, out_h = [], []
    for eta, nu in zip(run.eta, run.nu, strict=True):
        f, t, s = eta[3:]
        cf, sf, ct, st, cp, sp = math.cos(f), math.sin(f), math.cos(t), math.sin(t), math.cos(s), math.sin(s)
        R = np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                      [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf], [-st, ct * sf, ct * cf]])
        imp = M @ nu
        p = R @ imp[:3]
        h = R @ imp[3:] + np.cross(eta[:3], p)
        out_p.append(p)
        out_h.append(h[2])
    return np.array(out_p), np.array(out_h)


@pytest.mark.parametrize("munk", [True, False])
def test_energy_and_momentum_without_damping(remus, mech, munk):
    v = dataclasses.replace(remus, damping=False, munk_moments=munk)
    x0 = np.zeros(13)
    x0[3:6] = [0.2, -0.1, 0.4]
    x0[6:12] = [1.0, 0.3, -0.2, 0.5, -0.3, 0.4]
    run = simulate(v, mech, mech.inverse_chart([0.0, 0.0]), 10.0, rpm=0.0, x0=x0, dt=0.005)
    assert np.all(run.rpm == 0) and np.all(run.thrust == 0)
    E = v.energy(np.column_stack([run.eta, run.nu]))
    assert np.max(np.abs(E - E[0])) < 1e-7 * abs(E[0])
    if munk:   # the ideal-fluid (Kirchhoff) model: impulse conserved
        p, hz = _momentum(v, run)
        assert np.max(np.abs(p - p[0])) < 1e-7
        assert np.max(np.abs(hz - hz[0])) < 1e-7 * (1 + abs(hz[0]))


def test_step_halving_and_timing(remus, mech):
    d = mech.inverse_chart([0.0, math.sin(math.radians(10))])
    simulate(remus, mech, d, 1.0)   # builds (cached)
    t0 = time.perf_counter()
    run = simulate(remus, mech, d, 60.0, check_step=False)
    plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    run = simulate(remus, mech, d, 60.0)
    checked = time.perf_counter() - t0
    assert len(run.t) == 6001 and run.t[-1] == pytest.approx(60.0)
    assert 0 < run.step_error < 1e-6
    print(f"\nsimulate 60 s @ 100 Hz: {plain:.3f} s (with the dt/2 check {checked:.3f} s); "
          f"step error {run.step_error:.3g}")
    assert plain < 1.0   # generous for a loaded CI machine; measured ~0.02 s compiled, ~0.2 s in the VM
    # halving the step again: RK4 error falls ~16x
    fine = simulate(remus, mech, d, 20.0, dt=0.02)
    finer = simulate(remus, mech, d, 20.0, dt=0.04)
    ratio = finer.step_error / fine.step_error
    assert 8 < ratio < 32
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

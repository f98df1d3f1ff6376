"""The vehicle (issue 27): the simulation against scipy's adaptive integrator, and the manoeuvre OCP.

* ``simulate`` of a turn at 10 deg tilt, n_max (60 s at 100 Hz, 6000 RK4 steps, at ``full``)
  against ``scipy.integrate.solve_ivp`` (RK45) on the same model: the same CasADi function
  (:func:`~thrustvec_opt.vehicle.system.auv_system`) called as a numpy callable, outputs at the
  same times. The tolerance is chosen for equal accuracy: both runs are compared with a
  reference (``simulate`` at dt/8), and solve_ivp gets the loosest rtol of a decade-and-a-half
  ladder whose error is no larger than ``simulate``'s (atol = rtol / 10); the note states both
  errors. The issue's goal: >= 10x, and 0.5 s absolute; with and without the dt/2 step check
  (on by default).
* The compiled RK4 roll against the same step in the CasADi VM (the fallback without a compiler).
* The roll library: loading it from the disk cache against building it into an empty one, each in
  a new Python process (the ``roll_library`` call alone; imports excluded).
* The roll through ctypes (the package's loop, ``native/csrc/tvv_roll.c``) against CasADi's own
  loader: ``casadi.external`` of the same generated step under ``mapaccum``, one call of all steps.
* :func:`manoeuvre_rows`: the manoeuvre OCP (cold solve of a 90 deg heading change at N = 50 with
  IPOPT and FATROP, warm NMPC step at N = 20) through
  :func:`thrustvec_opt.vehicle.manoeuvre.plan_manoeuvre`, when it imports.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from common import Row, best_time
from scipy.integrate import solve_ivp

from thrustvec_opt import Mechanism
from thrustvec_opt.native.toolchain import CFLAGS, build_library, find_compiler
from thrustvec_opt.vehicle import Thruster, Vehicle, auv_system, rk4
from thrustvec_opt.vehicle.simulate import simulate

NAME = "vehicle"
DESCRIPTION = "simulate vs solve_ivp at equal accuracy; compiled vs VM roll; manoeuvre OCP (IPOPT, FATROP)"

DURATION = {"tiny": 5.0, "small": 60.0, "full": 60.0}
REPEAT = {"tiny": 2, "small": 3, "full": 5}
DT = 0.01
TILT = math.radians(10.0)
#: solve_ivp's candidate rtol (atol = rtol / 10), loosest first.
RTOLS = (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11)
#: The issue's absolute target for 60 s at 100 Hz [s].
TARGET_60S = 0.5


def _errors(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference of the 12 vehicle states (m, rad, m/s, rad/s)."""
    return float(np.max(np.abs(a[:, :12] - b[:, :12])))


def simulation_rows(size: str) -> list[Row]:
    """``simulate`` against ``solve_ivp`` at equal accuracy, the 0.5 s target, compiled vs VM."""
    vehicle, mech = Vehicle.remus100(), Mechanism()
    thruster = Thruster.for_vehicle(vehicle)
    duration = DURATION[size]
    steps = round(duration / DT)
    u = np.array([0.0, math.sin(TILT)])
    d = mech.inverse_chart(u)
    simulate(vehicle, mech, d, 1.0)                       # build / load the compiled roll once
    run = simulate(vehicle, mech, d, duration, check_step=False)
    ref = simulate(vehicle, mech, d, duration, dt=DT / 8, check_step=False)
    X = np.column_stack([run.eta, run.nu, run.rpm / 60.0])
    Xref = np.column_stack([ref.eta, ref.nu, ref.rpm / 60.0])[::8]
    err_sim = _errors(X, Xref)
    chart = run.chart[0]                                  # the forward kinematics of the strokes
    system = auv_system(vehicle, thruster)
    zeros2, zeros3 = np.zeros(2), np.zeros(3)

    def rhs(t, x):
        # the same CasADi function as a numpy callable (constant command, shaft at n_max)
        return np.asarray(system(x, chart, zeros2, 0.0, zeros2, zeros3), float).ravel()

    x0 = X[0]

    def ivp(rtol):
        return solve_ivp(rhs, (0.0, run.t[-1]), x0, method="RK45", t_eval=run.t, rtol=rtol, atol=rtol / 10)

    chosen = None
    for rtol in RTOLS:
        sol = ivp(rtol)
        err_ivp = _errors(sol.y.T, Xref)
        if sol.success and err_ivp <= err_sim:
            chosen = (rtol, err_ivp, sol.nfev)
            break
    if chosen is None:
        rtol, err_ivp, nfev = RTOLS[-1], err_ivp, sol.nfev
        reached = f"not reached at rtol {rtol:g}"
    else:
        rtol, err_ivp, nfev = chosen
        reached = "no larger"
    rep = REPEAT[size]
    t_ivp = best_time(lambda: ivp(rtol), repeat=max(1, rep - 1))
    t_plain = best_time(lambda: simulate(vehicle, mech, d, duration, check_step=False), repeat=rep)
    t_check = best_time(lambda: simulate(vehicle, mech, d, duration), repeat=rep)
    case = f"{duration:g} s turn at 10 deg tilt, {1 / DT:g} Hz ({steps} RK4 steps)"
    accuracy = (f"error vs simulate at dt/8: simulate {err_sim:.2g}, solve_ivp {err_ivp:.2g} ({reached}; "
                f"rtol {rtol:g}, atol {rtol / 10:g}, {nfev} evaluations; m, rad, m/s, rad/s)")
    baseline = "scipy solve_ivp RK45, same CasADi model, equal accuracy"
    full = steps == 6000
    rows = [
        Row(NAME, case + ", no step check", 1, "vehicle.simulate(check_step=False)", t_plain, baseline, t_ivp,
            goal=10.0 if full else None, note=accuracy),
        Row(NAME, case + ", with the dt/2 step check", 1, "vehicle.simulate (default check_step=True)", t_check,
            baseline, t_ivp, goal=10.0 if full else None,
            note="the step check runs the model again at dt/2 (3x the steps) and bounds the error"),
        Row(NAME, case + ", whole call, no step check", 1, "vehicle.simulate(check_step=False)", t_plain,
            f"issue target {TARGET_60S:g} s for 60 s", TARGET_60S * duration / 60.0, goal=1.0 if full else None),
        Row(NAME, case + ", whole call, with the step check", 1, "vehicle.simulate", t_check,
            f"issue target {TARGET_60S:g} s for 60 s", TARGET_60S * duration / 60.0, goal=1.0 if full else None),
    ]
    rows.append(_roll_row(vehicle, thruster, chart, x0, steps, rep))
    rows.append(_library_row(vehicle, thruster, size))
    rows.append(_external_row(vehicle, thruster, chart, x0, steps, rep))
    return rows


def _roll_row(vehicle, thruster, chart, x0, steps, rep) -> Row:
    """The RK4 roll alone: the compiled library against the same step in the CasADi VM."""
    lib = rk4.roll_library(vehicle, thruster, None)
    W = np.zeros((3, steps, 7))
    W[:, :, 0:2] = chart
    vc = np.zeros(3)
    if lib is None:
        return Row(NAME, "skipped", 0, "compiled RK4 roll", 0.0, "CasADi VM", 0.0,
                   note="no C compiler: simulate runs the CasADi VM")
    compiled = rk4.roll(vehicle, thruster, None, DT, x0, W, vc, library=lib)
    vm = rk4.roll(vehicle, thruster, None, DT, x0, W, vc, library=None)
    t_c = best_time(lambda: rk4.roll(vehicle, thruster, None, DT, x0, W, vc, library=lib), repeat=rep)
    t_vm = best_time(lambda: rk4.roll(vehicle, thruster, None, DT, x0, W, vc, library=None), repeat=max(1, rep - 1))
    diff = float(np.max(np.abs(compiled - vm) / np.maximum(np.abs(vm), 1e-300)))
    return Row(NAME, f"RK4 roll of {steps} steps (the model 4x per step)", steps, "compiled C roll (ctypes)",
               t_c / steps, "the same step by mapaccum in the CasADi VM", t_vm / steps,
               note=f"largest relative difference {diff:.1e}; the VM is the fallback without a compiler")


#: Run in a new process: the time of the REMUS 100 roll library's ``roll_library`` call (the cache
#: directory from THRUSTVEC_CACHE_DIR), printed as JSON.
_OPEN_LIBRARY = """
import json, time
from thrustvec_opt.vehicle import Thruster, Vehicle, rk4
v = Vehicle.remus100()
th = Thruster.for_vehicle(v)
t0 = time.perf_counter()
lib = rk4.roll_library(v, th, None)
print(json.dumps({"seconds": time.perf_counter() - t0, "compiled": lib is not None}))
"""


def _open_in_new_process(cache: str) -> float:
    """Seconds of ``roll_library`` in a fresh interpreter with the cache directory ``cache``."""
    env = dict(os.environ, THRUSTVEC_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", _OPEN_LIBRARY], env=env, capture_output=True, text=True, check=True)
    data = json.loads(out.stdout.strip().splitlines()[-1])
    if not data["compiled"]:
        raise RuntimeError(f"the roll library did not build: {out.stderr.strip()[-300:]}")
    return data["seconds"]


def _library_row(vehicle, thruster, size: str) -> Row:
    """Build the roll library into an empty cache, then load it from that cache: each in a new
    process, as a first and a later run of a user's script do."""
    ops = rk4.step_function(vehicle, thruster, None).n_instructions()
    case = f"compiled roll library of one vehicle ({ops} operations per RK4 step), each in a new process"
    if find_compiler() is None:
        return Row(NAME, "skipped", 0, "roll library load", 0.0, "roll library build", 0.0,
                   note="no C compiler: simulate runs the CasADi VM")
    builds, loads = [], []
    for _ in range(1 if size == "tiny" else 2):
        with tempfile.TemporaryDirectory(prefix="thrustvec_bench_rk4_") as tmp:
            builds.append(_open_in_new_process(tmp))
            loads.extend(_open_in_new_process(tmp) for _ in range(REPEAT[size]))
    return Row(NAME, case, 1, "load from the disk cache (generate the source for the key, dlopen)", min(loads),
               "build into an empty cache (generate, compile)", min(builds),
               note=f"{' '.join(CFLAGS)}; the roll_library call in a fresh interpreter, imports excluded")


def _external_row(vehicle, thruster, chart, x0, steps, rep) -> Row:
    """The roll of ``steps`` steps through ctypes against ``casadi.external`` of the same
    generated step under ``mapaccum`` (CasADi's loader and loop, numpy arguments), one call."""
    compiler = find_compiler()
    if compiler is None:
        return Row(NAME, "skipped", 0, "compiled C roll (ctypes)", 0.0, "casadi.external + mapaccum", 0.0,
                   note="no C compiler")
    lib = rk4.roll_library(vehicle, thruster, None)
    step = rk4.step_function(vehicle, thruster, None)
    W = np.zeros((3, steps, 7))
    W[:, :, 0:2] = chart
    vc = np.zeros(3)
    with tempfile.TemporaryDirectory(prefix="thrustvec_bench_ext_") as tmp:
        cg = ca.CodeGenerator("ext_rk4.c", {"casadi_real": "double"})   # CasADi's defaults: exported symbols
        cg.add(step)
        cg.generate(tmp + os.sep)
        target = Path(tmp) / "ext_rk4.so"
        build_library({"ext_rk4.c": (Path(tmp) / "ext_rk4.c").read_text()}, compiler, target)
        rolled = ca.external(step.name(), str(target)).mapaccum("ext_roll", steps)

        def external():
            res = rolled(x=x0, w0=W[0].T, w1=W[1].T, w2=W[2].T, v_c=np.tile(vc[:, None], (1, steps)),
                         h=np.full((1, steps), DT))
            return np.asarray(res["x_next"], float).T

        def ctypes_roll():
            return rk4.roll(vehicle, thruster, None, DT, x0, W, vc, library=lib)

        ext, own = external(), ctypes_roll()[1:]
        diff = float(np.max(np.abs(ext - own) / np.maximum(np.abs(own), 1e-300)))
        t_own = best_time(ctypes_roll, repeat=rep)
        t_ext = best_time(external, repeat=rep)
    return Row(NAME, f"RK4 roll of {steps} steps, one call: the package's ctypes loop vs CasADi's loader", 1,
               "compiled C roll (ctypes)", t_own, "casadi.external of the same step, mapaccum", t_ext,
               note=f"same generated step, same compiler and flags; largest relative difference {diff:.1e}")


def manoeuvre_rows(size: str) -> list[Row]:
    """The manoeuvre OCP rows (issue 27's targets: cold solve <= 1 s, warm NMPC step <= 50 ms).

    Through :func:`thrustvec_opt.vehicle.manoeuvre.plan_manoeuvre` when it imports (an empty list
    otherwise). Cold: a 90 deg heading change at 1.5 m/s, N = 50, IPOPT (stage functions in
    CasADi's VM, and compiled: the first call compiles them into the cache once, ~45 s) and
    FATROP, each problem's NLP built once first (the first call's time in the note), then timed
    from the trimmed straight run's initial guess; warm: the same goal at N = 20 warm-started
    from its own plan (the NMPC re-solve). ``check=False``: the OCP and the planner pass, without
    the consistency simulation. Not run at ``tiny`` (one skipped row): a cold solve takes seconds.
    """
    try:
        from thrustvec_opt.vehicle.goals import HeadingChange
        from thrustvec_opt.vehicle.manoeuvre import plan_manoeuvre
    except ImportError:  # the manoeuvre module is optional here: the simulation rows stand alone
        return []
    if size == "tiny":
        # a cold solve at N = 50 takes seconds (its first, with the NLP build, far more): beyond
        # the smoke test's budget, and a smaller N is not the problem
        return [Row(NAME, "skipped", 0, "plan_manoeuvre", 0.0, "issue targets 1 s / 50 ms", 1.0,
                    note="the manoeuvre OCP rows run at the small and full sizes")]
    vehicle, mech = Vehicle.remus100(), Mechanism()
    goal = HeadingChange(math.radians(90.0), 1.5)
    n_cold = 50
    rep = 1 if size == "small" else 2
    rows = []
    for solver, compiled in (("ipopt", False), ("ipopt", True), ("fatrop", False)):
        t0 = time.perf_counter()
        what = f"{solver}, compiled kernels" if compiled else solver
        try:
            first = plan_manoeuvre(vehicle, mech, goal, N=n_cold, solver=solver, check=False, compiled=compiled)
        except Exception as exc:  # noqa: BLE001 -- a failing solver is a row, not a failed benchmark
            rows.append(Row(NAME, "skipped", 0, f"plan_manoeuvre ({what})", 0.0, "issue target 1 s", 1.0,
                            note=f"cold solve N = {n_cold} failed: {type(exc).__name__}: {str(exc)[:120]}"))
            continue
        t_first = time.perf_counter() - t0
        stats = []

        def cold(solver=solver, stats=stats, compiled=compiled):
            stats.append(plan_manoeuvre(vehicle, mech, goal, N=n_cold, solver=solver, check=False,
                                        compiled=compiled).stats)

        t_cold = best_time(cold, repeat=rep)
        best = min(stats, key=lambda s: s.total_time)
        rows.append(Row(NAME, f"90 deg heading change at 1.5 m/s, N = {n_cold}, cold start ({what})", 1,
                        f"plan_manoeuvre(solver={solver!r}, compiled={compiled}, check=False)", t_cold,
                        "issue target 1 s", 1.0,
                        goal=1.0,
                        note=f"T = {first.duration:.3f} s; {best.iterations} iterations, solver "
                             f"{best.solve_time:.3g} s of the call; first call with the NLP build "
                             f"{'(and the kernels compiled or loaded) ' if compiled else ''}{t_first:.2f} s"))
    try:
        base = plan_manoeuvre(vehicle, mech, goal, N=20, check=False, compiled=True)
        plan_manoeuvre(vehicle, mech, goal, N=20, check=False, warm_start=base, compiled=True)  # builds it
        warm_stats = []

        def warm():
            warm_stats.append(plan_manoeuvre(vehicle, mech, goal, N=20, check=False, warm_start=base,
                                             compiled=True).stats)

        t_warm = best_time(warm, repeat=rep + 1)
        best = min(warm_stats, key=lambda s: s.total_time)
        rows.append(Row(NAME, "NMPC step: the same turn at N = 20, warm-started (ipopt, compiled kernels)", 1,
                        "plan_manoeuvre(N=20, warm_start=plan, compiled=True, check=False)", t_warm,
                        "issue target 50 ms", 0.050,
                        goal=1.0,
                        note=f"{best.iterations} iterations, solver {best.solve_time * 1e3:.3g} ms of the call"))
    except Exception as exc:  # noqa: BLE001
        rows.append(Row(NAME, "skipped", 0, "plan_manoeuvre warm (ipopt)", 0.0, "issue target 50 ms", 0.050,
                        note=f"warm NMPC step failed: {type(exc).__name__}: {str(exc)[:120]}"))
    rows += closed_loop_rows(size)
    return rows


def closed_loop_rows(size: str) -> list[Row]:
    """The closed loop (issue 27, section 4): the 90 deg turn re-solved at 10 Hz on a disturbed plant.

    The plant: REMUS 100 with 1.1 x added mass and 0.9 x damping in a 0.2 m/s cross current (the
    controller measures the current, not the model error); the row's time is the median re-solve
    against the 0.1 s control period (real time at 10 Hz), the note the goal errors and the
    slowest step. Not at ``tiny`` (about a minute).
    """
    from thrustvec_opt.vehicle import track_manoeuvre
    from thrustvec_opt.vehicle.goals import HeadingChange

    if size == "tiny":
        return [Row(NAME, "skipped", 0, "track_manoeuvre (re-solves of plan_manoeuvre's OCP)", 0.0,
                    "control period 0.1 s", 0.1, note="the closed-loop row runs at the small and full sizes")]
    vehicle, mech = Vehicle.remus100(), Mechanism()
    try:
        run = track_manoeuvre(vehicle, mech, HeadingChange(math.radians(90.0), 1.5),
                              plant=vehicle.perturbed(added_mass=1.1, damping=0.9), current=(0.0, 0.2, 0.0),
                              progress=False)
    except Exception as exc:  # noqa: BLE001
        return [Row(NAME, "skipped", 0, "track_manoeuvre (re-solves of plan_manoeuvre's OCP)", 0.0,
                    "control period 0.1 s", 0.1, note=f"failed: {type(exc).__name__}: {str(exc)[:160]}")]
    e, st = run.errors, run.solve_times
    retries = sum("re-solved cold" in n for n in run.notes)
    return [Row(NAME, "closed loop: 90 deg turn at 10 Hz, plant 1.1 x added mass, 0.9 x damping, 0.2 m/s cross "
                      "current (median re-solve, N = 20, compiled)", 1,
                "track_manoeuvre (re-solves of plan_manoeuvre's OCP)", float(np.median(st)),
                "control period 0.1 s (real time)", 0.1, goal=1.0,
                note=f"{st.size} re-solves, median {np.median(run.iterations):.0f} iterations, slowest "
                     f"{np.max(st):.2f} s, {retries} cold retries; final heading error "
                     f"{math.degrees(abs(e['heading'])):.3f} deg, |r| {e['yaw_rate']:.1e} rad/s; track "
                     f"{e['track']:.2f} m off the still-water plan over {e['distance']:.2f} m (the current's "
                     f"drift); largest stroke rate {e['limit_ratio']:.3f} of the actuators' limit")]


def run(size: str) -> list[Row]:
    rows = simulation_rows(size)
    try:
        rows += manoeuvre_rows(size)
    except Exception as exc:  # noqa: BLE001 -- a failing OCP is a row; the simulation rows stand alone
        rows.append(Row(NAME, "skipped", 0, "plan_manoeuvre", 0.0, "issue targets 1 s / 50 ms", 1.0,
                        note=f"the manoeuvre rows failed: {type(exc).__name__}: {str(exc)[:160]}"))
    return rows

"""Forward kinematics: a batch of stroke pairs and a single warm-started solve, against
``scipy.optimize.fsolve`` per point on the same closed form (same residual, same exact Jacobian)."""
from __future__ import annotations

import time
import warnings

import numpy as np
from common import Row, best_time

from thrustvec_opt import Geometry
from thrustvec_opt.kinematics.compiled import CompiledFallbackWarning, CompiledKinematics
from thrustvec_opt.kinematics.mechanism import COMPILED_FK_MIN

NAME = "fk"
DESCRIPTION = "forward kinematics (d2, d3) -> (alpha, beta)"

N = {"tiny": 200, "small": 10_000, "full": 100_000}
N_FSOLVE = {"tiny": 20, "small": 500, "full": 2_000}
N_STREAM = {"tiny": 20, "small": 500, "full": 2_000}


def _fsolve_solver(mech):
    from scipy.optimize import fsolve

    ik, jac = mech.functions.ik_chart, mech.functions.jac_chart

    def solve(target, x0):
        def f(u):
            return np.asarray(ik(u)[0]).ravel() - target

        def fp(u):
            return np.asarray(jac(u))

        return fsolve(f, x0, fprime=fp, xtol=1e-13, full_output=False)

    return solve


def run(size: str) -> list[Row]:
    try:
        import scipy  # noqa: F401
    except ImportError:
        return [Row(NAME, "skipped", 0, "-", float("nan"), "scipy not installed", float("nan"))]
    g = Geometry.paper()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CompiledFallbackWarning)
        ck = CompiledKinematics(g)
    mech = ck.mechanism
    rng = np.random.default_rng(1)
    n = N[size]
    a = rng.uniform(0, 2 * np.pi, n)
    b = np.radians(36.6) * np.sqrt(rng.uniform(0, 1, n))
    d = mech.inverse(a, b)
    u_true = np.stack([np.cos(a) * np.sin(b), np.sin(a) * np.sin(b)], axis=-1)
    solve = _fsolve_solver(mech)

    # Baseline: one fsolve per point from the home pose, on a subset (it is slow), per point.
    m = N_FSOLVE[size]
    t0 = time.perf_counter()
    u_fs = np.array([solve(d[i], np.zeros(2)) for i in range(m)])
    t_fs = (time.perf_counter() - t0) / m
    fs_err = float(np.max(np.abs(u_fs - u_true[:m])))

    rows = []
    t_vm = best_time(lambda: mech.forward(d), 1 if size == "full" else 2)
    res = mech.forward(d)
    assert np.max(np.abs(res.chart - u_true)) < 1e-9
    # From COMPILED_FK_MIN points Mechanism.forward runs the compiled Newton when it can: label
    # the row by what it measured, and time the VM Newton itself on its own row.
    hooked = n >= COMPILED_FK_MIN and mech.compiled() is not None
    rows.append(Row(NAME, f"batch FK, {n:.0e} stroke pairs", n,
                    "Mechanism.forward (auto: compiled hook)" if hooked else "Mechanism.forward (CasADi VM)",
                    t_vm / n, f"fsolve per point ({m} timed)", t_fs, goal=100.0,
                    note=f"max chart error: project {np.max(np.abs(res.chart - u_true)):.1e}, fsolve {fs_err:.1e}"))
    m_vm = min(n, N_FSOLVE[size])
    t_vm_only = best_time(lambda: mech.forward(d[:m_vm], backend="casadi"), 1 if size == "full" else 2)
    rows.append(Row(NAME, f"batch FK, {m_vm:.0e} stroke pairs", m_vm, 'Mechanism.forward(backend="casadi")',
                    t_vm_only / m_vm, f"fsolve per point ({m} timed)", t_fs, note="the CasADi VM Newton"))
    if ck.backend == "c":
        t_c = best_time(lambda: ck.forward(d), 3)
        resc = ck.forward(d)
        assert np.max(np.abs(resc.chart - u_true)) < 1e-9
        rows.append(Row(NAME, f"batch FK, {n:.0e} stroke pairs", n, "CompiledKinematics.forward", t_c / n,
                        f"fsolve per point ({m} timed)", t_fs, goal=100.0,
                        note=f"max chart error {np.max(np.abs(resc.chart - u_true)):.1e}"))

    # Streaming: encoder readings along a slew, each solve warm-started at the previous answer.
    k = N_STREAM[size]
    t = np.linspace(0.0, 1.0, k + 1)
    d_path = mech.inverse(2 * np.pi * t, np.radians(30) * np.sin(np.pi * t / 2))
    u0 = mech.forward(d_path[0]).chart

    def stream(solver):
        u = u0
        for i in range(1, k + 1):
            u = solver(d_path[i], u)
        return u

    def vm_solver(di, u):
        return mech.forward(di, guess=u).chart

    def fs_solver(di, u):
        return solve(di, u)

    t_vm1 = best_time(lambda: stream(vm_solver), 1 if size == "full" else 2) / k
    t_fs1 = best_time(lambda: stream(fs_solver), 1 if size == "full" else 2) / k
    rows.append(Row(NAME, "single warm-started solve (streaming)", k, "Mechanism.forward(guess=previous)", t_vm1,
                    "fsolve(x0=previous)", t_fs1))
    if ck.backend == "c":
        def c_solver(di, u):
            return ck.forward_one(di[0], di[1], guess=u).chart

        t_c1 = best_time(lambda: stream(c_solver), 3) / k
        rows.append(Row(NAME, "single warm-started solve (streaming)", k,
                        "CompiledKinematics.forward_one(guess=previous)",
                        t_c1, "fsolve(x0=previous)", t_fs1))
    return rows

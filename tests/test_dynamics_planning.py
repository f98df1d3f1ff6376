"""Force-limited planning (issue 16): slower than the kinematic plan, meets f_max on the emitted
samples, and its v/a stage matches a slow reference NLP of the discretised force-limited problem."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics import (
    Payload,
    PropellerLoad,
    actuator_forces,
    actuator_forces_chart,
    path_force_coefficients,
)
from thrustvec_opt.io.setpoints import ExportError, export_setpoints
from thrustvec_opt.planning import ActuatorLimits, ActuatorLimitsError, GreatCirclePath, Planner
from thrustvec_opt.planning.reachability import solve_force_limited
from thrustvec_opt.planning.topp import solve_topp

PAYLOAD = Payload(mass=0.6)
LOAD = PropellerLoad(thrust=3.0, torque=0.05, spin_rate=600.0, rotor_inertia=5e-5)
PATH = GreatCirclePath((0.3, math.radians(30)), (0.3 + math.pi * 0.8, math.radians(25)))
LIM = ActuatorLimits(0.25, 4.0, 100.0)


@pytest.fixture(scope="module")
def plans():
    mech = Mechanism(Geometry.paper())
    kin = Planner(mech, LIM).follow(PATH)
    peak = np.abs(actuator_forces(mech, PAYLOAD, LOAD, kin)).max(axis=0)
    lim = dataclasses.replace(LIM, f_max=tuple(0.85 * peak))
    forced = Planner(mech, lim, payload=PAYLOAD, load=LOAD).follow(PATH)
    return mech, kin, forced, lim


def test_force_limited_plan_is_slower_and_meets_f_max(plans):
    mech, kin, forced, lim = plans
    assert forced.duration > kin.duration * 1.02
    f = actuator_forces(mech, PAYLOAD, LOAD, forced)
    ratio = np.abs(f).max(axis=0) / np.asarray(lim.f_max)
    assert np.all(ratio <= 1 + 1e-6), ratio
    assert ratio.max() > 0.99  # the limit is active, not merely respected
    for k, ax in enumerate(("d2", "d3")):
        # the verification also holds the plan's dense re-sampling between the ticks
        assert ratio[k] * (1 - 1e-12) <= forced.verification.ratios[f"f_max[{ax}]"] <= 1 + 1e-6
    # the forces the acceptance test recorded, against the chart form of the dynamics fed with
    # the emitted attitudes differentiated numerically (not the stroke columns): a second
    # route to the same physics (test_dynamics holds the chart form to Lagrange's equations);
    # central differences at 1 kHz err by ~1e-3 N where the jerk switches
    dt = 1.0 / forced.rate
    u = forced.chart
    ud = (u[2:] - u[:-2]) / (2 * dt)
    udd = (u[2:] - 2 * u[1:-1] + u[:-2]) / dt**2
    f_chart = actuator_forces_chart(mech, PAYLOAD, LOAD, u[1:-1], ud, udd)
    err = np.abs(f_chart - forced.forces[1:-1]) / np.abs(forced.forces).max()
    assert err.max() < 3e-3 and np.median(err) < 1e-5, (err.max(), np.median(err))
    assert forced.verification.ok()


def _reference_nlp(s, dd, ddd, lim, coeffs):
    """min sum 2h / (sqrt x_k + sqrt x_k+1) over (x, u) with the exact force rows (IPOPT)."""
    A, B, C, D = coeffs
    n = s.size - 1
    h = np.diff(s)
    x = ca.MX.sym("x", n + 1)
    u = ca.MX.sym("u", n)
    rx = ca.sqrt(x + 1e-14)
    T = ca.sum1(2 * h / (rx[:-1] + rx[1:]))
    g, lb, ub = [x[1:] - x[:-1] - 2 * h * u], [np.zeros(n)], [np.zeros(n)]
    for j in range(2):
        g.append(dd[:n, j] * u + ddd[:n, j] * x[:n])
        lb.append(-lim.a_max[j] * np.ones(n))
        ub.append(lim.a_max[j] * np.ones(n))
        g.append(A[:n, j] * u + B[:n, j] * x[:n] + C[:n, j] * rx[:n] + D[:n, j])
        lb.append(-lim.f_max[j] * np.ones(n))
        ub.append(lim.f_max[j] * np.ones(n))
    vb = np.min(np.asarray(lim.v_max)[None, :] ** 2 / np.maximum(dd**2, 1e-300), axis=1)
    lbx = np.concatenate([np.zeros(n + 1), -np.inf * np.ones(n)])
    ubx = np.concatenate([vb, np.inf * np.ones(n)])
    ubx[0] = ubx[n] = 0.0
    solver = ca.nlpsol(
        "ref",
        "ipopt",
        {"x": ca.vertcat(x, u), "f": T, "g": ca.vertcat(*g)},
        {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-10, "ipopt.max_iter": 3000},
    )
    x0 = np.concatenate([np.full(n + 1, 1e-3 * vb.min()), np.zeros(n)])
    x0[0] = x0[n] = 0.0
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=np.concatenate(lb), ubg=np.concatenate(ub))
    assert solver.stats()["success"], solver.stats()["return_status"]
    return float(sol["f"])


def test_force_limited_va_stage_matches_a_reference_nlp(plans):
    mech, _, _, lim = plans
    bound = PATH.bind(mech)
    P = bound.sample(np.linspace(0.0, PATH.length, 201))
    coeffs = path_force_coefficients(mech, PAYLOAD, LOAD, P.u, P.du, P.ddu, P.dd)
    kin = solve_topp(P, lim)
    x, passes = solve_force_limited(P.s, P.dd, P.ddd, lim, coeffs, kin.b)
    rb = np.sqrt(x)
    T = float(np.sum(2 * np.diff(P.s) / (rb[:-1] + rb[1:])))
    T_ref = _reference_nlp(P.s, P.dd, P.ddd, lim, coeffs)
    assert T > kin.duration * 1.02
    print(f"force-limited v/a: {T:.6f} s in {passes} passes, reference NLP {T_ref:.6f} s")
    assert abs(T - T_ref) <= 0.01 * T_ref, (T, T_ref, passes)
    # every pass's profile meets the exact force rows at the nodes
    A, B, C, D = coeffs
    a = np.diff(x) / (2 * np.diff(P.s))
    f = A[:-1] * a[:, None] + B[:-1] * x[:-1, None] + C[:-1] * rb[:-1, None] + D[:-1]
    assert np.all(np.abs(f) <= np.asarray(lim.f_max) * (1 + 1e-9))


def test_export_refuses_a_force_violation_naming_the_sample(plans, tmp_path):
    _, _, forced, lim = plans
    export_setpoints(forced, tmp_path / "ok.csv")
    bad = dataclasses.replace(forced, forces=forced.forces * 1.01)
    with pytest.raises(ExportError, match=r"sample \d+ .*f_max\[d[23]\]"):
        export_setpoints(bad, tmp_path / "bad.csv")
    assert not (tmp_path / "bad.csv").exists()


def test_f_max_validation():
    assert ActuatorLimits(0.1, 1.0, 10.0).f_max is None
    assert ActuatorLimits(0.1, 1.0, 10.0, f_max=20).f_max == (20.0, 20.0)
    with pytest.raises(ActuatorLimitsError, match=r"f_max\[d3\]"):
        ActuatorLimits(0.1, 1.0, 10.0, f_max=(20.0, -1.0))
    assert ActuatorLimits(0.1, 1.0, 10.0, f_max=(5, 6)).as_dict()["f_max"] == [5.0, 6.0]


def test_the_structured_solver_with_force_rows_reaches_ipopts_optimum(plans, monkeypatch):
    """Issue 26, item 5: the force rows in the structured C solver. The same force-limited path
    planned with the structured solver and with IPOPT (``jerk.STRUCTURED = False``: the other
    solver of the same NLP) reaches the same duration to 1e-6; the structured plan binds f_max
    (by the dynamics' own per-sample forces, not the planner's coefficients)."""
    import thrustvec_opt.planning.jerk as jerk_module

    mech, _, _, lim = plans
    pl = Planner(mech, lim, payload=PAYLOAD, load=LOAD)
    structured = pl.parameterise(PATH)
    assert structured.profile.status == "structured: converged"
    monkeypatch.setattr(jerk_module, "STRUCTURED", False)
    ipopt = Planner(mech, lim, payload=PAYLOAD, load=LOAD).parameterise(PATH)
    assert ipopt.profile.status == "Solve_Succeeded"
    assert structured.duration == pytest.approx(ipopt.duration, rel=1e-6)
    monkeypatch.setattr(jerk_module, "STRUCTURED", True)
    traj = pl.follow(PATH)
    ratio = np.abs(actuator_forces(mech, PAYLOAD, LOAD, traj)).max(axis=0) / np.asarray(lim.f_max)
    assert 0.99 < ratio.max() <= 1 + 1e-6, ratio

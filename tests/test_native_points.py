"""The single-point kernels: the inverse kinematics of the CasADi VM, and the forward kinematics'
Newton of Python (kinematics.forward.newton_chart) step for step -- including where the number
of step halvings decides the verdict, so that C and Python cannot drift apart again."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.kinematics.forward import newton_chart
from thrustvec_opt.model import attitude
from thrustvec_opt.native.points import PointKernels
from thrustvec_opt.native.toolchain import find_compiler

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")

G = Geometry.table1()


@pytest.fixture(scope="module")
def pk():
    k = PointKernels(G.parameters)
    assert k.available
    return k


@pytest.fixture(scope="module")
def mech():
    return Mechanism(G)


def test_inverse_is_the_closed_form_of_the_vm(pk, mech):
    rng = np.random.default_rng(8)
    for a, b in zip(rng.uniform(0, 2 * np.pi, 50), rng.uniform(0, math.radians(40), 50)):
        code, d2, d3, *m = pk.inverse(float(a), float(b))
        d_vm, m_vm = mech.functions.ik_euler(a, b)
        assert code == 0
        np.testing.assert_allclose((d2, d3), np.asarray(d_vm).ravel(), rtol=0, atol=1e-15)
        np.testing.assert_allclose(m, np.asarray(m_vm).ravel(), rtol=0, atol=1e-15)
    code, *_, m1, m2, m3 = pk.inverse(0.0, math.radians(80))
    assert code == 1 and min(m1, m2, m3) < 0   # a bar cannot close: the caller's reference path explains


def test_forward_converges_like_the_python_newton(pk, mech):
    u = attitude.euler_to_chart(1.1, math.radians(30))
    d = mech.inverse_chart(u)
    code, x, y, resid, iters, det = pk.forward(float(d[0]), float(d[1]), (0.0, 0.0), 1e-13, 60)
    py_u, py_iters, py_resid, conv, _ = newton_chart(mech.functions, np.zeros((1, 2)), d[None, :].copy(), 1e-13, 60)
    assert code == 0 and conv[0]
    assert iters == py_iters and resid <= 1e-13
    np.testing.assert_allclose((x, y), u, atol=1e-12)
    np.testing.assert_allclose((x, y), py_u[0], atol=1e-14)
    J = mech.jacobian_chart(np.array([x, y]))
    assert det == pytest.approx(np.linalg.det(J), rel=1e-12)


def test_forward_stalls_where_the_python_newton_stalls(pk, mech):
    # From home towards these strokes no step of at least 2**-FK_HALVINGS of the Newton step lowers
    # the residual in the second iteration: both loops stall there, 89 mm from the target
    # (Mechanism.forward: not reachable in the working assembly mode). With 40 halvings, as the C
    # loop had before it took the number from Python, it crept on and converged after 9 iterations
    # to a solution beyond a direct-kinematic singularity, where Python stalls.
    target = np.array([[-0.1, -0.08125]])
    code, x, y, resid, iters, _ = pk.forward(-0.1, -0.08125, (0.0, 0.0), 1e-13, 60)
    py_u, py_iters, py_resid, conv, unreachable = newton_chart(mech.functions, np.zeros((1, 2)), target.copy(),
                                                               1e-13, 60)
    assert code == 1 and not conv[0] and unreachable[0]      # 1: stalled
    assert iters == py_iters == 2
    assert resid == pytest.approx(py_resid[0], rel=1e-12) and resid == pytest.approx(0.0894, abs=1e-4)
    np.testing.assert_allclose((x, y), py_u[0], atol=1e-12)


def test_an_unreachable_start_is_refused(pk):
    code, *_ = pk.forward(0.0, 0.0, (0.7, 0.7), 1e-13, 60)
    assert code == 3

"""The jerk stage's node rows at many nodes: C and the CasADi VM agree, the derivatives are the
finite differences of the rows, and wrong shapes are refused by name."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import InputError
from thrustvec_opt.native.jerk import jerk_nodes
from thrustvec_opt.native.kernels import JERK_NODE_ROWS, native_available


def _nodes(n, seed=3):
    rng = np.random.default_rng(seed)
    z = np.column_stack([rng.uniform(0, 1, n), rng.uniform(0.1, 1.0, n), rng.uniform(-0.5, 0.5, (n, 3)),
                         rng.uniform(0.8, 1.2, n)])
    q = np.column_stack([rng.uniform(0, 1, n), rng.uniform(-0.1, 0.1, (n, 6)), rng.uniform(0.1, 0.3, (n, 2)),
                         rng.uniform(1, 3, (n, 2)), rng.uniform(10, 30, (n, 2)), np.full(n, 1.2), np.full(n, 0.8),
                         np.full(n, 20.0)])
    return z, q, rng.uniform(-1, 1, (n, JERK_NODE_ROWS))


@pytest.mark.skipif(not native_available(), reason="needs a C compiler")
def test_c_and_the_vm_agree():
    z, q, y = _nodes(25)
    for c_out, vm_out in zip(jerk_nodes(z, q, y, native=True), jerk_nodes(z, q, y, native=False)):
        np.testing.assert_allclose(c_out, vm_out, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(jerk_nodes(z, q, native=True), jerk_nodes(z, q, native=False), rtol=1e-12, atol=1e-14)


def test_derivatives_are_the_finite_differences_of_the_rows():
    z, q, y = _nodes(4, seed=9)
    g, jac, hess = jerk_nodes(z, q, y)
    np.testing.assert_allclose(g, jerk_nodes(z, q), rtol=0, atol=0)
    h = 1e-6
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        dg = (jerk_nodes(z + e, q) - jerk_nodes(z - e, q)) / (2 * h)
        np.testing.assert_allclose(jac[:, :, k], dg, rtol=1e-6, atol=1e-7)
        # d/dz_k of y.g is column k of the Hessian of y.g
        gp, jp, _ = jerk_nodes(z + e, q, y)
        gm, jm, _ = jerk_nodes(z - e, q, y)
        dyj = (np.einsum("nr,nrj->nj", y, jp) - np.einsum("nr,nrj->nj", y, jm)) / (2 * h)
        np.testing.assert_allclose(hess[:, :, k], dyj, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(hess, hess.transpose(0, 2, 1), atol=1e-12)


def test_wrong_shapes_are_refused():
    z, q, y = _nodes(3)
    with pytest.raises(InputError, match=r"z \[n, 6\], q \[n, 16\]"):
        jerk_nodes(z[:, :5], q)
    with pytest.raises(InputError, match=r"y \[n, 14\]"):
        jerk_nodes(z, q, y[:, :13])

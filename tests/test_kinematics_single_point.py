"""The single-point fast paths of Mechanism.inverse / forward (native kernels) give the batch
path's numbers and the batch path's errors."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism, WorkspaceError
from thrustvec_opt.model import attitude


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.table1())


def test_single_point_inverse_equals_the_batch(mech):
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2 * np.pi, 200)
    b = rng.uniform(0, math.radians(35), 200)
    batch = mech.inverse(a, b)
    one = np.array([mech.inverse(float(x), float(y)) for x, y in zip(a, b)])
    np.testing.assert_allclose(one, batch, rtol=0, atol=1e-15)


def test_single_point_forward_equals_the_batch_and_round_trips(mech):
    rng = np.random.default_rng(4)
    u = attitude.euler_to_chart(rng.uniform(0, 2 * np.pi, 100), rng.uniform(0, math.radians(35), 100))
    d = mech.inverse_chart(u)
    batch = mech.forward(d).chart
    guess = u + 1e-4
    for i in range(u.shape[0]):
        res = mech.forward(d[i], guess=guess[i])
        np.testing.assert_allclose(res.chart, batch[i], atol=1e-12)
        np.testing.assert_allclose(res.chart, u[i], atol=1e-12)
        assert res.residual <= 1e-13
        al, be = attitude.chart_to_euler(res.chart)
        assert float(res.alpha) == pytest.approx(float(al), abs=1e-12)
        assert float(res.beta) == pytest.approx(float(be), abs=1e-12)


def test_single_point_errors_are_the_batch_errors(mech):
    with pytest.raises(WorkspaceError) as one:
        mech.inverse(0.3, math.radians(80))
    with pytest.raises(WorkspaceError) as batch:
        mech.inverse(np.array([0.3]), np.array([math.radians(80)]))
    assert one.value.branch == batch.value.branch
    with pytest.raises(WorkspaceError):
        mech.forward(np.array([0.5, -0.5]))

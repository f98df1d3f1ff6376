"""The reachability passes: a one-step problem solved by hand, the C kernel and its Python twin
agreeing on random problems (feasible or not), and the row limit of the C buffers."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import InputError
from thrustvec_opt.native.kernels import REACH_MAX_ROWS, native_available
from thrustvec_opt.native.reachability import reach

BACKENDS = [False] + ([True] if native_available() else [])


@pytest.mark.parametrize("native", BACKENDS)
def test_one_step_by_hand(native):
    # |u| <= 1 rad/s^2 on one segment of h = 0.5 rad: x1 = x0 + u, so from x0 = 0 the end value
    # x1 = 1 needs u = 1, and the controllable set of node 0 is x0 in [0, 2]
    a, b, c = np.array([[1.0, -1.0]]), np.zeros((1, 2)), np.ones((1, 2))
    status, x, lo, hi = reach(a, b, c, np.full(2, 10.0), np.array([0.5]), 0.0, 1.0, 1e-12, native=native)
    assert status == -1
    np.testing.assert_allclose(x, [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(lo, [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(hi, [2.0, 1.0], atol=1e-15)
    # x1 = 3 is out of reach from x0 = 0 (at most 1): the start is outside node 0's set [1, 4]
    status, *_ = reach(a, b, c, np.full(2, 10.0), np.array([0.5]), 0.0, 3.0, 1e-12, native=native)
    assert status == -2
    # an end value above the bound of the last node: its own set is empty
    status, *_ = reach(a, b, c, np.array([10.0, 0.5]), np.array([0.5]), 0.0, 1.0, 1e-12, native=native)
    assert status == 1


def _problem(rng, n, rows):
    """Rows a u + b x <= c of a speed and acceleration limit, with some random extra rows."""
    a = rng.uniform(-1.0, 1.0, (n, rows))
    b = rng.uniform(-0.5, 0.5, (n, rows))
    c = rng.uniform(0.5, 2.0, (n, rows))
    return a, b, c, rng.uniform(1.0, 3.0, n + 1), rng.uniform(0.01, 0.05, n)


@pytest.mark.skipif(not native_available(), reason="needs a C compiler")
def test_c_and_python_agree_on_random_problems():
    rng = np.random.default_rng(12)
    statuses = set()
    for trial in range(60):
        n, rows = int(rng.integers(5, 40)), int(rng.integers(1, REACH_MAX_ROWS + 1))
        args = _problem(rng, n, rows)
        x0, xn = float(rng.uniform(0, 1.5)), float(rng.uniform(0, 3.5))
        c_out = reach(*args, x0, xn, 1e-12, native=True)
        py_out = reach(*args, x0, xn, 1e-12, native=False)
        assert c_out[0] == py_out[0], trial
        statuses.add(c_out[0] if c_out[0] < 0 else "empty")
        if c_out[0] == -1:
            for got, want in zip(c_out[1:], py_out[1:]):
                np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
    assert -1 in statuses and len(statuses) > 1   # both feasible and infeasible problems were met


def test_more_rows_than_the_c_buffers_hold_are_refused():
    rng = np.random.default_rng(1)
    args = _problem(rng, 3, REACH_MAX_ROWS + 1)
    with pytest.raises(InputError, match=f"at most {REACH_MAX_ROWS} rows"):
        reach(*args, 0.0, 0.0, 1e-12, native=False)
    assert reach(*_problem(rng, 3, REACH_MAX_ROWS), 0.0, 0.0, 1e-12, native=False)[0] is not None

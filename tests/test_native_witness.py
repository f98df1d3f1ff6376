"""native.witness: the compiled tick witness is the numpy one bit for bit.

The witness itself is checked against exact rational arithmetic and against ruckig in
``test_planning_witness.py``; here its C loop against the numpy code (the one used without a
compiler) on the adversarial transitions of those tests, non-finite and zero states included.
"""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt.native import native_available
from thrustvec_opt.native import witness as native_witness
from thrustvec_opt.planning.enforce import _WITNESS_INV, witness_ratios

pytestmark = pytest.mark.skipif(not native_available(), reason="no C compiler: only the numpy witness exists")


def test_the_compiled_witness_is_the_numpy_one_bit_for_bit():
    from test_planning_witness import DT, LIM, _adversarial

    cases = _adversarial(LIM, DT, np.random.default_rng(3))
    pos = np.array([[s[0], e[0]] for s, e in cases]).reshape(-1, 2)
    vel = np.array([[s[1], e[1]] for s, e in cases]).reshape(-1, 2)
    acc = np.array([[s[2], e[2]] for s, e in cases]).reshape(-1, 2)
    vel[11, 0], acc[40, 1], pos[77, 0] = np.nan, np.inf, -np.inf
    acc[100:110] = 0.0
    compiled = witness_ratios(pos, vel, acc, LIM, DT)
    reference = witness_ratios(pos, vel, acc, LIM, DT, native=False)
    np.testing.assert_array_equal(compiled, reference)
    assert np.isnan(compiled).sum() >= 3 and np.isfinite(compiled).sum() > 10_000


def test_fewer_than_two_states_have_no_transition():
    lim = np.ones(6)
    assert native_witness.witness(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)), _WITNESS_INV, lim,
                                  1e-3).shape == (0,)

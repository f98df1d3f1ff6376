"""native.va: the v/a plan's check kernels, the second-order stroke jets against the third-order
ones of the CasADi VM and finite differences, and the ratio loop against numpy."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, native
from thrustvec_opt.native import va as va_native
from thrustvec_opt.native.toolchain import find_compiler

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def _curve(s):
    u = 0.24 * np.stack([np.sin(s), np.cos(2 * s)], axis=1)
    u1 = 0.24 * np.stack([np.cos(s), -2 * np.sin(2 * s)], axis=1)
    u2 = 0.24 * np.stack([-np.sin(s), -4 * np.cos(2 * s)], axis=1)
    u3 = 0.24 * np.stack([-np.cos(s), 8 * np.sin(2 * s)], axis=1)
    return u, u1, u2, u3


@pytest.mark.parametrize("geometry", [Geometry.paper(), Geometry.table1()], ids=["paper", "table1"])
@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "vm"])
def test_second_order_jets_are_the_vm_jets_and_finite_differences(geometry, compiled):
    if compiled and find_compiler() is None:
        pytest.skip("no C compiler")
    s = np.linspace(0.1, 2.0, 40)
    d1, d2 = va_native.jets2(geometry.parameters, *_curve(s)[:3], native=compiled)
    ref = native.stroke_jets(geometry.parameters, *_curve(s), native=False)
    np.testing.assert_allclose(d1, ref[1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d2, ref[2], rtol=1e-12, atol=1e-15)
    h = 1e-5
    d0 = [native.stroke_jets(geometry.parameters, *_curve(s + e * h), native=False)[0] for e in (-1, 1)]
    np.testing.assert_allclose((d0[1] - d0[0]) / (2 * h), d1, atol=2e-9)
    up, dn = (va_native.jets2(geometry.parameters, *_curve(s + e * h)[:3], native=compiled)[0] for e in (1, -1))
    np.testing.assert_allclose((up - dn) / (2 * h), d2, atol=2e-8)
    unreachable = va_native.jets2(geometry.parameters, *(np.array([[0.7, 0.7]]),) * 3, native=compiled)
    assert not np.all(np.isfinite(unreachable[0]))


@needs_compiler
def test_the_compiled_ratios_are_numpys():
    rng = np.random.default_rng(4)
    n, m = 300, 9
    b = rng.uniform(0.0, 2.0, n + 1)
    a = rng.normal(0.0, 1.0, n)
    ds = np.sort(rng.uniform(0.0, 0.01, (n, m)), axis=1)
    dd, ddd = rng.normal(0, 0.05, (n, m, 2)), rng.normal(0, 0.1, (n, m, 2))
    b[5], a[6], dd[7, 3, 1] = 1e-3, -40.0, np.nan  # a profile through b < 0, and a NaN derivative
    fast = va_native.ratios(b, a, ds, dd, ddd, (0.05, 0.04), (0.2, 0.25), native=True)
    slow = va_native.ratios(b, a, ds, dd, ddd, (0.05, 0.04), (0.2, 0.25), native=False)
    for x, y in zip(fast, slow):
        np.testing.assert_array_equal(x, y)
    assert np.isnan(fast[0][7]) and np.isnan(fast[1][7])

"""The compiled stroke jets: the same numbers as the CasADi VM, finite differences and the
mechanism's own inverse kinematics, for any geometry (the geometry is an input)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism, native
from thrustvec_opt.planning import WaypointPath


def _curve(s):
    """A chart curve with analytic derivatives: u = 0.3 (sin s, cos 2s) * 0.8."""
    u = 0.24 * np.stack([np.sin(s), np.cos(2 * s)], axis=1)
    u1 = 0.24 * np.stack([np.cos(s), -2 * np.sin(2 * s)], axis=1)
    u2 = 0.24 * np.stack([-np.sin(s), -4 * np.cos(2 * s)], axis=1)
    u3 = 0.24 * np.stack([-np.cos(s), 8 * np.sin(2 * s)], axis=1)
    return u, u1, u2, u3


@pytest.mark.parametrize("geometry", [Geometry.paper(), Geometry.table1()], ids=["paper", "table1"])
def test_jets_agree_with_the_vm_and_finite_differences(geometry):
    s = np.linspace(0.1, 2.0, 25)
    jets = native.stroke_jets(geometry.parameters, *_curve(s))
    vm = native.stroke_jets(geometry.parameters, *_curve(s), native=False)
    for a, b in zip(jets, vm):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
    mech = Mechanism(geometry)
    np.testing.assert_allclose(jets[0], mech.inverse_chart(_curve(s)[0], check_range=False), atol=1e-14)
    h = 1e-5
    for k in range(3):
        up = native.stroke_jets(geometry.parameters, *_curve(s + h))[k]
        dn = native.stroke_jets(geometry.parameters, *_curve(s - h))[k]
        np.testing.assert_allclose((up - dn) / (2 * h), jets[k + 1], atol=2e-7 * 10**k)


def test_bound_path_samples_are_the_jets_of_the_path():
    mech = Mechanism(Geometry.table1())
    path = WaypointPath([(0.0, 0.2), (1.0, 0.3), (2.5, 0.25)])
    s = np.linspace(0.0, path.length, 17)
    S = path.bind(mech).sample(s)
    # the symbolic composition (kept for the reference NLP) gives the same values
    ref = [np.asarray(x).T for x in path.bind(mech).function(s[None, :])]
    for a, b in zip((S.u, S.du, S.ddu, S.d, S.dd, S.ddd, S.dddd), ref):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-13)


def test_empty_input_gives_empty_output():
    out = native.stroke_jets(Geometry.paper().parameters, *(np.empty((0, 2)),) * 4)
    assert [o.shape for o in out] == [(0, 2)] * 4 + [(0, 3)]


def test_unreachable_points_give_negative_margins_and_nan_strokes():
    u = np.array([[0.7, 0.7]])
    d, *_, m = native.stroke_jets(Geometry.paper().parameters, u, u * 0, u * 0, u * 0)
    assert np.any(m < 0) and np.any(~np.isfinite(d))
    assert math.isfinite(float(np.min(m)))

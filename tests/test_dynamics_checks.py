"""The argument checks of the dynamics API (:mod:`thrustvec_opt.dynamics.checks`): each names the
argument and the first bad sample."""

from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.dynamics.checks import check_chart, check_number, check_singular, resolve_device, sample_rows
from thrustvec_opt.errors import InputError, ShapeError, WorkspaceError


def test_check_number():
    assert check_number("Payload", "mass", np.float32(0.5)) == 0.5
    for value, message in ((True, "must be a real number"), ("1", "must be a real number"),
                           (float("inf"), "must be finite")):
        with pytest.raises(InputError, match=f"Payload.mass {message}"):
            check_number("Payload", "mass", value)
    with pytest.raises(InputError, match=r"rho must be > 0"):
        check_number("PropellerLoad", "rho", 0.0, positive=True)
    with pytest.raises(InputError, match=r"must be >= 0"):
        check_number("Payload", "mass", -1.0, minimum=0.0)


def test_resolve_device():
    g = Geometry.table1()
    mech = Mechanism(g)
    assert resolve_device(mech) == (g, mech)
    geometry, made = resolve_device(g)
    assert geometry is g and made.geometry is g
    assert resolve_device(None)[0] == Geometry.paper()
    with pytest.raises(InputError, match="mechanism must be a Mechanism or a Geometry, got int"):
        resolve_device(3)


def test_sample_rows():
    np.testing.assert_array_equal(sample_rows("u", [0.1, 0.2]), [[0.1, 0.2]])
    with pytest.raises(ShapeError, match=r"u must have shape \[3, 2\], got \(2, 2\)"):
        sample_rows("u", np.zeros((2, 2)), 3)
    with pytest.raises(InputError, match=r"u_dot must be finite, got \[0.0, nan\] at sample 1"):
        sample_rows("u_dot", [[0.0, 0.0], [0.0, np.nan]])


def test_chart_and_singularity_checks_name_the_sample():
    mech = Mechanism(Geometry.paper())
    check_chart(mech, np.array([[0.1, 0.2]]))
    with pytest.raises(WorkspaceError, match="sample 1 is outside the hemisphere") as err:
        check_chart(mech, np.array([[0.1, 0.2], [0.8, 0.8]]))
    assert err.value.index == 1
    J = np.stack([np.eye(2), [[1.0, 2.0], [2.0, 4.0]]])
    with pytest.raises(WorkspaceError, match=r"singular at chart point \[0.3, 0.0\] \(sample 1\)") as err:
        check_singular(J, np.array([[0.0, 0.0], [0.3, 0.0]]))
    assert err.value.index == 1 and err.value.branch == "singular"

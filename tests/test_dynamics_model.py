"""The symbolic inverse-dynamics model (:mod:`thrustvec_opt.dynamics.model`): its parameter vector
and its functions per geometry (the physics is checked against Lagrange's equations in
test_dynamics.py)."""

from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry
from thrustvec_opt.dynamics.loads import Payload, PropellerLoad
from thrustvec_opt.dynamics.model import dynamics_functions, parameter_vector
from thrustvec_opt.errors import InputError


def test_parameter_vector_layout():
    payload = Payload(mass=0.5, inertia=[[1e-4, 1e-6, 2e-6], [1e-6, 2e-4, 3e-6], [2e-6, 3e-6, 3e-4]],
                      coulomb=0.3, viscous=2.0)
    load = PropellerLoad(thrust=7.0, torque=0.1, spin_rate=300.0)
    p = parameter_vector(payload, load, [1.0, 2.0, 3.0])
    assert p.shape == (25,)
    assert (p[0], p[2], p[5], p[7]) == (0.5, 1e-4, 1e-6, 3e-6)
    assert (p[13], p[14], p[17]) == (7.0, 0.1, 300.0)
    np.testing.assert_array_equal(p[20:], [1.0, 2.0, 3.0, 0.3, 2.0])
    np.testing.assert_array_equal(parameter_vector(payload, load, None)[20:23], 0.0)
    with pytest.raises(InputError, match="gravity must be a finite 3-vector"):
        parameter_vector(payload, load, [0.0, 1.0])


def test_functions_per_geometry():
    g = Geometry.table1()
    fns = dynamics_functions(g)
    assert dynamics_functions(g) is fns  # built once per geometry
    assert set(fns) == {"chart", "chart_w", "strokes", "strokes_w"}
    for kind, fn in fns.items():
        rates = ["ud", "udd"] if kind.startswith("chart") else ["vd", "vdd"]
        assert fn.name_in() == ["u", *rates, "p"] and fn.name_out() == ["f", "wrench", "Ju"]

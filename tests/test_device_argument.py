"""The device argument rule (docs/architecture.md): an analysis takes the device first, and a
Mechanism or a Geometry is accepted wherever one of them is."""
from __future__ import annotations

import importlib
import inspect
import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, InputTypeError, Mechanism
from thrustvec_opt.analysis import constraints, singularity, strokes
from thrustvec_opt.kinematics.mechanism import mechanism_of
from thrustvec_opt.model import loop_closure
from thrustvec_opt.studies import paper, sensitivity

#: Modules of analyses (functions of the device). Sub-commands, file formats and the planner's
#: objects (which hold their mechanism) are not analyses.
ANALYSES = ("analysis.workspace", "analysis.singularity", "analysis.strokes", "studies.paper", "studies.sensitivity",
            "analysis.constraints", "model.loop_closure", "native.codegen", "studies.extended_model",
            "studies.calibration", "studies.calibration_studies", "studies.design", "studies.optimise",
            "studies.multistart", "dynamics.statics", "sim.mujoco_model")
DEVICE = {"geometry", "mechanism", "mech"}
#: Design studies vary the device: the design space comes first, the base geometry after it.
DESIGN_STUDIES = {"studies.design.sweep", "studies.design.open_store", "studies.design.check_sweep_values",
                  "studies.optimise.optimise_design",
                  "studies.multistart.optimise_multistart", "studies.multistart.start_points"}
#: Modules being rewritten on another branch (dynamics, issue 16): emptied when it is merged.
PENDING: set = set()


def _functions():
    for name in ANALYSES:
        mod = importlib.import_module(f"thrustvec_opt.{name}")
        for fname in getattr(mod, "__all__", ()):
            obj = getattr(mod, fname, None)
            if inspect.isfunction(obj):
                yield f"{name}.{fname}", obj


def test_the_device_comes_first():
    late = []
    for qual, fn in _functions():
        params = list(inspect.signature(fn).parameters)
        device = [p for p in params if p in DEVICE]
        if device and params[0] not in DEVICE and qual not in DESIGN_STUDIES and qual.split(".")[0] not in PENDING:
            late.append(f"{qual}({', '.join(params[:4])}...)")
    assert late == [], "analyses whose device argument is not the first: " + "; ".join(late)


def test_mechanism_of_promotes_a_geometry_once_and_refuses_the_rest():
    g = Geometry.table1()
    m = mechanism_of(g)
    assert isinstance(m, Mechanism) and m.geometry == g and mechanism_of(g) is m
    own = Mechanism(g)
    assert mechanism_of(own) is own
    with pytest.raises(InputTypeError, match="Mechanism or Geometry, got str"):
        mechanism_of("table1")
    # an equal geometry under another name gets its own mechanism (its messages name it)
    renamed = g.replace(name="prototype")
    assert mechanism_of(renamed).geometry.name == "prototype" and mechanism_of(g).geometry.name == g.name


@pytest.mark.parametrize("call", [
    lambda dev: paper.stroke_extremes(dev, [math.radians(20)], 360),
    lambda dev: paper.origin_drift(dev, [math.radians(20)], 90)[1],
    lambda dev: paper.reproduce_table1(dev),
    lambda dev: strokes.stroke_extreme_on_cone(dev, math.radians(30), 3, "min", tol=1e-9),
    lambda dev: singularity.singularity_measure(dev, np.array([0.1, 0.2])),
    lambda dev: loop_closure.home_pose(dev),
    lambda dev: sensitivity.attitude_sensitivity(dev, 0.5, 0.3),
    lambda dev: constraints.default_constraints(dev).evaluate(0.4, 0.3),
], ids=["stroke_extremes", "origin_drift", "reproduce_table1", "stroke_extreme_on_cone", "singularity_measure",
        "home_pose", "attitude_sensitivity", "default_constraints"])
def test_a_geometry_and_its_mechanism_give_the_same_numbers(call):
    g = Geometry.table1()
    a, b = call(g), call(Mechanism(g))
    for x, y in zip(np.atleast_1d(a) if not isinstance(a, tuple) else a,
                    np.atleast_1d(b) if not isinstance(b, tuple) else b):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))

"""Input checking of the public API (issue 13, items 7, 11, 12): one rule for bad values and
types, empty in -> empty out, and every deliberate error a ThrustvecError."""
from __future__ import annotations

import ast
import inspect
import pathlib

import numpy as np
import pytest

import thrustvec_opt
from thrustvec_opt import Geometry, GeometryError, Mechanism, errors
from thrustvec_opt.errors import InputError, InputTypeError, ShapeError, ThrustvecError
from thrustvec_opt.kinematics.compiled import CompiledKinematics, find_compiler
from thrustvec_opt.model.geometry import LENGTH_RANGE

SRC = pathlib.Path(thrustvec_opt.__file__).parent


@pytest.fixture(scope="module")
def mech():
    return Mechanism(Geometry.paper())


@pytest.mark.parametrize("field, value", [("l1", 1e300), ("r", 1e200), ("R", 11.0), ("l2", 1e-5),
                                          ("stroke_max", 1e9), ("stroke_min", -20.0)])
def test_geometry_values_outside_physical_range_name_parameter_value_and_range(field, value):
    with pytest.raises(GeometryError) as info:
        Geometry.paper().replace(**{field: value})
    msg = str(info.value)
    assert f"Geometry.{field}" in msg and f"{value:.6g}" in msg and "physical range" in msg


def test_geometry_at_the_ends_of_the_physical_range_builds_a_mechanism():
    lo, hi = LENGTH_RANGE
    big = Mechanism(Geometry(l1=hi, l2=hi, l3=hi, r=hi / 2, R=hi * 0.9, stroke_min=-5, stroke_max=5))
    small = Mechanism(Geometry(l1=3 * lo, l2=3 * lo, l3=3 * lo, r=lo, R=2 * lo,
                               stroke_min=-1e-4, stroke_max=1e-4))
    for m in (big, small):
        d = m.inverse(0.3, 0.2)
        assert np.all(np.isfinite(d))
        np.testing.assert_allclose(m.forward(d).chart, m.forward(d).chart)
        assert abs(float(m.forward(d).beta) - 0.2) < 1e-9


BAD_NUMBERS = ["0.1", b"0.1", True, np.bool_(False), None, 1 + 1j, np.array(["a"]), [0.1, "x"],
               [[0.1, 0.2], [0.3]], object()]


@pytest.mark.parametrize("bad", BAD_NUMBERS, ids=repr)
def test_strings_bools_and_non_numbers_are_refused_everywhere(mech, bad):
    calls = [lambda: mech.inverse(bad, 0.2), lambda: mech.inverse(0.1, bad), lambda: mech.jacobian(bad, 0.1),
             lambda: mech.margins(0.1, bad), lambda: mech.pose(bad, 0.1), lambda: mech.inverse_chart(bad),
             lambda: mech.forward(bad), lambda: mech.forward(bad, 0.0)]
    if bad is not None:  # guess=None means "start at home"
        calls.append(lambda: mech.forward(0.0, 0.0, guess=bad))
    if find_compiler():
        ck = CompiledKinematics(Geometry.paper(), mechanism=mech)
        calls += [lambda: ck.inverse(bad, 0.1), lambda: ck.inverse_chart(bad), lambda: ck.forward_one(bad, 0.0)]
    for call in calls:
        with pytest.raises(InputTypeError) as info:
            call()
        assert isinstance(info.value, ValueError) and isinstance(info.value, TypeError)


def test_empty_in_empty_out(mech):
    e = np.array([])
    assert mech.inverse(e, e).shape == (0, 2)
    assert mech.inverse(np.zeros((0, 3)), 0.1).shape == (0, 3, 2)
    assert mech.inverse_chart(np.zeros((0, 2))).shape == (0, 2)
    assert mech.jacobian(e, e).shape == (0, 2, 2) and mech.jacobian_chart(np.zeros((0, 2))).shape == (0, 2, 2)
    assert mech.margins(e, e).shape == (0, 3) and mech.is_reachable(e, e).shape == (0,)
    assert mech.pose(e, e).rotation.shape == (0, 3, 3)
    res = mech.forward(np.zeros((0, 2)), pose=True)
    assert res.alpha.shape == res.beta.shape == (0,) and res.chart.shape == (0, 2)
    assert res.pose.axis.shape == (0, 3) and res.residual == 0.0
    assert mech.forward(e, e).alpha.shape == (0,)


def test_forward_guess_of_the_wrong_shape_is_a_shape_error(mech):
    d = mech.inverse(np.zeros(3), np.full(3, 0.2))
    with pytest.raises(ShapeError, match=r"guess .*\(3, 2\).*got shape \(2, 2\)"):
        mech.forward(d, guess=np.zeros((2, 2)))
    # broadcasting guesses still work
    np.testing.assert_allclose(mech.forward(d, guess=np.zeros(2)).beta, 0.2, atol=1e-12)


@pytest.mark.parametrize("alpha", [1e308, -1e5, 2e4])
def test_huge_precession_refused(mech, alpha):
    with pytest.raises(InputError, match="too large"):
        mech.inverse(alpha, 0.1)


@pytest.mark.parametrize("kw", [{"tol": True}, {"tol": "1e-9"}, {"tol": -1.0}, {"max_iter": True},
                                {"max_iter": 2.5}, {"max_iter": 0}])
def test_forward_options_refused_by_one_rule(mech, kw):
    with pytest.raises(InputError):
        mech.forward(0.0, 0.0, **kw)


def test_error_hierarchy():
    value_errors = [errors.InputError, errors.ShapeError, errors.InputTypeError, errors.GeometryError,
                    errors.WorkspaceError]
    for cls in value_errors:
        assert issubclass(cls, ThrustvecError) and issubclass(cls, ValueError)
    assert issubclass(errors.InputTypeError, TypeError)
    for cls in (errors.ConvergenceError, errors.BackendError):
        assert issubclass(cls, ThrustvecError) and issubclass(cls, RuntimeError)
    # every class the errors module defines is in the documented tree
    defined = {n for n, c in inspect.getmembers(errors, inspect.isclass) if issubclass(c, Exception)}
    assert all(name in errors.__doc__ for name in defined)


BUILTIN = {"ValueError", "TypeError", "RuntimeError", "KeyError", "IndexError", "AttributeError", "Exception"}


def _bare_raises(path: pathlib.Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name) and exc.id in BUILTIN:
                yield f"{path.relative_to(SRC)}:{node.lineno}: raise {exc.id}"


def test_no_bare_builtin_raise_anywhere():
    files = list(SRC.rglob("*.py"))
    bare = [hit for p in files for hit in _bare_raises(p)]
    # sweep.parse_values raises and catches a bare ValueError internally to share one message;
    # a __getattr__ must raise AttributeError (the attribute protocol), not a value error
    bare = [b for b in bare if not b.startswith("cli/sweep.py") and not b.endswith("raise AttributeError")]
    assert bare == []


# ------------------------------------------------------------ value problems named, not KeyError
def test_unknown_names_and_shapes_are_package_errors_naming_them():
    from thrustvec_opt import ExportError, GeometryError, InputError, ShapeError
    from thrustvec_opt.model.drive import DriveTrain
    from thrustvec_opt.model.loop_closure import solve
    from thrustvec_opt.studies.calibration_studies import table1_study
    from thrustvec_opt.studies.sensitivity import explain_misses

    with pytest.raises(GeometryError, match=r"unknown Geometry field\(s\) \['rr'\]"):
        Geometry.paper().replace(rr=0.07)
    with pytest.raises(ExportError, match="one dict of AxisDrive fields per axis"):
        DriveTrain.from_dict({"d2": {}})
    with pytest.raises(ExportError, match=r"drive of d2: unknown field\(s\) \['gear'\]"):
        DriveTrain.from_dict({"d2": {"gear": 1.0}, "d3": {}})
    with pytest.raises(ShapeError, match="guess must broadcast"):
        solve(Mechanism(), np.zeros(2), guess=np.zeros(5))
    with pytest.raises(InputError, match=r"unknown free parameter\(s\) \['bogus'\]"):
        explain_misses(Geometry.paper(), free=["r", "bogus"])
    res = table1_study()[0]
    with pytest.raises(InputError, match="unknown parameter 'x'"):
        res.value("x")
    with pytest.raises(InputError, match="'R' was not a free parameter"):
        res.uncertainty("R")


def test_planner_inputs_accept_numpy_numbers_and_refuse_the_rest_by_name(monkeypatch):
    from thrustvec_opt import ActuatorLimitsError, BackendError, PlanningError
    from thrustvec_opt.native import reachability as native
    from thrustvec_opt.planning import ActuatorLimits, StartState

    assert StartState(np.int64(1), np.float32(0.5)).speed == 1.0  # numpy integers are numbers too
    with pytest.raises(PlanningError, match="start state speed must be a finite number"):
        StartState(True)
    with pytest.raises(ActuatorLimitsError, match="v_max"):
        ActuatorLimits.from_mm(None, 200, 2000)  # named by the constructor, not a TypeError
    # asking for the compiled kernel where there is none is an error, as for the stroke jets
    monkeypatch.setattr(native, "planner_library", lambda: None)  # a machine without a C compiler
    args = (np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), np.ones(2), np.ones(1), 0.0, 0.0, 1e-12)  # 1 step
    with pytest.raises(BackendError, match="C compiler"):
        native.reach(*args, native=True)
    assert native.reach(*args)[0] is not None  # the default falls back to the Python loop

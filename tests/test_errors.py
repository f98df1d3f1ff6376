"""errors.py holds every exception class of the package, all exported from the top level."""
from __future__ import annotations

import ast
import importlib
import pathlib
import warnings

import pytest

import thrustvec_opt
from thrustvec_opt import errors

SRC = pathlib.Path(thrustvec_opt.__file__).parent


def _exception_classes_defined_outside_errors():
    """(module, class) for every class deriving from an exception, defined outside errors.py."""
    found = []
    for path in SRC.rglob("*.py"):
        if path.name == "errors.py" and path.parent == SRC:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                bases = {ast.unparse(b) for b in node.bases}
                if any(b.endswith(("Error", "Exception", "Warning")) for b in bases):
                    found.append((str(path.relative_to(SRC)), node.name))
    return found


def test_every_exception_class_lives_in_errors_py():
    stray = _exception_classes_defined_outside_errors()
    assert stray == [], f"exception classes outside errors.py: {stray}"


def test_every_error_is_exported_from_the_top_level():
    classes = [name for name, obj in vars(errors).items()
               if isinstance(obj, type) and issubclass(obj, BaseException)]
    assert len(classes) >= 15
    for name in classes:
        assert getattr(thrustvec_opt, name) is getattr(errors, name), name
        assert name in thrustvec_opt.__all__, name
        assert name in errors.__all__, name


def test_value_problems_are_value_errors():
    value_problems = ["InputError", "ShapeError", "InputTypeError", "GeometryError", "DeviceLimitsError",
                      "HomeInfeasibleError", "DesignSpaceError", "ActuatorLimitsError", "WorkspaceError",
                      "PlanningError", "ExportError", "OutputPathError", "ResourceLimitError"]
    for name in value_problems:
        cls = getattr(errors, name)
        assert issubclass(cls, ValueError) and issubclass(cls, errors.ThrustvecError), name
    for name in ["ConvergenceError", "BackendError"]:
        cls = getattr(errors, name)
        assert issubclass(cls, RuntimeError) and not issubclass(cls, ValueError), name


def test_the_modules_that_raise_them_still_offer_them():
    # existing imports (from thrustvec_opt.io.setpoints import ExportError, ...) keep working, and it is
    # the same class, so `except` clauses written against either path catch it
    for module, name in [("io.setpoints", "ExportError"), ("util.fileio", "OutputPathError"),
                         ("util.resources", "ResourceLimitError"), ("studies.optimise", "DesignSpaceError"),
                         ("analysis.constraints", "HomeInfeasibleError"), ("planning", "PlanningError"),
                         ("kinematics.compiled", "CompiledFallbackWarning"), ("util.docblocks", "DocsBlockError")]:
        mod = importlib.import_module(f"thrustvec_opt.{module}")
        assert getattr(mod, name) is getattr(errors, name), (module, name)


@pytest.mark.parametrize("module, old, new", [("analysis.constraints", "LimitsError", "DeviceLimitsError"),
                                              ("planning", "LimitError", "ActuatorLimitsError"),
                                              ("planning.limits", "LimitError", "ActuatorLimitsError")])
def test_renamed_errors_warn_under_their_old_names(module, old, new):
    mod = importlib.import_module(f"thrustvec_opt.{module}")
    with pytest.warns(DeprecationWarning, match=new):
        cls = getattr(mod, old)
    assert cls is getattr(errors, new)
    with pytest.raises(AttributeError, match="no attribute"):
        getattr(mod, "NoSuchError")  # noqa: B009 - the attribute access is what is tested


def test_the_limits_errors_say_which_limits_they_are_about():
    from thrustvec_opt.analysis.constraints import DeviceLimits
    from thrustvec_opt.planning import ActuatorLimits

    with pytest.raises(errors.DeviceLimitsError, match="cone_limit"):
        DeviceLimits(cone_limit=-1.0)
    with pytest.raises(errors.ActuatorLimitsError, match="v_max"):
        ActuatorLimits(v_max=-1.0, a_max=1.0, j_max=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not issubclass(errors.DeviceLimitsError, errors.ActuatorLimitsError)

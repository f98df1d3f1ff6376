"""thrustvec_opt: kinematics, workspace, planning and export for an RS+2PRS vector propeller.

The Python API is SI throughout: metres, radians, seconds. The subpackages, by role (lowest
first; docs/architecture.md has the rules and the import order):

* ``util`` -- signals, atomic files, memory estimates, documentation blocks, the version
* ``model`` -- the geometry, the symbolic closed form, attitudes and the axis chart, the
  loop-closure model, the drive trains
* ``native`` -- the C toolchain, the one loader of compiled libraries, generated C, kernels
* ``kinematics`` -- ``Mechanism`` (inverse/forward kinematics, Jacobians, poses), compiled batches
* ``analysis`` -- device limits and constraints, singularities, the workspace boundary
* ``dynamics`` -- inverse dynamics and statics (actuator forces)
* ``io`` -- setpoint files for the actuators
* ``planning`` -- paths, the v/a and jerk stages, ruckig, the ``Planner``
* ``studies`` -- sweeps, design, optimisation, calibration, tolerances, the paper
* ``plotting`` -- every figure; ``sim`` -- MuJoCo; ``report`` -- the main job; ``cli`` -- ``thrustvec``

The flat module paths of earlier releases (``thrustvec_opt.workspace``, ...) still import, with
a ``DeprecationWarning`` naming the new one (``legacy``).
"""
from __future__ import annotations

import importlib

from . import legacy
from .errors import (
    ActuatorLimitsError,
    BackendError,
    CompiledFallbackWarning,
    CompilerError,
    ConvergenceError,
    DesignSpaceError,
    DeviceLimitsError,
    DocsBlockError,
    ExportError,
    GeometryError,
    HomeInfeasibleError,
    InputError,
    InputTypeError,
    ManoeuvreConsistencyError,
    OutputPathError,
    PlanningError,
    ResourceLimitError,
    ShapeError,
    SweepError,
    SweepStoreError,
    ThrustvecError,
    WorkspaceError,
)

#: The classes of the facade, imported on first use: ``import thrustvec_opt`` (and the console
#: script, which must install its signal handlers before CasADi loads, ~0.3 s) stays cheap.
_LAZY = {"Geometry": "model.geometry", "Mechanism": "kinematics.mechanism", "Pose": "kinematics.pose",
         "ForwardResult": "kinematics.forward", "__version__": "util.version"}

__all__ = [
    "Geometry", "Mechanism", "Pose", "ForwardResult",
    # every exception class (thrustvec_opt.errors), importable from the top level
    "ThrustvecError", "InputError", "ShapeError", "InputTypeError", "GeometryError", "DeviceLimitsError",
    "HomeInfeasibleError", "DesignSpaceError", "ActuatorLimitsError", "WorkspaceError", "PlanningError",
    "ManoeuvreConsistencyError",
    "ExportError", "OutputPathError", "ResourceLimitError", "SweepStoreError", "SweepError", "ConvergenceError",
    "BackendError",
    "CompilerError",
    "DocsBlockError", "CompiledFallbackWarning",
    "__version__",
]

legacy.install()


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value   # once: later lookups do not come here
        return value
    # "from thrustvec_opt import workspace" of the flat layout: the moved module, with a warning
    if name in legacy.MOVED:
        return legacy.moved_module(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

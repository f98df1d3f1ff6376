"""thrustvec_opt: kinematics, workspace, planning and export for an RS+2PRS vector propeller.

The Python API is SI throughout: metres, radians, seconds.
"""
from __future__ import annotations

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
    OutputPathError,
    PlanningError,
    ResourceLimitError,
    ShapeError,
    SweepError,
    SweepStoreError,
    ThrustvecError,
    WorkspaceError,
)
from .geometry import Geometry
from .kinematics import ForwardResult, Mechanism, Pose
from .version import __version__

__all__ = [
    "Geometry", "Mechanism", "Pose", "ForwardResult",
    # every exception class (thrustvec_opt.errors), importable from the top level
    "ThrustvecError", "InputError", "ShapeError", "InputTypeError", "GeometryError", "DeviceLimitsError",
    "HomeInfeasibleError", "DesignSpaceError", "ActuatorLimitsError", "WorkspaceError", "PlanningError",
    "ExportError", "OutputPathError", "ResourceLimitError", "SweepStoreError", "SweepError", "ConvergenceError",
    "BackendError",
    "CompilerError",
    "DocsBlockError", "CompiledFallbackWarning",
    "__version__",
]

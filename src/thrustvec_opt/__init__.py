"""thrustvec_opt: kinematics, workspace, planning and export for an RS+2PRS vector propeller.

The Python API is SI throughout: metres, radians, seconds.
"""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version as _version

from .errors import ConvergenceError, GeometryError, ThrustvecError, WorkspaceError
from .geometry import Geometry
from .kinematics import ForwardResult, Mechanism, Pose

try:
    __version__ = _version("thrustvec_opt")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = [
    "Geometry", "Mechanism", "Pose", "ForwardResult",
    "ThrustvecError", "GeometryError", "WorkspaceError", "ConvergenceError", "__version__",
]

"""The import paths of the flat layout (before issue 25), kept working for one release.

``import thrustvec_opt.workspace`` and ``from thrustvec_opt import workspace`` give the module
that now lives at ``thrustvec_opt.analysis.workspace`` -- the same module object, so its
functions, classes and constants are the new ones -- with a ``DeprecationWarning`` that names
the new path. Three modules became packages of the same name (``dynamics``, ``kinematics``,
``native``): their packages re-export the old public names, so those paths need nothing here.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings

__all__ = ["MOVED", "install", "moved_module"]

#: old module (relative to thrustvec_opt) -> its new place.
MOVED = {
    "interrupt": "util.interrupt", "version": "util.version", "fileio": "util.fileio",
    "resources": "util.resources", "docblocks": "util.docblocks",
    "geometry": "model.geometry", "symbolic": "model.symbolic", "attitude": "model.attitude",
    "loop_closure": "model.loop_closure",
    "toolchain": "native.toolchain", "codegen": "native.codegen", "batchlib": "native.batch",
    "compiled": "kinematics.compiled",
    "constraints": "analysis.constraints", "singularity": "analysis.singularity", "workspace": "analysis.workspace",
    "statics": "dynamics.statics",
    "export": "io.setpoints",
    "sweeps": "studies.sweeps", "design": "studies.design", "optimise": "studies.optimise",
    "calibration": "studies.calibration", "sensitivity": "studies.sensitivity", "paper": "studies.paper",
    "mujoco_model": "sim.mujoco_model",
}
_PACKAGE = __name__.rpartition(".")[0]


def moved_module(old: str):
    """The module formerly at ``thrustvec_opt.<old>``, with a DeprecationWarning naming its new path.

    Parameters
    ----------
    old : str
        The old module name relative to the package (a key of :data:`MOVED`).

    Returns
    -------
    module
        ``thrustvec_opt.<MOVED[old]>``.
    """
    new = f"{_PACKAGE}.{MOVED[old]}"
    warnings.warn(f"{_PACKAGE}.{old} moved to {new}: import it from there (the old path works until the "
                  f"next release)", DeprecationWarning, stacklevel=3)
    return importlib.import_module(new)


class _Loader(importlib.abc.Loader):
    def __init__(self, old: str):
        self.old = old

    def create_module(self, spec):
        return moved_module(self.old)

    def exec_module(self, module):
        # the module is the new one, already executed: nothing to run
        return None


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        head, _, old = fullname.partition(".")
        if head != _PACKAGE or old not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, _Loader(old))


def install() -> None:
    """Serve the old paths (idempotent; called by the package's ``__init__``)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())

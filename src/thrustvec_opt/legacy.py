"""The import paths of the flat layout (before issue 25), kept working for one release.

``import thrustvec_opt.workspace`` and ``from thrustvec_opt import workspace`` give the module
that now lives at ``thrustvec_opt.analysis.workspace`` -- the same module object, so its
functions, classes and constants are the new ones -- with a ``DeprecationWarning`` that names
the new path. A module that was split into several (``calibration``, ``sweeps``, ``optimise``)
is served by a module of the old name whose attributes are looked up in the new modules, in
order, so ``thrustvec_opt.sweeps.Grid`` is ``thrustvec_opt.studies.grid.Grid``. Three modules
became packages of the same name (``dynamics``, ``kinematics``, ``native``): their packages
re-export the old public names, so those paths need nothing here.
"""
from __future__ import annotations

import importlib
import importlib.machinery
import sys
import types
import warnings

__all__ = ["MOVED", "install", "moved_module", "new_places"]

#: old module (relative to thrustvec_opt) -> its new place, or the places its parts went (the
#: first holds the old module's main concept).
MOVED = {
    "interrupt": "util.interrupt", "version": "util.version", "fileio": "util.fileio",
    "resources": "util.resources", "docblocks": "util.docblocks",
    "geometry": "model.geometry", "symbolic": "model.symbolic", "attitude": "model.attitude",
    "loop_closure": "model.loop_closure",
    "toolchain": "native.toolchain", "codegen": "native.codegen", "batchlib": "native.batch",
    "compiled": "kinematics.compiled",
    "constraints": ("analysis.constraints", "analysis.device_limits"),
    "singularity": ("analysis.singularity", "analysis.singularity_measure", "analysis.singularity_classification",
                    "analysis.singularity_maps"),
    "workspace": "analysis.workspace",
    "statics": "dynamics.statics",
    "export": "io.setpoints",
    "sweeps": ("studies.sweeps", "studies.grid", "studies.sweep_store", "studies.executors"),
    "design": "studies.design", "optimise": ("studies.optimise", "studies.multistart"),
    "calibration": ("studies.calibration", "studies.extended_model", "studies.calibration_studies"),
    "sensitivity": "studies.sensitivity", "paper": "studies.paper",
    "mujoco_model": "sim.mujoco_model",
}
_PACKAGE = __name__.rpartition(".")[0]


def new_places(old: str) -> tuple[str, ...]:
    """The full names of the modules that hold what ``thrustvec_opt.<old>`` held.

    Parameters
    ----------
    old : str
        The old module name relative to the package (a key of :data:`MOVED`).

    Returns
    -------
    tuple of str
        One name for a moved module; several, main concept first, for a split one.
    """
    places = MOVED[old]
    return tuple(f"{_PACKAGE}.{p}" for p in ((places,) if isinstance(places, str) else places))


def moved_module(old: str):
    """The module formerly at ``thrustvec_opt.<old>``, with a DeprecationWarning naming its new path.

    Parameters
    ----------
    old : str
        The old module name relative to the package (a key of :data:`MOVED`).

    Returns
    -------
    module
        The new module itself; for a split module, a module of the old name whose attributes
        are those of the new modules (the first that has a name wins).
    """
    places = new_places(old)
    where = places[0] if len(places) == 1 else ", ".join(places[:-1]) + " and " + places[-1]
    warnings.warn(f"{_PACKAGE}.{old} moved to {where}: import it from there (the old path works until the "
                  f"next release)", DeprecationWarning, stacklevel=3)
    modules = [importlib.import_module(p) for p in places]
    if len(modules) == 1:
        return modules[0]
    return _Joined(f"{_PACKAGE}.{old}", modules)


class _Joined(types.ModuleType):
    """The old module of a split one: its names, looked up in the new modules."""

    def __init__(self, name: str, modules: list):
        super().__init__(name, f"Moved: the parts of {name} are in {', '.join(m.__name__ for m in modules)}.")
        self._modules = modules
        self.__all__ = [n for m in modules for n in getattr(m, "__all__", ())]

    def __getattr__(self, name: str):
        for m in self._modules:
            if hasattr(m, name):
                return getattr(m, name)
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __dir__(self) -> list[str]:
        return sorted({n for m in self._modules for n in dir(m)})


class _Loader:  # the loader protocol; importlib.abc would cost ~50 ms of the console script's start
    def __init__(self, old: str):
        self.old = old

    def create_module(self, spec):
        return moved_module(self.old)

    def exec_module(self, module):
        # the module is the new one (or a view of the new ones), already executed: nothing to run
        return None


class _Finder:  # the meta path finder protocol
    def find_spec(self, fullname, path=None, target=None):
        head, _, old = fullname.partition(".")
        if head != _PACKAGE or old not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, _Loader(old))


def install() -> None:
    """Serve the old paths (idempotent; called by the package's ``__init__``)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())

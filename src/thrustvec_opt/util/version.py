"""The installed version of thrustvec_opt, in a module of its own.

Modules that stamp their output with the version (generated C, compiled-library keys, exported
files) import it from here rather than from the package ``__init__``, which imports most of the
package: a submodule importing its own package would run against a half-initialised package.
"""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

__all__ = ["__version__"]

try:
    __version__ = _version("thrustvec_opt")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

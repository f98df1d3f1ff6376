"""Every exception class of thrustvec_opt, in one module.

Every error the package raises on purpose is a :class:`ThrustvecError`; every value problem
(a bad argument, an unreachable attitude, a file that does not verify) is also a
:class:`ValueError`, so callers that only know the standard library can still catch it; every
error names the offending value and the limit it violates::

    ThrustvecError (Exception)
    |-- InputError (ValueError)            an argument has a bad value: a count, a name, an option
    |   |-- ShapeError                     an array has the wrong shape (names expected and got)
    |   `-- InputTypeError (TypeError)     an argument has the wrong type: a string or bool where a
    |                                      number is expected, not a Geometry / Mechanism / ...
    |                                      (both a ValueError and a TypeError)
    |-- GeometryError (ValueError)         a geometry or limit parameter is non-physical
    |   |-- DeviceLimitsError              a DeviceLimits field (workspace constraints) is non-physical
    |   |-- HomeInfeasibleError            the home pose already violates an enabled constraint
    |   `-- DesignSpaceError               a design optimisation's free parameter or bounds are invalid
    |-- ActuatorLimitsError (ValueError)   an ActuatorLimits field (v/a/j of the sliders) is non-physical
    |-- WorkspaceError (ValueError)        an attitude or stroke pair cannot be reached
    |-- PlanningError (ValueError)         a planning request is infeasible (names constraint and point)
    |   `-- ManoeuvreConsistencyError      a vehicle manoeuvre's simulated setpoints miss its plan (names the tolerance)
    |-- ExportError (ValueError)           a setpoint file cannot be written or does not verify
    |-- OutputPathError (ValueError)       an output path cannot be written
    |-- ResourceLimitError (ValueError)    a request would need more memory or work than is available
    |-- SweepStoreError (ValueError)       a sweep store belongs to another sweep or is damaged
    |-- SweepError (RuntimeError)          the executor of a sweep failed (what was stored stays)
    |-- ConvergenceError (RuntimeError)    an iterative solve ran out of budget (carries the
    |                                      residual): not a value problem, the input may be fine
    `-- BackendError (RuntimeError)        a requested backend (the C compiler) is unavailable
        `-- CompilerError (OSError)        the C compiler could not be run, or failed (the
                                           compiled paths catch it and fall back to the VM)

    DocsBlockError (ValueError)            a generated block of a document is missing or malformed
                                           (maintenance tooling; not a ThrustvecError)
    CompiledFallbackWarning (RuntimeWarning)  the compiled path is unavailable, the CasADi VM is used

The command line (:mod:`thrustvec_opt.cli`) prints any ThrustvecError as one line and exits 2.
Renamed in 0.2 (the old names still import, with a DeprecationWarning): ``LimitsError`` ->
:class:`DeviceLimitsError`, ``LimitError`` -> :class:`ActuatorLimitsError`.
"""
from __future__ import annotations

import math
import warnings

__all__ = ["ManoeuvreConsistencyError", "ThrustvecError", "InputError", "ShapeError", "InputTypeError", "GeometryError",
           "DeviceLimitsError", "HomeInfeasibleError", "DesignSpaceError", "ActuatorLimitsError",
           "WorkspaceError", "PlanningError", "ExportError", "OutputPathError", "ResourceLimitError",
           "SweepStoreError", "SweepError",
           "ConvergenceError", "BackendError", "CompilerError", "DocsBlockError", "CompiledFallbackWarning",
           "fmt_attitude", "renamed"]


class ThrustvecError(Exception):
    """Base class of every error raised by thrustvec_opt."""


class InputError(ThrustvecError, ValueError):
    """An argument has a bad value (names the argument, its value and the accepted range)."""


class ShapeError(InputError):
    """An array argument has the wrong shape (names the expected and the given shape)."""


class InputTypeError(InputError, TypeError):
    """An argument has the wrong type, e.g. a string or a bool where a number is expected.

    Both a :class:`ValueError` (like every input problem here) and a :class:`TypeError`.
    """


class GeometryError(ThrustvecError, ValueError):
    """A geometry or limit parameter is non-physical (names the parameter and its value)."""


class DeviceLimitsError(GeometryError):
    """A :class:`~thrustvec_opt.analysis.device_limits.DeviceLimits` field is non-physical.

    These are the device's workspace limits (stroke range, cone, clearances, singularity margin);
    the sliders' motion limits are :class:`ActuatorLimitsError`'s.
    """


class HomeInfeasibleError(GeometryError):
    """The home pose (beta = 0) already violates an enabled constraint.

    Parameters
    ----------
    message : str
        The error text.
    constraint : str
        The violated constraint's name (also the attribute ``constraint``).
    value : float
        g at home, in the constraint's unit (see :mod:`thrustvec_opt.analysis.constraints`; also the
        attribute ``value``).
    """

    def __init__(self, message: str, *, constraint: str, value: float):
        super().__init__(message)
        self.constraint = constraint
        self.value = value


class DesignSpaceError(GeometryError):
    """A free parameter, its bounds or the starting design are invalid.

    Parameters
    ----------
    message : str
        The error text.
    parameter : str or None, optional
        The offending design parameter (also the attribute ``parameter``).
    """

    def __init__(self, message: str, *, parameter: str | None = None):
        super().__init__(message)
        self.parameter = parameter


class ActuatorLimitsError(ThrustvecError, ValueError):
    """An :class:`~thrustvec_opt.planning.ActuatorLimits` field (slider v/a/j) is non-physical.

    Names the field and the value.
    """


class WorkspaceError(ThrustvecError, ValueError):
    """An attitude or stroke pair cannot be reached by the mechanism.

    Parameters
    ----------
    message : str
        The error text (names the value and the limit).
    attitude : tuple[float, float] or None, optional
        (alpha, beta) in radians of the first offending sample, when known.
    branch : str or None, optional
        The kinematic branch or limit that fails (for example ``"bar 2 (P2-R2-S2)"``).
    index : int or None, optional
        Flat index of the first offending sample in a vectorised call.
    strokes : tuple[float, float] or None, optional
        (d2, d3) [m] of the offending sample, when known.

    Attributes
    ----------
    attitude, branch, index, strokes
        As given.
    """

    def __init__(self, message: str, *, attitude=None, branch=None, index=None, strokes=None):
        super().__init__(message)
        self.attitude = attitude
        self.branch = branch
        self.index = index
        self.strokes = strokes


class PlanningError(ThrustvecError, ValueError):
    """A planning request is infeasible.

    Parameters
    ----------
    message : str
        The error text.
    constraint : str | None
        The violated constraint (for example ``"v_max[d2]"`` or ``"bar 2 (P2-R2-S2)"``).
    waypoint : int | None
        Index of the offending waypoint, when the request is a waypoint list.
    s : float | None
        Path parameter of the offending path point [rad of thrust-direction travel].
    attitude : tuple[float, float] | None
        (alpha, beta) [rad] of the offending point.
    """

    def __init__(self, message: str, *, constraint=None, waypoint=None, s=None, attitude=None):
        super().__init__(message)
        self.constraint = constraint
        self.waypoint = waypoint
        self.s = s
        self.attitude = attitude


class ExportError(ThrustvecError, ValueError):
    """A trajectory cannot be exported (names the sample, the quantity and the limit).

    Also raised for a file that is not a complete, unaltered setpoint export.

    Parameters
    ----------
    message : str
        The error text.
    sample : int or None, optional
        Index of the first offending sample (also the attribute ``sample``).
    limit : str or None, optional
        The violated limit or quantity, e.g. ``"v_max[d2]"`` (also the attribute ``limit``).
    """

    def __init__(self, message: str, *, sample: int | None = None, limit: str | None = None):
        super().__init__(message)
        self.sample = sample
        self.limit = limit


class OutputPathError(ThrustvecError, ValueError):
    """An output path cannot be written (a folder where a file is expected, read-only, ...)."""


class ResourceLimitError(ThrustvecError, ValueError):
    """A request would need more memory (or work) than is available; says what would fit."""


class SweepStoreError(ThrustvecError, ValueError):
    """A sweep store cannot be used: another grid, not a store, damaged; says what to do."""


class SweepError(ThrustvecError, RuntimeError):
    """The executor failed (a worker died, the cluster is gone): the sweep stopped; what was
    stored stays, and the message says how to resume."""


class ConvergenceError(ThrustvecError, RuntimeError):
    """An iterative solve did not converge; ``residual`` holds the last residual (SI units).

    Parameters
    ----------
    message : str
        The error text.
    residual : float
        Last residual of the solve, in the unit of its equations (m for the kinematics).
    index : int or None, optional
        Flat index of the offending sample in a vectorised call.
    """

    def __init__(self, message: str, *, residual: float, index=None):
        super().__init__(message)
        self.residual = residual
        self.index = index


class BackendError(ThrustvecError, RuntimeError):
    """A backend that was asked for explicitly is not available (e.g. no C compiler)."""


class CompilerError(BackendError, OSError):
    """The C compiler could not be run, or ran and failed (its output is in the message).

    An ``OSError`` too, like the cache directory that cannot be written: the compiled paths
    catch both and fall back to the CasADi VM with one :class:`CompiledFallbackWarning`."""


class DocsBlockError(ValueError):
    """A document does not have exactly one well-formed block of the given name."""


class CompiledFallbackWarning(RuntimeWarning):
    """Issued once per process when the compiled path is unavailable and the VM is used."""


def fmt_attitude(alpha: float, beta: float) -> str:
    """Format an attitude given in radians as degrees for messages.

    Parameters
    ----------
    alpha, beta : float
        Precession and nutation [rad].

    Returns
    -------
    str
        ``"(alpha=... deg, beta=... deg)"``, 6 significant digits.
    """
    return f"(alpha={math.degrees(alpha):.6g} deg, beta={math.degrees(beta):.6g} deg)"


def renamed(module: str, **aliases):
    """A module ``__getattr__`` that keeps old exception names importable, with a warning.

    Parameters
    ----------
    module : str
        The module's ``__name__`` (for messages).
    **aliases : type
        Old name -> the class it is now.

    Returns
    -------
    callable
        ``__getattr__(name)``: the new class for an old name (with a :class:`DeprecationWarning`
        naming the new one), else :class:`AttributeError`.
    """
    def __getattr__(name: str):
        if name in aliases:
            new = aliases[name]
            warnings.warn(f"{module}.{name} is deprecated: use thrustvec_opt.errors.{new.__name__}",
                          DeprecationWarning, stacklevel=2)
            return new
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__


class ManoeuvreConsistencyError(PlanningError):
    """The simulated stroke setpoints do not reproduce the OCP's plan within a tolerance.

    Parameters
    ----------
    message : str
        What failed, with the numbers.
    constraint : str
        The tolerance that failed (``"track"``, ``"heading"``, ``"depth"``, ``"point"``).
    measured, tolerance : float
        The measured difference and its tolerance (SI: m or rad).
    """

    def __init__(self, message: str, *, constraint: str, measured: float, tolerance: float):
        super().__init__(message, constraint=constraint)
        self.measured = measured
        self.tolerance = tolerance

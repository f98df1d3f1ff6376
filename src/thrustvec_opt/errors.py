"""Exception hierarchy of thrustvec_opt.

Every value problem is a subclass of :class:`ValueError`, so callers that only know the
standard library can still catch it; every error names the offending value and the limit.
"""
from __future__ import annotations

import math


class ThrustvecError(Exception):
    """Base class of every error raised by thrustvec_opt."""


class GeometryError(ThrustvecError, ValueError):
    """A geometry or limit parameter is non-physical (names the parameter and its value)."""


class WorkspaceError(ThrustvecError, ValueError):
    """An attitude or stroke pair cannot be reached by the mechanism.

    Attributes
    ----------
    attitude : tuple[float, float] | None
        (alpha, beta) in radians of the first offending sample, when known.
    branch : str | None
        The kinematic branch or limit that fails (for example ``"bar 2 (P2-R2-S2)"``).
    index : int | None
        Flat index of the first offending sample in a vectorised call.
    """

    def __init__(self, message: str, *, attitude=None, branch=None, index=None, strokes=None):
        super().__init__(message)
        self.attitude = attitude
        self.branch = branch
        self.index = index
        self.strokes = strokes


class ConvergenceError(ThrustvecError, RuntimeError):
    """An iterative solve did not converge; ``residual`` holds the last residual (SI units)."""

    def __init__(self, message: str, *, residual: float, index=None):
        super().__init__(message)
        self.residual = residual
        self.index = index


def fmt_attitude(alpha: float, beta: float) -> str:
    """Format an attitude given in radians as degrees for messages."""
    return f"(alpha={math.degrees(alpha):.6g} deg, beta={math.degrees(beta):.6g} deg)"

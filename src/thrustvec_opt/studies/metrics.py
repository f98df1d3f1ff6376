"""Custom metrics of a design sweep: what a metrics object declares, and its checks.

:func:`thrustvec_opt.studies.design.sweep` evaluates :func:`~thrustvec_opt.studies.design.evaluate_design`
at every point by default. ``sweep(grid, metrics=M)`` evaluates a caller's object ``M`` instead,
one that follows :class:`SweepMetrics`:

* ``M.names`` / ``M.units``: the metric fields of the table, in order, and their SI units;
* ``M.parameters`` / ``M.parameter_units``: extra parameters the grid may vary besides
  :data:`~thrustvec_opt.studies.design.SWEEPABLE` (an actuator's ``v_max`` [m/s], a vehicle
  speed [m/s], ...), and their units;
* ``M(geometry, limits, **values) -> dict``: the metrics of one point, ``values`` the point's
  extra parameters (those the grid varies; the object's own defaults stand for the others);
* optionally ``M.check_parameters(values)``: refuse bad grid values before any work (raise a
  ValueError naming the value); and ``M.identity``: a string that fixes its results (default
  ``repr(M)``), part of the store's key, so that a store of another metric set is refused.

``M`` is sent to the workers (a process pool, a Dask cluster), so it must pickle: an instance
of a module-level class (a frozen dataclass is the natural choice), not a lambda or a closure.
:func:`metric_spec` checks all of it once, before the sweep starts.
"""
from __future__ import annotations

import numbers
import pickle
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import InputError, InputTypeError

__all__ = ["SweepMetrics", "MetricSpec", "metric_spec", "metric_units", "RESERVED"]

#: Field names a metric or parameter may not take: the store's row index and the error text.
RESERVED = ("index", "error")


@runtime_checkable
class SweepMetrics(Protocol):
    """What a custom metrics object of :func:`~thrustvec_opt.studies.design.sweep` provides.

    Attributes
    ----------
    names : tuple of str
        The metric fields, in table order (Python identifiers).
    units : tuple of str
        Their SI units (``"1"`` for a ratio), one per name.
    parameters : tuple of str
        Extra parameters a grid may vary (besides the design's SWEEPABLE fields).
    parameter_units : tuple of str
        Their SI units, one per parameter.
    """

    names: tuple
    units: tuple
    parameters: tuple
    parameter_units: tuple

    def __call__(self, geometry, limits, **values) -> dict:
        """The metrics of one design point.

        Parameters
        ----------
        geometry : Geometry
            The point's design (SI).
        limits : DeviceLimits
            Its device limits.
        **values : float
            The point's values of the extra parameters the grid varies (SI).

        Returns
        -------
        dict
            Every name of ``names`` -> a float (SI).
        """


@dataclass(frozen=True)
class MetricSpec:
    """A checked metrics object and what the sweep needs of it (built by :func:`metric_spec`).

    Parameters
    ----------
    metrics : SweepMetrics
        The caller's object.
    names, units : tuple of str
        Its metric fields and their units.
    parameters, parameter_units : tuple of str
        Its extra grid parameters and their units.
    identity : str
        ``module.Class identity``: part of the store's key.
    """

    metrics: object
    names: tuple
    units: tuple
    parameters: tuple
    parameter_units: tuple
    identity: str

    def check_values(self, values: dict) -> None:
        """Check the grid's values of the extra parameters (before any work).

        Parameters
        ----------
        values : dict
            Parameter name -> ndarray of its grid values (SI).

        Raises
        ------
        InputError
            A value given twice (it would only repeat its rows).
        ValueError
            What the object's ``check_parameters`` refuses (its own message).
        """
        for name, a in values.items():
            u, counts = np.unique(a, return_counts=True)
            if np.any(counts > 1):
                unit = self.parameter_units[self.parameters.index(name)]
                raise InputError(f"sweep value {name}: the value {float(u[counts > 1][0]):g} {unit} is given more "
                                 f"than once (it would only repeat its rows)")
        check = getattr(self.metrics, "check_parameters", None)
        if values and check is not None:
            check({k: np.asarray(v, dtype=float) for k, v in values.items()})

    def evaluate(self, geometry, limits, values: dict) -> dict:
        """The metrics of one point, checked (every declared name, a real number each).

        Parameters
        ----------
        geometry : Geometry
            The point's design.
        limits : DeviceLimits
            Its device limits.
        values : dict
            The point's extra parameter values (SI).

        Returns
        -------
        dict
            Name -> float, in the order of :attr:`names`.

        Raises
        ------
        InputTypeError
            The object returned no dict, or a value that is not a real number.
        InputError
            The dict misses a declared name or has an undeclared one.
        """
        out = self.metrics(geometry, limits, **values)
        if not isinstance(out, dict):
            raise InputTypeError(f"metrics {type(self.metrics).__name__} returned {type(out).__name__}, "
                                 f"not a dict of {', '.join(self.names)}")
        missing = [n for n in self.names if n not in out]
        extra = [n for n in out if n not in self.names]
        if missing or extra:
            raise InputError(f"metrics {type(self.metrics).__name__} returned the names {sorted(out)}: "
                             + (f"missing {missing}" if missing else "") + ("; " if missing and extra else "")
                             + (f"undeclared {extra}" if extra else ""))
        result = {}
        for n in self.names:
            v = out[n]
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Real, np.floating, np.integer)):
                raise InputTypeError(f"metrics {type(self.metrics).__name__} returned {n} = {v!r:.60}, "
                                     f"not a real number")
            result[n] = float(v)
        return result

    def units_by_name(self) -> dict:
        """Units of the parameters and metrics by name (for :func:`~thrustvec_opt.studies.design.save_table`).

        Returns
        -------
        dict
            Name -> SI unit.
        """
        return dict(zip(self.parameters + self.names, self.parameter_units + self.units))


def _names(owner: str, what: str, value) -> tuple:
    if isinstance(value, str) or not isinstance(value, (tuple, list)):
        raise InputTypeError(f"{owner}.{what} must be a tuple of strings, got {value!r:.80}")
    out = tuple(value)
    for n in out:
        if not isinstance(n, str):
            raise InputTypeError(f"{owner}.{what} must hold strings, got {n!r:.60}")
    return out


def _identity(metrics, owner: str) -> str:
    ident = getattr(metrics, "identity", None)
    if ident is None:
        ident = repr(metrics)
        if " at 0x" in ident:
            raise InputError(f"metrics {owner}: its repr {ident!r:.80} names a memory address, so a stopped sweep "
                             f"could never be resumed from its store: give it a stable repr (a dataclass) or an "
                             f"attribute 'identity' (a string that changes whenever its results would)")
    if not isinstance(ident, str):
        raise InputTypeError(f"metrics {owner}.identity must be a string, got {type(ident).__name__}")
    cls = type(metrics)
    return f"{cls.__module__}.{cls.__qualname__} {ident}"


def metric_spec(metrics, sweepable) -> MetricSpec:
    """Check a custom metrics object once, before a sweep (see the module docstring).

    Parameters
    ----------
    metrics : SweepMetrics
        The caller's object.
    sweepable : sequence of str
        The design's own grid parameters (an extra parameter may not take one of their names).

    Returns
    -------
    MetricSpec
        The checked object with its names, units and identity.

    Raises
    ------
    InputTypeError
        Not callable, a declaration that is not a tuple of strings, or an object that does not
        pickle (it is sent to the workers).
    InputError
        An empty, duplicated, reserved (``index``, ``error``) or non-identifier name; a name that
        is both a metric and a parameter, or a parameter that is a design field; units that do
        not match the names; a repr that names a memory address (no stable identity).
    """
    owner = type(metrics).__name__
    if not callable(metrics):
        raise InputTypeError(f"metrics must be callable as metrics(geometry, limits, **values) -> dict, got "
                             f"{owner}")
    for attr in ("names", "units"):
        if not hasattr(metrics, attr):
            raise InputTypeError(f"metrics {owner} must declare '{attr}' (a tuple of strings)")
    names = _names(owner, "names", metrics.names)
    units = _names(owner, "units", metrics.units)
    params = _names(owner, "parameters", getattr(metrics, "parameters", ()))
    punits = _names(owner, "parameter_units", getattr(metrics, "parameter_units", ()))
    if not names:
        raise InputError(f"metrics {owner}.names is empty: a sweep needs at least one metric")
    for what, ns, us in (("names", names, units), ("parameters", params, punits)):
        if len(us) != len(ns):
            raise InputError(f"metrics {owner}: {len(ns)} {what} but {len(us)} units ({what} {list(ns)}, "
                             f"units {list(us)})")
        for n in ns:
            if not n.isidentifier():
                raise InputError(f"metrics {owner}.{what}: {n!r} is not a valid field name (a Python identifier)")
            if n in RESERVED:
                raise InputError(f"metrics {owner}.{what}: {n!r} is reserved for the table's own field")
        seen = [n for i, n in enumerate(ns) if n in ns[:i]]
        if seen:
            raise InputError(f"metrics {owner}.{what}: {seen[0]!r} is declared twice")
    both = [n for n in params if n in names]
    if both:
        raise InputError(f"metrics {owner}: {both[0]!r} is both a metric and a parameter")
    clash = [n for n in params + names if n in sweepable]
    if clash:
        raise InputError(f"metrics {owner}: {clash[0]!r} is already a design parameter of the sweep "
                         f"({', '.join(sweepable)}): name it otherwise")
    identity = _identity(metrics, owner)
    try:
        pickle.dumps(metrics)
    except Exception as exc:  # noqa: BLE001 - any pickling failure means the same to the caller
        raise InputTypeError(f"metrics {owner} does not pickle ({type(exc).__name__}: {exc}); it is sent to the "
                             f"sweep's workers: use an instance of a module-level class, not a lambda or a "
                             f"closure") from None
    return MetricSpec(metrics, names, units, params, punits, identity)


def metric_units(metrics) -> dict:
    """Units of a custom metrics object's fields by name, for the header of a CSV table.

    Parameters
    ----------
    metrics : SweepMetrics
        The object (checked as by :func:`metric_spec`).

    Returns
    -------
    dict
        Parameter and metric name -> SI unit (``save_table(table, path, units=metric_units(M))``).

    Raises
    ------
    InputError, InputTypeError
        As :func:`metric_spec`.
    """
    return metric_spec(metrics, ()).units_by_name()


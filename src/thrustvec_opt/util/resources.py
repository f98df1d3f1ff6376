"""Estimates of what a request will cost, checked before the work starts.

A request that cannot fit is refused with a one-line :class:`ResourceLimitError` saying
what it would need and what would fit, instead of being OOM-killed minutes later.
"""
from __future__ import annotations

import math
import os
import sys

from ..errors import ResourceLimitError

__all__ = ["ResourceLimitError", "available_memory", "check_memory", "check_samples", "progress_enabled", "round_up"]

#: Peak memory per sample of a vectorised CasADi evaluation (kinematics, measures) [bytes]:
#: measured ~500 B per node for the singularity map in one batch; with slack.
BYTES_PER_EVALUATED_SAMPLE = 1000

#: Share of the available memory a single request may plan to use.
MEMORY_SHARE = 0.5


def available_memory() -> int:
    """Memory available to new allocations (Linux MemAvailable; else physical memory).

    Returns
    -------
    int
        Bytes: MemAvailable of ``/proc/meminfo``, else the available physical pages, else 8 GiB.
    """
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 * 1024**3


def check_memory(needed: float, what: str, fits) -> None:
    """Raise :class:`ResourceLimitError` when ``needed`` bytes exceed half the available memory.

    Parameters
    ----------
    needed : float
        Planned peak memory of the request [bytes].
    what : str
        Describes the request ("resolution 1e-06 deg: 3.6e+08 precession samples").
    fits : callable
        ``fits(budget_bytes) -> str``: the text of what would fit ("a resolution >= 0.0003 deg").

    Raises
    ------
    ResourceLimitError
        If ``needed`` > :data:`MEMORY_SHARE` * :func:`available_memory`.
    """
    budget = MEMORY_SHARE * available_memory()
    if needed > budget:
        raise ResourceLimitError(f"{what} would need ~{_size(needed)} of memory, but only {_size(budget)} "
                                 f"(half of the available memory) can be used: use {fits(budget)}")


def check_samples(count: float, what: str, *, bytes_per_sample: float = BYTES_PER_EVALUATED_SAMPLE) -> None:
    """Refuse (before allocating) ``count`` samples evaluated in one batch when they would not fit.

    Parameters
    ----------
    count : float
        Number of samples.
    what : str
        Describes the request (for the message).
    bytes_per_sample : float, optional
        Peak memory per sample [bytes] (default :data:`BYTES_PER_EVALUATED_SAMPLE`).

    Raises
    ------
    ResourceLimitError
        When they would not fit in memory; the message names the largest count that would.
    """
    check_memory(float(count) * bytes_per_sample, f"{what} ({float(count):.3g} samples)",
                 lambda budget: f"at most {int(budget // bytes_per_sample)} samples")


def round_up(x: float, digits: int = 2) -> float:
    """``x`` > 0 rounded up to ``digits`` significant digits (a suggested bound that holds).

    Parameters
    ----------
    x : float
        A positive number (any unit).
    digits : int, optional
        Significant digits (default 2).

    Returns
    -------
    float
        The smallest number >= x (to a 1e-12 relative slack) with ``digits`` significant digits.
    """
    scale = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.ceil(x / scale * (1 - 1e-12)) * scale


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1024 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PB"


def progress_enabled(progress, expected_seconds: float) -> bool:
    """Whether to show a progress bar.

    Parameters
    ----------
    progress : bool or None
        True/False forces it; None decides by ``expected_seconds``.
    expected_seconds : float
        Estimated duration of the work [s].

    Returns
    -------
    bool
        ``progress`` if given; else whether the work is expected to take more than ~2 s and
        stderr is a terminal.
    """
    if progress is not None:
        return bool(progress)
    return expected_seconds > 2.0 and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()

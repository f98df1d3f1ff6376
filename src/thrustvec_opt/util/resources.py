"""Estimates of what a request will cost, checked before the work starts, and its progress.

A request that cannot fit is refused with a one-line :class:`ResourceLimitError` saying
what it would need and what would fit, instead of being OOM-killed minutes later. Work that takes
more than ~2 s shows progress on stderr (:func:`progress_bar`): a bar on a terminal, one plain
line every 10 s (and at the end) in a log or a pipe; ``TQDM_DISABLE=1`` silences it.
"""
from __future__ import annotations

import io
import math
import os
import sys

from tqdm import tqdm

from ..errors import ResourceLimitError

__all__ = ["ResourceLimitError", "available_memory", "check_memory", "check_samples",
           "progress_bar", "round_up", "LOG_INTERVAL", "SHOW_AFTER"]

#: Seconds between two progress lines away from a terminal.
LOG_INTERVAL = 10.0
#: Seconds of work before a progress bar appears (quick work shows none).
SHOW_AFTER = 2.0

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


class _Lines(io.TextIOBase):
    """tqdm's stream away from a terminal: every refresh a line of its own (no carriage returns
    piling up in a log)."""

    def __init__(self, stream):
        self._stream = stream
        self._last = ""

    def write(self, text: str) -> int:
        line = text.replace("\r", "").strip()
        if line and line != self._last:   # the closing refresh repeats the last one
            self._stream.write(line + "\n")
            self._stream.flush()
            self._last = line
        return len(text)

    def flush(self) -> None:
        self._stream.flush()


def progress_bar(iterable=None, *, total: float | None = None, desc: str, unit: str, expected_seconds: float,
                 progress: bool | None = None, initial: float = 0):
    """A progress bar (tqdm) for work that may take more than ~2 s.

    Parameters
    ----------
    iterable : iterable, optional
        What to iterate over (as ``tqdm(iterable)``); else update the bar by hand.
    total : float, optional
        The number of ``unit`` the work has (default ``len(iterable)`` where it has one).
    desc : str
        What the work is, e.g. ``"workspace boundary"``.
    unit : str
        What is counted, e.g. ``"alpha"``.
    expected_seconds : float
        Estimated duration of the work [s] (an estimate can be wrong: the bar appears only once
        the work has taken :data:`SHOW_AFTER` s, unless ``progress`` forces it).
    progress : bool, optional
        True shows the bar from the start, False never; None (default) after :data:`SHOW_AFTER`
        s of work.
    initial : float, optional
        Units already done (a resumed sweep).

    Returns
    -------
    tqdm.tqdm
        On a terminal (stderr is a tty) the usual bar, removed when done; elsewhere a line every
        :data:`LOG_INTERVAL` s and a last one when done; nothing for work shorter than
        :data:`SHOW_AFTER` s or with ``progress=False``.
    """
    if progress is False:
        return tqdm(iterable, total=total, disable=True)
    # quick work shows nothing: tqdm's delay keeps the bar hidden for its first seconds
    delay = 0.0 if progress else SHOW_AFTER
    if hasattr(sys.stderr, "isatty") and sys.stderr.isatty():
        return tqdm(iterable, total=total, desc=desc, unit=unit, initial=initial, leave=False, delay=delay)
    return tqdm(iterable, total=total, desc=desc, unit=unit, initial=initial, file=_Lines(sys.stderr), delay=delay,
                mininterval=LOG_INTERVAL, maxinterval=LOG_INTERVAL, ascii=True, leave=True,
                bar_format="{desc}: {n_fmt}/{total_fmt} {unit} ({percentage:3.0f} %, {elapsed} elapsed, "
                           "about {remaining} left)")

"""The console script ``thrustvec`` (and ``python -m thrustvec_opt``): signal handlers first.

Importing the command line loads CasADi, numpy and matplotlib (~0.3 s). A Ctrl-C or SIGTERM in
that time must stop the program like one during the work -- one line, exit status 130 or 143 --
not with an import traceback or a silent death, so this module installs its handlers before it
imports anything of the package beyond its cheap ``__init__``. (The interpreter's own start,
before any of the package's code runs, is outside its reach: about 20 ms.)
"""
from __future__ import annotations

import importlib
import os
import signal
import sys

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run ``thrustvec`` with the arguments ``argv`` (default ``sys.argv[1:]``).

    Parameters
    ----------
    argv : list of str, optional
        The arguments.

    Returns
    -------
    int
        The exit status of :func:`thrustvec_opt.cli.main`, or 130 (SIGINT) / 143 (SIGTERM) for a
        signal that arrives while the command line is imported.
    """
    received: list[int] = []

    def early(signum, frame):
        received.append(signum)
        raise KeyboardInterrupt

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, early)
    try:
        # the heavy import, deferred until the handlers are in place (the point of this module)
        cli = importlib.import_module("thrustvec_opt.cli")
    except BaseException:
        # an extension's import that the signal interrupted can surface it as its own error
        # (numpy: "ImportError: PyCapsule_Import could not import module datetime")
        if not received:
            raise
        terminated = received[0] == signal.SIGTERM
        print("thrustvec: terminated (SIGTERM)" if terminated else "thrustvec: interrupted", file=sys.stderr)
        _leave(143 if terminated else 130)
    code = cli.main(argv)
    if code in (130, 143):
        _leave(code)
    return code


def _leave(code: int) -> None:
    """Exit after a signal: the work has unwound (temporaries removed, files as they were, one
    line said), so leave without the interpreter's finalization, where an extension whose call
    (or import) the signal cut short has been seen to abort the process ("Fatal Python error:
    PyThreadState_Get", status -6 instead of 143; once in ~100 trials under load)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)

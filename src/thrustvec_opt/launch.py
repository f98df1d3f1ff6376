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
    except KeyboardInterrupt:
        if received and received[0] == signal.SIGTERM:
            print("thrustvec: terminated (SIGTERM)", file=sys.stderr)
            return 143
        print("thrustvec: interrupted", file=sys.stderr)
        return 130
    code = cli.main(argv)
    if code in (130, 143):
        # Stopped by a signal: the work has unwound (temporaries removed, files as they were, one
        # line said). Leave without the interpreter's finalization, where an extension whose
        # call the signal cut short has been seen to abort the process ("Fatal Python error:
        # PyThreadState_Get", status -6 instead of 143; once in ~100 trials under load).
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code

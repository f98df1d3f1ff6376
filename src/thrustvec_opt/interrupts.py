"""Interrupts during CasADi/IPOPT solves: always an interrupt, never a result or "infeasible".

CasADi checks for Python signals inside its solvers and turns a KeyboardInterrupt raised there
into a failed solve (IPOPT status ``NonIpopt_Exception_Thrown`` or ``User_Requested_Stop``),
so a Ctrl-C would come back as "no feasible solution". :func:`solver_guard` records SIGINT and
SIGTERM while a solve runs and re-raises them afterwards: SIGINT as :class:`KeyboardInterrupt`,
SIGTERM through the handler that was installed before (the CLI's exits with status 143; the
default handler ends the process).
"""
from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["solver_guard"]


@contextlib.contextmanager
def solver_guard():
    """Context manager around a CasADi solve (see the module doc). Outside the main thread
    (where Python cannot install handlers) it is a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def handler(signum, frame):
        received.append(signum)
        # stop the solver at its next signal check
        raise KeyboardInterrupt

    old_int = signal.signal(signal.SIGINT, handler)
    old_term = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    except KeyboardInterrupt:
        if not received:
            received.append(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
    if received:
        if signal.SIGTERM in received:
            signal.raise_signal(signal.SIGTERM)
        raise KeyboardInterrupt

"""Ctrl-C and SIGTERM during CasADi solves: always an interruption, never a result.

CasADi polls for signals inside its solvers; on one it swallows the Python exception,
prints a warning and returns a status such as ``NonIpopt_Exception_Thrown`` or
``User_Requested_Stop``, which a caller would take for a failed (or, worse, a finished)
solve. :func:`call_solver` records the signal instead, hides CasADi's warning about it and,
once the solver has returned, delivers the signal the way the process had asked for:
SIGINT as :class:`KeyboardInterrupt`, SIGTERM to its previous handler (the CLI exits 143;
without a handler the process terminates).
"""
from __future__ import annotations

import contextlib
import functools
import io
import os
import signal
import sys
import threading

__all__ = ["call_solver", "received", "checkpoint", "interruptible"]

#: Signals recorded by the CLI's handlers during the current command, in order. A library
#: may swallow the exception such a handler raises (a solver turning it into a status); the
#: record survives, so that :func:`checkpoint` and the CLI still stop.
received: list[int] = []


def checkpoint() -> None:
    """Raise :class:`KeyboardInterrupt` if a signal was recorded (see :data:`received`).

    Called before a result is committed (the rename of an atomic write), so that nothing
    computed after a swallowed interrupt is ever written.

    Raises
    ------
    KeyboardInterrupt
        If :data:`received` is not empty.
    """
    if received:
        raise KeyboardInterrupt


_SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None)


@contextlib.contextmanager
def _recording_signals():
    """Record SIGINT/SIGTERM (raising KeyboardInterrupt so that CasADi stops); yields the list."""
    got: list[int] = []
    previous = {}
    if threading.current_thread() is threading.main_thread():
        def record(signum, _frame):
            got.append(signum)
            # on record for the call's own checkpoints too (a long loop inside it stops at the
            # next one even where a library swallowed the exception); taken back at the end
            received.append(signum)
            raise KeyboardInterrupt

        for s in _SIGNALS:
            old = signal.getsignal(s)
            if old is not signal.SIG_IGN and old is not None:
                previous[s] = old
                signal.signal(s, record)
    try:
        yield got, previous
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
        for signum in got:   # the delivery below records it again where the caller's handler does
            with contextlib.suppress(ValueError):
                received.remove(signum)


def _deliver(signum: int, previous) -> None:
    """Act on ``signum`` as the handler in place before the solve would have."""
    old = previous.get(signum, signal.SIG_DFL)
    if callable(old):
        old(signum, None)  # default_int_handler raises KeyboardInterrupt; the CLI's exits 143
        raise KeyboardInterrupt  # a handler that returns: the solve was stopped all the same
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)
    raise KeyboardInterrupt  # not reached where the default action terminates the process


def _swallowed_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is a KeyboardInterrupt that a C extension turned into something else.

    A signal handler that raises while a SWIG wrapper (CasADi) or numpy's C code is running
    surfaces as ``SystemError: ... returned a result with an exception set``, the interrupt
    in its context.
    """
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def interruptible(func):
    """Decorator: a SIGINT/SIGTERM during ``func`` always ends it as an interruption.

    Some C extensions swallow the KeyboardInterrupt a signal handler raises (a type
    conversion that clears the error and tries the next one) or turn it into a SystemError,
    and the call would then return a result computed past the interrupt, or fail with
    another error. While ``func`` runs the signals are recorded; when it ends with a signal on
    record, whatever it returned or raised, the signal is delivered the way the process had
    asked for (see :func:`call_solver`). Nested uses deliver once, at the outermost call.

    Parameters
    ----------
    func : callable
        The function to guard (called in the main thread for the signals to be recorded).

    Returns
    -------
    callable
        ``func`` wrapped: same arguments and result; an interruption raises
        :class:`KeyboardInterrupt` (or ends the process on SIGTERM without a handler).
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with _recording_signals() as (got, previous):
            try:
                result = func(*args, **kwargs)
            except BaseException as exc:
                if not (got or _swallowed_interrupt(exc)):
                    raise
                if not got:
                    got.append(signal.SIGINT)
                result = None
        if got:
            _deliver(got[0], previous)
        return result

    return wrapper


def call_solver(solver, /, **kwargs):
    """``solver(**kwargs)`` for a CasADi ``nlpsol``/``rootfinder``/``Function``, interruptible.

    A SIGINT or SIGTERM during the call is delivered after it returns (see the module
    docstring), also when the solver itself swallowed it (its status then reads
    ``NonIpopt_Exception_Thrown``). CasADi's own stderr output is passed through afterwards.

    Parameters
    ----------
    solver : casadi.Function
        The solver or function to call.
    **kwargs
        Its named inputs (``x0``, ``lbx``, ``p``, ...).

    Returns
    -------
    dict
        The solver's outputs, as returned by it.

    Raises
    ------
    KeyboardInterrupt
        After a SIGINT during the call (or a SIGTERM where the previous handler raises or
        returns); a SIGTERM without a handler terminates the process.
    """
    real_stderr = sys.stderr
    captured = io.StringIO()
    with _recording_signals() as (received_here, previous):
        sys.stderr = captured
        try:
            out = solver(**kwargs)
        except KeyboardInterrupt:
            if not received_here:
                received_here.append(signal.SIGINT)
            out = None
        finally:
            sys.stderr = real_stderr
    text = captured.getvalue()
    # Off the main thread no handler records the signal, but CasADi still reports catching it.
    if received_here or "KeyboardInterruptException" in text:
        _deliver(received_here[0] if received_here else signal.SIGINT, previous)
    if text:
        real_stderr.write(text)
    return out

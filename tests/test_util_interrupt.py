"""Ctrl-C and SIGTERM stop the work: exit 130/143, one line, no traceback, no result, no partial file."""
import signal
import threading
import time

import casadi as ca
import numpy as np
import pytest
from signal_helpers import interrupt_cli

from thrustvec_opt.util.interrupt import call_solver


@pytest.fixture(scope="module")
def slow_nlp():
    """An NLP that takes IPOPT well over a second (hundreds of iterations on 2000 variables)."""
    x = ca.MX.sym("x", 2000)
    f = ca.sumsqr(ca.sin(x) - ca.cos(x[::-1]) ** 3)
    g = ca.vertcat(*[ca.sumsqr(x[i:i + 50]) - 1 for i in range(0, 1900)])
    return ca.nlpsol("slow", "ipopt", {"x": x, "f": f, "g": g},
                     {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 3000,
                      "ipopt.tol": 1e-14})


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_solver_interrupt_is_raised_not_returned_as_a_status(signum, capfd, slow_nlp):
    solver = slow_nlp
    previous = signal.getsignal(signal.SIGTERM)

    class Terminated(Exception):
        pass

    def on_term(*_):
        raise Terminated

    signal.signal(signal.SIGTERM, on_term)
    try:
        timer = threading.Timer(0.2, signal.raise_signal, (signum,))
        timer.start()
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt if signum == signal.SIGINT else Terminated):
            call_solver(solver, x0=np.linspace(0, 1, 2000), lbg=0, ubg=0)
        timer.join()
    finally:
        signal.signal(signal.SIGTERM, previous)
    # the solve stopped (a full solve takes seconds) and CasADi's own warning was not shown
    assert solver.stats()["return_status"] == "NonIpopt_Exception_Thrown"
    assert time.monotonic() - t0 < 5.0
    assert "KeyboardInterruptException" not in capfd.readouterr().err


def test_uninterrupted_solver_result_and_warnings_pass_through():
    x = ca.SX.sym("x")
    solver = ca.nlpsol("q", "ipopt", {"x": x, "f": (x - 2) ** 2},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    sol = call_solver(solver, x0=0.0)
    assert float(sol["x"]) == pytest.approx(2.0, abs=1e-8)
    assert solver.stats()["success"]


def _assert_one_line_interrupted(rc, out, err, command, expected_rc):
    assert rc == expected_rc, err
    word = "interrupted" if expected_rc == 130 else "terminated"
    assert err.strip().splitlines() == [err.strip()] and err.startswith(f"thrustvec {command}: {word}"), err
    assert "Traceback" not in err
    assert "optimal geometry" not in out and "verified" not in out


@pytest.mark.parametrize("signum, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_optimise_interrupted_during_ipopt_exits_130_or_143_without_a_result(tmp_path, signum, rc):
    # ~2.5 CPU s in: past the starting workspace boundary, inside the IPOPT rounds (~7 s in all)
    res = interrupt_cli(["optimise", "--free", "r=60:90", "--free", "R=120:180"], signum, after_cpu=2.5,
                        cwd=tmp_path)
    _assert_one_line_interrupted(*res[:3], "optimise", rc)
    assert res[3] < 3.0  # the rest of the optimisation (~4 s of CPU) is not awaited


@pytest.mark.parametrize("signum, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_sweep_interrupt_cancels_pending_points_and_stops_within_a_second(tmp_path, signum, rc):

    out = tmp_path / "table.csv"
    res = interrupt_cli(["sweep", "--vary", "r=60:90:0.25", "--json", "--out", str(out), "--workers", "2"],
                        signum, after_cpu=1.5, cwd=tmp_path)
    code, stdout, err, seconds = res
    assert code == rc, err
    assert err.strip() == f"thrustvec sweep: {'interrupted' if rc == 130 else 'terminated (SIGTERM)'}", err
    assert stdout == "" and not out.exists() and not list(tmp_path.glob(".*.tmp"))
    # 121 points at ~0.5 s each on 2 workers would take ~30 s more; a point in flight is not awaited
    # (measured: 0.11-0.17 s from the signal to the exit; the bound leaves room for a loaded machine)
    assert seconds < 5.0, seconds


def test_sweep_never_starts_more_workers_than_points(monkeypatch):
    import concurrent.futures as cf

    from thrustvec_opt.studies import design

    seen = []

    class Recording(cf.ThreadPoolExecutor):
        def __init__(self, max_workers=None, initializer=None):
            seen.append(max_workers)
            super().__init__(max_workers=max_workers)

    monkeypatch.setattr(design.cf, "ProcessPoolExecutor", Recording)
    table = design.sweep({"r": [0.065, 0.07]}, progress=False, max_workers=1000)
    assert seen == [2] and table.size == 2 and not any(table["error"])


@pytest.mark.parametrize("signum, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_report_leaves_the_previous_report_complete(tmp_path, signum, rc):
    from thrustvec_opt.report import report_files

    out = tmp_path / "results"
    out.mkdir()
    old = {name: f"old {name}" for name in report_files()}
    for name, text in old.items():
        (out / name).write_text(text)
    # ~2 CPU s in: Table 1 and the fits are written, the figures are under way (~16 s in all)
    code, stdout, err, _ = interrupt_cli(["report", "--out", str(out), "--json"], signum, after_cpu=2.0,
                                         cwd=tmp_path)
    assert code == rc, err
    assert err.strip() == f"thrustvec report: {'interrupted' if rc == 130 else 'terminated (SIGTERM)'}", err
    assert {p.name: p.read_text() for p in out.iterdir()} == old
    assert [p.name for p in tmp_path.iterdir()] == ["results"]  # no temporary folder left


@pytest.mark.parametrize("signum, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_workspace_interrupted_writes_nothing_and_exits_130_or_143(tmp_path, signum, rc):
    out = tmp_path / "ws"
    code, stdout, err, seconds = interrupt_cli(["workspace", "--out", str(out), "--resolution", "0.05"], signum,
                                               after_cpu=1.0, cwd=tmp_path)
    assert code == rc, err
    assert err.strip() == f"thrustvec workspace: {'interrupted' if rc == 130 else 'terminated (SIGTERM)'}"
    assert stdout == "" and (not out.exists() or not list(out.iterdir()))


def test_an_interrupt_swallowed_by_a_library_still_stops_the_command_and_commits_no_file(tmp_path, capsys,
                                                                                       monkeypatch):
    """A solver that turns Ctrl-C into a status (as CasADi's do) must not lead to a written result."""
    import os

    from thrustvec_opt.analysis import workspace
    from thrustvec_opt.cli import main

    real = workspace.beta_max

    def swallowing(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)  # the CLI's handler records it and raises
        except KeyboardInterrupt:
            pass  # ... and the library swallows it
        return real(*args, **kwargs)

    monkeypatch.setattr(workspace, "beta_max", swallowing)
    assert main(["workspace", "--out", str(tmp_path), "--resolution", "1"]) == 130
    assert capsys.readouterr().err == "thrustvec workspace: interrupted\n"
    assert list(tmp_path.iterdir()) == []
    # and the record does not outlive the command
    from thrustvec_opt.util import fileio, interrupt

    assert interrupt.received == []
    fileio.atomic_write_text(tmp_path / "after.txt", "fine")


def test_interrupted_export_leaves_the_previous_set_of_formats(tmp_path):
    out = tmp_path / "sp"
    out.mkdir()
    old = {f"setpoints.{f}": f"old {f}" for f in ("csv", "json", "npz")}
    for name, text in old.items():
        (out / name).write_text(text)
    # at 2 mm/s the plan takes seconds (at 50 mm/s the whole export now ends before the signal)
    argv = ["export", "--slew", "40", "30", "220", "30", "--v-max", "2", "--out", str(out)]
    code, stdout, err, _ = interrupt_cli(argv, signal.SIGTERM, after_cpu=0.5, cwd=tmp_path)
    assert code == 143, err
    assert err.strip().splitlines()[-1] == "thrustvec export: terminated (SIGTERM)" and "Traceback" not in err
    assert {p.name: p.read_text() for p in out.iterdir()} == old


# ------------------------------------------------------------------ interruptible (the Python API)
def _self_interrupt():
    signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
    time.sleep(0.05)  # let the handler run here, inside the body


def test_interruptible_raises_an_interrupt_the_body_swallowed():
    from thrustvec_opt.util.interrupt import interruptible

    @interruptible
    def swallowing():
        try:
            _self_interrupt()
        except KeyboardInterrupt:
            pass  # what a C extension's type conversion may do
        return "a result computed past the interrupt"

    with pytest.raises(KeyboardInterrupt):
        swallowing()


def test_interruptible_turns_a_system_error_with_an_interrupt_inside_into_the_interrupt():
    from thrustvec_opt.util.interrupt import interruptible

    @interruptible
    def mangled():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("<function DM.__array__> returned a result with an exception set") from exc

    with pytest.raises(KeyboardInterrupt):
        mangled()


def test_interruptible_passes_results_and_other_errors_through_and_nests():
    from thrustvec_opt.util.interrupt import interruptible

    @interruptible
    def inner(x):
        if x < 0:
            raise ValueError("negative")
        return 2 * x

    @interruptible
    def outer():
        try:
            _self_interrupt()
        except KeyboardInterrupt:
            pass
        return inner(1)

    assert inner(3) == 6
    with pytest.raises(ValueError, match="negative"):
        inner(-1)
    with pytest.raises(KeyboardInterrupt):
        outer()
    # the process's own SIGINT handler is back in place afterwards
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_signal_a_library_swallows_inside_an_interruptible_call_stops_it_at_the_next_checkpoint():
    # the planner's long loops call checkpoint(); a signal whose KeyboardInterrupt a C extension
    # swallowed must still stop them (it was recorded only in the decorator's own list)
    import os
    import signal

    from thrustvec_opt.util import interrupt

    steps = []

    @interrupt.interruptible
    def work():
        for k in range(1000):
            if k == 3:
                try:
                    os.kill(os.getpid(), signal.SIGINT)   # the handler raises here ...
                except KeyboardInterrupt:
                    pass                                  # ... and a "library" swallows it
            interrupt.checkpoint()
            steps.append(k)
        return "finished"

    with pytest.raises(KeyboardInterrupt):
        work()
    assert steps == [0, 1, 2] and interrupt.received == []   # stopped at once; nothing left on record
    assert interrupt.checkpoint() is None                     # later work is not stopped by it

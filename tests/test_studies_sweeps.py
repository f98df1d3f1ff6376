"""The sweep engine: a bounded stream of tasks into the store, failures as rows, cancellation, and
resume after Ctrl-C, SIGTERM, kill -9 or a lost worker (bit for bit). The grid, the store and the
executors have their own files (test_studies_grid.py, test_studies_sweep_store.py,
test_studies_executors.py)."""
from __future__ import annotations

import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from signal_helpers import cpu_seconds, startup_cpu
from sweep_helpers import ROW, task

from thrustvec_opt.cli import main
from thrustvec_opt.errors import SweepError, SweepStoreError
from thrustvec_opt.studies import design, executors, sweeps
from thrustvec_opt.studies.design import evaluate_design, load_table, sweep
from thrustvec_opt.studies.executors import SerialExecutor
from thrustvec_opt.studies.grid import Grid
from thrustvec_opt.studies.sweep_store import SweepStore


class CountingExecutor(cf.ThreadPoolExecutor):
    """Threads that record how many submitted tasks were unfinished at each submission."""

    def __init__(self, n):
        super().__init__(max_workers=n)
        self.outstanding, self.peak, self.lock = 0, 0, threading.Lock()

    def submit(self, fn, /, *args, **kwargs):
        with self.lock:
            self.outstanding += 1
            self.peak = max(self.peak, self.outstanding)
        fut = super().submit(fn, *args, **kwargs)

        def done(_):
            with self.lock:
                self.outstanding -= 1

        fut.add_done_callback(done)
        return fut


# ---------------------------------------------------------------- streaming, bounded
def test_tasks_in_flight_are_bounded_and_results_reach_the_store_as_they_arrive(tmp_path):
    g = Grid.from_dict({"x": np.arange(200.0)})
    store = SweepStore.open(tmp_path / "s", key=g.key(), size=g.size, dtype=ROW, description=g.describe())
    seen_chunks = []

    def sink(rows):
        store.append(rows)
        seen_chunks.append(len(store.manifest["chunks"]))

    ex = CountingExecutor(3)
    with ex:
        sweeps.run(g, task, 2.0, sink, todo=np.arange(200), executor=ex, points_per_task=4, max_in_flight=5,
                   flush_rows=16, progress=False)
    assert ex.peak <= 5  # never more than max_in_flight tasks submitted and unfinished
    # written during the sweep, not once at its end: a flush takes at most what arrived since the
    # last one, flush_rows - 1 rows plus one wave of max_in_flight tasks of points_per_task rows
    assert len(seen_chunks) >= 200 // (16 - 1 + 5 * 4)
    table = np.concatenate(list(store.windows()))
    assert np.array_equal(table["y"], 2.0 * np.arange(200.0) ** 2)
    # reopened from disk, the store says the same
    again = SweepStore.open(tmp_path / "s", key=g.key(), size=g.size, dtype=ROW, description=g.describe())
    assert again.done().all() and np.concatenate(list(again.windows(rows=7)))["y"].tobytes() == table["y"].tobytes()


def test_a_grid_above_the_limit_is_refused_before_anything_runs(monkeypatch):
    calls = []
    monkeypatch.setattr(sweeps, "run", lambda *a, **k: calls.append(a))
    with pytest.raises(ValueError, match=r"200001 r = 2e\+05 design points, above the limit of 100000"):
        sweep({"r": np.linspace(0.06, 0.09, 200_001)}, progress=False)
    with pytest.raises(ValueError, match="above the limit of 10 "):
        sweep({"r": np.linspace(0.06, 0.09, 11)}, progress=False, max_points=10)
    with pytest.raises(ValueError, match="point limit must be an integer"):
        sweep({"r": [0.07]}, progress=False, max_points=0)
    assert calls == []
    # a raised limit lets a 10^6-point grid through to the engine
    sweep({"r": np.linspace(0.06, 0.09, 1000), "R": np.linspace(0.12, 0.18, 1000)}, progress=False,
          max_points=10**6, store=None, return_table=True, max_workers=1)
    assert len(calls) == 1 and calls[0][0].size == 10**6


def test_cli_refuses_an_absurd_step_and_a_non_integer_limit(capsys):
    assert main(["sweep", "--vary", "r=60:90:1e-9", "--max-points", "1e6"]) == 2
    err = capsys.readouterr().err
    assert "gives 3e+10 values, above the sweep limit of 1000000 points: use a step >= 3e-05" in err
    assert main(["sweep", "--vary", "r=60:90:1", "--max-points", "2.5"]) == 2
    assert "--max-points must be an integer" in capsys.readouterr().err


def test_estimate_is_given_after_the_first_chunk():
    g = Grid.from_dict({"x": np.arange(40.0)})
    got = []
    sweeps.run(g, task, 1.0, lambda rows: None, todo=np.arange(40), executor=SerialExecutor(), points_per_task=2,
               flush_rows=10, progress=False, on_estimate=got.append)
    assert len(got) == 1 and got[0] > 0


# ---------------------------------------------------------------- failures are data
def test_failing_points_are_rows_with_their_error(monkeypatch):
    g = Grid.from_dict({"x": [1.0, -2.0, 3.0]})
    out = []
    sweeps.run(g, task, 1.0, out.append, todo=np.arange(3), executor=SerialExecutor(), progress=False)
    rows = np.concatenate(out)
    rows = rows[np.argsort(rows["index"])]  # the sink gets rows in the order they arrive
    assert list(rows["error"]) == ["", "ValueError: x = -2.0 < 0", ""] and np.isnan(rows["y"][1])
    # in the design sweep, any exception of a point is kept with its type, the others run
    real = design.evaluate_design

    def flaky(geometry, limits=None, **kw):
        if abs(geometry.r - 0.07) < 1e-12:
            raise RuntimeError("solver blew up")
        return real(geometry, limits, **kw)

    monkeypatch.setattr(design, "evaluate_design", flaky)
    table = sweep({"r": [0.065, 0.07], "l1": [0.06, 0.14]}, progress=False, max_workers=1)
    err = dict(zip(zip(table["r"], table["l1"]), table["error"]))
    assert err[(0.07, 0.14)] == "RuntimeError: solver blew up"
    # l1 = 60 mm cannot be built: its geometry fails before any evaluation
    assert err[(0.07, 0.06)].startswith("GeometryError: cannot assemble")
    assert err[(0.065, 0.06)].startswith("GeometryError: cannot assemble")
    assert err[(0.065, 0.14)] == ""
    ok = table[table["error"] == ""][0]
    assert ok["inscribed_cone"] == evaluate_design(design.Geometry.paper().replace(r=0.065, l1=0.14))["inscribed_cone"]


def test_a_task_the_executor_fails_stops_the_sweep_keeping_what_was_stored(tmp_path):
    g = Grid.from_dict({"x": np.arange(10.0)})
    store = SweepStore.open(tmp_path / "s", key="k", size=10, dtype=ROW, description="d")

    def broken(context, index, points):
        if index[0] >= 6:
            raise OSError("worker lost")
        return task(context, index, points)

    with pytest.raises(SweepError, match=r"OSError: worker lost\); 6 new point\(s\) were stored"):
        sweeps.run(g, broken, 1.0, store.append, todo=np.arange(10), executor=SerialExecutor(), progress=False,
                   points_per_task=2)
    assert np.flatnonzero(store.done()).tolist() == [0, 1, 2, 3, 4, 5]


# ---------------------------------------------------------------- cancel
def test_interrupt_cancels_pending_tasks_and_leaves_the_store_valid(tmp_path):
    g = Grid.from_dict({"x": np.arange(100.0)})
    store = SweepStore.open(tmp_path / "s", key="k", size=100, dtype=ROW, description="d")
    started = []

    def slow(context, index, points):
        started.append(int(index[0]))
        if index[0] == 20:
            raise KeyboardInterrupt  # Ctrl-C arriving while this task runs
        return task(context, index, points)

    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        sweeps.run(g, slow, 1.0, store.append, todo=np.arange(100), executor=SerialExecutor(), progress=False,
                   points_per_task=1, flush_rows=5)
    assert time.monotonic() - t0 < 1.0 and max(started) == 20  # nothing after the interrupt started
    reopened = SweepStore.open(tmp_path / "s", key="k", size=100, dtype=ROW, description="d")
    done = np.flatnonzero(reopened.done())
    # every flushed chunk is intact; at most the unflushed rows (< flush_rows + a round of tasks) are lost
    assert done.tolist() == list(range(done.size)) and 20 - 5 - 2 < done.size <= 20
    with pytest.raises(SweepStoreError, match=f"incomplete: {100 - done.size} of 100 points missing"):
        reopened.table()


def test_pending_futures_are_cancelled_on_a_callers_executor(monkeypatch):
    g = Grid.from_dict({"x": np.arange(50.0)})
    gate = threading.Event()
    futures, stored = [], []

    class Recording(cf.ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):
            fut = super().submit(fn, *args, **kwargs)
            futures.append(fut)
            return fut

    def blocking(context, index, points):
        gate.wait(5)
        return task(context, index, points)

    def interrupted_wait(*a, **k):
        raise KeyboardInterrupt  # Ctrl-C while the loop waits for results

    monkeypatch.setattr(sweeps.cf, "wait", interrupted_wait)
    with Recording(max_workers=1) as ex:
        try:
            with pytest.raises(KeyboardInterrupt):
                sweeps.run(g, blocking, 1.0, stored.append, todo=np.arange(50), executor=ex, points_per_task=1,
                           max_in_flight=4, progress=False)
            assert len(futures) == 4  # bounded: only max_in_flight were ever submitted
            assert sum(f.cancelled() for f in futures) == 3  # all but the one running
        finally:
            gate.set()
    assert stored == []


def test_never_more_workers_than_missing_tasks(monkeypatch, tmp_path):
    seen = []

    class Recording(cf.ThreadPoolExecutor):
        def __init__(self, max_workers=None, initializer=None):
            seen.append(max_workers)
            super().__init__(max_workers=max_workers)

    monkeypatch.setattr(sweeps.cf, "ProcessPoolExecutor", Recording)
    grid = {"r": [0.065, 0.07, 0.075, 0.08]}
    full = sweep(grid, progress=False, max_workers=1)
    # a store holding two of the four points (as a stopped run leaves it), resumed with 8 workers
    st = design.open_store(tmp_path / "s", grid)
    rows = np.zeros(2, dtype=st.dtype)
    rows["index"] = [0, 2]
    for n in full.dtype.names:
        rows[n] = full[n][[0, 2]]
    st.append(rows)
    again = sweep(grid, progress=False, max_workers=8, store=tmp_path / "s")
    assert seen == [2]  # two missing points: two workers
    assert again.tobytes() == full.tobytes()


# ---------------------------------------------------------------- resume after a lost worker
def test_a_lost_local_worker_stops_the_sweep_and_a_rerun_completes_it_bit_for_bit(tmp_path):
    # 12 points, at most 2 x 2 tasks in flight: when the first result is stored, at least 7 are
    # not yet submitted, so the kill always lands while work is left (on an idle machine too)
    grid = {"r": np.linspace(0.064, 0.078, 12)}
    serial = sweep(grid, progress=False, max_workers=1)
    store = tmp_path / "s"
    pool = executors.local_pool(2)
    killed = []

    def kill_one():
        # once the first point is stored, SIGKILL one worker process (an OOM kill, a crash)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            m = store / "manifest.json"
            if m.exists() and json.loads(m.read_text())["chunks"]:
                break
            time.sleep(0.02)
        procs = executors.worker_processes(pool)
        os.kill(procs[0].pid, signal.SIGKILL)
        killed.append(procs[0].pid)

    t = threading.Thread(target=kill_one)
    t.start()
    try:
        with pytest.raises(SweepError, match="BrokenProcessPool.*run the same sweep again"):
            sweep(grid, progress=False, executor=pool, store=store, points_per_task=1)
    finally:
        t.join()
        pool.shutdown(wait=False, cancel_futures=True)
    stored = int(design.open_store(store, grid).done().sum())
    assert killed and 1 <= stored < 12
    resumed = sweep(grid, progress=False, store=store, max_workers=2)
    assert resumed.tobytes() == serial.tobytes()


# ---------------------------------------------------------------- resume after signals and kill -9
def _cli(argv):
    """The command line of ``thrustvec argv`` in a fresh interpreter."""
    return [sys.executable, "-c", "import sys; from thrustvec_opt.cli import main; sys.exit(main())", *argv]


def _stored(store):
    m = store / "manifest.json"
    try:
        return sum(c["rows"] for c in json.loads(m.read_text())["chunks"])
    except (OSError, ValueError):
        return -1


def test_sweep_killed_at_random_moments_resumes_to_the_serial_table_bit_for_bit(tmp_path):
    values = [64, 66, 68, 70, 72, 74]
    argv = ["sweep", "--vary", "r=" + ",".join(map(str, values)), "--vary", "cone_limit=45,50",
            "--workers", "2", "--out", str(tmp_path / "t.npy")]
    store = tmp_path / "t.npy.sweep"
    rng = np.random.default_rng(17)
    history = []
    for signum in (signal.SIGKILL, signal.SIGTERM, signal.SIGKILL):
        proc = subprocess.Popen(_cli(argv), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
        try:
            # a random moment of the work, in CPU seconds of the sweep and its workers beyond the
            # start-up (a loaded machine does not shift it); the whole sweep needs ~6 CPU s
            threshold = startup_cpu("sweep") + rng.uniform(0.3, 3.0)
            deadline = time.monotonic() + 60
            while cpu_seconds(proc.pid) < threshold and time.monotonic() < deadline and proc.poll() is None:
                time.sleep(0.01)
            if proc.poll() is None:
                if signum == signal.SIGKILL:
                    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, like a crash
                else:
                    proc.send_signal(signum)
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
        history.append((signum, proc.returncode, _stored(store)))
        if signum in (signal.SIGINT, signal.SIGTERM) and proc.returncode != 0:
            assert proc.returncode == (130 if signum == signal.SIGINT else 143), err
            assert err.strip().splitlines()[-1].startswith("thrustvec sweep: "), err
        # whatever happened, the store opens and every point it lists is a complete row
        if _stored(store) >= 0:
            design.open_store(store, {"r": [v / 1000 for v in values], "cone_limit": np.radians([45, 50])},
                              resume=True).done()
    assert any(n > 0 for _, _, n in history), history
    stored = _stored(store)
    done = subprocess.run(_cli(argv), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    if 0 < stored < 12:
        assert f"{stored} of 12 points already stored" in done.stderr  # only the rest was computed
    table = load_table(tmp_path / "t.npy")
    serial = sweep({"r": [v / 1000 for v in values], "cone_limit": np.radians([45, 50]).tolist()},
                   progress=False, max_workers=1)
    assert table.dtype == serial.dtype and table.tobytes() == serial.tobytes(), history


def test_cli_store_of_another_grid_is_refused_and_resume_needs_a_store(tmp_path, capsys):
    out = tmp_path / "t.csv"
    assert main(["sweep", "--vary", "r=70", "--out", str(out), "--workers", "1", "--json"]) == 0
    capsys.readouterr()
    assert main(["sweep", "--vary", "r=71", "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "holds another grid (r: 1 value 0.07; this one is r: 1 value 0.071)" in err and err.count("\n") == 1
    assert main(["sweep", "--vary", "r=70", "--r", "74", "--out", str(out), "--workers", "1"]) == 2
    assert "the same grid (r: 1 value 0.07) around another base design" in capsys.readouterr().err
    assert main(["sweep", "--vary", "r=70", "--out", str(tmp_path / "new.csv"), "--resume"]) == 2
    assert "nothing to resume" in capsys.readouterr().err
    assert main(["sweep", "--vary", "r=70", "--resume"]) == 2
    assert "--resume needs --out" in capsys.readouterr().err
    # the same sweep again: nothing is computed, the table is rewritten from the store
    t0 = time.monotonic()
    assert main(["sweep", "--vary", "r=70", "--out", str(out), "--workers", "1", "--resume", "--json"]) == 0
    assert time.monotonic() - t0 < 5 and json.loads(capsys.readouterr().out)[0]["r_mm"] == 70.0

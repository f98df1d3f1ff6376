"""One run writes a sweep store at a time (issue 24, item 13): a second run is refused up front,
naming the first, and leaves its store alone; the lock dies with its process (kill -9 leaves none
behind), and pool workers forked while a store is open do not hold it."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from sweep_helpers import ROW, task

from thrustvec_opt.errors import SweepStoreError
from thrustvec_opt.studies import design, executors
from thrustvec_opt.studies.design import load_table, sweep
from thrustvec_opt.studies.grid import Grid
from thrustvec_opt.studies.sweep_store import SweepStore

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX locks, /proc")


def _cli(argv):
    return [sys.executable, "-c", "import sys; from thrustvec_opt.cli import main; sys.exit(main())", *argv]


def _holder(store, script: str) -> subprocess.Popen:
    """A Python process that opens ``store`` (SweepStore of sweep_helpers' rows), says "open" on
    stdout and then runs ``script`` (it reads a line of stdin before it goes on)."""
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from sweep_helpers import ROW
        from thrustvec_opt.studies.sweep_store import SweepStore
        st = SweepStore.open({str(store)!r}, key="k", size=4, dtype=ROW, description="x: 4 values")
        print("open", flush=True)
    """) + textwrap.dedent(script)
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "open", proc.communicate()
    return proc


def _wait_for_the_lock_of(store, pid, timeout=120.0):
    """Until the run ``pid`` holds the lock of ``store`` and its manifest is written (the run is
    past the store's creation; its first chunk may or may not be stored yet: with four points a
    loaded machine or a quick one may store them all in one chunk, so a test that waited for a
    chunk could find the run finished and the lock free)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if ((store / "lock").read_text().split()[:1] == [str(pid)]
                    and "chunks" in json.loads((store / "manifest.json").read_text())):
                return
        except (OSError, ValueError, IndexError):
            pass
        time.sleep(0.005)
    raise AssertionError(f"run {pid} never took the lock of {store}")


def test_a_second_sweep_of_the_same_store_is_refused_up_front_and_the_first_finishes(tmp_path):
    out = tmp_path / "t.npy"
    store = tmp_path / "t.npy.sweep"
    argv = ["sweep", "--vary", "r=64,67,70,73", "--workers", "1", "--out", str(out)]
    first = subprocess.Popen(_cli(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_the_lock_of(store, first.pid)
        # frozen while it holds the store, so that the second run meets it there however loaded
        # the machine is
        os.kill(first.pid, signal.SIGSTOP)
        manifest = (store / "manifest.json").read_text()
        t0 = time.monotonic()
        second = subprocess.run(_cli(argv), capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stderr
        assert second.stderr.strip() == (f"thrustvec sweep: error: sweep store {str(store)!r} is being written by "
                                         f"another sweep (pid {first.pid}): wait for it to finish (then run again "
                                         f"to resume it), or name another output")
        assert time.monotonic() - t0 < 60  # refused before any point (one takes ~0.5 s)
        assert (store / "manifest.json").read_text() == manifest and second.stdout == ""
    finally:
        os.kill(first.pid, signal.SIGCONT)
    stdout, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    assert f"table written to {out}" in stdout
    # the first run's store and table are complete and are what a serial run computes
    serial = sweep({"r": [0.064, 0.067, 0.070, 0.073]}, progress=False, max_workers=1)
    assert load_table(out).tobytes() == serial.tobytes()
    with design.open_store(store, {"r": [0.064, 0.067, 0.070, 0.073]}, resume=True) as st:
        assert st.done().all() and st.table().tobytes() == serial.tobytes()


def test_the_holder_keeps_writing_while_another_process_is_refused(tmp_path):
    store = tmp_path / "s"
    holder = _holder(store, """
        import numpy as np
        from sweep_helpers import task
        from thrustvec_opt.studies.grid import Grid
        sys.stdin.readline()
        g = Grid.from_dict({"x": np.arange(4.0)})
        for i in range(4):
            st.append(task(2.0, np.array([i]), g.points(np.array([i]))))
        st.close()
    """)
    try:
        with pytest.raises(SweepStoreError, match=rf"is being written by another sweep \(pid {holder.pid}\)"):
            SweepStore.open(store, key="k", size=4, dtype=ROW, description="x: 4 values")
        # whatever this run is: the store is the other's while it writes
        with pytest.raises(SweepStoreError, match="is being written by another sweep"):
            SweepStore.open(store, key="other", size=2, dtype=ROW, description="y: 2 values", resume=True)
    finally:
        holder.stdin.write("go\n")
        holder.stdin.flush()
        _, err = holder.communicate(timeout=60)
    assert holder.returncode == 0, err
    with SweepStore.open(store, key="k", size=4, dtype=ROW, description="x: 4 values") as st:
        assert st.done().all() and st.table()["y"].tolist() == [0.0, 2.0, 8.0, 18.0]
        assert len(st.manifest["chunks"]) == 4


def test_a_killed_writer_leaves_no_lock_behind(tmp_path):
    store = tmp_path / "s"
    holder = _holder(store, "sys.stdin.readline()\n")
    holder.kill()  # SIGKILL: no cleanup of ours runs
    holder.communicate(timeout=60)
    # the file stays, naming the dead writer; its lock died with it
    assert (store / "lock").read_text().split()[0] == str(holder.pid)
    with SweepStore.open(store, key="k", size=4, dtype=ROW, description="x: 4 values", resume=True) as st:
        assert not st.done().any()
        st.append(task(1.0, np.array([0]), Grid.from_dict({"x": np.arange(4.0)}).points(np.array([0]))))
    assert (store / "lock").read_text().split()[0] == str(os.getpid())


def test_pool_workers_forked_while_a_store_is_open_do_not_hold_its_lock(tmp_path):
    store = tmp_path / "s"
    st = SweepStore.open(store, key="k", size=4, dtype=ROW, description="x: 4 values")
    pool = executors.local_pool(2)
    try:
        assert pool.submit(os.getpid).result(timeout=60) != os.getpid()  # a worker forked now
        st.close()
        # the store's run is over while its workers live on: another process may write now
        probe = subprocess.run([sys.executable, "-c", textwrap.dedent(f"""
            import sys
            sys.path.insert(0, {os.path.dirname(__file__)!r})
            from sweep_helpers import ROW
            from thrustvec_opt.studies.sweep_store import SweepStore
            SweepStore.open({str(store)!r}, key="k", size=4, dtype=ROW, description="x: 4 values").close()
        """)], capture_output=True, text=True, timeout=60)
        assert probe.returncode == 0, probe.stderr
    finally:
        pool.shutdown()


def test_stores_of_one_process_share_the_lock_and_the_chunk_list(tmp_path):
    g = Grid.from_dict({"x": np.arange(4.0)})
    a = SweepStore.open(tmp_path / "s", key="k", size=4, dtype=ROW, description="d")
    b = SweepStore.open(tmp_path / "s", key="k", size=4, dtype=ROW, description="d")
    a.append(task(1.0, np.array([0, 1]), g.points(np.array([0, 1]))))
    b.append(task(1.0, np.array([2, 3]), g.points(np.array([2, 3]))))  # never over a's chunk
    assert [c["file"] for c in json.loads((tmp_path / "s" / "manifest.json").read_text())["chunks"]] == [
        "chunk-000000.npy", "chunk-000001.npy"]
    a.close()
    b.close()
    with pytest.raises(SweepStoreError, match="was closed: open it again to write to it"):
        b.append(task(1.0, np.array([0]), g.points(np.array([0]))))
    with SweepStore.open(tmp_path / "s", key="k", size=4, dtype=ROW, description="d") as c:
        assert c.done().all()

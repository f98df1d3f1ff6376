"""Sweeps and multistarts on a Dask cluster: a LocalCluster of two worker processes gives the
serial table bit for bit, through the API (``client.get_executor()``) and the CLI
(``--scheduler``), also with a custom metrics object, and runs the starts of a multistart."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from distributed import Client, LocalCluster  # in the test extra: this test runs in CI, never skipped

from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.cli import main
from thrustvec_opt.studies.design import load_table, open_store, sweep
from thrustvec_opt.studies.executors import worker_count
from thrustvec_opt.studies.multistart import optimise_multistart
from thrustvec_opt.vehicle import VehicleMetrics

GRID = {"l1": [0.06, 0.14], "r": [0.065, 0.0725, 0.08]}  # l1 = 60 mm < |R - r|: three points fail


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as lc:
        with Client(lc) as client:
            yield lc, client


@pytest.fixture(scope="module")
def serial():
    return sweep(GRID, progress=False, max_workers=1)


def test_sweep_on_a_local_cluster_equals_the_serial_run_bit_for_bit(cluster, serial, tmp_path):
    lc, client = cluster
    ex = client.get_executor()
    assert worker_count(ex) == 2
    table = sweep(GRID, executor=ex, progress=False)
    assert table.dtype == serial.dtype and table.tobytes() == serial.tobytes()
    assert sum(bool(e) for e in table["error"]) == 3 and all("cannot assemble" in e for e in table["error"][:3])
    # resumed on the cluster: a store holding the serial run's last three rows gets the rest
    st = open_store(tmp_path / "s", GRID)
    rows = np.zeros(3, dtype=st.dtype)
    rows["index"] = [3, 4, 5]
    for n in serial.dtype.names:
        rows[n] = serial[n][3:]
    st.append(rows)
    stored = sweep(GRID, executor=ex, progress=False, store=tmp_path / "s", points_per_task=2)
    assert stored.tobytes() == serial.tobytes()


def test_cli_scheduler_option_runs_on_the_cluster(cluster, serial, tmp_path, capsys):
    lc, _ = cluster
    out = tmp_path / "t.npy"
    argv = ["sweep", "--vary", "l1=60,140", "--vary", "r=65,72.5,80", "--scheduler", lc.scheduler_address,
            "--out", str(out), "--json"]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["r_mm"] for r in rows] == [65.0, 72.5, 80.0] * 2
    # the CLI's mm values are these SI values exactly (60/1000 == 0.06, ...): the same bytes
    assert load_table(out).tobytes() == serial.tobytes()


def test_cli_scheduler_errors_are_one_line(capsys):
    assert main(["sweep", "--vary", "r=70", "--scheduler", "tcp://127.0.0.1:9", "--workers", "2"]) == 2
    assert "--workers and --scheduler exclude each other" in capsys.readouterr().err


@pytest.mark.slow  # ~6 s: two IPOPT runs in fresh worker processes
def test_multistart_runs_its_starts_on_the_cluster(cluster):
    _, client = cluster
    free, fast = {"r": (0.080, 0.090)}, {"alpha_step": math.radians(10.0), "resolution": math.radians(0.5)}
    ms = optimise_multistart(free, starts=2, executor=client.get_executor(), **fast)
    assert len(ms.optima) == 1 and ms.optima[0].starts == (0, 1) and not ms.failures
    # the cone decreases with r here: both starts end on the lower bound, and the reported value
    # is the workspace solver's (recomputed in this process)
    best = ms.best
    assert best.geometry.r == pytest.approx(0.080, abs=1e-9)
    assert best.value == workspace_boundary(best.geometry, resolution=math.radians(0.5)).inscribed_cone


def test_a_custom_metrics_sweep_runs_on_the_cluster_unchanged(cluster):
    # the vehicle's turning circles (no optimal control): the metrics object travels to the
    # workers with the points; the rows equal the serial run's bit for bit
    _, client = cluster
    metrics = VehicleMetrics(turn=False, compare_rudder=False)
    grid = {"cone_limit": [math.radians(45.0), math.radians(50.0)], "speed": [0.5, 1.5]}
    table = sweep(grid, metrics=metrics, executor=client.get_executor(), progress=False)
    serial_table = sweep(grid, metrics=metrics, progress=False, max_workers=1)
    assert (table["error"] == "").all()
    assert table.dtype == serial_table.dtype and table.tobytes() == serial_table.tobytes()

"""Design sweeps (issue 17): local-pool throughput against the serial loop, the engine's overhead
per point on a Dask LocalCluster, and the overhead of resuming a 10^4-point store."""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from common import Row, best_time
from numpy.lib import recfunctions

from thrustvec_opt import Geometry
from thrustvec_opt.studies.design import _row_dtype, evaluate_design, open_store, sweep

NAME = "sweep"
DESCRIPTION = "design sweeps: local pool vs serial loop, Dask overhead per point, resume of a stored table"

#: Points of the throughput row and the precession step of their evaluation (coarser when tiny).
N_POINTS = {"tiny": 4, "small": 8, "full": 24}
RESOLUTION_DEG = {"tiny": 5.0, "small": 1.0, "full": 1.0}
#: Points of the cluster-overhead row (each fails at once: what is timed is the engine).
N_OVERHEAD = {"tiny": 100, "small": 1000, "full": 4000}
#: Side of the square grid of the resume row (full: 100 x 100 = 10^4 points).
RESUME_SIDE = {"tiny": 30, "small": 100, "full": 100}
#: Rows per chunk in the resume row's store: a 2-core sweep stores ~4 points per 1-s flush.
ROWS_PER_CHUNK = 4


def _throughput(size: str) -> Row:
    n = N_POINTS[size]
    res = math.radians(RESOLUTION_DEG[size])
    rs = np.linspace(0.064, 0.078, n)
    base = Geometry.paper()
    t0 = time.perf_counter()
    serial = [evaluate_design(base.replace(r=float(r)), resolution=res) for r in rs]
    t_serial = (time.perf_counter() - t0) / n
    cores = os.cpu_count() or 1
    t0 = time.perf_counter()
    table = sweep({"r": rs}, progress=False, resolution=res)  # default: a pool of every core, started here
    t_pool = (time.perf_counter() - t0) / n
    assert all(table["inscribed_cone"][i] == serial[i]["inscribed_cone"] for i in range(n))
    return Row(NAME, f"sweep of {n} points, local pool ({cores} cores)", n, "design.sweep (process pool)", t_pool,
               "serial evaluate_design loop", t_serial, goal=0.8 * cores,
               note=f"goal 0.8 x {cores} cores; pool start-up included; identical metrics")


def _cluster_overhead(size: str, t_point: float) -> Row:
    try:
        from distributed import Client, LocalCluster  # noqa: PLC0415 - optional (extra "cluster")
    except ImportError:
        return Row(NAME, "skipped", 0, "-", float("nan"), "distributed not installed", float("nan"))
    n = N_OVERHEAD[size]
    # l1 = 10 mm cannot be assembled: each point fails at once, so the time is the engine's
    # (task submission, scheduling, transfer of the rows, the store's atomic writes)
    grid = {"l1": [0.01], "r": np.linspace(0.06, 0.09, n)}
    folder = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as lc, \
                Client(lc) as client:
            ex = client.get_executor()
            sweep({"l1": [0.01], "r": [0.07, 0.071]}, executor=ex, progress=False)  # workers import the package
            t0 = time.perf_counter()
            table = sweep(grid, executor=ex, progress=False, store=folder / "s")
            t_over = (time.perf_counter() - t0) / n
        assert table.size == n and all(e.startswith("GeometryError") for e in table["error"])
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return Row(NAME, f"Dask LocalCluster (2 processes), {n} points", n, "engine + store per point", t_over,
               "one evaluate_design (serial)", t_point, goal=round(t_point / 5e-3, 3),
               note=f"overhead {t_over * 1e3:.3g} ms per point; goal = point cost / 5 ms, i.e. <= 5 ms per point")


def _resume(size: str) -> Row:
    side = RESUME_SIDE[size]
    grid = {"r": np.linspace(0.06, 0.09, side), "R": np.linspace(0.12, 0.18, side)}
    n = side * side
    folder = Path(tempfile.mkdtemp(prefix="bench_resume_"))
    try:
        store = open_store(folder / "s", grid)
        # a complete store as a 2-core sweep leaves it (chunks of a few rows), written directly
        rows = np.zeros(n, dtype=_row_dtype(["r", "R"]))
        rows["index"] = np.arange(n)
        rows["r"], rows["R"] = (a.ravel() for a in np.meshgrid(grid["r"], grid["R"], indexing="ij"))
        rows["inscribed_cone"] = np.linspace(0.5, 0.7, n)
        chunks = []
        for c, start in enumerate(range(0, n, ROWS_PER_CHUNK)):
            name = f"chunk-{c:06d}.npy"
            np.save(folder / "s" / name, rows[start:start + ROWS_PER_CHUNK])
            chunks.append({"file": name, "rows": int(min(ROWS_PER_CHUNK, n - start))})
        manifest = dict(store.manifest, chunks=chunks)
        # written behind the store's back, so the store is closed first: an open store keeps its
        # process's view of the manifest (one writer per store)
        store.close()
        (folder / "s" / "manifest.json").write_text(json.dumps(manifest))
        flat = folder / "t.npy"
        np.save(flat, recfunctions.repack_fields(rows[[k for k in rows.dtype.names if k != "index"]]))

        def resume():
            # everything a resumed sweep does besides computing: open and check the store,
            # find the missing points (none), assemble the table in grid order
            return sweep(grid, store=folder / "s", progress=False, max_workers=1)

        table = resume()
        assert table.size == n and np.array_equal(table["inscribed_cone"], rows["inscribed_cone"])
        t_resume = best_time(resume, 3)
        t_load = best_time(lambda: np.load(flat), 3)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return Row(NAME, f"resume of a complete {n}-point store ({len(chunks)} chunks)", n, "sweep(store=...) resumed",
               t_resume / n, "np.load of the same table (one .npy)", t_load / n,
               note=f"resume overhead {t_resume:.3g} s in all (goal <= 1 s for 10^4 points)")


def run(size: str) -> list[Row]:
    rows = [_throughput(size)]
    t_point = best_time(lambda: evaluate_design(Geometry.paper()), 1 if size == "full" else 2)
    rows.append(_cluster_overhead(size, t_point))
    rows.append(_resume(size))
    return rows

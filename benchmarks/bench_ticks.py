"""The per-tick cost and the memory of ``Planner.follow`` on long plans (issue 26, items 2 and 3).

A slow full coning circle (the issue's reproduction: 36 deg at 1.208 mm/s, 180.2 mm/s^2,
2413.1 mm/s^3, table1 geometry) is 336545 ticks at 1 kHz; the same manoeuvre at 2.95 kHz is about
10^6 ticks (the tick limit). Measured per call, in this process:

* the time of ``follow()`` end to end, and what it spends beyond the solves (``traj.solve_time``:
  the v/a and jerk stages): the workspace check, the dense re-sampling (``dense`` samples per
  tick with the exact stroke derivatives, once per refinement round that passes the quick
  look), the tick certification, the sampling of the ticks, the forward kinematics and the path
  deviation of every tick and the acceptance test -- divided by the number of ticks;
* the peak resident memory of the call above the process's resident memory just before it
  (Linux: ``/proc/self/clear_refs`` resets the high-water mark ``VmHWM``; elsewhere the row says
  it was not measured), against the issue's bound: the trajectory's own arrays (the bytes of
  its numpy fields) plus 200 MB.

The baselines are the issue's targets (2 us per tick beyond the solves; 1 s for the 336545-tick
cone), not another implementation: the project's time before this work is in the CHANGELOG.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from common import Row

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.planning import ActuatorLimits, ConingPath, Planner

NAME = "ticks"
DESCRIPTION = "follow() per emitted tick and its peak memory on 3e5 and 1e6-tick plans"

r = math.radians
LIMITS_MM = (1.208, 180.2, 2413.1)
ALLOWANCE = 200e6   # bytes above the trajectory's own arrays (issue 26, item 3)


def _rss() -> int | None:
    """Resident memory now [bytes] (Linux), or None."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _peak_reset() -> bool:
    """Reset the resident high-water mark to the current resident memory (Linux >= 4.0)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def _peak() -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _array_bytes(traj) -> int:
    """Bytes of the trajectory's numpy fields (its own arrays)."""
    return sum(v.nbytes for v in vars(traj).values() if isinstance(v, np.ndarray))


def _measure(rate: float, sweep_deg: float):
    mech = Mechanism(Geometry.table1())
    planner = Planner(mech, ActuatorLimits.from_mm(*LIMITS_MM), rate=rate, progress=False)
    path = ConingPath(r(35.994), alpha0=r(233.7843), sweep=r(sweep_deg))
    planner.follow(ConingPath(r(35.994), alpha0=r(233.7843), sweep=r(5.0)))   # compiled kernels opened once
    before = _rss()
    reset = _peak_reset()
    t0 = time.perf_counter()
    traj = planner.follow(path)
    elapsed = time.perf_counter() - t0
    peak = _peak() if reset else None
    excess = None if (peak is None or before is None) else peak - before
    return traj, elapsed, excess


def _row(rate: float, sweep_deg: float, goal_total: float | None) -> list[Row]:
    traj, elapsed, excess = _measure(rate, sweep_deg)
    n = int(traj.time.size)
    beyond = max(elapsed - traj.solve_time, 0.0)
    own = _array_bytes(traj)
    if excess is None:
        memory = "peak memory not measured (no /proc/self/clear_refs)"
    else:
        bound = own + ALLOWANCE
        memory = (f"peak memory of the call {excess / 1e6:.0f} MB above the process before it; the trajectory's "
                  f"arrays {own / 1e6:.0f} MB + 200 MB = {bound / 1e6:.0f} MB: "
                  + ("met" if excess <= bound else "**not met**"))
    note = (f"{n} ticks at {rate:g} Hz ({traj.duration:.1f} s); follow() {elapsed:.2f} s, of which the solves "
            f"{traj.solve_time:.2f} s; {memory}; plan limit ratio {traj.planned_verification.max_ratio:.9f}, "
            f"path deviation {traj.path_deviation_deg:.1e} deg")
    rows = [Row(NAME, f"coning 36 deg at 1.2 mm/s, {n} ticks: follow() beyond the solves, per tick", n,
                "Planner.follow", beyond / n, "issue target 2 us per tick", 2e-6, goal=1.0, note=note)]
    if goal_total is not None:
        rows.append(Row(NAME, f"coning 36 deg at 1.2 mm/s, {n} ticks: follow(), end to end", 1, "Planner.follow",
                        elapsed, f"issue target {goal_total:g} s", goal_total, goal=1.0, note=memory))
    return rows


def run(size: str) -> list[Row]:
    if size == "tiny":
        # seconds: a 20 deg arc (about 19k ticks), the same measurement
        return _row(1000.0, 20.0, None)
    rows = _row(1000.0, 360.0, 1.0)
    if size == "full":
        rows += _row(2950.0, 360.0, None)   # ~0.99e6 ticks, just inside the tick limit (10^6)
    return rows

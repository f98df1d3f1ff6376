"""planning.trajectory: cutting and splicing results, and the verification they carry.

Expected values from the trajectories themselves (a cut is a prefix; a tail spliced back on its
head is the same motion; a splice is continuous in acceleration within j_max) and the limits.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism, PlanningError
from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner

r = math.radians


@pytest.fixture(scope="module")
def slew():
    pl = Planner(Mechanism(Geometry.table1()), ActuatorLimits.from_mm(50, 200, 2000))
    return pl, pl.follow(GreatCirclePath((r(40), r(20)), (r(100), r(25))))


def test_cut_is_a_prefix_and_keeps_the_verification(slew):
    _, traj = slew
    k = traj.time.size // 3
    part = traj.cut(k)
    assert part.time.size == k + 1 and part.time[-1] == traj.time[k]
    for name in ("strokes", "velocity", "acceleration", "jerk", "chart", "alpha", "beta"):
        np.testing.assert_array_equal(getattr(part, name), getattr(traj, name)[: k + 1])
    assert part.planned_duration == pytest.approx(min(traj.planned_duration, traj.time[k]))
    assert part.verification == traj.verification
    with pytest.raises(PlanningError, match="outside the trajectory"):
        traj.cut(traj.time.size)


def test_then_splices_a_continuation_and_checks_the_junction(slew):
    pl, traj = slew
    k = traj.time.size // 2
    head = traj.cut(k)
    new = pl.retarget(traj, traj.time[k], (r(160), r(15)))   # leaves the slew at tick k
    # the retargeted trajectory starts with the head, then continues without a jump
    np.testing.assert_array_equal(new.strokes[: k + 1], head.strokes)
    dt = 1.0 / new.rate
    jump = np.abs(np.diff(new.acceleration, axis=0)) / dt / np.asarray(new.limits.j_max)
    assert jump.max() <= 1 + 1e-6
    # the tail after tick k, spliced back on the head, is the same motion sample for sample
    keep = ("strokes", "velocity", "acceleration", "jerk", "alpha", "beta", "axis", "chart")
    tail = dataclasses.replace(new, time=new.time[k:] - new.time[k], **{n: getattr(new, n)[k:] for n in keep})
    again = head.then(tail, route="again")
    np.testing.assert_array_equal(again.strokes, new.strokes)
    np.testing.assert_allclose(again.time, new.time, atol=1e-12)
    # a continuation that does not start at the head's last state is refused, naming the splice
    shifted = dataclasses.replace(tail, strokes=tail.strokes + 1e-6)
    with pytest.raises(PlanningError, match="the strokes differ by 1e-06") as err:
        head.then(shifted, route="bad")
    assert err.value.constraint == "splice"


def test_verification_ratios_are_the_measured_peaks_over_the_limits(slew):
    # measured here from the emitted columns: finite differences of the strokes (v), of the
    # velocities (a) and of the accelerations (j) and the columns themselves, each over its
    # limit; the verification is the larger of those and the plan's own re-sampling
    _, traj = slew
    ver, planned, lim = traj.verification, traj.planned_verification, traj.limits
    dt = 1.0 / traj.rate
    for j, ax in enumerate(("d2", "d3")):
        fd = {"v_max": max(np.abs(np.diff(traj.strokes[:, j])).max() / dt, np.abs(traj.velocity[:, j]).max()),
              "a_max": max(np.abs(np.diff(traj.velocity[:, j])).max() / dt, np.abs(traj.acceleration[:, j]).max()),
              "j_max": np.abs(np.diff(traj.acceleration[:, j])).max() / dt}
        for name, peak in fd.items():
            key = f"{name}[{ax}]"
            measured = peak / lim.field(name)[j]
            assert ver.ratios[key] == pytest.approx(max(measured, planned.ratios[key]), rel=1e-12), key
            # the plan, re-sampled ten times per tick, sees at least what its ticks show (a tick's
            # finite difference is a mean over the tick, the column a sample of the plan)
            assert planned.ratios[key] >= measured * (1 - 1e-3), key
    # the slew saturates some limit, and the largest ratio is the contract's 1 + 1e-9 at most
    assert 0.99 < ver.max_ratio <= 1 + 1e-9 and ver.ok()
    assert traj.summary()["samples"] == traj.time.size


def test_the_attitudes_of_a_long_trajectory_are_solved_a_block_at_a_time(slew, monkeypatch):
    # issue 24, item 6: the forward kinematics of a million ticks was one ~5 s call no signal could
    # stop; in blocks it gives the same attitudes (each point its own warm-started Newton), and an
    # unreachable stroke is named by its place in the trajectory, not in its block
    from thrustvec_opt.planning import trajectory

    pl, traj = slew
    whole = trajectory.forward_attitudes(pl.mechanism, traj.strokes, traj.chart, traj.time)
    monkeypatch.setattr(trajectory, "FORWARD_BLOCK", 97)
    blocks = trajectory.forward_attitudes(pl.mechanism, traj.strokes, traj.chart, traj.time)
    np.testing.assert_array_equal(blocks, whole)
    np.testing.assert_allclose(blocks, traj.chart, atol=1e-12)
    bad = traj.strokes.copy()
    bad[300] = [1.0, 1.0]   # a metre: outside the stroke range
    with pytest.raises(PlanningError, match=rf"at t={traj.time[300]:.6g} s: .*at index 300 ") as exc:
        trajectory.forward_attitudes(pl.mechanism, bad, traj.chart, traj.time)
    assert "stroke range" in exc.value.constraint

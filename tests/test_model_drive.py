"""model.drive: the sliders' drive trains, strokes to motor units.

Expected values are hand-computed from the drive's geometry (a pinion turn moves 2 pi r, a screw
turn its lead).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt.errors import ExportError
from thrustvec_opt.model.drive import AxisDrive


def test_drive_train_conversion_against_hand_numbers():
    rack = AxisDrive(kind="rack", pitch_radius=0.01, gear_ratio=3.0, counts_per_rev=4096, direction=-1,
                     zero_offset=100.0)
    # one pinion turn (2 pi r of rack travel) is three motor turns = 3 * 4096 counts, reversed
    pos, vel, acc = rack.to_motor(2 * math.pi * 0.01, 0.0, 0.0)
    assert pos == pytest.approx(100.0 - 3 * 4096)
    screw = AxisDrive(kind="screw", lead=0.002, counts_per_rev=200 * 16)
    pos, vel, acc = screw.to_motor(0.001, 0.004, 0.0)  # half a lead; two leads per second
    assert pos == pytest.approx(1600.0) and vel == pytest.approx(2 * 3200.0)
    with pytest.raises(ExportError, match="pitch_radius"):
        AxisDrive(pitch_radius=0.0)
    with pytest.raises(ExportError, match="direction"):
        AxisDrive(direction=2)
    with pytest.raises(ExportError, match="kind"):
        AxisDrive(kind="belt")


@pytest.mark.parametrize("name, lo, hi", [("pitch_radius", 0.5e-3, 0.2), ("lead", 0.1e-3, 0.1),
                                          ("gear_ratio", 0.01, 1000.0), ("counts_per_rev", 1.0, 2.0**32)])
def test_every_drive_parameter_has_a_physical_range(name, lo, hi):
    # the bounds themselves are drives; just outside them, and the degenerate values of the
    # review (a lead of 1e-320 m, a gear ratio of 1e308), are refused by name with the range
    AxisDrive(**{name: lo})
    AxisDrive(**{name: hi})
    AxisDrive(**{name: np.float64(hi)})
    for bad in (lo * (1 - 1e-9) if name != "counts_per_rev" else 0.0, hi * 2, 1e-320, 1e308, math.inf, math.nan,
                -lo):
        with pytest.raises(ExportError, match=rf"AxisDrive\.{name} must be a number in \["):
            AxisDrive(**{name: bad})
    with pytest.raises(ExportError, match=name):
        AxisDrive(**{name: True})


def test_counts_are_whole_and_the_offset_is_exact_in_a_float_column():
    AxisDrive(counts_per_rev=np.int64(4096))
    with pytest.raises(ExportError, match="whole number"):
        AxisDrive(counts_per_rev=1.5)
    with pytest.raises(ExportError, match="counts_per_rev"):
        AxisDrive(counts_per_rev=1e20)
    AxisDrive(zero_offset=-(2.0**53))
    for bad in (2.0**53 * 1.0000001, math.nan, math.inf):
        with pytest.raises(ExportError, match="zero_offset"):
            AxisDrive(zero_offset=bad)


def test_the_extreme_drives_give_finite_exact_motor_columns_over_the_stroke_range():
    # the finest drive in range: a 0.5 mm pinion, 1000:1, 2**32 counts: the largest counts per
    # metre; over a 0.1 m stroke the positions stay below 2**53 (exact integers in float64)
    fine = AxisDrive(kind="rack", pitch_radius=0.5e-3, gear_ratio=1000.0, counts_per_rev=2.0**32)
    pos, vel, acc = fine.to_motor(np.array([-0.1, 0.1]), np.array([1.0, -1.0]), np.array([10.0, -10.0]))
    assert np.all(np.isfinite(pos)) and np.all(np.abs(pos) < 2.0**53)
    assert fine.counts_per_metre == pytest.approx(1000.0 * 2.0**32 / (2 * math.pi * 0.5e-3), rel=1e-15)

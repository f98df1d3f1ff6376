"""model.drive: the sliders' drive trains, strokes to motor units.

Expected values are hand-computed from the drive's geometry (a pinion turn moves 2 pi r, a screw
turn its lead).
"""
from __future__ import annotations

import math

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

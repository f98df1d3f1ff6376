"""Setpoint export: limits refused with the first offending sample, atomic writes, exact round trips."""
import json
import math

import numpy as np
import pytest

from thrustvec_opt import Geometry
from thrustvec_opt import fileio
from thrustvec_opt.export import (AxisDrive, DriveTrain, ExportError, Setpoints, export_setpoints,
                                  read_setpoints)

RATE = 1000.0


def sine_setpoints(amp=0.03, freq=0.5, seconds=2.0, drive=None, limits_scale=1.2):
    """A smooth two-axis motion with analytic derivatives and limits 20 % above its peaks."""
    t = np.arange(int(seconds * RATE) + 1) / RATE
    w = 2 * math.pi * freq
    phase = np.array([0.0, 1.0])
    arg = w * t[:, None] + phase
    d = amp * np.sin(arg)
    v = amp * w * np.cos(arg)
    a = -amp * w**2 * np.sin(arg)
    j = -amp * w**3 * np.cos(arg)
    lim = {"v_max": [amp * w * limits_scale] * 2, "a_max": [amp * w**2 * limits_scale] * 2,
           "j_max": [amp * w**3 * limits_scale] * 2}
    meta = {"rate_hz": RATE, "geometry": Geometry.paper().to_dict(), "limits": lim,
            "units": {"time": "s", "strokes": "m", "velocity": "m/s", "acceleration": "m/s^2", "jerk": "m/s^3",
                      "motor_position": "counts", "motor_velocity": "counts/s", "motor_acceleration": "counts/s^2"},
            "drive": drive.to_dict() if drive else None}
    return Setpoints(time=t, strokes=d, velocity=v, acceleration=a, jerk=j, metadata=meta)


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_round_trip_is_exact(tmp_path, suffix):
    sp = sine_setpoints(drive=DriveTrain())
    path = tmp_path / f"sp{suffix}"
    checksum = export_setpoints(sp, path)
    back = read_setpoints(path)
    for q in ("time", "strokes", "velocity", "acceleration", "jerk"):
        assert np.array_equal(getattr(back, q), getattr(sp, q)), q
    assert back.metadata["geometry"] == sp.metadata["geometry"]
    assert back.metadata["rate_hz"] == RATE
    assert checksum.startswith("sha256:")
    assert not list(tmp_path.glob(".*.tmp"))


def test_csv_header_gives_units_and_json_metadata(tmp_path):
    sp = sine_setpoints(drive=DriveTrain())
    export_setpoints(sp, tmp_path / "a.csv")
    lines = (tmp_path / "a.csv").read_text().splitlines()
    meta = json.loads(lines[0][2:])
    assert meta["rate_hz"] == RATE and meta["checksum"].startswith("sha256:")
    header = lines[1].split(",")
    assert header[:3] == ["time [s]", "strokes_d2 [m]", "strokes_d3 [m]"]
    assert "motor_position_d2 [counts]" in header and "jerk_d3 [m/s^3]" in header
    export_setpoints(sp, tmp_path / "a.json")
    doc = json.loads((tmp_path / "a.json").read_text())
    for key in ("geometry", "limits", "rate_hz", "package_version", "checksum"):
        assert key in doc["metadata"]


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


def test_motor_columns_match_drive(tmp_path):
    drive = DriveTrain(d2=AxisDrive(counts_per_rev=1000), d3=AxisDrive(kind="screw", lead=0.004, direction=-1))
    sp = sine_setpoints(drive=drive)
    cols = sp.columns()
    assert np.allclose(cols["motor_position_d2"], sp.strokes[:, 0] * 1000 / (2 * math.pi * 0.01))
    assert np.allclose(cols["motor_velocity_d3"], -sp.velocity[:, 1] * 4096 / 0.004)


@pytest.mark.parametrize("quantity,limit", [("velocity", "v_max"), ("acceleration", "a_max"), ("jerk", "j_max")])
def test_refuses_first_sample_over_a_limit(tmp_path, quantity, limit):
    sp = sine_setpoints()
    arr = getattr(sp, quantity)
    arr[700, 1] = 1.01 * sp.metadata["limits"][limit][1]
    arr[900, 0] = 2.0 * sp.metadata["limits"][limit][0]
    path = tmp_path / "x.csv"
    with pytest.raises(ExportError) as err:
        export_setpoints(sp, path)
    assert err.value.sample == 700 and err.value.limit == f"{limit}[d3]"
    assert "sample 700" in str(err.value) and "t = 0.7 s" in str(err.value)
    assert not path.exists()


def test_refuses_stroke_out_of_range_and_bad_grid(tmp_path):
    sp = sine_setpoints()
    sp.strokes[5, 0] = Geometry.paper().stroke_max + 1e-4
    with pytest.raises(ExportError, match=r"sample 5 .* violates stroke_max\[d2\]"):
        export_setpoints(sp, tmp_path / "x.npz")
    sp = sine_setpoints()
    sp.time[10] += 1e-4
    with pytest.raises(ExportError, match="uniform 1000 Hz grid"):
        export_setpoints(sp, tmp_path / "x.npz")
    sp = sine_setpoints()
    sp.jerk[3, 1] = np.nan
    with pytest.raises(ExportError, match="sample 3: jerk is not finite"):
        export_setpoints(sp, tmp_path / "x.npz")
    with pytest.raises(ExportError, match="unknown export format"):
        export_setpoints(sine_setpoints(), tmp_path / "x.txt")


def test_interrupted_export_leaves_previous_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "sp.json"
    export_setpoints(sine_setpoints(), path)
    before = path.read_bytes()

    def exploding_dump(obj, fh):
        fh.write('{"metadata": {"truncated')
        raise KeyboardInterrupt

    monkeypatch.setattr("thrustvec_opt.export.json.dump", exploding_dump)
    with pytest.raises(KeyboardInterrupt):
        export_setpoints(sine_setpoints(amp=0.02), path)
    assert path.read_bytes() == before
    assert not list(tmp_path.glob(".*.tmp"))


def test_tampered_file_fails_checksum(tmp_path):
    path = tmp_path / "sp.csv"
    export_setpoints(sine_setpoints(), path)
    lines = path.read_text().splitlines()
    lines[50] = lines[50].replace("0.", "1.", 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ExportError, match="checksum mismatch"):
        read_setpoints(path)


def test_atomic_write_helper(tmp_path):
    target = tmp_path / "sub" / "f.txt"
    with fileio.atomic_write(target) as fh:
        fh.write("hello")
    assert target.read_text() == "hello"


@pytest.fixture(scope="module")
def planned():
    from thrustvec_opt import Mechanism
    from thrustvec_opt.planning import ActuatorLimits, Planner

    mech = Mechanism(Geometry.paper())
    return Planner(mech, ActuatorLimits.from_mm(50, 200, 2000)).point_to_point((0.0, 0.0), (math.radians(120),
                                                                                          math.radians(30)))


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_planned_trajectory_round_trip(tmp_path, planned, suffix):
    path = tmp_path / f"plan{suffix}"
    export_setpoints(planned, path, drive=DriveTrain())
    back = read_setpoints(path)
    for q in ("time", "strokes", "velocity", "acceleration", "jerk"):
        assert np.array_equal(getattr(back, q), getattr(planned, q)), q
    assert back.metadata["geometry"] == Geometry.paper().to_dict()
    assert back.metadata["limits"]["v_max"] == list(planned.limits.v_max)
    # the file's samples satisfy the limits they declare (export checked them before writing)
    lim = back.metadata["limits"]
    assert np.all(np.abs(back.velocity) <= np.asarray(lim["v_max"]) * (1 + 1e-9))
    assert np.all(np.abs(back.jerk) <= np.asarray(lim["j_max"]) * (1 + 1e-9))


def test_export_cli_writes_every_format(tmp_path, capsys):
    from thrustvec_opt.cli import main

    assert main(["export", "--to", "120", "30", "--out", str(tmp_path), "--drive", "screw", "--lead", "4",
                 "--invert", "d3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["files"]) == 3 and out["rate_hz"] == 1000.0
    back = read_setpoints(tmp_path / "setpoints.npz")
    drive = DriveTrain.from_dict(back.metadata["drive"])
    assert drive.d3.direction == -1 and drive.d2.lead == pytest.approx(0.004)
    assert main(["export", "--to", "120", "30", "--out", str(tmp_path), "--format", "xml"]) == 2
    assert "--format 'xml': choose one or more of csv, json, npz" in capsys.readouterr().err


def test_truncated_or_foreign_files_raise_export_error(tmp_path):
    path = tmp_path / "sp.csv"
    export_setpoints(sine_setpoints(), path)
    text = path.read_text()
    path.write_text(text[: len(text) // 2])  # cut mid-row, as a crash of a non-atomic writer would
    with pytest.raises(ExportError, match="not a complete|checksum"):
        read_setpoints(path)
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(ExportError, match="not a complete"):
        read_setpoints(tmp_path / "x.json")


def test_written_files_follow_the_umask(tmp_path):
    import os
    old = os.umask(0o022)
    try:
        export_setpoints(sine_setpoints(), tmp_path / "sp.json")
    finally:
        os.umask(old)
    assert (os.stat(tmp_path / "sp.json").st_mode & 0o777) == 0o644

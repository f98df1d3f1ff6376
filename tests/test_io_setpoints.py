"""Setpoint export: limits refused with the first offending sample, atomic writes, exact round trips."""
import json
import math

import numpy as np
import pytest

from thrustvec_opt import Geometry
from thrustvec_opt.io.setpoints import ExportError, Setpoints, export_setpoints, read_setpoints
from thrustvec_opt.model.drive import AxisDrive, DriveTrain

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

    monkeypatch.setattr("thrustvec_opt.io.setpoints.json.dump", exploding_dump)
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


# ----------------------------------------------------------------- hardening (issue 13, items 13-17)
def _edit_metadata(path, edit):
    """Rewrite a setpoint file with ``edit(meta)`` applied to its metadata, the data untouched."""
    suffix = path.suffix
    if suffix == ".csv":
        lines = path.read_text().splitlines(keepends=True)
        meta = json.loads(lines[0][2:])
        edit(meta)
        lines[0] = "# " + json.dumps(meta, sort_keys=True) + "\n"
        path.write_text("".join(lines))
    elif suffix == ".json":
        doc = json.loads(path.read_text())
        edit(doc["metadata"])
        path.write_text(json.dumps(doc))
    else:
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("metadata")))
        edit(meta)
        np.savez(path, metadata=np.array(json.dumps(meta)), **arrays)


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
@pytest.mark.parametrize("edit", [
    lambda m: m.update(rate_hz=1900.0),
    lambda m: m["geometry"].update(r=0.08),
    lambda m: m["limits"]["v_max"].__setitem__(0, 1.0),
    lambda m: m["units"].update(strokes="mm"),
    lambda m: m.update(samples=m["samples"] - 1),
    lambda m: m["drive"]["d2"].update(counts_per_rev=8192.0),
], ids=["rate", "geometry", "limits", "units", "samples", "drive"])
def test_checksum_covers_every_metadata_field(tmp_path, suffix, edit):
    path = tmp_path / f"sp{suffix}"
    export_setpoints(sine_setpoints(drive=DriveTrain()), path)
    read_setpoints(path)
    _edit_metadata(path, edit)
    with pytest.raises(ExportError, match="checksum mismatch"):
        read_setpoints(path)


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_unknown_format_versions_are_rejected_naming_the_version(tmp_path, suffix):
    path = tmp_path / f"sp{suffix}"
    export_setpoints(sine_setpoints(), path)
    assert read_setpoints(path).metadata["format"] == "thrustvec_opt setpoints 2"
    _edit_metadata(path, lambda m: m.update(format="thrustvec_opt setpoints 7"))
    with pytest.raises(ExportError, match="setpoint format version '7'; thrustvec_opt .* reads version 2 only"):
        read_setpoints(path)
    _edit_metadata(path, lambda m: m.update(format="thrustvec_opt setpoints 1"))
    with pytest.raises(ExportError, match="version '1'.*checksum does not cover the metadata"):
        read_setpoints(path)


@pytest.mark.parametrize("cut", [0, 10, 100, 0.5, -30, -1])
def test_corrupted_or_truncated_npz_raises_export_error(tmp_path, cut):
    path = tmp_path / "sp.npz"
    export_setpoints(sine_setpoints(), path)
    data = path.read_bytes()
    n = int(len(data) * cut) if isinstance(cut, float) else cut % len(data)
    path.write_bytes(data[:n])
    with pytest.raises(ExportError, match="not a complete thrustvec_opt setpoint export"):
        read_setpoints(path)
    # flipped bytes inside the archive
    corrupt = bytearray(data)
    for i in range(len(corrupt) // 3, len(corrupt) // 3 + 64):
        corrupt[i] ^= 0xFF
    path.write_bytes(bytes(corrupt))
    with pytest.raises(ExportError):
        read_setpoints(path)


def test_export_refuses_strokes_that_jump_although_the_stated_columns_are_within_limits(tmp_path):
    sp = sine_setpoints()
    sp.strokes[500:, 0] += 0.001  # 1 mm in one tick: ~1 m/s against v_max ~0.11 m/s; v/a/j columns untouched
    with pytest.raises(ExportError, match=r"samples 499-500 .* strokes of d2 imply a velocity of 1\.0\d* m/s "
                                          r"\(finite difference at 1000 Hz\), beyond v_max\[d2\]") as err:
        export_setpoints(sp, tmp_path / "x.csv")
    assert err.value.sample == 499 and not (tmp_path / "x.csv").exists()


def test_export_refuses_columns_inconsistent_with_the_strokes(tmp_path):
    sp = sine_setpoints()
    sp.velocity[:, 1] *= 0.9  # within every limit, but not the derivative of the strokes
    with pytest.raises(ExportError, match=r"the velocity column of d3 does not integrate to its strokes"):
        export_setpoints(sp, tmp_path / "x.json")
    for wrong in (0.0, -1.0):  # a zero jerk column while the acceleration changes; a sign-flipped one
        sp = sine_setpoints()
        sp.jerk[:] *= wrong
        with pytest.raises(ExportError, match=r"the jerk column of d2 does not integrate to its acceleration"):
            export_setpoints(sp, tmp_path / "x.json")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_export_with_incomplete_or_non_si_metadata_units_raises_export_error(tmp_path, suffix):
    sp = sine_setpoints()
    del sp.metadata["units"]["strokes"]
    with pytest.raises(ExportError,
                       match=r"metadata\['units'\] lacks the unit of 'strokes' \(the format's: strokes \[m\]\)"):
        export_setpoints(sp, tmp_path / f"x{suffix}")
    sp = sine_setpoints()
    sp.metadata["units"]["velocity"] = "mm/s"
    with pytest.raises(ExportError, match=r"metadata\['units'\]\['velocity'\] = 'mm/s'.*'m/s' \(SI\)"):
        export_setpoints(sp, tmp_path / f"x{suffix}")
    sp = sine_setpoints()
    del sp.metadata["rate_hz"]
    with pytest.raises(ExportError, match=r"metadata lacks 'rate_hz'"):
        export_setpoints(sp, tmp_path / f"x{suffix}")
    assert not list(tmp_path.iterdir())


def test_export_cli_prints_each_files_own_sha256_and_names_the_content_checksum(tmp_path, capsys):
    import hashlib

    from thrustvec_opt.cli import main

    assert main(["export", "--to", "120", "30", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for f in ("csv", "json", "npz"):
        path = tmp_path / f"setpoints.{f}"
        digest = hashlib.sha256(path.read_bytes()).hexdigest()  # what sha256sum prints
        assert f"wrote {path} (sha256 of the file, as sha256sum prints it: {digest})" in out
    stored = read_setpoints(tmp_path / "setpoints.json")  # the checksum verifies on reading
    assert stored.time.size > 2
    assert "content checksum stored in every file (metadata and data): sha256:" in out
    assert main(["export", "--to", "120", "30", "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert all(v["sha256"] == hashlib.sha256(open(k, "rb").read()).hexdigest() for k, v in doc["files"].items())
    assert doc["content_checksum"] == json.loads((tmp_path / "setpoints.json").read_text())["metadata"]["checksum"]


def test_export_cli_checks_its_output_paths_before_planning(tmp_path, capsys):
    from thrustvec_opt.cli import main

    (tmp_path / "setpoints.json").mkdir()
    assert main(["export", "--to", "120", "30", "--out", str(tmp_path)]) == 2
    assert "is an existing folder" in capsys.readouterr().err
    assert not (tmp_path / "setpoints.csv").exists()


# ---------------------------------------------------------------- issue 24, items 1 and 5

def test_a_drive_out_of_range_in_the_metadata_is_refused_before_writing(tmp_path):
    sp = sine_setpoints(drive=DriveTrain())
    sp.metadata["drive"]["d2"]["lead"] = 1e-320
    sp.metadata["drive"]["d2"]["kind"] = "screw"
    with pytest.raises(ExportError, match=r"lead must be a number in \["):
        export_setpoints(sp, tmp_path / "sp.csv")
    assert not list(tmp_path.iterdir())


def test_a_file_with_non_finite_columns_is_refused_even_with_a_valid_checksum(tmp_path):
    from thrustvec_opt.io import setpoints as mod

    path = tmp_path / "sp.json"
    export_setpoints(sine_setpoints(), path)
    doc = json.loads(path.read_text())
    doc["data"]["velocity_d3"][7] = math.inf
    meta = doc["metadata"]
    meta["checksum"] = mod._checksum(meta, {c: np.asarray(doc["data"][c], float) for c in meta["columns"]})
    path.write_text(json.dumps(doc))
    with pytest.raises(ExportError, match=r"sample 7: column velocity_d3 is inf"):
        read_setpoints(path)


def test_the_csv_header_labels_are_checked_against_the_metadata(tmp_path):
    path = tmp_path / "sp.csv"
    export_setpoints(sine_setpoints(drive=DriveTrain()), path)
    text = path.read_text()
    for old, new in (("[m/s^2]", "[m/sN2]"), ("jerk_d2 [m/s^3]", "jerk_d3 [m/s^3]"), ("time [s]", "time [ms]")):
        altered = tmp_path / "altered.csv"
        altered.write_text(text.replace(old, new, 1))
        with pytest.raises(ExportError, match="header"):
            read_setpoints(altered)


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_a_single_bit_flip_anywhere_is_an_export_error_or_changes_nothing(tmp_path, suffix):
    """300 seeded single-bit flips per format: each read either raises ExportError (never another
    exception) or returns exactly the data and metadata written."""
    path = tmp_path / f"sp{suffix}"
    export_setpoints(sine_setpoints(seconds=0.2, drive=DriveTrain()), path)
    good = read_setpoints(path)
    raw = path.read_bytes()
    rng = np.random.default_rng(24)
    # every byte of the CSV's two header lines, or the flag and method fields of every zip record
    # of the NPZ (where a flip means "encrypted" or an unknown compression to the reader), and
    # random bytes of the whole file
    if suffix == ".csv":
        positions = list(range(raw.index(b"\n", raw.index(b"\n") + 1)))
    elif suffix == ".npz":
        positions = [i + k for sig, off in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8))
                     for i in range(len(raw)) if raw.startswith(sig, i) for k in range(off, off + 4)]
    else:
        positions = []
    positions += rng.integers(0, len(raw), 300).tolist()
    bad = tmp_path / f"bad{suffix}"
    unchanged = 0
    for pos in positions:
        flipped = bytearray(raw)
        flipped[pos] ^= 1 << int(rng.integers(0, 8))
        bad.write_bytes(bytes(flipped))
        try:
            back = read_setpoints(bad)
        except ExportError:
            continue
        unchanged += 1
        assert back.metadata == good.metadata
        for q in ("time", "strokes", "velocity", "acceleration", "jerk"):
            np.testing.assert_array_equal(getattr(back, q), getattr(good, q))
    assert unchanged < len(positions) // 2   # the flips did reach the data


# ---------------------------------------------------------------- export's integrity checks (issue 24, item 22)

def test_the_earliest_sample_is_named_whichever_quantity_fails_there(tmp_path):
    sp = sine_setpoints()
    sp.velocity[800, 0] = 1.5 * sp.metadata["limits"]["v_max"][0]
    sp.jerk[300, 1] = -1.5 * sp.metadata["limits"]["j_max"][1]   # earlier, another quantity, negative
    with pytest.raises(ExportError) as err:
        export_setpoints(sp, tmp_path / "x.csv")
    assert err.value.sample == 300 and err.value.limit == "j_max[d3]"


@pytest.mark.parametrize("quantity, limit", [("velocity", "v_max"), ("acceleration", "a_max"), ("jerk", "j_max")])
def test_a_negative_spike_is_a_violation_too(tmp_path, quantity, limit):
    sp = sine_setpoints()
    getattr(sp, quantity)[1200, 0] = -1.01 * sp.metadata["limits"][limit][0]
    with pytest.raises(ExportError) as err:
        export_setpoints(sp, tmp_path / "x.csv")
    assert err.value.sample == 1200 and err.value.limit == f"{limit}[d2]"


def test_a_time_grid_off_by_a_hundred_thousandth_of_a_tick_is_refused(tmp_path):
    sp = sine_setpoints()
    sp.time[10] += 1e-8   # 1e-5 of a 1 ms tick
    with pytest.raises(ExportError, match="uniform 1000 Hz grid"):
        export_setpoints(sp, tmp_path / "x.npz")


def test_the_strokes_own_acceleration_and_jerk_are_divided_by_h_squared_and_cubed(tmp_path):
    h = 1.0 / RATE
    t = np.arange(2001) * h
    sp = sine_setpoints()   # a velocity step of 0.01 m/s hidden in the strokes: 10 m/s^2 at one tick
    sp.strokes[1000:, 0] += 0.01 * (t[1000:] - t[999])
    with pytest.raises(ExportError, match=r"samples 998-1000 .* of d2 imply a acceleration of (9\.9|10\.0)\d* m/s\^2"):
        export_setpoints(sp, tmp_path / "x.csv")
    sp = sine_setpoints()   # an acceleration step of 0.05 m/s^2 near the end: a third difference of h^2 a / 2, 25 m/s^3
    sp.strokes[1990:, 1] += 0.5 * 0.05 * (t[1990:] - t[1989]) ** 2
    with pytest.raises(ExportError, match=r"strokes of d3 imply a jerk of 2[3-6]\.\d* m/s\^3"):
        export_setpoints(sp, tmp_path / "x.csv")


def test_a_velocity_column_off_by_a_hundred_times_the_trapezoid_bound_is_refused(tmp_path):
    sp = sine_setpoints()
    h, j_max = 1.0 / RATE, sp.metadata["limits"]["j_max"][0]
    bound = 2 * h**3 * j_max / 12   # the rule's error bound per tick under the jerk limit [m]
    sp.velocity[:, 0] += 100 * bound / h   # far within v_max, but not the strokes' derivative
    with pytest.raises(ExportError, match="the velocity column of d2 does not integrate to its strokes"):
        export_setpoints(sp, tmp_path / "x.csv")


def test_the_checksum_sees_a_change_in_the_twelfth_digit(tmp_path):
    path = tmp_path / "sp.csv"
    export_setpoints(sine_setpoints(), path)
    lines = path.read_text().splitlines()
    cells = lines[12].split(",")
    cells[1] = repr(float(cells[1]) * (1 + 1e-12))   # below float32's resolution
    lines[12] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ExportError, match="checksum mismatch"):
        read_setpoints(path)


# ---------------------------------------------------------------- the limits' own numbers (issue 24, mutation run)

def test_a_stroke_below_stroke_min_is_named_as_such(tmp_path):
    sp = sine_setpoints()
    sp.strokes[5, 1] = Geometry.paper().stroke_min - 1e-4
    with pytest.raises(ExportError, match=r"sample 5 .* violates stroke_min\[d3\]") as err:
        export_setpoints(sp, tmp_path / "x.npz")
    assert err.value.sample == 5 and err.value.limit == "stroke_min[d3]"


def test_the_limit_slack_is_a_billionth(tmp_path):
    # LIMIT_RTOL = 1e-9: with v_max[d2] at the motion's peak speed (d2's at t = 1 s, a sample),
    # that sample 1e-7 over is refused, 1e-10 over exported (both far inside the columns'
    # trapezoid check: 0.5 h 1e-7 v ~ 5e-12 m)
    sp = sine_setpoints()
    peak = float(sp.velocity[1000, 0])
    assert peak == pytest.approx(-np.abs(sp.velocity[:, 0]).max(), rel=1e-15)
    sp.metadata["limits"]["v_max"] = [abs(peak), sp.metadata["limits"]["v_max"][1]]
    export_setpoints(sp, tmp_path / "x.npz")
    sp.velocity[1000, 0] = peak * (1 + 1e-7)
    with pytest.raises(ExportError) as err:
        export_setpoints(sp, tmp_path / "x.npz")
    assert err.value.sample == 1000 and err.value.limit == "v_max[d2]"
    sp.velocity[1000, 0] = peak * (1 + 1e-10)
    export_setpoints(sp, tmp_path / "x.npz")


def test_forces_a_millionth_over_f_max_are_refused(tmp_path, planned):
    import dataclasses

    from thrustvec_opt.planning import ActuatorLimits

    lim = ActuatorLimits(planned.limits.v_max, planned.limits.a_max, planned.limits.j_max, f_max=(10.0, 8.0))
    forces = np.full((planned.time.size, 2), 4.0)
    forces[123, 1] = -8.0 * (1 + 1e-5)
    with pytest.raises(ExportError, match=r"sample 123 .* needs \|f3\| = 8\.00008 N > f_max\[d3\] = 8 N") as err:
        export_setpoints(dataclasses.replace(planned, limits=lim, forces=forces), tmp_path / "x.csv")
    assert err.value.sample == 123 and err.value.limit == "f_max[d3]"
    forces[123, 1] = -8.0 * (1 + 1e-7)
    export_setpoints(dataclasses.replace(planned, limits=lim, forces=forces), tmp_path / "x.csv")

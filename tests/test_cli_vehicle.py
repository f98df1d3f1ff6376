"""``thrustvec vehicle``: turn, depth, circle; outputs as one set, units and one-line errors."""
from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from thrustvec_opt.cli import main


def _outputs(folder):
    csv = np.loadtxt(folder / "track.csv", delimiter=",", skiprows=3)
    with Image.open(folder / "vehicle.png") as im:
        im.verify()
    return csv, json.loads((folder / "summary.json").read_text())


def test_circle_writes_the_set_and_reports_the_circle(tmp_path, capsys):
    gif = tmp_path / "c.gif"
    rc = main(["vehicle", "circle", "25", "--duration", "20", "--dt", "0.05", "--out", str(tmp_path), "--json",
               "--animate", str(gif), "--frames", "4"])
    assert rc == 0
    printed = json.loads(capsys.readouterr().out)
    csv, summary = _outputs(tmp_path)
    assert printed["diameter_m"] == pytest.approx(summary["diameter_m"])
    assert csv.shape[1] == 21 and csv[-1, 0] == pytest.approx(20.0)
    # diameter 2 U / r from the track's last row (SI columns: u, v, w at 7:10, r at 12)
    U, r = np.linalg.norm(csv[-1, 7:10]), csv[-1, 12]
    assert summary["diameter_m"] == pytest.approx(2 * U / r, rel=1e-9)
    assert summary["yaw_rate_deg_s"] == pytest.approx(np.degrees(r), rel=1e-9)
    assert summary["steady"] is True and 5.0 < summary["diameter_m"] < 30.0
    with Image.open(gif) as im:
        assert im.n_frames == 4
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_port_circle_mirrors(tmp_path, capsys):
    assert main(["vehicle", "circle", "-25", "--duration", "5", "--dt", "0.05", "--out", str(tmp_path),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["yaw_rate_deg_s"] < 0 and summary["alpha_deg"] == 270.0


@pytest.mark.parametrize("argv,parts", [
    (["circle", "80"], ["TILT_DEG", "deg", "workspace boundary towards starboard"]),
    (["circle", "0"], ["TILT_DEG", "0.1"]),
    (["circle", "10", "--speed", "3"], ["--speed", "m/s", "n_max = 1525 rpm"]),
    (["circle", "10", "--speed", "0.01"], ["--speed", "[0.05,"]),
    (["circle", "10", "--duration", "0"], ["--duration", "s"]),
    (["circle", "10", "--dt", "1"], ["--dt", "[0.0001, 0.1] s"]),
    (["circle", "10", "--frames", "5"], ["--frames applies to --animate"]),
    (["turn", "0"], ["DEG", "0.01 <= |DEG| <= 720 deg"]),
    (["turn", "nan"], ["DEG"]),
    (["turn", "90", "--intervals", "2"], ["--intervals", "[5, 200]"]),
    (["depth", "0"], ["M", "0.001 <= |M| <= 1000 m"]),
    (["depth", "5", "--speed", "20"], ["--speed", "m/s"]),
])
def test_bad_input_is_one_line_naming_the_option_and_limit(argv, parts, tmp_path, capsys):
    assert main(["vehicle", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    for p in parts:
        assert p in err, (p, err)
    assert not (tmp_path / "o").exists()


def test_bad_animation_target_before_work(tmp_path, capsys):
    assert main(["vehicle", "circle", "10", "--out", str(tmp_path), "--animate", str(tmp_path / "a.mp4")]) == 2
    assert ".gif" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_help_per_action(capsys):
    for action, word in (("turn", "DEG"), ("depth", "deeper"), ("circle", "TILT_DEG")):
        with pytest.raises(SystemExit) as exc:
            main(["vehicle", action, "--help"])
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert word in out and "--json" in out and "m/s" in out


def test_missing_action_is_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["vehicle"])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.slow
def test_turn_plans_and_simulates(tmp_path, capsys):
    rc = main(["vehicle", "turn", "90", "--speed", "1.5", "--intervals", "50", "--dt", "0.02", "--out",
               str(tmp_path), "--json"])
    assert rc == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    csv, saved = _outputs(tmp_path)
    assert saved["duration_s"] == pytest.approx(summary["duration_s"])
    assert np.degrees(csv[-1, 6]) == pytest.approx(90.0, abs=1.0)          # psi [rad] in the CSV
    assert summary["heading_change_deg"] == pytest.approx(90.0, abs=1.0)
    assert summary["consistency"]["track_ratio"] < 0.01


@pytest.mark.slow
def test_depth_plans_and_simulates(tmp_path, capsys):
    rc = main(["vehicle", "depth", "5", "--intervals", "30", "--dt", "0.02", "--out", str(tmp_path), "--json"])
    assert rc == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    csv, _ = _outputs(tmp_path)
    assert csv[-1, 3] == pytest.approx(5.0, rel=0.01) and summary["depth_change_m"] == pytest.approx(5.0, rel=0.01)

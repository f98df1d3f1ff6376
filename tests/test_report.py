"""report: the main job writes every file, with the paper's claims checked in its summary."""
from __future__ import annotations

import json

import numpy as np
import pytest

from thrustvec_opt.cli import main
from thrustvec_opt.report import report_files


def test_report_writes_every_file(tmp_path, capsys):
    assert main(["report", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    for expected in ("table1.csv", "table1_typos.json", "table1_fit.json", "summary.md", "summary.json",
                     "fig6_beta_vs_alpha_table1.png", "fig7_origin_drift_table1.png",
                     "fig8_stroke_extremes_table1.png", "stroke_convention.png", "workspace_paper.csv",
                     "workspace_table1.png", "singularity_paper.png", "manoeuvre.png", "setpoints.csv",
                     "setpoints.json", "setpoints.npz", "mechanism_home.png", "mechanism_worst_case.png",
                     "manoeuvre.gif", "vehicle.png", "vehicle.csv"):
        assert expected in names
    assert not [n for n in names if n.endswith(".tmp")]
    summary = json.loads((tmp_path / "summary.json").read_text())
    table1_claims = {c["name"]: c["reproduced"] for c in summary["claims"]["table1"]}
    assert table1_claims["Table 1 strokes"] is True
    # ruckig meets its limits to its numerical precision on the dense re-sampling (~3e-9 relative)
    assert summary["manoeuvre"]["max_limit_ratio"] <= 1 + 1e-8
    worst = summary["worst_case_attitude"]
    assert worst["geometry"] == "table1" and 0.0 < worst["singularity_measure"] < 1.0
    assert 35.0 < worst["beta_deg"] < 45.0  # on the workspace boundary (inscribed cone 38.04 deg)
    beta_claim = [c for c in summary["claims"]["paper"] if c["name"] == "maximum nutation angle beta_max"][0]
    assert beta_claim["reproduced"] is False  # neither reading of Section 5 gives 36.6 deg
    from thrustvec_opt.io.setpoints import read_setpoints
    assert read_setpoints(tmp_path / "setpoints.json").time.size == summary["manoeuvre"]["duration_s"] * 1000 + 1
    # the vehicle manoeuvre: a steady turning circle at 10 deg tilt (docs/vehicle.md: 20.4 m at n_max;
    # from 1.5 m/s at its trimmed rpm, wider and slower)
    vehicle = summary["vehicle"]
    assert vehicle["tilt_deg"] == 10.0 and 10.0 < vehicle["diameter_m"] < 40.0 and vehicle["yaw_rate_deg_s"] > 0
    track = np.loadtxt(tmp_path / "vehicle.csv", delimiter=",", skiprows=3)
    assert track.shape[1] == 21 and track[-1, 0] == pytest.approx(vehicle["duration_s"])
    assert names == set(report_files())
    rows = (tmp_path / "table1.csv").read_text().splitlines()
    assert len(rows) == 22 and rows[0].startswith("time_s,alpha_deg,beta_deg")


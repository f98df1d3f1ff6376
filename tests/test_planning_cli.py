"""``thrustvec plan``: files written, units at the interface, one-line errors."""
from __future__ import annotations

import json

import numpy as np

from thrustvec_opt.cli import main


def test_plan_slew_writes_png_and_csv(tmp_path, capsys):
    rc = main(["plan", "--json", "--slew", "0", "15", "180", "15", "--v-max", "40", "--out", str(tmp_path)])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert (tmp_path / "plan.png").stat().st_size > 1000
    data = np.loadtxt(tmp_path / "plan.csv", delimiter=",", skiprows=1)
    # velocity columns in mm/s never exceed the requested 40 mm/s
    assert np.max(np.abs(data[:, 3:5])) <= 40.0 * (1 + 1e-6)
    assert summary["limits"]["v_max"] == [0.04, 0.04]
    assert summary["verification"]["ratios"]["v_max[d2]"] <= 1 + 1e-6


def test_plan_bad_limit_is_a_one_line_error(tmp_path, capsys):
    rc = main(["plan", "--to", "10", "10", "--j-max", "0", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "--j-max must be > 0 mm/s^3" in err and err.count("\n") == 1

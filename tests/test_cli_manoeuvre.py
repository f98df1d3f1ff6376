"""cli.manoeuvre: the manoeuvre options plan, export and forces share, checked in the CLI's units."""
from __future__ import annotations

import pytest

from thrustvec_opt.cli import main
from thrustvec_opt.cli.manoeuvre import ALPHA_LIMIT_DEG
from thrustvec_opt.kinematics.arrays import ALPHA_LIMIT


@pytest.mark.parametrize("command", ["plan", "export", "forces"])
@pytest.mark.parametrize("argv, message", [
    (["--to", "1e308", "0"], "--to: |alpha| must be <= 572958 deg, got 1e+308 deg"),
    (["--cone", "30", "--alpha0", "1e308"], "--alpha0: |alpha| must be <= 572958 deg"),
    (["--slew", "0", "10", "600000", "10"], "--slew goal: |alpha| must be <= 572958 deg"),
    (["--waypoints", "0,10", "nan,20"], "--waypoints #2 must be finite degrees"),
    (["--from", "10", "10", "--slew", "0", "10", "20", "10"], "--from applies to --to only"),
    (["--to", "10", "90"], "--to: beta must be in [0, 90) deg"),
])
def test_every_command_refuses_the_same_manoeuvre_in_one_line_before_planning(command, argv, message, tmp_path,
                                                                              capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([command, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith(f"thrustvec {command}: error:")
    assert list(tmp_path.iterdir()) == []


def test_the_alpha_bound_is_the_kinematics_own():
    assert ALPHA_LIMIT_DEG == pytest.approx(ALPHA_LIMIT * 180.0 / 3.141592653589793, rel=1e-15)
    assert round(ALPHA_LIMIT_DEG) == 572958

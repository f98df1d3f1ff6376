"""``thrustvec plan``: files written, units at the interface, one-line errors."""
from __future__ import annotations

import json
import signal

import numpy as np
import pytest
from signal_helpers import interrupt_cli

from thrustvec_opt.cli import main
from thrustvec_opt.io.setpoints import read_setpoints


def test_plan_slew_writes_png_and_csv(tmp_path, capsys):
    rc = main(["plan", "--json", "--slew", "0", "15", "180", "15", "--v-max", "40", "--out", str(tmp_path)])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert (tmp_path / "plan.png").stat().st_size > 1000
    sp = read_setpoints(tmp_path / "plan.csv")  # the export format, SI
    # the velocity columns never exceed the requested 40 mm/s
    assert np.max(np.abs(sp.velocity)) <= 0.040 * (1 + 1e-6)
    assert sp.time.size == summary["samples"]
    assert summary["limits"]["v_max"] == [0.04, 0.04]
    assert summary["verification"]["ratios"]["v_max[d2]"] <= 1 + 1e-6


def test_plan_bad_limit_is_a_one_line_error(tmp_path, capsys):
    rc = main(["plan", "--to", "10", "10", "--j-max", "0", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "--j-max must be > 0 mm/s^3" in err and err.count("\n") == 1


def test_plan_refuses_options_of_another_mode(tmp_path, capsys):
    for argv in (["--slew", "0", "15", "180", "15", "--from", "1", "1"], ["--to", "10", "10", "--sweep", "90"],
                 ["--waypoints", "0,5", "90,10", "--alpha0", "3"]):
        rc = main(["plan", *argv, "--out", str(tmp_path)])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and ("apply to" in err or "applies to" in err)


def test_plan_with_absurd_limits_is_refused_in_one_line(tmp_path, capsys):
    rc = main(["plan", "--to", "10", "10", "--v-max", "1e-9", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "not a valid Result" not in err and "ruckig" in err
    rc = main(["plan", "--cone", "20", "--v-max", "1e-3", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "ticks" in err
    assert not (tmp_path / "plan.csv").exists()


def test_plan_checks_the_output_before_planning(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    rc = main(["plan", "--cone", "20", "--out", str(target)])
    assert rc == 2 and "not a folder" in capsys.readouterr().err  # checked before any planning


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_plan_exits_130_or_143_in_one_line(tmp_path, sig, code):
    # a long, slow coning manoeuvre (a 134.6 s plan, seconds of work); the signal arrives once
    # the command has spent a second of CPU on it (at 50 mm/s the whole plan now takes ~0.3 s)
    argv = ["plan", "--cone", "30", "--sweep", "1440", "--v-max", "10", "--out", str(tmp_path)]
    proc_code, out, err, _ = interrupt_cli(argv, sig, after_cpu=1.0, cwd=tmp_path)
    assert proc_code == code, (out, err)
    assert "Traceback" not in err and "feasible" not in err and err.count("\n") <= 1
    assert not (tmp_path / "plan.csv").exists()

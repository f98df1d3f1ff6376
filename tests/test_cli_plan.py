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
    assert rc == 2 and "--j-max must be in [1, 1e+10] mm/s^3, got 0 mm/s^3" in err and err.count("\n") == 1


def test_plan_refuses_options_of_another_mode(tmp_path, capsys):
    for argv in (["--slew", "0", "15", "180", "15", "--from", "1", "1"], ["--to", "10", "10", "--sweep", "90"],
                 ["--waypoints", "0,5", "90,10", "--alpha0", "3"]):
        rc = main(["plan", *argv, "--out", str(tmp_path)])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and ("apply to" in err or "applies to" in err)


def test_plan_with_absurd_limits_is_refused_in_one_line(tmp_path, capsys):
    # issue 24, item 12: the review's values, refused by their range in mm, never by a library
    for argv, message in ((["--v-max", "1e-320"], "--v-max must be in [0.01, 10000] mm/s, got 9.99989e-321 mm/s"),
                          (["--a-max", "1e308", "--j-max", "1e308"], "--a-max must be in [0.1, 1e+07] mm/s^2"),
                          (["--v-max", "1e308"], "--v-max must be in [0.01, 10000] mm/s, got 1e+308 mm/s"),
                          (["--v-max", "1e-9"], "--v-max must be in [0.01, 10000] mm/s")):
        rc = main(["plan", "--to", "10", "10", *argv, "--out", str(tmp_path)])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and message in err and "ruckig" not in err
    # in range, but a plan longer than the tick budget: refused up front, naming the ticks
    rc = main(["plan", "--cone", "20", "--v-max", "0.01", "--out", str(tmp_path)])   # the range's floor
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


# ---------------------------------------------------------------- outputs as one set (issue 24, items 2 and 4)

def _snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_refused_plan_leaves_the_previous_outputs_untouched(tmp_path, capsys):
    out = tmp_path / "P"
    assert main(["plan", "--slew", "40", "30", "100", "30", "--out", str(out)]) == 0
    before = _snapshot(out)
    for argv in (["--to", "0", "0"], ["--to", "-0.0", "1e-320"]):
        assert main(["plan", *argv, "--out", str(out)]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
        assert _snapshot(out) == before


def test_an_interrupted_plan_changes_none_of_its_files(tmp_path, capsys, monkeypatch):
    from thrustvec_opt.cli import plan as plan_cmd

    out, gif = tmp_path / "P", tmp_path / "a.gif"
    assert main(["plan", "--to", "30", "20", "--out", str(out), "--animate", str(gif), "--frames", "2"]) == 0
    before, gif_before = _snapshot(out), gif.read_bytes()

    def interrupted(traj, mech, path, **kw):
        path.write_bytes(b"GIF89a half an animation")
        raise KeyboardInterrupt

    monkeypatch.setattr(plan_cmd, "animate_trajectory", interrupted)
    assert main(["plan", "--to", "40", "25", "--out", str(out), "--animate", str(gif), "--frames", "2"]) == 130
    assert _snapshot(out) == before and gif.read_bytes() == gif_before
    assert not [p for p in tmp_path.rglob(".*")]   # no temporaries left


def test_outputs_through_links_keep_the_links(tmp_path, capsys, monkeypatch):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "P").symlink_to(real)
    assert main(["plan", "--to", "30", "20", "--out", str(tmp_path / "P")]) == 0
    assert (tmp_path / "P").is_symlink() and sorted(p.name for p in real.iterdir()) == ["plan.csv", "plan.png"]
    pic = tmp_path / "pic.png"
    pic.write_bytes(b"old")
    (tmp_path / "link.png").symlink_to(pic)
    assert main(["draw", "30", "20", "--out", str(tmp_path / "link.png")]) == 0
    assert (tmp_path / "link.png").is_symlink() and pic.read_bytes().startswith(b"\x89PNG")


def test_report_into_a_link_to_an_empty_folder_replaces_the_folder_and_keeps_the_link(tmp_path, capsys,
                                                                                        monkeypatch):
    from thrustvec_opt import report

    def quick(out, progress):   # the report's files, without the 20 s of work behind them
        for name in report.report_files():
            (out / name).write_text(name)
        return {"files": list(report.report_files())}

    monkeypatch.setattr(report, "_write_report", quick)
    real = tmp_path / "empty"
    real.mkdir()
    (tmp_path / "LINK").symlink_to(real)
    assert main(["report", "--out", str(tmp_path / "LINK")]) == 0, capsys.readouterr().err
    assert (tmp_path / "LINK").is_symlink()
    assert sorted(p.name for p in real.iterdir()) == sorted(report.report_files())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["LINK", "empty"]   # no orphaned temporaries


def test_a_cone_too_small_to_move_the_strokes_is_one_line_and_exit_2(tmp_path, capsys):
    # issue 24, item 6: `--cone 1e-10` grew to ~5 GB and ended in an _ArrayMemoryError traceback;
    # its strokes move less than a picometre, the planner's zero-length move
    rc = main(["plan", "--cone", "1e-13", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "zero-length path has nothing to plan" in err and "beta=1e-13 deg" in err
    assert not (tmp_path / "plan.csv").exists()


def test_plan_solve_budget_is_checked_and_reaches_the_planner(tmp_path, capsys, monkeypatch):
    """``--solve-budget S`` (issue 26): a negative one is a one-line error naming the range; 0 is
    no budget (None) and a value is handed to the Planner in seconds."""
    rc = main(["plan", "--cone", "20", "--solve-budget", "-1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "--solve-budget must be in [0, 3600] s (0: none), got -1 s" in err and err.count("\n") == 1
    import thrustvec_opt.cli.manoeuvre as manoeuvre

    seen = []

    class Spy(manoeuvre.Planner):
        def __init__(self, *a, **kw):
            seen.append(kw.get("solve_budget"))
            super().__init__(*a, **kw)

    monkeypatch.setattr(manoeuvre, "Planner", Spy)
    for budget, expected in (("0", None), ("2.5", 2.5)):
        assert main(["plan", "--cone", "20", "--sweep", "45", "--solve-budget", budget, "--out", str(tmp_path)]) == 0
        assert seen[-1] == expected

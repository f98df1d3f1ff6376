"""``thrustvec draw``, ``thrustvec plan --animate`` and the report's pictures."""
import json
import math

import numpy as np
import pytest
from PIL import Image

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis import singularity
from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.cli import main
from thrustvec_opt.report import report_files, worst_case_attitude


def test_draw_writes_the_picture_and_names_the_violations(tmp_path, capsys):
    out = tmp_path / "m.png"
    assert main(["draw", "300", "45", "--geometry", "table1", "--out", str(out), "--json", "--no-cone"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["violated"] == ["cone_S2"] and res["inscribed_cone_deg"] is None
    d = Mechanism(Geometry.table1()).inverse(math.radians(300), math.radians(45)) * 1000
    assert res["d2_mm"] == pytest.approx(d[0], abs=1e-9) and res["d3_mm"] == pytest.approx(d[1], abs=1e-9)
    assert Image.open(out).size[0] > 800
    assert [p.name for p in tmp_path.iterdir()] == ["m.png"]


@pytest.mark.parametrize("argv, message", [
    (["draw", "0", "85"], "cannot close"),
    (["draw", "0", "-5"], "beta must be in [0, 90) deg"),
    (["draw", "nan", "5"], "alpha must be finite"),
    (["draw", "0", "5", "--out", "x.gif"], "must end in one of .png, .svg, .pdf"),
])
def test_draw_bad_input_is_one_line(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_plan_animate_writes_a_gif_beside_the_plan(tmp_path, capsys):
    gif = tmp_path / "anim" / "p.gif"
    gif.parent.mkdir()
    assert main(["plan", "--to", "30", "20", "--geometry", "table1", "--out", str(tmp_path),
                 "--animate", str(gif), "--frames", "3", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["files"]["animation"] == str(gif)
    assert Image.open(gif).n_frames == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["anim", "plan.csv", "plan.png"]


@pytest.mark.parametrize("argv, message", [
    (["plan", "--to", "30", "20", "--animate", "a.avi"], ".gif or .mp4"),
    (["plan", "--to", "30", "20", "--animate", "a.gif", "--frames", "500"], "--frames must be in [2, 200]"),
    (["plan", "--to", "30", "20", "--frames", "10"], "--frames applies to --animate only"),
])
def test_plan_animate_options_are_checked_before_planning(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["export", "forces"])
def test_only_plan_has_the_animation_options(command, tmp_path, capsys, monkeypatch):
    # export and forces share plan's manoeuvre options, not its outputs (issue 24, item 18)
    monkeypatch.chdir(tmp_path)
    for extra in (["--animate", "a.gif"], ["--frames", "3"]):
        with pytest.raises(SystemExit) as exc:
            main([command, "--to", "30", "20", *extra])
        assert exc.value.code == 2 and f"unrecognized arguments: {extra[0]}" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_report_lists_its_pictures():
    names = report_files()
    for n in ("mechanism_home.png", "mechanism_worst_case.png", "manoeuvre.gif"):
        assert n in names


def test_worst_case_is_the_lowest_measure_on_the_boundary():
    mech = Mechanism(Geometry.table1())
    wb = workspace_boundary(mech.geometry, resolution=math.radians(1.0))
    a, b, mu = worst_case_attitude(mech, wb)
    i = int(np.flatnonzero(wb.alpha == a)[0])
    assert b == wb.beta_max[i]
    # the measure by its definition, 2 |det J_t| / ||J_t||_F^2, from the tangent Jacobian
    from thrustvec_opt.model import attitude

    J = singularity.tangent_jacobian(mech, attitude.euler_to_chart(wb.alpha, wb.beta_max))
    by_definition = 2 * np.abs(np.linalg.det(J)) / np.sum(J ** 2, axis=(-2, -1))
    assert mu == pytest.approx(by_definition.min(), rel=1e-9)
    assert int(np.argmin(by_definition)) == i

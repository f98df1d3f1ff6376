"""Requests too large to fit are refused before anything is allocated, naming what would fit;
output paths are checked before the work."""
import math
import time

import numpy as np
import pytest

from thrustvec_opt.cli import main


def test_sweep_refuses_a_step_that_gives_more_points_than_the_limit_before_allocating(capsys):
    t0 = time.monotonic()
    assert main(["sweep", "--vary", "r=60:90:1e-9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "gives 3e+10 values, above the sweep limit of 100000 points: use a step >= 0.00030000" in err
    assert time.monotonic() - t0 < 5.0  # refused from the arithmetic, not after building 3e10 values


def test_sweep_refuses_a_grid_whose_product_exceeds_the_limit(capsys):
    assert main(["sweep", "--vary", "r=60:90:0.001", "--vary", "R=120:180:0.01"]) == 2
    err = capsys.readouterr().err
    assert "30001 r x 6001 R = 1.8e+08 design points, above the limit of 100000" in err
    from thrustvec_opt.studies.design import sweep

    with pytest.raises(ValueError, match="design points, above the limit"):
        sweep({"r": np.linspace(0.06, 0.09, 1000), "R": np.linspace(0.12, 0.18, 1000)}, progress=False)


def test_sweep_checks_its_output_path_before_computing(tmp_path, capsys):
    (tmp_path / "table.csv").mkdir()
    t0 = time.monotonic()
    assert main(["sweep", "--vary", "r=60:90:0.25", "--out", str(tmp_path / "table.csv")]) == 2
    assert "is an existing folder" in capsys.readouterr().err
    assert time.monotonic() - t0 < 5.0  # 121 points would take a minute


@pytest.mark.parametrize("command", ["workspace", "optimise"])
def test_workspace_and_optimise_refuse_a_resolution_that_needs_more_memory_than_available(tmp_path, command, capsys):
    argv = [command, "--resolution", "1e-6"] + (["--out", str(tmp_path)] if command == "workspace"
                                                else ["--free", "r=60:90"])
    t0 = time.monotonic()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert "resolution 1e-06 deg (3.6e+08 precession samples) would need ~134 GB of memory" in err
    assert "use a resolution >= " in err
    assert time.monotonic() - t0 < 5.0 and not list(tmp_path.iterdir())


def test_workspace_boundary_refusal_names_a_resolution_that_fits(monkeypatch):
    from thrustvec_opt import Geometry
    from thrustvec_opt.analysis.workspace import check_resolution, workspace_boundary
    from thrustvec_opt.util import resources
    from thrustvec_opt.util.resources import ResourceLimitError

    monkeypatch.setattr(resources, "available_memory", lambda: 2 * 1024**3)  # a 2 GB machine: 1 GB usable
    with pytest.raises(ResourceLimitError, match=r"use a resolution >= ([0-9.e-]+) deg") as info:
        workspace_boundary(Geometry.paper(), resolution=math.radians(1e-4))
    suggested = float(info.value.args[0].rsplit(">= ", 1)[1].split()[0])
    # the suggestion fits, and a resolution a little finer than it does not
    check_resolution(math.radians(suggested))
    with pytest.raises(ResourceLimitError):
        check_resolution(math.radians(suggested / 1.1))


def test_workspace_boundary_in_blocks_equals_one_batch_and_shows_progress(capsys):
    from thrustvec_opt import Geometry
    from thrustvec_opt.analysis.constraints import default_constraints
    from thrustvec_opt.analysis.workspace import _BLOCK, beta_max, workspace_boundary

    wb = workspace_boundary(Geometry.paper(), resolution=2 * math.pi / (_BLOCK + 7), progress=True)
    assert wb.alpha.size == _BLOCK + 7
    assert "workspace boundary" in capsys.readouterr().err
    b, a = beta_max(default_constraints(Geometry.paper()), wb.alpha)
    assert np.array_equal(b, wb.beta_max) and tuple(a) == wb.active


def test_workspace_checks_its_output_folder_before_computing(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert main(["workspace", "--out", str(tmp_path / "file")]) == 2
    assert "is an existing file, not a folder" in capsys.readouterr().err


def test_singularity_map_refuses_a_grid_that_needs_more_memory_than_available(monkeypatch):
    from thrustvec_opt import Geometry
    from thrustvec_opt.analysis import singularity as sg
    from thrustvec_opt.util import resources
    from thrustvec_opt.util.resources import ResourceLimitError

    with pytest.raises(ResourceLimitError, match=r"a 10000000 x 10000000 singularity map \(1e\+14 nodes\)"):
        sg.measure_map(Geometry.paper(), n=10_000_000)
    monkeypatch.setattr(resources, "available_memory", lambda: 512 * 1024**2)
    with pytest.raises(ResourceLimitError, match=r"use a grid n <= (\d+)") as info:
        sg.check_map_grid(2001)
    largest = int(info.value.args[0].rsplit("<= ", 1)[1])
    assert sg.check_map_grid(largest) == largest**2
    with pytest.raises(ResourceLimitError):
        sg.check_map_grid(largest + 1)


def test_singularity_map_in_row_blocks_shows_progress_and_matches_the_pointwise_measure(capsys):
    from thrustvec_opt import Geometry
    from thrustvec_opt.analysis import singularity as sg
    from thrustvec_opt.model import attitude

    g = Geometry.paper()
    n = 300  # 300 rows of 300: blocks of 218 rows, so two blocks
    mmap = sg.measure_map(g, n=n, progress=True)
    assert "singularity map" in capsys.readouterr().err
    # nodes of both blocks against the measure evaluated one point at a time
    for i, j in ((10, 150), (150, 200), (250, 120), (299, 150)):
        if mmap.mu.mask[i, j]:
            continue
        alpha, beta = attitude.tilt_to_euler(np.array([mmap.q[j], mmap.q[i]]))
        u = attitude.euler_to_chart(alpha, beta)
        assert mmap.mu[i, j] == pytest.approx(float(sg.singularity_measure(g, u)), rel=1e-12)


def test_singularity_checks_its_output_path_before_computing(tmp_path, capsys):
    (tmp_path / "singularity_paper.png").mkdir()
    assert main(["singularity", "--out", str(tmp_path), "--grid", "2001"]) == 2
    assert "is an existing folder" in capsys.readouterr().err


def test_report_refuses_a_folder_with_foreign_files_or_the_current_folder_before_the_work(tmp_path, capsys,
                                                                                           monkeypatch):
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "notes.txt").write_text("mine")
    t0 = time.monotonic()
    assert main(["report", "--out", str(tmp_path / "results")]) == 2
    assert "holds 'notes.txt', which is not a report file" in capsys.readouterr().err
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--out", "."]) == 2
    assert "is the current folder" in capsys.readouterr().err
    assert time.monotonic() - t0 < 5.0
    assert (tmp_path / "results" / "notes.txt").read_text() == "mine"


def test_other_grids_refuse_what_cannot_fit_before_allocating():
    from thrustvec_opt import Geometry, Mechanism
    from thrustvec_opt.analysis.singularity import minimum_in_disc
    from thrustvec_opt.dynamics.statics import force_map
    from thrustvec_opt.studies.design import sweep
    from thrustvec_opt.util.resources import ResourceLimitError

    t0 = time.monotonic()
    with pytest.raises(ResourceLimitError, match=r"minimum_in_disc \(1e\+14 samples\).*use at most \d+ samples"):
        minimum_in_disc(Geometry.paper(), n_alpha=10**7, n_beta=10**7)
    with pytest.raises(ResourceLimitError, match="force map"):
        force_map(Geometry.paper(), n_alpha=10**7, n_beta=10**7)
    with pytest.raises(ResourceLimitError, match="workspace boundary at resolution"):
        sweep({"r": [0.07, 0.075]}, resolution=1e-12, progress=False)
    try:
        from thrustvec_opt.sim.mujoco_model import coning_trajectory
    except ImportError:
        pass
    else:
        with pytest.raises(ResourceLimitError, match="coning trajectory"):
            coning_trajectory(Mechanism(Geometry.paper()), 0.3, rate=1e15)
    assert time.monotonic() - t0 < 10.0


def test_optimise_shows_progress_over_its_rounds(capsys):
    from thrustvec_opt.studies.optimise import optimise_design

    res = optimise_design({"r": (0.06, 0.09)}, progress=True, resolution=math.radians(1.0))
    assert "optimise" in capsys.readouterr().err and res.rounds >= 1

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
    from thrustvec_opt.design import sweep

    with pytest.raises(ValueError, match="design points, above the limit"):
        sweep({"r": np.linspace(0.06, 0.09, 1000), "R": np.linspace(0.12, 0.18, 1000)}, progress=False)


def test_sweep_checks_its_output_path_before_computing(tmp_path, capsys):
    (tmp_path / "table.csv").mkdir()
    t0 = time.monotonic()
    assert main(["sweep", "--vary", "r=60:90:0.25", "--out", str(tmp_path / "table.csv")]) == 2
    assert "is an existing folder" in capsys.readouterr().err
    assert time.monotonic() - t0 < 5.0  # 121 points would take a minute

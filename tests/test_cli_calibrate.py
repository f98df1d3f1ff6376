"""``thrustvec calibrate``: Table 1 and synthetic prototypes of known truth; no python -m demo left."""
from __future__ import annotations

import contextlib
import importlib
import io
import json
import math
import re

import pytest
from scipy import stats

from thrustvec_opt.cli import main
from thrustvec_opt.util import resources


@pytest.fixture(scope="module")
def synthetic_json():
    """``calibrate --seeds 2 --json``, run once for the tests that read it (a few seconds)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        assert main(["calibrate", "--seeds", "2", "--json"]) == 0
    return json.loads(out.getvalue())


def test_calibrate_table1_residuals_are_the_tables_rounding(synthetic_json):
    out = synthetic_json
    # Table 1 prints strokes to 1e-4 mm: a model that explains the table leaves residuals of
    # uniform rounding, std 1e-4/sqrt(12) = 2.89e-5 mm, max 5e-5 mm (independent of the fit)
    rounding = 1e-4 / math.sqrt(12)
    for res in out["table1"]:
        assert res["residual_unit"] == "mm"
        assert 0.5 * rounding < res["rms"] < 1.5 * rounding, res
        assert res["max_abs"] <= 5e-5 * 1.2
    # r is identified to a fraction of a micrometre, consistently across the free sets
    rs = [res["parameters"]["r"]["value"] for res in out["table1"]]
    assert max(rs) - min(rs) < 1e-4
    # lengths and R cannot be separated well (a weak direction is reported for the larger sets)
    assert out["table1"][0]["weak_directions"] == []
    assert out["table1"][1]["weak_directions"]


def test_calibrate_synthetic_uncertainties_are_honest(synthetic_json):
    syn = synthetic_json["synthetic"]
    assert syn["dof"] == 28 and len(syn["chi2"]) == 2
    # chi-square with 28 dof: a two-sided 99.9 % interval (a statistical check, not a fit)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], syn["dof"])
    assert lo < syn["chi2_total"] < hi, syn["chi2_total"]
    for res in syn["results"]:
        # the residual rms is the simulated sensor noise (0.05 deg) less the fitted dof share
        assert 0.03 < res["rms"] < 0.07, res["rms"]


def test_calibrate_shows_progress_and_speaks_mm(monkeypatch, capsys):
    # a line per update away from a terminal (capsys is not one), from the first second on, so
    # that a short run shows what a long one does every 10 s
    monkeypatch.setattr(resources, "LOG_INTERVAL", 0.0)
    monkeypatch.setattr(resources, "SHOW_AFTER", 0.0)
    assert main(["calibrate", "--seeds", "2"]) == 0
    out, err = capsys.readouterr()
    assert re.search(r"^synthetic prototypes: 2/2 prototypes \(100 %", err, re.MULTILINE), err
    assert "WARNING" not in err
    # Table 1's fitted values are millimetres, their uncertainties micrometres: both say so
    assert re.search(r"r = 68\.410\d\d mm \+- 0\.0\d\d um", out), out


@pytest.mark.parametrize("argv, message", [
    (["--seeds", "-1"], "--seeds must be in [0, 100] (~0.6 s per prototype), got -1"),
    (["--seeds", "1000000000"], "--seeds must be in [0, 100] (~0.6 s per prototype), got 1000000000"),
    (["--sensor-sigma", "0"], "--sensor-sigma must be in [0.0001, 0.5] deg"),
    (["--sensor-sigma", "1e308"], "got 1e+308 deg"),
    (["--sensor-sigma", "nan"], "got nan deg"),
    (["--sensor-sigma", "0.6"], "--sensor-sigma must be in [0.0001, 0.5] deg"),
])
def test_calibrate_refuses_bad_options_in_its_units(argv, message, capsys):
    assert main(["calibrate", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("module", ["studies.extended_model", "studies.calibration", "studies.calibration_studies",
                                    "studies.sensitivity"])
def test_no_python_m_demo_left(module):
    mod = importlib.import_module(f"thrustvec_opt.{module}")
    assert not hasattr(mod, "_main")

"""``thrustvec calibrate``: Table 1 and synthetic prototypes of known truth; no python -m demo left."""
from __future__ import annotations

import importlib
import json
import math

import pytest
from scipy import stats

from thrustvec_opt.cli import main


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_calibrate_table1_residuals_are_the_tables_rounding(capsys):
    out = _json(capsys, ["calibrate", "--seeds", "2"])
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


def test_calibrate_synthetic_uncertainties_are_honest(capsys):
    out = _json(capsys, ["calibrate", "--seeds", "2"])
    syn = out["synthetic"]
    assert syn["dof"] == 28 and len(syn["chi2"]) == 2
    # chi-square with 28 dof: a two-sided 99.9 % interval (a statistical check, not a fit)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], syn["dof"])
    assert lo < syn["chi2_total"] < hi, syn["chi2_total"]
    for res in syn["results"]:
        # the residual rms is the simulated sensor noise (0.05 deg) less the fitted dof share
        assert 0.03 < res["rms"] < 0.07, res["rms"]


def test_calibrate_refuses_bad_options(capsys):
    assert main(["calibrate", "--seeds", "-1"]) == 2
    assert "--seeds must be >= 0, got -1" in capsys.readouterr().err
    assert main(["calibrate", "--sensor-sigma", "0"]) == 2
    assert "--sensor-sigma must be > 0 deg" in capsys.readouterr().err


@pytest.mark.parametrize("module", ["studies.extended_model", "studies.calibration", "studies.calibration_studies",
                                    "studies.sensitivity"])
def test_no_python_m_demo_left(module):
    mod = importlib.import_module(f"thrustvec_opt.{module}")
    assert not hasattr(mod, "_main")

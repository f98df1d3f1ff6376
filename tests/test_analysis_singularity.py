"""Singularities in one place: ``analysis.singularity`` offers every name of its three modules
(the flat layout's ``thrustvec_opt.singularity``), and ``thrustvec singularity`` reports them."""
from __future__ import annotations

import json

from thrustvec_opt.analysis import singularity as sg
from thrustvec_opt.analysis import singularity_classification, singularity_maps, singularity_measure
from thrustvec_opt.cli import main


def test_every_name_of_the_three_modules_is_offered_here():
    modules = (singularity_measure, singularity_classification, singularity_maps)
    names = [n for m in modules for n in m.__all__]
    assert sorted(sg.__all__) == sorted(names) and len(set(names)) == len(names)
    for m in modules:
        for n in m.__all__:
            assert getattr(sg, n) is getattr(m, n), n
    # the names of the flat layout's module
    for n in ("singularity_measure", "classify", "measure_map", "minimum_in_disc", "nearest_singularity",
              "PAPER_BETA_MAX", "MeasureMap", "Classification", "measure_expression", "measure_functions"):
        assert n in sg.__all__, n


def test_cli_singularity(tmp_path, capsys):
    assert main(["singularity", "--out", str(tmp_path), "--json", "--grid", "41"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (tmp_path / "singularity_paper.png").exists()
    assert 0.0 < out["min_measure"] < out["home_measure"] <= 1.0
    assert out["min_beta_deg"] <= 36.6 + 1e-9
    assert out["nearest_singularity"]["beta_deg"] > 36.6
    assert main(["singularity", "--out", str(tmp_path), "--beta-max", "95"]) == 2

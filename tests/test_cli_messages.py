"""CLI messages in the user's units, one line each (issue 13, items 8 and 19)."""
from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from thrustvec_opt.cli import main

SI_METRES = re.compile(r"\d m\b|m\^2|check_range|Geometry\.")


def run(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err.strip()


def one_line_error(argv, capsys):
    rc, _, err = run(argv, capsys)
    assert rc == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("argv, context", [
    (["ik", "10", "20", "30"], "thrustvec ik: error: unrecognized arguments: 30"),
    (["ik", "a", "b"], "thrustvec ik: error: argument alpha: invalid float value: 'a'"),
    (["ik"], "thrustvec ik: error: the following arguments are required: alpha, beta"),
    (["fk", "1", "1", "--bogus"], "thrustvec fk: error: unrecognized arguments: --bogus"),
    (["export", "--to", "1", "2", "--drive", "belt"], "thrustvec export: error: argument --drive"),
    (["bogus"], "thrustvec: error: argument COMMAND: invalid choice"),
])
def test_argparse_errors_are_one_line_in_the_subcommands_context_with_a_help_hint(argv, context, capsys):
    err = one_line_error(argv, capsys)
    assert err.startswith(context) and "--help" in err and "usage:" not in err


def test_ik_outside_stroke_range_speaks_mm_and_cli_options(capsys):
    err = one_line_error(["ik", "10", "60"], capsys)
    assert "d2 = -155.74 mm" in err and "[-100, 100] mm" in err and "--stroke-min/--stroke-max" in err
    assert not SI_METRES.search(err)


@pytest.mark.parametrize("argv, expect", [
    (["ik", "10", "20", "--l1", "1e200", "--l2", "1e200", "--l3", "1e200", "--r", "1e200", "--R", "1e200"],
     "--l1 = 1e+200 mm is outside the physical range [0.1 mm, 10000 mm]"),
    (["workspace", "--r", "1e200"], "--r = 1e+200 mm is outside the physical range"),
    (["ik", "10", "20", "--l1", "60"], "--l1 = 60 mm must exceed |R - r| = 75 mm"),
    (["fk", "1", "1", "--stroke-min", "5"], "--stroke-min = 5 mm"),
    (["ik", "1e308", "10"], "alpha = 1e+308 deg is too large"),
    (["ik", "10", "80", "--stroke-min", "-300", "--stroke-max", "300"], "bar 1 (R1-S1) cannot close"),
])
def test_bad_geometry_and_attitude_reported_in_mm_and_deg(argv, expect, capsys):
    err = one_line_error(argv, capsys)
    assert expect in err and not SI_METRES.search(err)


@pytest.mark.parametrize("option, unit", [("--pitch-radius", "mm"), ("--lead", "mm"), ("--gear-ratio", ""),
                                          ("--counts-per-rev", "")])
@pytest.mark.parametrize("value", ["0", "-1"])
def test_export_drive_options_refuse_zero_and_negative_instead_of_the_default(option, unit, value, tmp_path, capsys):
    drive = "screw" if option == "--lead" else "rack"
    err = one_line_error(["export", "--to", "10", "10", "--drive", drive, option, value, "--out", str(tmp_path)],
                         capsys)
    # refused by the drive's physical range (model.drive.DRIVE_RANGES), in the option's unit
    assert f"{option} must be in [" in err and f"got {float(value):g}{' ' + unit if unit else ''}" in err
    assert "0.001" not in err and not os.listdir(tmp_path)  # mm, and nothing written


def test_fk_unreachable_strokes_message_has_no_index_and_no_guess(capsys):
    err = one_line_error(["fk", "50", "-50"], capsys)
    assert "d2 = 50 mm, d3 = -50 mm are not reachable" in err
    assert "index" not in err and "guess" not in err and not SI_METRES.search(err)
    err = one_line_error(["fk", "1", "1", "--l1", "0.2", "--l2", "0.2", "--l3", "0.2", "--r", "0.1", "--R", "0.2"],
                         capsys)
    assert "not reachable" in err and "guess" not in err and "index" not in err


def test_singularity_disc_beyond_reach_names_the_attitude_not_an_index(tmp_path, capsys):
    err = one_line_error(["singularity", "--beta-max", "89", "--grid", "21", "--out", str(tmp_path)], capsys)
    assert "--beta-max 89 deg" in err and "beta = 65.267 deg" in err and "index" not in err


def test_optimise_bounds_reported_in_mm(capsys):
    err = one_line_error(["optimise", "--free", "r=90:60"], capsys)
    assert "--free r=90:60" in err and not SI_METRES.search(err)
    err = one_line_error(["optimise", "--free", "r=1:2"], capsys)
    assert "148 mm" in err and not SI_METRES.search(err)


def test_unwritable_cache_directory_is_not_reported_as_a_missing_compiler(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code = ("import warnings; warnings.simplefilter('always');"
            "from thrustvec_opt.kinematics.compiled import CompiledKinematics; print(CompiledKinematics().backend)")
    env = dict(os.environ, THRUSTVEC_CACHE_DIR=str(blocker))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert proc.stdout.strip() == "casadi"
    assert "THRUSTVEC_CACHE_DIR" in proc.stderr and "install a C compiler" not in proc.stderr.lower()


def test_cli_warnings_are_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    env = dict(os.environ, THRUSTVEC_CACHE_DIR=str(blocker))
    # the CLI's warning format, on the compiled path's fallback warning
    code = ("import sys, warnings, numpy as np; from thrustvec_opt.cli import main, _one_line_warning;"
            "warnings.showwarning = _one_line_warning;"
            "from thrustvec_opt import Mechanism; Mechanism().compiled()")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("thrustvec: warning: ")


@pytest.mark.parametrize("argv", [["ik", "-1e-3", "10"], ["fk", "-1.5e1", "-2E+1"], ["ik", "-0.5", "1e1"]])
def test_negative_numbers_in_scientific_notation_are_positionals(argv, capsys):
    rc, out, err = run(argv, capsys)
    assert rc == 0 and err == "", err


def test_negative_infinity_is_refused_as_a_value_not_taken_for_an_option(capsys):
    err = one_line_error(["ik", "-inf", "10"], capsys)
    assert "alpha must be finite" in err


def test_codegen_json_reports_the_geometry_in_mm(tmp_path, capsys):
    import json

    rc, out, _ = run(["codegen", "--out", str(tmp_path / "c"), "--json", "--r", "70"], capsys)
    geometry = json.loads(out)["geometry_mm"]
    assert rc == 0 and geometry["r"] == 70.0 and geometry["l1"] == 140.0 and geometry["stroke_max"] == 100.0


@pytest.mark.parametrize("argv, message", [
    (["draw", "0", "80"], "attitude (alpha=0 deg, beta=80 deg) is not reachable: bar 1 (R1-S1) cannot close there"),
    (["ik", "0", "80"], "attitude (alpha=0 deg, beta=80 deg) is not reachable: bar 1 (R1-S1) cannot close there"),
    (["plan", "--to", "0", "80"], "the goal attitude (alpha=0 deg, beta=80 deg) is not reachable: bar 1 (R1-S1)"),
    (["plan", "--from", "0", "80", "--to", "10", "10"], "the start attitude (alpha=0 deg, beta=80 deg)"),
    (["fk", "nan", "nan"], "d2 must be finite, got nan mm"),
])
def test_the_cli_names_an_unreachable_attitude_in_degrees_without_si_margins(argv, message, tmp_path, capsys,
                                                                             monkeypatch):
    # issue 24, item 14: "l^2 - offset^2 = -0.0086121 m^2", "margin -0.0086121", "d2 = nan mm is outside"
    monkeypatch.chdir(tmp_path)
    err = one_line_error(argv, capsys)
    assert message in err and "m^2" not in err and "margin" not in err and "outside the stroke range" not in err


@pytest.mark.parametrize("vary, message", [
    # the ranges of --r and the other geometry options (0.1 mm to 10 m for a length)
    ("r=1e308", "--vary r = 1e+308 mm is outside the physical range [0.1 mm, 10000 mm] of a length"),
    ("r=1e-3", "--vary r = 0.001 mm is outside the physical range [0.1 mm, 10000 mm] of a length"),
    ("stroke_max=-5", "the stroke range must contain the home stroke 0 strictly: got stroke_min (preset paper) = "
                      "-100 mm, --vary stroke_max = -5 mm"),
    ("cone_limit=1e308", "--vary cone_limit must be in (0, 180) deg, got 1e+308 deg"),
    ("cone_limit=0,30", "--vary cone_limit must be in (0, 180) deg, got 0 deg"),
    ("clearance=-1", "--vary clearance must be >= 0 mm, got -1 mm"),
    ("r=60,60", "--vary r: the value 60 mm is given more than once"),
    ("r=60,inf", "--vary r: values must be finite, got inf mm"),
])
def test_sweep_values_refused_up_front_in_mm_and_deg(vary, message, capsys):
    err = one_line_error(["sweep", "--vary", vary, "--workers", "1"], capsys)
    assert message in err and not SI_METRES.search(err) and " rad" not in err, err


def test_sweep_values_refused_by_the_rule_of_the_geometry_options(capsys):
    # one rule: what --r refuses, --vary r refuses, with the same range
    single = one_line_error(["sweep", "--vary", "l1=140", "--r", "1e308"], capsys)
    varied = one_line_error(["sweep", "--vary", "r=1e308"], capsys)
    assert single.split(" is outside ")[1] == varied.split(" is outside ")[1]


@pytest.mark.parametrize("argv, message", [
    (["--alpha-step", "0"], "--alpha-step must be in [0.5, 60] deg, got 0 deg"),
    (["--alpha-step", "nan"], "--alpha-step must be in [0.5, 60] deg, got nan deg"),
    (["--resolution", "0"], "--resolution must be in (0, 10] deg, got 0 deg"),
    (["--starts", "2", "--seed", "-1"], "--seed must be >= 0, got -1"),
])
def test_optimise_options_refused_by_their_names(argv, message, capsys):
    err = one_line_error(["optimise", "--free", "r=60:90", *argv], capsys)
    assert message in err and "alpha_step" not in err, err

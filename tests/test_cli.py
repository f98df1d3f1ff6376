"""The CLI as a whole: every sub-command has --help and --json, bad input is one line."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from thrustvec_opt.cli import COMMANDS, build_parser, main


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help_and_json(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--json" in out
    assert "mm" in out or "deg" in out or command in ("report", "codegen")


def test_top_level_help_lists_every_command(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for command in COMMANDS:
        assert command in out
    assert "mm" in out and "degrees" in out


def test_console_script_bad_input_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "thrustvec_opt.cli", "ik", "0", "89"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "beta=89 deg" in proc.stderr


def test_sweep_cli_units_and_table(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["sweep", "--vary", "r=70,75", "--vary", "cone_limit=45", "--json", "--out", str(out),
                 "--workers", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["r_mm"] for r in rows] == [70.0, 75.0]
    assert rows[0]["cone_limit_deg"] == pytest.approx(45.0)
    assert all(0 < r["inscribed_cone_deg"] < 90 for r in rows)
    header = out.read_text().splitlines()[0]
    assert header.startswith("r [m],cone_limit [rad],inscribed_cone [rad]")


@pytest.mark.parametrize("spec,message", [("r=65:x", "bad values for r"), ("bogus=1", "cannot sweep 'bogus'"),
                                          ("r", "NAME=VALUES"), ("r=80:60:5", "bad values")])
def test_sweep_cli_bad_values(spec, message, capsys):
    assert main(["sweep", "--vary", spec]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_parser_builds_with_all_commands():
    assert set(build_parser()._subparsers._group_actions[0].choices) == set(COMMANDS)


@pytest.mark.parametrize("argv,message", [
    (["ik", "0", "36", "--r", "-5"], "--r = -5 mm is outside the physical range [0.1 mm, 10000 mm]"),
    (["fk", "500", "500"], "d2 = 500 mm is outside the stroke range [-100, 100] mm"),
    (["plan", "--to", "10", "20", "--v-max", "-5"], "--v-max must be in [0.01, 10000] mm/s, got -5 mm/s"),
    (["plan", "--to", "10", "20", "--rate", "1e6"], "--rate must be in [1, 20000] Hz"),
    (["plan", "--cone", "0"], "--cone must be a nutation in (0, 90) deg"),
    (["singularity", "--grid", "100000"], "--grid must be in [3, 2001]"),
    (["workspace", "--enable", "bogus"], "--enable: unknown constraint(s) bogus;"),
    (["sweep", "--vary", "r=60", "--vary", "r=70"], "--vary r given more than once"),
    (["sweep", "--vary", "r=60", "--out", "x.txt"], "--out must end in .csv or .npy"),
    (["export", "--to", "10", "20", "--name", "../escape"], "--name must be a plain file stem"),
    (["export", "--to", "10", "20", "--lead", "5"], "--lead needs --drive"),
    (["ik", "0", "50"], "outside the stroke range [-100, 100] mm"),
])
def test_bad_values_are_named_in_cli_units(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_json_is_strict_even_with_nan(capsys):
    # a failed design point carries NaN metrics: strict JSON has null there
    assert main(["sweep", "--vary", "l1=60,140", "--json", "--workers", "1"]) == 0
    rows = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert rows[0]["inscribed_cone_deg"] is None and "cannot assemble" in rows[0]["error"]


def test_version(capsys):
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith("thrustvec_opt ")


def _console_script():
    script = shutil.which("thrustvec", path=os.path.dirname(sys.executable))
    return [script] if script else [sys.executable, "-m", "thrustvec_opt"]


@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "thrustvec: interrupted"),
                                             (signal.SIGTERM, 143, "thrustvec: terminated (SIGTERM)")])
def test_a_signal_while_the_package_imports_is_one_line_and_its_status(sig, code, line):
    """Issue 24, item 9: signals at seeded moments of the first half second (the import of CasADi,
    numpy, matplotlib: before any sub-command runs) end the program with one line and 130/143."""
    rng = np.random.default_rng(9 + code)
    # before the interpreter runs any of the package's code no handler can exist (launch.py's
    # docstring): start after three times a bare interpreter's start, measured now (load varies)
    bare = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        bare.append(time.perf_counter() - t0)
    first = 3 * sorted(bare)[1] + 0.02
    for delay in rng.uniform(first, first + 0.45, 8):
        proc = subprocess.Popen([*_console_script(), "ik", "10", "10"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
        if proc.returncode == 0:   # the command finished first: a result, and nothing else
            assert "d2" in out and err == ""
            continue
        lines = err.strip().splitlines()
        ending = line.split(": ", 1)[1]   # "thrustvec: ..." during the import, "thrustvec ik: ..." after
        assert proc.returncode == code and len(lines) == 1, (delay, err)
        assert lines[0].startswith("thrustvec") and lines[0].endswith(ending), (delay, err)

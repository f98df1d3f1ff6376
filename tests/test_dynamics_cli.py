"""``thrustvec forces`` (issue 16): the manoeuvre and map modes, the statics maxima and the figure, one-line errors."""

from __future__ import annotations

import pytest

from thrustvec_opt.cli import main


def test_forces_cli_manoeuvre_and_map(capsys):
    import json

    assert main(["forces", "--slew", "0", "10", "120", "30", "--drive", "screw", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mode"] == "manoeuvre" and len(out["force_N"]["peak"]) == 2
    assert all(p >= r > 0 for p, r in zip(out["force_N"]["peak"], out["force_N"]["rms"]))
    assert "motor_torque_N_m" in out
    assert main(["forces", "--map", "--grid", "12", "3", "--thrust", "50", "--json"]) == 0
    m0 = json.loads(capsys.readouterr().out)
    assert (
        main(
            [
                "forces",
                "--map",
                "--grid",
                "12",
                "3",
                "--thrust",
                "50",
                "--angular-acceleration",
                "5000",
                "--json",
            ]
        )
        == 0
    )
    m1 = json.loads(capsys.readouterr().out)
    assert m1["max_abs_force_N"] > m0["max_abs_force_N"] >= m0["max_abs_static_force_N"] - 1e-9


def test_forces_cli_reproduces_the_statics_maxima_and_writes_the_figure(tmp_path, capsys):
    # a massless payload is the statics: 73.15 N on the paper geometry for 50 N (issue 9's figure,
    # from the old statics script), and the figure of docs/beyond_paper.md
    png = tmp_path / "forces.png"
    massless = [
        "--mass",
        "0",
        "--inertia",
        "0",
        "0",
        "--bar-mass",
        "0",
        "--carriage-mass",
        "0",
        "--coulomb",
        "0",
        "--viscous",
        "0",
        "--volume",
        "0",
    ]
    assert (
        main(
            [
                "forces",
                "--map",
                "--thrust",
                "50",
                "--grid",
                "361",
                "38",
                *massless,
                "--figure",
                str(png),
                "--json",
            ]
        )
        == 0
    )
    import json

    out = json.loads(capsys.readouterr().out)
    assert f"{out['max_abs_force_N']:.2f}" == "73.15" and out["at"]["slider"] == 2  # docs: 73.2 N
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["forces"], "give a manoeuvre"),
        (["forces", "--map", "--to", "10", "20"], "--map replaces"),
        (["forces", "--map", "--rpm", "1500"], "--rpm needs --diameter"),
        (["forces", "--map", "--mass", "-1"], "--mass must be in [0, 1000] kg"),
        (["forces", "--map", "--thrust", "nan"], "--thrust must be finite"),
        (["forces", "--to", "10", "20", "--figure", "x.png"], "--figure applies to --map only"),
    ],
)
def test_forces_cli_bad_input_is_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.mark.parametrize("argv, message", [
    (["--viscous", "-1"], "--viscous must be in [0, 10000] N per mm/s, got -1 N per mm/s"),
    (["--inertia", "-1", "-1"], "--inertia must be in [0, 1e+09] kg mm^2, got -1 kg mm^2"),
    (["--mass", "-1"], "--mass must be in [0, 1000] kg, got -1 kg"),
    (["--drive", "rack", "--efficiency", "2"], "--efficiency must be in (0, 1], got 2"),
    (["--thrust", "1e308"], "--thrust must be in [-100000, 100000] N, got 1e+308 N"),
    (["--drive", "screw", "--lead", "1e-320"], "--lead must be in [0.1, 100] mm"),
    (["--vehicle", "nan", "0"], "--vehicle must be finite"),
])
def test_forces_speaks_its_own_options_and_units(argv, message, capsys):
    # issue 24, items 14 and 18: not "Payload.viscous must be >= 0, got -1000.0" (SI, Python names)
    assert main(["forces", "--to", "10", "10", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert "Payload" not in err and "e+308" not in err.replace("got 1e+308", "")

"""Ships as tested (issue 23): the package as a plain install has it, and the checks of
``.ci/ship_check.py`` can fail.

The suite itself runs with the test extra (scipy, mujoco, ...), so the first tests hide every
optional package from a child interpreter and require the whole package -- every module, every
sub-command -- to work without them. CI runs the full ship check (a fresh clone, a wheel in a
clean environment, no compiler) before the suite; the tests here check its comparisons on
deliberately broken outputs.
"""
from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Packages of the extras (test, bench, sim, cluster) and their heavy dependencies.
OPTIONAL = ("scipy", "mujoco", "toppra", "distributed", "dask", "pytest", "hypothesis", "numpydoc", "grimp",
            "nbmake", "IPython", "ipykernel")

_BLOCKER = textwrap.dedent(f"""
    import importlib, pkgutil, sys
    BLOCKED = {OPTIONAL!r}

    class Blocker:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {{name!r}} (hidden by the test)", name=name)
            return None

    for name in list(sys.modules):
        if name.split(".")[0] in BLOCKED:
            del sys.modules[name]
    sys.meta_path.insert(0, Blocker())
""")


def _run(code: str, tmp_path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _BLOCKER + textwrap.dedent(code)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)


def test_every_module_and_sub_command_works_without_the_optional_packages(tmp_path):
    proc = _run("""
        import thrustvec_opt
        from thrustvec_opt.cli import COMMANDS, main
        names = [m.name for m in pkgutil.walk_packages(thrustvec_opt.__path__, "thrustvec_opt.")]
        for name in names:
            if not name.endswith("__main__"):   # importing a __main__ runs the program
                importlib.import_module(name)
        for command in COMMANDS:
            try:
                main([command, "--help"])
            except SystemExit as exc:
                assert exc.code == 0, (command, exc.code)
        loaded = sorted({m.split(".")[0] for m in sys.modules} & set(BLOCKED))
        print("RESULT", len(names), loaded)
    """, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    count, loaded = proc.stdout.rsplit("RESULT", 1)[1].split(maxsplit=1)
    assert int(count) > 40 and loaded.strip() == "[]"


def test_the_main_job_runs_without_the_optional_packages(tmp_path):
    """A plan (the report's manoeuvre machinery: planner, ruckig, export, plot) in the child."""
    proc = _run("""
        from thrustvec_opt.cli import main
        sys.exit(main(["plan", "--slew", "40", "30", "100", "30", "--v-max", "50", "--out", "p"]))
    """, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "p" / "plan.csv").stat().st_size > 0 and (tmp_path / "p" / "plan.png").stat().st_size > 0


def test_a_command_that_needs_an_optional_package_says_so_in_one_line(tmp_path):
    proc = _run("""
        from thrustvec_opt.cli import main
        sys.exit(main(["sweep", "--vary", "r=60,70", "--scheduler", "tcp://127.0.0.1:1"]))
    """, tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "distributed" in lines[0] and "thrustvec_opt[cluster]" in lines[0]


# ------------------------------------------------------------------ the ship check's own checks

@pytest.fixture(scope="module")
def ship():
    spec = importlib.util.spec_from_file_location("ship_check", ROOT / ".ci" / "ship_check.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    from thrustvec_opt.report import write_report

    out = tmp_path_factory.mktemp("ship") / "report"
    write_report(out, progress=lambda *_: None)
    return out


def test_the_readme_lists_exactly_the_report_files(ship):
    from thrustvec_opt.report import report_files

    assert ship._readme_report_files(ROOT / "README.md") == list(report_files())


def test_check_report_accepts_a_report_and_refuses_broken_ones(ship, report_dir, tmp_path):
    ship.check_report(report_dir, None)
    ship.check_report(report_dir, report_dir)   # a report matches itself
    cases = {
        "missing file": lambda d: (d / "workspace_paper.png").unlink(),
        "empty file": lambda d: (d / "table1.csv").write_bytes(b""),
        "truncated PNG": lambda d: (d / "manoeuvre.png").write_bytes((d / "manoeuvre.png").read_bytes()[:200]),
        "foreign file": lambda d: (d / "notes.txt").write_text("x"),
        "bad JSON": lambda d: (d / "table1_fit.json").write_text("{"),
        "bad setpoints": lambda d: (d / "setpoints.csv").write_text(
            (d / "setpoints.csv").read_text().replace("0.0,", "0.5,", 1)),
    }
    for what, damage in cases.items():
        broken = tmp_path / what.replace(" ", "_")
        shutil.copytree(report_dir, broken)
        damage(broken)
        with pytest.raises(ship.CheckFailed):
            ship.check_report(broken, None)


def test_the_no_compiler_comparison_fails_outside_its_tolerances(ship, report_dir, tmp_path):
    def variant(name, change):
        d = tmp_path / name
        shutil.copytree(report_dir, d)
        summary = json.loads((d / "summary.json").read_text())
        change(summary)
        (d / "summary.json").write_text(json.dumps(summary))
        return d

    rel_n, _ = ship.TOLERANCES["numbers"]
    rel_t = ship.TOLERANCES["planned_duration"]
    inside = variant("inside", lambda s: s["manoeuvre"].update(
        planned_duration_s=s["manoeuvre"]["planned_duration_s"] * (1 + 0.5 * rel_t)))
    ship.check_report(inside, report_dir)
    late = variant("late", lambda s: s["manoeuvre"].update(
        planned_duration_s=s["manoeuvre"]["planned_duration_s"] * (1 + 2 * rel_t)))
    over = variant("over", lambda s: s["manoeuvre"].update(max_limit_ratio=1 + 1e-6))
    fit = variant("fit", lambda s: s["table1_fit"]["r_only"]["fitted_mm"].update(
        r=s["table1_fit"]["r_only"]["fitted_mm"]["r"] * (1 + 10 * rel_n)))
    for d in (late, over, fit):
        with pytest.raises(ship.CheckFailed, match="differs"):
            ship.check_report(d, report_dir)
    # a workspace CSV cell off by more than the tolerance
    ws = tmp_path / "ws"
    shutil.copytree(report_dir, ws)
    lines = (ws / "workspace_paper.csv").read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln and ln[0].isdigit())
    cells = lines[i].split(",")
    cells[1] = repr(float(cells[1]) * (1 + 1e-6))
    lines[i] = ",".join(cells)
    (ws / "workspace_paper.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(ship.CheckFailed, match="workspace_paper.csv"):
        ship.check_report(ws, report_dir)


def test_ci_runs_the_ship_check_before_the_readme_test_command():
    text = (ROOT / ".ci" / "run").read_text()
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    assert lines.index("python3 .ci/ship_check.py") < lines.index("exec python3 run.py test")
    assert "python3 run.py test" in (ROOT / "README.md").read_text()

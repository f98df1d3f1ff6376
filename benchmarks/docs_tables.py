"""Tables in README.md and docs/ generated from ``benchmarks/results.md`` and
``benchmarks/first_run.json`` (one source each).

Documentation quotes benchmark figures only inside marked blocks::

    <!-- bench:begin -->
    ... generated, do not edit ...
    <!-- bench:end -->

:func:`blocks` renders every block from the text of a results file; :func:`update_docs` writes
them into the files (``run.py`` does so after a full run; ``run.py --docs-only`` from the
existing ``results.md``). ``tests/test_benchmarks_smoke.py`` checks that the committed blocks
equal what this module renders from the committed ``benchmarks/results.md``, so a figure in
the docs cannot drift from the measured one. The README's "what it takes" block comes from
``benchmarks/first_run.json``, written by ``python3 .ci/ship_check.py --record
benchmarks/first_run.json`` (the checks every CI run makes: a fresh clone's first report, a
wheel installed elsewhere, the report without a C compiler).
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from thrustvec_opt.util.docblocks import DocsBlockError, read_block, update_blocks  # noqa: F401 (re-exported)

ROOT = Path(__file__).resolve().parents[1]
FIRST_RUN = ROOT / "benchmarks" / "first_run.json"
FATROP = ROOT / "benchmarks" / "fatrop_jerk.md"
MUTATION = ROOT / "benchmarks" / "mutation.md"
COLUMNS = ("benchmark", "case", "project", "project per item", "baseline", "baseline per item",
           "speedup", "goal", "met", "note")


def parse_results(text: str) -> tuple[dict[str, str], list[dict[str, str]]]:
    """(header facts, rows) of a results file written by ``run.py``.

    The facts are the command line and the machine list (``cpu``, ``python`` ...); each row
    maps :data:`COLUMNS` to the cell text.
    """
    facts: dict[str, str] = {}
    m = re.search(r"^Command: `([^`]*)` \(([^,]*), ([^)]*)\)\.", text, flags=re.M)
    if not m:
        raise DocsBlockError("results file has no 'Command: ...' line")
    facts["command"], facts["date"], facts["elapsed"] = m.groups()
    for key, value in re.findall(r"^- ([^:]+): (.*)$", text, flags=re.M):
        facts[key.strip()] = value.strip()
    rows = []
    in_results = False
    for line in text.splitlines():
        if line.startswith("## "):
            in_results = line.strip() == "## Results"
            continue
        if not in_results or not line.startswith("| ") or line.startswith("| benchmark |"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if len(cells) != len(COLUMNS):
            raise DocsBlockError(f"results row with {len(cells)} cells, expected {len(COLUMNS)}: {line!r}")
        rows.append(dict(zip(COLUMNS, cells)))
    if not rows:
        raise DocsBlockError("results file has no rows under '## Results'")
    return facts, rows


def _machine_line(facts: dict[str, str]) -> str:
    cc = facts.get("C compiler", "none").split(": ", 1)[-1]
    return (f"`{facts['command']}` ({facts['elapsed']}) ran on {facts['date']} on {facts.get('cpu', '?')} "
            f"({facts.get('cores (os.cpu_count)', '?')} cores; Python {facts.get('python', '?')}, numpy "
            f"{facts.get('numpy', '?')}, casadi {facts.get('casadi', '?')}, {cc}); the full table with the "
            f"machine description is `benchmarks/results.md`. Ratios are measured in one process on the "
            f"same inputs; absolute times on a shared machine vary between runs.")


def _table(rows: list[dict[str, str]]) -> list[str]:
    out = ["| benchmark | project | baseline | ratio | goal |", "|---|---|---|---|---|"]
    for r in rows:
        goal = f"{r['goal']}, {'met' if r['met'] == 'yes' else 'not met'}" if r["goal"] else ""
        out.append(f"| {r['benchmark']}: {r['case']} | {r['project']}, {r['project per item']} | "
                   f"{r['baseline']}, {r['baseline per item']} | {r['speedup']} | {goal} |")
    return out


def readme_block(facts, rows) -> str:
    """README: the machine line and every row that has a goal (the project's speed targets)."""
    return "\n".join([_machine_line(facts), "", *_table([r for r in rows if r["goal"]])])


def codegen_block(facts, rows) -> str:
    """docs/codegen.md: the generated-C and compiled-path rows (codegen, ik, fk)."""
    picked = [r for r in rows if r["benchmark"] in ("codegen", "ik", "fk")]
    return "\n".join([_machine_line(facts), "", *_table(picked)])


def _noted_block(benchmark: str, keep=None):
    """A renderer of every row of one benchmark (those ``keep(row)`` accepts), with its note."""
    def render(facts, rows) -> str:
        picked = [r for r in rows if r["benchmark"] == benchmark and (keep is None or keep(r))]
        out = [_machine_line(facts), "", "| case | project | baseline | ratio | goal | note |",
               "|---|---|---|---|---|---|"]
        for r in picked:
            goal = f"{r['goal']}, {'met' if r['met'] == 'yes' else 'not met'}" if r["goal"] else ""
            out.append(f"| {r['case']} | {r['project']}, {r['project per item']} | {r['baseline']}, "
                       f"{r['baseline per item']} | {r['speedup']} | {goal} | {r['note']} |")
        return "\n".join(out)

    render.__doc__ = f"The {benchmark} rows, with their notes."
    return render


#: docs/planning.md: every planner row, with its note (durations, gaps, deviations).
planning_block = _noted_block("planner")


def _simulation_row(row: dict[str, str]) -> bool:
    """A vehicle row of the simulation (not of the manoeuvre OCP, ``plan_manoeuvre``)."""
    return "plan_manoeuvre" not in row["project"]


#: docs/vehicle.md: the simulation rows of the vehicle benchmark (simulate vs solve_ivp, the
#: compiled roll vs the VM and vs casadi.external, the library's build and load).
vehicle_block = _noted_block("vehicle", keep=_simulation_row)
#: docs/vehicle.md: the manoeuvre OCP rows (cold solves IPOPT / compiled / FATROP, the warm step).
manoeuvre_block = _noted_block("vehicle", keep=lambda row: not _simulation_row(row))


#: (file relative to the repository, marker) -> renderer.
BLOCKS = {("README.md", "bench"): readme_block, ("docs/codegen.md", "bench"): codegen_block,
          ("docs/planning.md", "bench:planner"): planning_block,
          ("docs/planning.md", "bench:campaign"): _noted_block("campaign"),
          ("docs/design.md", "bench:sweep"): _noted_block("sweep"),
          ("docs/dynamics.md", "bench:dynamics"): _noted_block("dynamics"),
          ("docs/vehicle.md", "bench:vehicle"): vehicle_block,
          ("docs/vehicle.md", "bench:manoeuvre"): manoeuvre_block}


def first_run_block(data: dict) -> str:
    """README: what the first run takes (times and disk measured by ``.ci/ship_check.py``)."""
    return "\n".join([
        f"Measured by `python3 .ci/ship_check.py --record benchmarks/first_run.json` (CI makes the same "
        f"checks on every run) on {data['date']}: {data['platform']}, {data['cpu_count']} cores, Python "
        f"{data['python']}, {data['compiler']}.",
        "",
        "| step | time | disk |",
        "|---|---|---|",
        f"| first `python3 run.py report` in a fresh clone: virtual environment, base install (pip's cache "
        f"off: every package downloaded), C compile, report | {data['first_run_s']:.0f} s | "
        f"`.venv` {data['venv_mb']} MB, compiled cache {data['cache_mb']} MB, report {data['report_mb']} MB |",
        f"| the report again (environment and compiled cache in place) | {data['warm_report_s']:.0f} s | |",
        f"| the report without a C compiler (Python and CasADi-VM fallbacks, one warning line) | "
        f"{data['no_compiler_report_s']:.0f} s | no compiled cache |",
        f"| `pip install` of the wheel into a new environment (base dependencies only) | "
        f"{data['wheel_install_s']:.0f} s | {data['wheel_env_mb']} MB |",
    ])


def summary_block(text: str, source: str, script: str) -> str:
    """A docs block made of the ``Command:`` line and the ``## Summary`` section of a report
    written by a measuring script (``benchmarks/<source>`` by ``benchmarks/<script>``)."""
    command = re.search(r"^Command: .*$", text, flags=re.M)
    summary = re.search(r"^## Summary\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    if not command or not summary:
        raise DocsBlockError(f"{source} needs a 'Command:' line and a '## Summary' section")
    return "\n".join([command.group(0), "", summary.group(1).strip(), "",
                      f"Per case: `benchmarks/{source}`; the method: the docstring of `benchmarks/{script}`."])


def fatrop_block(text: str) -> str:
    """docs/planning.md: the FATROP-against-the-structured-solver summary (issue 25's solver question)."""
    return summary_block(text, "fatrop_jerk.md", "bench_fatrop_jerk.py")


def mutation_block(text: str) -> str:
    """docs/planning.md: the mutation score summary (``<!-- mutation:begin -->``)."""
    return summary_block(text, "mutation.md", "mutation.py")


def blocks(results_text: str, first_run_text: str | None = None) -> dict[tuple[str, str], str]:
    """Every documentation block rendered from the text of a results file (and of
    ``first_run.json``; default the committed one)."""
    facts, rows = parse_results(results_text)
    out = {key: render(facts, rows) for key, render in BLOCKS.items()}
    first_run = json.loads(FIRST_RUN.read_text() if first_run_text is None else first_run_text)
    out[("README.md", "first-run")] = first_run_block(first_run)
    out[("docs/planning.md", "fatrop")] = fatrop_block(FATROP.read_text())
    out[("docs/planning.md", "mutation")] = mutation_block(MUTATION.read_text())
    return out


def update_docs(results_text: str, root: Path = ROOT, first_run_text: str | None = None) -> list[Path]:
    """Rewrite every generated block under ``root`` from ``results_text`` (and ``first_run.json``);
    returns the changed files."""
    return update_blocks(blocks(results_text, first_run_text), root)

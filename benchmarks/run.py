#!/usr/bin/env python3
"""Run the benchmarks, print the table and write it to ``benchmarks/results.md``.

    .venv/bin/python benchmarks/run.py                # full size (the issue's sizes)
    .venv/bin/python benchmarks/run.py --size tiny    # seconds; what the smoke test runs
    .venv/bin/python benchmarks/run.py --only ik fk   # a subset
    .venv/bin/python benchmarks/run.py --docs-only    # README/docs blocks from results.md

Benchmarks are the modules ``benchmarks/bench_*.py`` (interface in ``benchmarks/common.py``).
Every row times the project and a baseline in this one process and reports the speedup
(baseline time / project time). Timings are wall-clock minima over repeats on a shared machine:
compare ratios, not absolute times, and rerun when the load average is high.

A full run of every benchmark writes ``benchmarks/results.md`` and then rewrites the marked
benchmark blocks of README.md and docs/ from it (``docs_tables.py``), so the documentation
quotes exactly the measured figures. Other sizes and subsets write ``results-<size>.md`` (or
``--out``) and leave the documentation alone.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import importlib
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
# the benchmarks' own helpers, and the tests' oracles (tests/oracles: the reference NLPs that a
# benchmark row compares against; they are not part of the package)
for folder in (HERE, HERE.parent / "tests"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

import docs_tables  # noqa: E402
from common import SIZES, Row, atomic_write, fmt_time, machine_info  # noqa: E402


def discover() -> list:
    """The benchmark modules, in file-name order."""
    mods = []
    for path in sorted(HERE.glob("bench_*.py")):
        mods.append(importlib.import_module(path.stem))
    return mods


def table(rows: list[Row]) -> str:
    head = "| benchmark | case | project | per item | baseline | per item | speedup | goal | met | note |"
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        goal = f">= {r.goal:g}x" if r.goal is not None else ""
        note = " ".join(r.note.split())   # one table line: an error message's newlines would end the row
        lines.append(f"| {r.benchmark} | {r.case} | {r.project} | {fmt_time(r.project_s)} | {r.baseline} | "
                     f"{fmt_time(r.baseline_s)} | {r.speedup:.3g}x | {goal} | {r.met} | {note} |")
    return "\n".join(lines)


def render(rows: list[Row], size: str, info: dict, elapsed: float, failures: list[str]) -> str:
    when = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        "# Benchmark results",
        "",
        f"Command: `python benchmarks/run.py --size {size}` ({when}, {elapsed:.0f} s).",
        "Speedup = baseline time / project time, both measured in the same process on the same inputs;",
        "per-item times are wall-clock minima over repeats (shared machine: compare ratios).",
        "",
        "## Machine",
        "",
        *[f"- {k}: {v}" for k, v in info.items()],
        "",
        "## Results",
        "",
        table(rows),
        "",
    ]
    if failures:
        parts += ["## Failed benchmarks", "", *[f"- {f}" for f in failures], ""]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", choices=SIZES, default="full")
    parser.add_argument("--only", nargs="*", metavar="NAME", help="run only these benchmarks (by NAME)")
    parser.add_argument("--out", type=Path, default=None,
                        help="results file (default: benchmarks/results.md for a full run of everything, "
                             "else benchmarks/results-<size>.md)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--docs-only", action="store_true",
                        help="run nothing: rewrite the README/docs blocks from benchmarks/results.md")
    args = parser.parse_args(argv)
    official = HERE / "results.md"
    if args.docs_only:
        for path in docs_tables.update_docs(official.read_text()):
            print(f"updated {path}")
        return 0
    complete = args.size == "full" and not args.only
    out = args.out if args.out is not None else (official if complete else HERE / f"results-{args.size}.md")
    mods = discover()
    if args.only:
        unknown = set(args.only) - {m.NAME for m in mods}
        if unknown:
            parser.error(f"unknown benchmark(s) {sorted(unknown)}; known: {[m.NAME for m in mods]}")
        mods = [m for m in mods if m.NAME in args.only]
    info = machine_info()
    rows: list[Row] = []
    failures: list[str] = []
    t0 = time.perf_counter()
    for mod in mods:
        print(f"[{mod.NAME}] {mod.DESCRIPTION} ...", flush=True)
        try:
            new = mod.run(args.size)
        except Exception as exc:  # one broken benchmark must not hide the others
            traceback.print_exc()
            failures.append(f"{mod.NAME}: {type(exc).__name__}: {exc}")
            continue
        rows.extend(new)
        print(table(new), flush=True)
    text = render(rows, args.size, info, time.perf_counter() - t0, failures)
    print()
    print(text)
    if not args.no_write:
        atomic_write(out, text)
        print(f"written to {out}")
        if complete and not failures and out.resolve() == official.resolve():
            for path in docs_tables.update_docs(text):
                print(f"updated {path}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

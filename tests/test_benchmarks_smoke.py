"""Each benchmark runs at the tiny size and produces rows (no timing assertions)."""
from __future__ import annotations

import importlib
import math
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

MODULES = sorted(p.stem for p in BENCH.glob("bench_*.py"))


def test_benchmarks_are_discovered():
    assert {"bench_ik", "bench_fk", "bench_codegen"} <= set(MODULES)


@pytest.mark.parametrize("modname", MODULES)
def test_benchmark_runs_tiny(modname):
    from common import Row

    mod = importlib.import_module(modname)
    assert isinstance(mod.NAME, str) and isinstance(mod.DESCRIPTION, str)
    rows = mod.run("tiny")
    assert rows and all(isinstance(r, Row) for r in rows)
    for r in rows:
        assert r.benchmark == mod.NAME and r.case and r.project and r.baseline
        if r.case != "skipped":
            assert r.items > 0 and r.project_s > 0 and r.baseline_s > 0
            assert math.isfinite(r.speedup)


def test_runner_writes_table_atomically(tmp_path, capsys):
    import run

    out = tmp_path / "results.md"
    assert run.main(["--size", "tiny", "--only", "ik", "--out", str(out)]) == 0
    text = out.read_text()
    assert "## Machine" in text and "cpu:" in text and "casadi:" in text and "| ik |" in text
    assert not list(tmp_path.glob("*.tmp"))
    with pytest.raises(SystemExit):
        run.main(["--only", "no_such_benchmark", "--no-write"])


def test_docs_benchmark_blocks_equal_what_results_md_generates():
    # README.md and docs/codegen.md quote benchmark figures only in generated blocks
    import docs_tables

    rendered = docs_tables.blocks((BENCH / "results.md").read_text())
    assert {rel for rel, _ in rendered} == {"README.md", "docs/codegen.md", "docs/planning.md", "docs/design.md",
                                           "docs/dynamics.md", "docs/vehicle.md"}
    for (rel, marker), body in rendered.items():
        assert docs_tables.read_block(BENCH.parent / rel,
                                      marker) == body, f"{rel} is stale: run benchmarks/run.py --docs-only"


def test_docs_blocks_follow_a_new_results_file(tmp_path):
    import shutil

    import docs_tables

    for rel in ("README.md", "docs/codegen.md", "docs/planning.md", "docs/design.md", "docs/dynamics.md",
                "docs/vehicle.md"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(BENCH.parent / rel, tmp_path / rel)
    text = (BENCH / "results.md").read_text()
    facts, rows = docs_tables.parse_results(text)
    goal_rows = [r for r in rows if r["goal"]]
    assert goal_rows and any(r["benchmark"] == "fk" for r in goal_rows)
    # change one measured figure of an fk goal row (quoted in README and docs/codegen.md):
    # both documents follow, outside the blocks nothing changes
    row = next(r for r in goal_rows if r["benchmark"] == "fk")
    line = next(ln for ln in text.splitlines() if ln.startswith("| fk |") and f"| {row['speedup']} |" in ln)
    changed = text.replace(line, line.replace(f"| {row['speedup']} |", "| 12345x |", 1), 1)
    before = (tmp_path / "README.md").read_text()
    assert set(docs_tables.update_docs(changed, root=tmp_path)) == {tmp_path / "README.md",
                                                                    tmp_path / "docs/codegen.md"}
    after = (tmp_path / "README.md").read_text()
    assert "12345x" in docs_tables.read_block(tmp_path / "README.md", "bench")
    assert after.split("<!-- bench:begin -->")[0] == before.split("<!-- bench:begin -->")[0]
    assert after.split("<!-- bench:end -->")[1] == before.split("<!-- bench:end -->")[1]
    assert docs_tables.update_docs(changed, root=tmp_path) == []  # idempotent
    with pytest.raises(docs_tables.DocsBlockError):
        docs_tables.parse_results("# no table here")


def test_partial_runs_do_not_touch_results_md_or_docs(tmp_path, monkeypatch):
    import docs_tables

    import run

    calls = []
    monkeypatch.setattr(docs_tables, "update_docs", lambda *a, **k: calls.append(a) or [])
    official = (BENCH / "results.md").read_text()
    assert run.main(["--size", "tiny", "--only", "ik"]) == 0
    assert (BENCH / "results.md").read_text() == official and calls == []
    (BENCH / "results-tiny.md").unlink()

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

"""benchmarks/mutation.py: the catalogue still describes the source (no stale mutant), every
mutant changes its module and keeps it valid Python, and the report and its docs block render.

The run itself (minutes: every mutant against its module's test files) is not part of the
suite; ``python benchmarks/mutation.py`` records it in ``benchmarks/mutation.md``.
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import docs_tables  # noqa: E402
import mutation  # noqa: E402


def test_mutant_ids_are_unique_and_every_module_has_test_files():
    ids = [m.id for m in mutation.MUTANTS]
    assert len(ids) == len(set(ids))
    for module, files in mutation.MODULE_TESTS.items():
        assert (ROOT / mutation.PACKAGE / module).is_file(), module
        assert files and all((ROOT / f).is_file() for f in files), module
    assert {m.module for m in mutation.MUTANTS} == set(mutation.MODULE_TESTS)


@pytest.mark.parametrize("mutant", mutation.MUTANTS, ids=lambda m: m.id)
def test_each_mutant_applies_exactly_once_and_parses(mutant):
    # a mutant whose text is gone is stale: the catalogue must follow the source (fix the entry
    # in benchmarks/mutation.py to the new code, then re-run it)
    text = (ROOT / mutation.PACKAGE / mutant.module).read_text()
    assert text.count(mutant.old) == 1, f"{mutant.id}: stale, {text.count(mutant.old)} matches in {mutant.module}"
    mutated = text.replace(mutant.old, mutant.new)
    assert mutated != text
    ast.parse(mutated)


def test_the_report_scores_and_the_docs_block():
    a, b, c = [m for m in mutation.MUTANTS if m.module == "planning/enforce.py"][:3]
    eq = mutation.Mutant("x-eq", "planning/enforce.py", "equivalent by argument", "a", "b", equivalent="same outputs")
    results = [mutation.Result(a, "killed", 1.0, "FAILED t"), mutation.Result(b, "survived", 1.0, "3 passed"),
               mutation.Result(c, "timeout", 1.0, "timeout"), mutation.Result(eq, "equivalent", 1.0, "3 passed")]
    assert mutation.scores(results) == {"planning/enforce.py": (2, 1, 1, 4)}
    text = mutation.render(results, 12.0, "python benchmarks/mutation.py")
    files = ", ".join(f"`{p.rsplit('/', 1)[-1]}`" for p in mutation.MODULE_TESTS["planning/enforce.py"])
    assert f"| `planning/enforce.py` | {files} | 4 | 2 | 1 | 1 | 67 % |" in text
    assert f"Surviving: `{b.id}`." in text and "same outputs" in text
    block = docs_tables.mutation_block(text)
    assert block.startswith("Command: `python benchmarks/mutation.py`") and "| module |" in block
    assert "## Mutants" not in block

"""docblocks: generated blocks in Markdown, replaced whole and atomically, refused when malformed."""
from __future__ import annotations

import pytest

from thrustvec_opt import DocsBlockError
from thrustvec_opt.util.docblocks import read_block, replace_block, update_blocks

DOC = "# Title\n\ntext\n<!-- table:begin -->\nold\n<!-- table:end -->\nafter\n"


def test_replace_keeps_everything_outside_the_markers():
    new = replace_block(DOC, "table", "| a |\n|---|\n")
    assert new == "# Title\n\ntext\n<!-- table:begin -->\n| a |\n|---|\n<!-- table:end -->\nafter\n"
    assert replace_block(new, "table", "old") == DOC  # and back


@pytest.mark.parametrize("text", ["no markers\n", DOC + DOC, "<!-- table:end -->\n<!-- table:begin -->\n"])
def test_missing_duplicated_or_reversed_markers_are_refused(text):
    with pytest.raises(DocsBlockError, match="exactly one '<!-- table:begin -->'"):
        replace_block(text, "table", "x")


def test_update_checks_every_file_before_writing_any(tmp_path):
    (tmp_path / "a.md").write_text(DOC)
    (tmp_path / "b.md").write_text("no block here\n")
    with pytest.raises(DocsBlockError):
        update_blocks({("a.md", "table"): "new", ("b.md", "table"): "new"}, tmp_path)
    assert (tmp_path / "a.md").read_text() == DOC  # untouched: b.md failed first check
    changed = update_blocks({("a.md", "table"): "new"}, tmp_path)
    assert changed == [tmp_path / "a.md"] and read_block(tmp_path / "a.md", "table") == "new"
    assert update_blocks({("a.md", "table"): "new"}, tmp_path) == []  # nothing to change
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.md", "b.md"]  # no temporaries left

"""``thrustvec report --update-docs``: the maintainers' command that regenerates docs blocks."""
from __future__ import annotations

import json
import pathlib
import shutil

from thrustvec_opt import report
from thrustvec_opt.cli import main
from thrustvec_opt.cli import report as cli_report
from thrustvec_opt.util.docblocks import read_block, replace_block

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_update_docs_rewrites_a_stale_block_and_reports_it(tmp_path, monkeypatch, capsys):
    (tmp_path / "docs").mkdir()
    shutil.copy(ROOT / "docs" / "paper.md", tmp_path / "docs" / "paper.md")
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    stale = tmp_path / "docs" / "paper.md"
    stale.write_text(replace_block(stale.read_text(), "claims", "stale numbers"))
    monkeypatch.setattr(cli_report, "update_docs", lambda: report.update_docs(tmp_path))
    assert main(["report", "--update-docs", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["updated"] == [str(stale)]
    body = report.docs_blocks()[("docs/paper.md", "claims")]
    assert read_block(stale, "claims") == body
    assert main(["report", "--update-docs"]) == 0
    assert "up to date" in capsys.readouterr().out

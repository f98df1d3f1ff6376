"""Generated blocks in Markdown documentation: figures come from code, never typed by hand.

A document quotes generated figures only between markers::

    <!-- NAME:begin -->
    ... generated, do not edit ...
    <!-- NAME:end -->

The generators are ``benchmarks/docs_tables.py`` (benchmark tables, from
``benchmarks/results.md``) and :func:`thrustvec_opt.report.docs_blocks` (the paper claims);
tests check that every committed block equals what its generator produces.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import DocsBlockError
from .fileio import atomic_write_text

__all__ = ["DocsBlockError", "read_block", "replace_block", "update_blocks"]


def _span(text: str, marker: str, where) -> tuple[int, int]:
    begin, end = f"<!-- {marker}:begin -->\n", f"<!-- {marker}:end -->"
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i or text.count(begin) != 1 or text.count(end) != 1:
        raise DocsBlockError(f"{where} needs exactly one '{begin.strip()}' ... '{end}' block")
    return i + len(begin), j


def read_block(path, marker: str) -> str:
    """The text between the markers of ``path`` (without the trailing newline).

    Parameters
    ----------
    path : str or pathlib.Path
        The Markdown file.
    marker : str
        Block name NAME of ``<!-- NAME:begin -->`` ... ``<!-- NAME:end -->``.

    Returns
    -------
    str
        The block's body.

    Raises
    ------
    DocsBlockError
        If the file does not have exactly one well-formed block of that name.
    """
    text = Path(path).read_text()
    i, j = _span(text, marker, path)
    return text[i:j].rstrip("\n")


def replace_block(text: str, marker: str, body: str, where="document") -> str:
    """``text`` with the block ``marker`` replaced by ``body``.

    Parameters
    ----------
    text : str
        The document.
    marker : str
        Block name.
    body : str
        New body (a trailing newline is normalised to one).
    where : str or pathlib.Path, optional
        How the error message names the document (default ``"document"``).

    Returns
    -------
    str
        The new document text.

    Raises
    ------
    DocsBlockError
        If ``text`` does not have exactly one well-formed block of that name.
    """
    i, j = _span(text, marker, where)
    return text[:i] + body.rstrip("\n") + "\n" + text[j:]


def update_blocks(bodies: dict, root) -> list[Path]:
    """Write ``{(relative path, marker): body}`` under ``root``; returns the changed files.

    Every file is checked before any is written, and each is replaced atomically.

    Parameters
    ----------
    bodies : dict
        ``(relative path, marker) -> body``; several markers may share a file.
    root : str or pathlib.Path
        Directory the paths are relative to.

    Returns
    -------
    list of pathlib.Path
        The files whose text changed (unchanged files are not rewritten).

    Raises
    ------
    DocsBlockError
        If a file lacks exactly one well-formed block of a given name (before anything is
        written).
    """
    root = Path(root)
    new_texts: dict[Path, str] = {}
    for (rel, marker), body in bodies.items():
        path = root / rel
        new_texts[path] = replace_block(new_texts.get(path, path.read_text()), marker, body, path)
    changed = []
    for path, text in new_texts.items():
        if path.read_text() != text:
            atomic_write_text(path, text)
            changed.append(path)
    return changed

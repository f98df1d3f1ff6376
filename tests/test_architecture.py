"""The import structure of thrustvec_opt, checked against the real imports (grimp, ast).

Rules (stated in docs/architecture.md, "Dependency order"):

* No import cycle. Measured on every module, leaf modules and the sub-modules of
  ``planning/`` and ``cli/`` alike, with one kind of edge left out: a package's own
  ``__init__`` importing its children (re-exporting them) is not a dependency of the package's
  code. Imports inside function bodies count (grimp reads them all).
* No module imports the root package ``thrustvec_opt`` itself (``from . import __version__``):
  its ``__init__`` is the public facade and imports most of the package, so such a module would
  run against a half-initialised package. Import the name from its module instead.
* No import inside a function body, except to keep an optional dependency optional
  (:data:`ALLOWED_IN_FUNCTIONS`, each commented or guarded by ``except ImportError`` at the
  place). :data:`PENDING_EDGES` and :data:`PENDING_IN_FUNCTIONS` list the known exceptions in
  files that other work owns; the lists must only shrink.
* The layer list of docs/architecture.md (between ``<!-- layers:begin -->`` and
  ``<!-- layers:end -->``, lowest layer first, one layer per line) names every module exactly
  once, and a module imports only modules listed before it: on an earlier line, or to its left
  on its own line. The Mermaid diagram below it is generated from that list and the imports:
  ``python tests/test_architecture.py`` rewrites it.
"""
from __future__ import annotations

import ast
import re
import sys
from collections import defaultdict
from pathlib import Path

import grimp
import pytest

from thrustvec_opt.util import docblocks

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "thrustvec_opt"
DOC = ROOT / "docs" / "architecture.md"
PACKAGE = "thrustvec_opt"
LAYERS_MARKER = "layers"
GRAPH_MARKER = "layers-graph"
REGENERATE = "python tests/test_architecture.py"

#: Imports that stay inside a function body for good: (file under src/thrustvec_opt,
#: function, imported module) -> why. Each one is commented at its place or guarded by
#: ``except ImportError``.
ALLOWED_IN_FUNCTIONS = {
    ("sim/mujoco_model.py", "replay", "mujoco"): "optional dependency (the 'sim' extra)",
    ("sim/mujoco_model.py", "replay_forces", "mujoco"): "optional dependency (the 'sim' extra)",
    ("cli/sweep.py", "connect", "distributed"): "optional dependency (the 'cluster' extra)",
    ("studies/executors.py", "_cluster_threads", "distributed"): "optional dependency (the 'cluster' extra), "
                                                                 "imported on a Dask worker",
}

_OTHER = "in a file another helper owns this session (2026-12-15); the lead removes it at the merge"

#: Known exceptions, each in a file that other work owns; remove an entry when its import is
#: gone (the tests fail on stale entries, so these lists only shrink). Imports between modules
#: (importer, imported) that break a rule -- here: importing the root package
#: (`from .. import __version__`; take it from thrustvec_opt.util.version):
PENDING_EDGES = {
}

#: ... and function-body imports, (file, function, module) as in ALLOWED_IN_FUNCTIONS.
PENDING_IN_FUNCTIONS: dict = {}


# ----------------------------------------------------------------------------- the real imports
def _short(module: str) -> str:
    """``thrustvec_opt.planning.path`` -> ``planning.path``; the root keeps its name."""
    return module if module == PACKAGE else module[len(PACKAGE) + 1:]


def _full(name: str) -> str:
    return name if name == PACKAGE else f"{PACKAGE}.{name}"


def import_graph() -> tuple[dict[str, set[str]], grimp.ImportGraph]:
    """Direct imports between the package's modules, by short name (importer -> imported)."""
    graph = grimp.build_graph(PACKAGE, cache_dir=None)
    edges = {_short(m): {_short(i) for i in graph.find_modules_directly_imported_by(m)}
             for m in graph.modules}
    return edges, graph


def _is_package(name: str, modules) -> bool:
    full = _full(name)
    return any(m != name and _full(m).startswith(full + ".") for m in modules)


def _where(graph: grimp.ImportGraph, importer: str, imported: str) -> str:
    """``file:line `code``` of the first import of ``imported`` in ``importer``."""
    details = graph.get_import_details(importer=_full(importer), imported=_full(imported))
    if not details:
        return _full(importer)
    d = details[0]
    path = SRC / Path(*_full(importer).split(".")[1:])
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    return f"{path.relative_to(ROOT)}:{d['line_number']} `{d['line_contents']}`"


@pytest.fixture(scope="module")
def imports():
    return import_graph()


# ----------------------------------------------------------------------------- cycles
def _cycle_edges(edges: dict[str, set[str]]) -> dict[str, set[str]]:
    """The edges that count for cycles: all but a package's ``__init__`` importing its children."""
    return {m: {i for i in deps if not (_is_package(m, edges) and _full(i).startswith(_full(m) + "."))}
            for m, deps in edges.items()}


def find_cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """One shortest cycle through each strongly connected component of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def visit(v: str) -> None:  # Tarjan's algorithm; the graph has ~60 nodes, recursion is fine
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1 or v in edges.get(v, ()):
                components.append(comp)

    for v in sorted(edges):
        if v not in index:
            visit(v)
    cycles = []
    for comp in components:
        start = min(comp)
        # breadth-first from start back to start, inside the component
        paths = {start: [start]}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for v in frontier:
                for w in sorted(edges.get(v, ())):
                    if w == start:
                        found = paths[v] + [start]
                        break
                    if w in comp and w not in paths:
                        paths[w] = paths[v] + [w]
                        nxt.append(w)
                if found:
                    break
            frontier = nxt
        cycles.append(found)
    return cycles


def test_cycle_finder_finds_a_planted_cycle():
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e"}, "planning": {"planning.x"},
             "planning.x": {"planning"}}
    cycles = find_cycles(_cycle_edges(edges))
    assert sorted(map(tuple, cycles)) == [("a", "b", "c", "a"), ("e", "e")]
    # the package-init exception is only for a package importing its own children
    assert find_cycles(edges) != cycles


def test_no_import_cycles(imports):
    edges, graph = imports
    cycles = find_cycles(_cycle_edges(edges))
    lines = []
    for cyc in cycles:
        lines.append(" -> ".join(cyc))
        lines += [f"    {_where(graph, a, b)}" for a, b in zip(cyc, cyc[1:])]
    assert not cycles, "import cycles (break each at one of the imports shown):\n" + "\n".join(lines)


def test_no_module_imports_the_root_package(imports):
    edges, graph = imports
    bad = sorted(m for m, deps in edges.items()
                 if PACKAGE in deps and m != PACKAGE and (m, PACKAGE) not in PENDING_EDGES)
    assert not bad, ("modules importing the package thrustvec_opt itself (its __init__ imports most of "
                     "the package): import the name from its own module, e.g. "
                     "`from .version import __version__`:\n"
                     + "\n".join(_where(graph, m, PACKAGE) for m in bad))
    stale = sorted((a, b) for (a, b) in PENDING_EDGES if b not in edges.get(a, ()))
    assert not stale, f"remove from PENDING_EDGES in {Path(__file__).name} (the import is gone): {stale}"


# ----------------------------------------------------------------------------- function bodies
def _resolve(node: ast.ImportFrom | ast.Import, module_path: Path, root: Path) -> list[str]:
    """Absolute names of the modules an import statement imports from."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if not node.level:
        return [node.module]
    parts = [PACKAGE, *module_path.relative_to(root).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts.pop()
    base = parts[:len(parts) - node.level + (1 if module_path.name == "__init__.py" else 0)]
    if node.module:
        return [".".join([*base, node.module])]
    return [".".join([*base, a.name]) for a in node.names]


def _catches_import_error(handler: ast.ExceptHandler) -> bool:
    names = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
    return any(isinstance(n, ast.Name) and n.id in ("ImportError", "ModuleNotFoundError") for n in names)


def function_body_imports(root: Path = SRC) -> dict[tuple[str, str, str], tuple[int, bool]]:
    """(file, qualified function, module) -> (line, commented or guarded) for every import
    statement inside a function body under ``root`` (a class body is not a function body)."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        lines = path.read_text().splitlines()
        rel = path.relative_to(root).as_posix()

        def walk(node, qual: str, in_function: bool, guarded: bool, lines=lines, path=path, rel=rel) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    name = f"{qual}.{child.name}" if qual else child.name
                    walk(child, name, in_function or not isinstance(child, ast.ClassDef), False, lines, path, rel)
                elif isinstance(child, (ast.Import, ast.ImportFrom)):
                    if in_function:
                        ln = child.lineno
                        commented = guarded or "#" in lines[ln - 1] or (
                            ln > 1 and lines[ln - 2].lstrip().startswith("#"))
                        for mod in _resolve(child, path, root):
                            found[(rel, qual, mod)] = (ln, commented)
                else:
                    walk(child, qual, in_function, guarded or (
                        isinstance(child, ast.Try) and any(map(_catches_import_error, child.handlers))),
                         lines, path, rel)

        walk(ast.parse("\n".join(lines)), "", False, False)
    return found


def test_the_scanner_sees_imports_in_functions_and_methods(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "m.py").write_text(
        "import os\n\n"
        "def f():\n    import json\n    from .sub import x  # why\n\n"
        "class C:\n    import io\n\n    def g(self):\n        def h():\n            import re\n"
        "        try:\n            import mujoco\n        except ImportError:\n            pass\n")
    (tmp_path / "sub" / "__init__.py").write_text("def k():\n    from .. import m\n    from . import y\n")
    found = function_body_imports(tmp_path)
    assert {k: v[1] for k, v in found.items()} == {
        ("m.py", "f", "json"): False,
        ("m.py", "f", "thrustvec_opt.sub"): True,
        ("m.py", "C.g.h", "re"): False,
        ("m.py", "C.g", "mujoco"): True,
        ("sub/__init__.py", "k", "thrustvec_opt.m"): False,
        ("sub/__init__.py", "k", "thrustvec_opt.sub.y"): False,
    }


def test_no_imports_inside_function_bodies():
    found = function_body_imports()
    known = set(ALLOWED_IN_FUNCTIONS) | set(PENDING_IN_FUNCTIONS)
    new = sorted(k for k in found if k not in known)
    assert not new, ("imports inside function bodies: move each to the top of its module; if it keeps an "
                     "optional dependency optional, comment it there and add it to ALLOWED_IN_FUNCTIONS in "
                     f"{Path(__file__).name}:\n"
                     + "\n".join(f"    src/thrustvec_opt/{f}:{found[(f, fn, m)][0]} in {fn}(): import {m}"
                                 for f, fn, m in new))
    uncommented = sorted(k for k in ALLOWED_IN_FUNCTIONS if k in found and not found[k][1])
    assert not uncommented, f"say why at the place (a comment, or except ImportError): {uncommented}"
    stale = sorted(k for k in known if k not in found)
    assert not stale, (f"remove from ALLOWED_IN_FUNCTIONS / PENDING_IN_FUNCTIONS in {Path(__file__).name} "
                       f"(the import is gone): {stale}")


# ----------------------------------------------------------------------------- private names
def private_imports(root: Path = SRC) -> list[str]:
    """``file:line: name from module`` for every import of a private name (one leading
    underscore) from another module of the package. A subpackage's modules may import their
    own package's private helpers (``from . import _plain`` in ``cli/sweep.py``): a package is
    one unit; everything else that is shared is public, documented API."""
    found = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom) or not node.level:
                continue
            own_package = node.level == 1 and node.module is None and path.name != "__init__.py"
            source = _resolve(node, path, root)[0]
            if node.module is None:  # "from .. import name": the name is in that package
                source = source.rsplit(".", 1)[0]
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__") and not own_package:
                    found.append(f"{path.relative_to(root).as_posix()}:{node.lineno}: {alias.name} from {source}")
    return found


def test_the_private_name_scanner_sees_them(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "a.py").write_text("from .b import _hidden, public\nfrom .b import public as _alias\n")
    (tmp_path / "pkg" / "__init__.py").write_text("_helper = 1\n")
    (tmp_path / "pkg" / "m.py").write_text("from . import _helper\nfrom .. import _top\n")
    assert private_imports(tmp_path) == ["a.py:1: _hidden from thrustvec_opt.b",
                                         "pkg/m.py:2: _top from thrustvec_opt"]


def test_no_module_imports_another_modules_private_names():
    found = private_imports()
    assert not found, ("a module uses another module's private name: make it public API there (a numpy "
                       "docstring, listed in __all__) or keep the helper local:\n    " + "\n    ".join(found))


# ----------------------------------------------------------------------------- the layer list
def read_layers(text: str | None = None) -> list[tuple[str, list[str]]]:
    """``[(layer name, [module, ...]), ...]`` of the layer block of docs/architecture.md."""
    block = docblocks.read_block(DOC, LAYERS_MARKER) if text is None else text
    layers = []
    for raw in block.splitlines():
        line = raw.strip()
        if not line or line.startswith("```"):
            continue
        if raw[:1].isspace() and layers:  # an indented line continues the layer above
            layers[-1][1].extend(line.split())
            continue
        name, sep, mods = line.partition(":")
        assert sep and mods.split(), f"a layer line is `name: module module ...`, got {line!r} in {DOC.name}"
        layers.append((name.strip(), mods.split()))
    return layers


def order_problems(layers, edges, graph=None) -> list[str]:
    """Every disagreement between the layer list and the imports, as instructions to fix it."""
    problems = []
    position: dict[str, tuple[int, int]] = {}
    for li, (name, mods) in enumerate(layers):
        for k, m in enumerate(mods):
            if m in position:
                problems.append(f"`{m}` is listed twice (lines '{layers[position[m][0]][0]}' and '{name}'): "
                                f"keep one")
            else:
                position[m] = (li, k)
    for m in sorted(position):
        if m not in edges:
            problems.append(f"`{m}` (line '{layers[position[m][0]][0]}') is not a module of {PACKAGE}: "
                            f"remove it (renamed or deleted?)")
    importers = defaultdict(set)
    for a, deps in edges.items():
        for b in deps:
            if (a, b) not in PENDING_EDGES:
                importers[b].add(a)
    for m in sorted(set(edges) - set(position)):
        deps = sorted((position[d], d) for d in edges[m] if d in position and (m, d) not in PENDING_EDGES)
        users = sorted((position[u], u) for u in importers[m] if u in position)
        if deps and users and deps[-1][0] >= users[0][0]:
            problems.append(f"`{m}` is missing and fits nowhere: it imports `{deps[-1][1]}` but is imported "
                            f"by `{users[0][1]}`, listed before it; fix those imports first")
            continue
        unlisted = sorted(d for d in edges[m] if d not in position and d in edges)
        if deps:
            where = (f"append it to the line '{layers[deps[-1][0][0]][0]}' (it imports `{deps[-1][1]}` from "
                     f"there) or put it on a later line")
        elif not unlisted:
            where = "put it on the first line (it imports no other module of the package)"
        else:
            where = "place it"
        if unlisted:
            where += f", after {', '.join(f'`{d}`' for d in unlisted)} (which it imports, missing too)"
        if users:
            where += f", before `{users[0][1]}` (line '{layers[users[0][0][0]][0]}'), which imports it"
        problems.append(f"`{m}` is missing from the layer list of {DOC.relative_to(ROOT)}: {where}")
    for a in sorted(edges):
        for b in sorted(edges[a]):
            listed = a in position and b in position
            if listed and position[b] >= position[a] and (a, b) not in PENDING_EDGES:
                la, lb = layers[position[a][0]][0], layers[position[b][0]][0]
                at = f" ({_where(graph, a, b)})" if graph is not None else ""
                problems.append(f"`{a}` (line '{la}') imports `{b}` (line '{lb}'), which is not listed "
                                f"before it{at}: move `{b}` before `{a}`, or drop the import if `{a}` "
                                f"should not need it")
    return problems


def test_order_check_names_the_fix():
    layers = read_layers("```text\nbase: errors geometry\ntop: kinematics\n     gone\n```")
    assert layers == [("base", ["errors", "geometry"]), ("top", ["kinematics", "gone"])]
    edges = {"errors": set(), "geometry": {"errors", "kinematics"}, "kinematics": {"geometry"},
             "dynamics": {"kinematics"}, "plots": {"dynamics"}}
    problems = order_problems(layers, edges)
    text = "\n".join(problems)
    assert "`gone` (line 'top') is not a module" in text
    assert "`dynamics` is missing from the layer list" in text and "append it to the line 'top'" in text
    assert "`geometry` (line 'base') imports `kinematics` (line 'top')" in text
    assert "`plots` is missing" in text and "after `dynamics` (which it imports, missing too)" in text
    assert len(problems) == 4
    with pytest.raises(AssertionError, match="name: module"):
        read_layers("no colon here")


def test_layer_list_agrees_with_the_imports(imports):
    edges, graph = imports
    problems = order_problems(read_layers(), edges, graph)
    assert not problems, (f"the layer list of {DOC.relative_to(ROOT)} (<!-- {LAYERS_MARKER}:begin -->) and "
                          f"the imports disagree; afterwards run `{REGENERATE}` for the diagram:\n- "
                          + "\n- ".join(problems))


# ----------------------------------------------------------------------------- packages by role
#: Layer lines that are not a subpackage: the lowest modules, the main job, the facade.
NOT_PACKAGES = {"foundation": {"legacy", "errors", "launch"}, "report": {"report"}, "api": {PACKAGE}}


def _package_of(module: str) -> str:
    return module.split(".")[0]


def test_every_layer_line_is_one_package(imports):
    edges, _ = imports
    problems = []
    for name, mods in read_layers():
        if name in NOT_PACKAGES:
            if set(mods) != NOT_PACKAGES[name]:
                problems.append(f"line '{name}' must hold {sorted(NOT_PACKAGES[name])}, holds {mods}")
            continue
        if name == "cli":
            mods = [m for m in mods if m != "__main__"]   # python -m thrustvec_opt is the CLI too
        others = [m for m in mods if _package_of(m) != name]
        if others:
            problems.append(f"line '{name}' holds modules of other packages: {others}")
        if not (SRC / name / "__init__.py").exists():
            problems.append(f"line '{name}' is not a subpackage of {PACKAGE}")
    assert not problems, "\n".join(problems)
    flat = sorted(p.stem for p in SRC.glob("*.py") if p.stem not in ("__init__", "__main__"))
    assert flat == ["errors", "launch", "legacy", "report"], f"modules outside a subpackage: {flat}"


def _declared_imports(package: str) -> set[str]:
    """The packages named in the "May import:" sentence of a subpackage's docstring."""
    doc = ast.get_docstring(ast.parse((SRC / package / "__init__.py").read_text())) or ""
    m = re.search(r"May import:(.*?)(?:\n\n|$)", doc, flags=re.S)
    assert m, f"{package}/__init__.py: the docstring says what may be imported ('May import: ...')"
    text = m.group(1)
    if re.search(r"\beverything\b", text):
        return {"*"}
    return set(re.findall(r"``(\w+)``", text))


def test_every_subpackage_says_what_lives_there_and_what_it_may_import(imports):
    edges, graph = imports
    problems = []
    for init in sorted(SRC.glob("*/__init__.py")):
        package = init.parent.name
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        if len(doc) < 80:
            problems.append(f"{package}/__init__.py: a docstring that says what lives there")
            continue
        declared = _declared_imports(package)
        if "*" in declared:
            continue
        used = {_package_of(d) for m, deps in edges.items() if _package_of(m) == package for d in deps}
        used -= {package, PACKAGE}
        undeclared = sorted(used - declared)
        if undeclared:
            problems.append(f"{package}/ imports {undeclared}, which its docstring does not allow")
    assert not problems, "\n".join(problems)


def test_the_old_flat_paths_import_with_a_warning_naming_the_new_one():
    import importlib
    import warnings

    from thrustvec_opt import legacy

    for old in legacy.MOVED:
        places = [importlib.import_module(p) for p in legacy.new_places(old)]
        sys.modules.pop(f"{PACKAGE}.{old}", None)
        with pytest.warns(DeprecationWarning, match=rf"{PACKAGE}\.{old} moved to {re.escape(places[0].__name__)}"):
            mod = importlib.import_module(f"{PACKAGE}.{old}")
        # every public name of the new places is reachable under the old path, as the same object
        for new_mod in places:
            for name in getattr(new_mod, "__all__", ()):
                assert getattr(mod, name) is getattr(new_mod, name), (old, name)
        assert mod is places[0] or len(places) > 1
        sys.modules.pop(f"{PACKAGE}.{old}", None)
        root = importlib.import_module(PACKAGE)
        root.__dict__.pop(old, None)
        with pytest.warns(DeprecationWarning, match=re.escape(places[0].__name__)):
            assert getattr(root, old).__name__ in (places[0].__name__, f"{PACKAGE}.{old}")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from thrustvec_opt.dynamics import Payload  # same-name packages re-export: no warning
        from thrustvec_opt.kinematics import Mechanism
        from thrustvec_opt.native import stroke_jets
    assert Payload and Mechanism and stroke_jets
    with pytest.raises(ImportError):
        importlib.import_module(f"{PACKAGE}.no_such_module")


# ----------------------------------------------------------------------------- the diagram
def mermaid(layers, edges) -> str:
    """The Mermaid flowchart of the layers: an arrow from a layer to each layer it imports from
    that no other path already reaches (transitive reduction)."""
    line_of = {m: i for i, (_, mods) in enumerate(layers) for m in mods}
    direct = defaultdict(set)
    for a, deps in edges.items():
        for b in deps:
            if a in line_of and b in line_of and line_of[a] != line_of[b] and (a, b) not in PENDING_EDGES:
                direct[line_of[a]].add(line_of[b])

    def reach(i, skip=None):
        seen, todo = set(), [j for j in direct[i] if j != skip]
        while todo:
            j = todo.pop()
            if j not in seen:
                seen.add(j)
                todo += direct[j]
        return seen

    out = ["```mermaid", "flowchart TD"]
    for i, (name, mods) in enumerate(layers):
        rows = [", ".join(mods[k:k + 4]) for k in range(0, len(mods), 4)]
        out.append(f'    L{i}["<b>{name}</b><br>' + "<br>".join(rows) + '"]')
    for i in reversed(range(len(layers))):
        for j in sorted(direct[i], reverse=True):
            if j not in reach(i, skip=j):
                out.append(f"    L{i} --> L{j}")
    out.append("```")
    return "\n".join(out)


def test_diagram_is_generated_from_the_layer_list(imports):
    edges, _ = imports
    expected = mermaid(read_layers(), edges)
    assert docblocks.read_block(DOC, GRAPH_MARKER) == expected, (
        f"the diagram of {DOC.relative_to(ROOT)} is out of date: run `{REGENERATE}`")


def test_diagram_draws_only_direct_layer_dependencies():
    layers = [("a", ["x"]), ("b", ["y"]), ("c", ["z"])]
    text = mermaid(layers, {"x": set(), "y": {"x"}, "z": {"x", "y"}})
    assert "L2 --> L1" in text and "L1 --> L0" in text and "L2 --> L0" not in text


if __name__ == "__main__":
    if not re.fullmatch(r"(--check)?", " ".join(sys.argv[1:])):
        sys.exit(f"usage: {REGENERATE} [--check]")
    edges, _ = import_graph()
    body = mermaid(read_layers(), edges)
    if sys.argv[1:] == ["--check"]:
        sys.exit(0 if docblocks.read_block(DOC, GRAPH_MARKER) == body else 1)
    docblocks.update_blocks({(DOC.relative_to(ROOT).as_posix(), GRAPH_MARKER): body}, ROOT)
    print(f"wrote the diagram of {DOC.relative_to(ROOT)}")

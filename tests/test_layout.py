"""Each module's tests are found by its name.

The tests of ``thrustvec_opt/a/b.py`` are in ``tests/test_a_b.py`` or ``tests/test_a_b_<topic>.py``
(``analysis/workspace.py`` -> ``test_analysis_workspace.py``), or, for a module of a subpackage, in
its package's file (``plotting/style.py`` in ``test_plotting.py``); a sub-command ``cli/x.py`` is
tested in ``test_cli_x*.py`` or with the module it drives, ``test_x*.py`` or ``test_<package>_x*.py``
(``thrustvec sweep`` in ``test_studies_sweeps.py``).
Tests of one concern across modules have names that say it (``test_architecture``,
``test_docstrings``, ``test_fuzz``, ``test_pickling``, ``test_readme``, ...). Entry points
(``__main__``) are tested through ``tests/test_cli.py``.
"""
from __future__ import annotations

import pathlib

import thrustvec_opt

SRC = pathlib.Path(thrustvec_opt.__file__).parent
TESTS = pathlib.Path(__file__).parent
#: Modules whose tests live under another name, with where (keep this short).
ELSEWHERE = {
    "util.version": "test_cli.py (--version) and test_io_setpoints.py (the stamp in every export)",
    "native.batch": "test_kinematics_compiled.py (the batch library against the reference kinematics)",
    "cli.export": "test_io_setpoints.py",
    "cli.forces": "test_dynamics_cli.py",
    "legacy": "test_architecture.py (the old import paths)",
    "launch": "test_cli.py (a signal while the package imports)",
}


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        if not parts or parts[-1] == "__main__":
            continue
        yield ".".join(parts)


def _has_tests(module: str, names: set[str]) -> bool:
    stem = "test_" + module.replace(".", "_")
    candidates = [stem]
    if module.startswith("cli."):
        # a sub-command is tested with its own name or with the module it drives (test_<package>_<name>)
        sub = module.split(".", 1)[1]
        candidates.append("test_" + sub)
        candidates += [n for n in names if n.endswith("_" + sub) or ("_" + sub + "_") in n]
    package = "test_" + module.rsplit(".", 1)[0].replace(".", "_") if "." in module else None
    return package in names or any(n == c or n.startswith(c + "_") for n in names for c in candidates)


def test_every_module_has_tests_named_after_it():
    names = {p.stem for p in TESTS.glob("test_*.py")}
    missing = [m for m in _modules() if m not in ELSEWHERE and not _has_tests(m, names)]
    assert missing == [], ("modules without a test file named after them (tests/test_<module>.py, "
                           "see this file's docstring): " + ", ".join(missing))


def test_the_exceptions_list_is_current():
    modules = set(_modules())
    assert set(ELSEWHERE) <= modules, set(ELSEWHERE) - modules
    for module, where in ELSEWHERE.items():
        for name in (w.split(" ")[0] for w in where.split(" and ")):
            assert (TESTS / name).exists(), f"{module}: {name} does not exist"

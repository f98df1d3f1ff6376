"""Every public function, class and method of thrustvec_opt has a numpy-style docstring.

What is checked (issue 14: "numpy-style Parameters/Returns/Raises on every public function"):

* Objects: every public module of the package (found by :func:`pkgutil.walk_packages`), and in
  it every public function and class *defined in that module* (``obj.__module__`` is the
  module: re-exports are checked where they are defined), and every public method of those
  classes (plain, ``classmethod`` and ``staticmethod`` members of the class's own ``__dict__``).
  "Public" means the name has no leading underscore.
* numpydoc checks (:func:`numpydoc.validate.validate`), the codes in :data:`CHECKS`:
  GL08 (there is a docstring), SS01 (a summary), SS03 (the summary ends with a period),
  PR01 (every parameter documented), PR02 (no unknown parameters documented), PR04 (every
  parameter has a type), PR07 (every parameter has a description), RT01 (a Returns section when
  the body returns a value: numpydoc already allows functions without a valued ``return``),
  RT03 (every return value has a description). Not checked: the style codes (SS05 infinitive
  verbs, SS06 one-line summaries, ES01 extended summaries, EX01 examples, SA sections, GL01/GL02
  blank lines), which say nothing about whether a caller can use the function.
* Raises (our own AST check, numpydoc does not look): every ``raise Name(...)`` / ``raise Name``
  in the function's own body (not in nested functions or classes) of a public exception class
  (one whose name has no leading underscore) must appear in a Raises section, by its name or by
  the name of one of its base classes (``raise ShapeError`` is covered by ``InputError``).
  A bare ``raise`` (re-raise) and ``raise variable`` are not checked: the class is not known.

Exemptions (stated, not silent):

* private modules (any dotted component starting with ``_``, e.g. ``__main__``);
* the sub-command modules ``thrustvec_opt.cli.<name>``: their ``configure``/``run`` are the
  command line's plumbing, called only by ``cli.main``; their user documentation is ``--help``;
* properties (documented by a one-line summary: they take no parameters and are attributes);
* methods a dataclass / NamedTuple generates (``__init__``, ``__repr__``, ``__eq__``, ``_replace``,
  ...) and every dunder method: ``__init__`` is documented on the class (numpydoc convention,
  so the class's Parameters section is checked against ``__init__``'s signature);
* the constructor signature of a ``typing.Protocol`` (``*args, **kwargs``, inherited from
  ``Protocol``; a protocol is never constructed): PR01/PR02 are not applied to it;
* what is in :data:`PENDING`, temporarily (see there).

Inline ``# numpydoc ignore=...`` comments are not honoured: every exemption is listed here.

Violations are collected into one list, ``module.object: CODE message`` per line.
"""
from __future__ import annotations

import ast
import builtins
import fnmatch
import functools
import importlib
import inspect
import pkgutil
import re

import numpydoc.validate
from numpydoc.docscrape import NumpyDocString, get_doc_object

import thrustvec_opt
from thrustvec_opt.errors import ShapeError

#: numpydoc validation codes that must not occur (see the module docstring).
CHECKS = frozenset({"GL08", "SS01", "SS03", "PR01", "PR02", "PR04", "PR07", "RT01", "RT03"})

#: Modules (or single objects, by dotted name; ``*`` patterns allowed) that other engineers are
#: editing in parallel on 2026-12-15; their docstrings are written with those edits.
#: TEMPORARY: to be emptied at merge (issue 14), after which every module is checked.
PENDING: frozenset = frozenset()  # every module is checked (it held modules under parallel edit)

_PRIVATE_MODULE = re.compile(r"(^|\.)_")


def _pending(name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pat) for pat in PENDING)


def public_modules() -> list[str]:
    """Dotted names of the package's public modules (the package itself included)."""
    names = [thrustvec_opt.__name__]
    for info in pkgutil.walk_packages(thrustvec_opt.__path__, prefix=thrustvec_opt.__name__ + "."):
        rel = info.name[len(thrustvec_opt.__name__) + 1:]
        if _PRIVATE_MODULE.search(rel):
            continue
        if rel.startswith("cli.") and rel.count(".") == 1:
            continue  # a sub-command module (exempt, see the module docstring)
        names.append(info.name)
    return names


def public_objects(modname: str) -> list[tuple[str, object]]:
    """(dotted name, object) of the public functions, classes and methods defined in a module."""
    module = importlib.import_module(modname)
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != modname:
            continue
        if inspect.isfunction(inspect.unwrap(obj)):  # also a decorated one (lru_cache, contextmanager)
            out.append((f"{modname}.{name}", obj))
        elif inspect.isclass(obj):
            out.append((f"{modname}.{name}", obj))
            for mname, member in vars(obj).items():
                if mname.startswith("_") or isinstance(member, property):
                    continue
                func = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
                if inspect.isfunction(inspect.unwrap(func)) and func.__module__ == modname:
                    out.append((f"{modname}.{name}.{mname}", func))
    return out


@functools.cache
def _module_functions(path: str) -> dict:
    """``(qualname) -> ast.FunctionDef`` of every function and method in a source file."""
    with open(path, encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    out = {}

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                if not isinstance(child, ast.ClassDef):
                    out[name] = child
                visit(child, f"{name}.<locals>." if not isinstance(child, ast.ClassDef) else f"{name}.")

    visit(tree, "")
    return out


def _raised_names(func) -> set[str]:
    """Names of the classes raised by name in ``func``'s own body (not in nested scopes)."""
    try:
        node = _module_functions(inspect.getsourcefile(func))[func.__qualname__]
    except (KeyError, OSError, TypeError):
        return set()  # not found in its file (generated code): nothing to check
    found: set[str] = set()

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
                continue
            if isinstance(child, ast.Raise) and child.exc is not None:
                exc = child.exc.func if isinstance(child.exc, ast.Call) else child.exc
                if isinstance(exc, ast.Name):
                    found.add(exc.id)
                elif isinstance(exc, ast.Attribute):
                    found.add(exc.attr)
            visit(child)

    visit(node)
    return found


def _exception_class(func, name: str):
    scope = {**vars(builtins), **getattr(func, "__globals__", {})}
    obj = scope.get(name)
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return obj
    return None


def raises_violations(dotted: str, func) -> list[str]:
    """Raised public exceptions of ``func`` that its Raises section does not name."""
    func = inspect.unwrap(func)  # a decorated function (contextmanager): its globals are its own
    section = NumpyDocString(inspect.getdoc(func) or "")["Raises"]
    # an entry's type line may list several classes: "InputTypeError, InputError" or "A or B"
    listed = {word.rsplit(".", 1)[-1] for entry in section
              for word in re.split(r"[\s,]+", f"{entry.name} {entry.type}") if word and word != "or"}
    out = []
    for name in sorted(_raised_names(func)):
        cls = _exception_class(func, name)
        if cls is None or cls.__name__.startswith("_"):
            continue
        if not any(base.__name__ in listed for base in cls.__mro__):
            if not section:
                out.append(f"{dotted}: RA01 raises {cls.__name__} but has no Raises section")
            else:
                out.append(f"{dotted}: RA02 raises {cls.__name__}, not named in its Raises section")
    return out


class _Validator(numpydoc.validate.Validator):
    """numpydoc's Validator of a given object, without the per-object source-line lookup (a
    second tokenisation of every function, most of the check's time): that line only serves inline
    ``# numpydoc ignore=`` comments, which are not honoured here (every exemption is stated in
    the module docstring)."""

    def __init__(self, obj_name: str, obj):
        # the undecorated function: numpydoc checks parameters and returns of functions only,
        # and an lru_cache wrapper is not one
        super().__init__(get_doc_object(obj if inspect.isclass(obj) else inspect.unwrap(obj)))

    @property
    def source_file_def_line(self):
        return None


def violations() -> tuple[list[str], int]:
    """Every violation as ``dotted.name: CODE message``, and the number of objects checked."""
    out = []
    checked = 0
    for modname in public_modules():
        if _pending(modname):
            continue
        for dotted, obj in public_objects(modname):
            if _pending(dotted):
                continue
            checked += 1
            result = numpydoc.validate.validate(dotted, validator_cls=_Validator, obj=obj)
            protocol = inspect.isclass(obj) and getattr(obj, "_is_protocol", False)
            out.extend(f"{dotted}: {code} {msg}" for code, msg in result["errors"]
                       if code in CHECKS and not (protocol and code in ("PR01", "PR02")))
            if not inspect.isclass(obj):
                out.extend(raises_violations(dotted, obj))
    return out, checked


def test_public_docstrings_are_numpy_style():
    found, checked = violations()
    assert checked > 100, f"only {checked} public objects found: is the module walk broken?"
    assert not found, f"{len(found)} docstring violation(s):\n" + "\n".join(found)


def test_the_checks_catch_an_undocumented_parameter_and_raise():
    """The checker itself fails on a function that hides a parameter and a raise."""
    def sample(x, y):
        """Add two numbers.

        Parameters
        ----------
        x : float
            The first [m].

        Returns
        -------
        float
            The sum [m].
        """
        if x < 0:
            raise ValueError("negative")
        return x + y

    assert raises_violations("sample", sample) == ["sample: RA01 raises ValueError but has no Raises section"]
    codes = {code for code, _ in numpydoc.validate.validate(get_doc_object(sample))["errors"]}
    assert "PR01" in codes  # y is not documented


def test_the_raises_check_names_the_class_or_a_base():
    def wrong():
        """Fail.

        Raises
        ------
        KeyError
            Never, in fact.
        """
        raise ShapeError("bad shape")

    def by_base():
        """Fail.

        Raises
        ------
        InputError, KeyError
            Always.
        """
        def nested():
            raise KeyboardInterrupt  # a nested function's raise is not the outer one's
        raise ShapeError("bad shape")

    assert raises_violations("wrong", wrong) == [
        "wrong: RA02 raises ShapeError, not named in its Raises section"]
    assert raises_violations("by_base", by_base) == []


def test_decorated_functions_and_methods_are_walked():
    """lru_cache / contextmanager functions and classmethods are checked too; re-exports are not."""
    names = {name for name, _ in public_objects("thrustvec_opt.native.kernels")}
    assert "thrustvec_opt.native.kernels.jet_function" in names  # functools.lru_cache
    names = {name for name, _ in public_objects("thrustvec_opt.util.fileio")}
    assert "thrustvec_opt.util.fileio.atomic_write" in names  # contextlib.contextmanager
    names = {name for name, _ in public_objects("thrustvec_opt.model.geometry")}
    assert {"thrustvec_opt.model.geometry.Geometry.preset", "thrustvec_opt.model.geometry.Geometry.replace"} <= names
    assert "thrustvec_opt.model.geometry.Geometry.parameters" not in names  # a property
    assert not any(name.startswith("thrustvec_opt.kinematics.mechanism.Geometry") for name, _ in
                   public_objects("thrustvec_opt.kinematics.mechanism"))  # imported there, defined in geometry

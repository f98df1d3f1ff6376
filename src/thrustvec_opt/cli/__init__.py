"""The ``thrustvec`` command-line tool. The CLI speaks millimetres and degrees.

Each sub-command lives in its own module of this package and exposes ``NAME``, ``HELP``,
``configure(parser)`` and ``run(args) -> int``. Add a new one to :data:`COMMANDS`.
On bad input the tool exits non-zero with a one-line message and no traceback.

May import: everything (the command line is the top layer).
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import re
import signal
import sys
import warnings

import numpy as np

from ..analysis.constraints import GROUPS, DeviceLimits, constraint_names
from ..errors import GeometryError, InputError, PlanningError, ThrustvecError, WorkspaceError
from ..model.geometry import Geometry, validate_geometry
from ..util import interrupt
from ..util.version import __version__

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS = ("report", "ik", "fk", "workspace", "singularity", "plan", "export", "codegen", "sweep", "optimise",
            "draw", "calibrate", "tolerances", "forces", "vehicle")


def add_geometry_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--geometry`` (preset) and per-parameter overrides in mm.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    """
    parser.add_argument("--geometry", default="paper", choices=["paper", "table1"],
                        help="geometry preset (default: paper)")
    for name in ("l1", "l2", "l3", "r", "R"):
        parser.add_argument(f"--{name}", type=float, metavar="MM", help=f"override {name} [mm]")
    parser.add_argument("--stroke-min", type=float, metavar="MM",
                        help="override the lower stroke limit [mm] (default -100)")
    parser.add_argument("--stroke-max", type=float, metavar="MM",
                        help="override the upper stroke limit [mm] (default 100)")


def geometry_from_args(args: argparse.Namespace) -> Geometry:
    """The preset named by ``--geometry`` with the mm overrides applied (returns SI).

    Checked by the same rules as :class:`Geometry` (``validate_geometry``), with messages in
    millimetres that name the options.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of :func:`add_geometry_options`.

    Returns
    -------
    Geometry
        The preset, or a copy named ``<preset>+custom`` with the overrides (SI).

    Raises
    ------
    GeometryError
        If an override is not finite or out of range (in mm, naming the option).
    """
    geom = Geometry.preset(args.geometry)
    fields = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max")
    given = {k: getattr(args, k) for k in fields if getattr(args, k, None) is not None}
    for k, v in given.items():
        if not math.isfinite(v):
            raise GeometryError(f"--{k.replace('_', '-')} must be finite, got {v:g} mm")
    changes = {k: v / 1000.0 for k, v in given.items()}

    def label(name):
        return f"--{name.replace('_', '-')}" if name in given else f"{name} (preset {args.geometry})"

    validate_geometry({k: changes.get(k, getattr(geom, k)) for k in fields}, label=label, unit="mm", scale=1000.0)
    return geom.replace(**changes, name=geom.name + "+custom") if changes else geom


def unreachable(exc: Exception, what: str) -> Exception:
    """An attitude's refusal in the CLI's terms: which bar or constraint fails there, no SI margins.

    The API's messages quote the failing margin in SI (m^2 of a bar's closure); on the command
    line the attitude in degrees and the name of what fails are the information.

    Parameters
    ----------
    exc : WorkspaceError or PlanningError
        The refusal of an attitude (with ``attitude`` and ``branch`` or ``constraint``).
    what : str
        How the CLI names the attitude, e.g. ``"--to"`` or ``"attitude"``.

    Returns
    -------
    Exception
        A WorkspaceError (or PlanningError) of the same kind with the CLI's message, or ``exc``
        itself when it is not an unreachable attitude (a stroke range, a hemisphere, ...).
    """
    att = getattr(exc, "attitude", None)
    if att is None:
        return exc
    where = f"(alpha={math.degrees(att[0]):.6g} deg, beta={math.degrees(att[1]):.6g} deg)"
    branch = getattr(exc, "branch", None)
    if isinstance(exc, WorkspaceError) and branch and branch.startswith("bar"):
        return WorkspaceError(f"{what} {where} is not reachable: {branch} cannot close there", attitude=att,
                              branch=branch)
    constraint = getattr(exc, "constraint", None)
    if isinstance(exc, PlanningError) and constraint and "(margin" in str(exc):
        return PlanningError(f"{what} {where} is not reachable: {constraint} is violated there",
                             waypoint=exc.waypoint, constraint=constraint, attitude=att)
    return exc


def positive_option(args: argparse.Namespace, name: str, unit: str, default: float | None = None) -> float | None:
    """The value of a positive option; 0, negative and non-finite values are refused.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.
    name : str
        The option without dashes, e.g. ``"v-max"``.
    unit : str
        Its unit, for the message (e.g. ``"mm/s"``).
    default : float, optional
        Returned when the option is not given (never in place of a refused value).

    Returns
    -------
    float or None
        The value in ``unit``, or ``default``.

    Raises
    ------
    InputError
        If the value is not > 0 and finite.
    """
    v = getattr(args, name.replace("-", "_"))
    if v is None:
        return default
    if not (math.isfinite(v) and v > 0.0):
        u = f" {unit}" if unit else ""
        raise InputError(f"--{name} must be > 0{u}, got {v:g}{u}")
    return v


def add_constraint_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--disable`` / ``--enable`` of workspace constraints (names or groups).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    """
    parser.add_argument("--disable", nargs="+", default=[], metavar="NAME",
                        help="constraint names or groups to disable "
                             f"({', '.join(g for g in GROUPS if g != 'assembly')})")
    parser.add_argument("--enable", nargs="+", default=[], metavar="NAME",
                        help="constraints disabled by default to enable (e.g. paper_s5 paper_s5_spindle)")


def limits_from_args(args: argparse.Namespace):
    """``DeviceLimits()`` with ``--enable`` / ``--disable`` applied.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of :func:`add_constraint_options`.

    Returns
    -------
    DeviceLimits
        The default limits with the named constraints or groups enabled / disabled.

    Raises
    ------
    InputError
        If a name is neither a constraint nor a group.
    """
    known = set(GROUPS) | set(constraint_names(DeviceLimits(), include_disabled=True))
    for opt in ("enable", "disable"):
        bad = [n for n in getattr(args, opt) if n not in known]
        if bad:
            raise InputError(f"--{opt}: unknown constraint(s) {', '.join(bad)}; known groups: {', '.join(GROUPS)}")
    limits = DeviceLimits()
    if args.enable:
        limits = limits.enabling(*args.enable)
    if args.disable:
        limits = limits.replace(disabled=tuple(dict.fromkeys((*limits.disabled, *args.disable))))
    return limits


def _plain(o):
    """JSON-safe copy of ``o``: numpy to Python, non-finite floats to null (strict JSON)."""
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def print_json(obj) -> None:
    """Print ``obj`` as strict JSON (numpy converted, NaN and infinities as null).

    Parameters
    ----------
    obj : object
        Dicts, lists, numbers, strings and numpy arrays or scalars.
    """
    print(json.dumps(_plain(obj), indent=2, allow_nan=False))


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``thrustvec ik: error: ... (see thrustvec ik --help)``.

    The usage block argparse prints by default is 5-9 lines; the README promises one line.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse takes "-1e-3" or "-inf" for an option (its negative-number pattern has no
        # exponent): accept every float literal as a negative number (no option looks like one)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$",
                                                   re.IGNORECASE)

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every sub-command.

    Returns
    -------
    argparse.ArgumentParser
        With one sub-parser per module of :data:`COMMANDS` (in ``parser.commands``).
    """
    parser = _Parser(
        prog="thrustvec",
        description="RS+2PRS vector-propeller toolkit. Lengths in mm, angles in degrees.")
    parser.add_argument("--version", action="version", version=f"thrustvec_opt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    parser.commands = {}
    for modname in COMMANDS:
        mod = importlib.import_module(f"{__name__}.{modname}")
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        p.add_argument("--json", action="store_true", help="machine-readable JSON output")
        mod.configure(p)
        p.set_defaults(_run=mod.run)
        parser.commands[mod.NAME] = p
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings on the command line: one line, no source location (not a traceback)."""
    print(f"thrustvec: warning: {message}", file=sys.stderr if file is None else file)


class Terminated(SystemExit):
    """SIGTERM received: unwinds like Ctrl-C (temporary files removed), exit status 143."""

    def __init__(self):
        super().__init__(143)


def _on_signal(signum, _frame):
    # Recorded as well as raised: an exception raised inside a C extension's callback may
    # surface as another exception (SWIG turns it into SystemError or NotImplementedError)
    # or be swallowed into a status (CasADi solvers), and must still end as an interruption.
    interrupt.received.append(signum)
    if signum == signal.SIGTERM:
        raise Terminated
    raise KeyboardInterrupt


def _interrupted(command: str) -> int:
    if interrupt.received and interrupt.received[0] == signal.SIGTERM:
        print(f"thrustvec {command}: terminated (SIGTERM)", file=sys.stderr)
        return 143
    print(f"thrustvec {command}: interrupted", file=sys.stderr)
    return 130


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``thrustvec`` console script.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 on success, 2 on bad input (one line), 130 on Ctrl-C and 143 on SIGTERM
        (one line, whatever the work was doing when the signal came).
    """
    interrupt.received.clear()
    # Signals as exceptions, so that atomic writes in flight remove their temporary files;
    # installed before the sub-commands are imported, so that a signal then is one line too
    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    old_show = warnings.showwarning
    warnings.showwarning = _one_line_warning
    given = sys.argv[1:] if argv is None else argv
    command = str(given[0]) if given else ""
    try:
        try:
            parser = build_parser()
            args, extra = parser.parse_known_args(argv)
            command = args.command
            if extra:
                # report stray arguments in the context of the sub-command they were given to
                parser.commands[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
            code = int(args._run(args) or 0)
        except BrokenPipeError:
            if interrupt.received:
                return _interrupted(command)
            # the reader (e.g. ``| head``) went away: not an error of ours
            sys.stderr.close()
            return 0
        except (KeyboardInterrupt, Terminated):
            if not interrupt.received:  # raised by the code itself (tests, a KeyboardInterrupt from C)
                interrupt.received.append(signal.SIGINT)
            return _interrupted(command)
        except BaseException as exc:
            if interrupt.received:
                return _interrupted(command)
            if isinstance(exc, (ThrustvecError, ValueError, OSError)):
                text = " ".join(str(exc).split()) or type(exc).__name__
                print(f"thrustvec {command}: error: {text}", file=sys.stderr)
                return 2
            raise
        # A signal that some library swallowed still stops the command with its status.
        return _interrupted(command) if interrupt.received else code
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        interrupt.received.clear()
        warnings.showwarning = old_show


if __name__ == "__main__":
    sys.exit(main())

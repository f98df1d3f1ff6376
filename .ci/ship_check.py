#!/usr/bin/env python3
"""Ship check: the product as a user gets it, before the test suite (issue 23).

Run by ``.ci/run`` with the system ``python3`` (standard library only) from a checkout; needs git,
Python >= 3.11 with venv and pip, and a C compiler for the compiled half:

1. **The README's main command in a fresh clone**: ``git clone`` of the checkout into a temporary
   folder, then ``python3 run.py report --out <tmp>`` there. Its ``.venv`` has never seen an
   extra (the test extra brings scipy, mujoco ...). Every file the README lists is checked:
   present, non-empty, parseable.
2. **A wheel installed elsewhere**: a wheel built from the clone, installed into a new virtual
   environment outside it with the base dependencies only. There every module of the package
   imports (from that environment, not from a source tree), every sub-command's ``--help`` exits
   0, and ``thrustvec report`` and ``thrustvec plan`` run from a folder outside the repository
   (which also catches package data, such as the C sources, missing from the wheel).
3. **The same without a C compiler**: ``PATH`` holds only the environment's ``bin``, ``CC`` and
   ``THRUSTVEC_CC`` are unset and the compiled cache is new. The report must complete on the
   Python fallbacks with exactly one warning line, and its numbers must match the compiled run
   within the tolerances of :data:`TOLERANCES` (the README's tolerance table).

``--record FILE`` writes what was measured (times, disk) as JSON; ``benchmarks/docs_tables.py``
renders the README's "what it takes" block from ``benchmarks/first_run.json``. The in-environment
checks are this same file run by the environment's python (``--check-report`` and friends).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = "Scripts" if os.name == "nt" else "bin"
#: The README's main command (the first of the quick start) and the plan that step 2 runs.
PLAN_ARGS = ("plan", "--slew", "40", "30", "220", "30")
#: Compiled vs no-compiler report: (relative, absolute) tolerance of every number of summary.json
#: and of the report's CSV tables, and the relative tolerance of the planned duration, whose
#: jerk stage is solved by IPOPT instead of the structured C solver (the same NLP, each to its
#: own tolerance). Stated in the README's tolerance table.
TOLERANCES = {"numbers": (1e-9, 1e-12), "planned_duration": 1e-5}


class CheckFailed(Exception):
    """A check of this script failed (the message says which and why)."""


# ---------------------------------------------------------------- helpers (system python)

def _log(msg: str) -> None:
    print(f"[ship-check] {msg}", flush=True)


def _run(cmd, *, cwd=None, env=None, what: str, capture: bool = False, timeout: float = 1200):
    """Run ``cmd``; CheckFailed (with its output) when it exits non-zero."""
    t0 = time.perf_counter()
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, text=True, timeout=timeout,
                          stdout=subprocess.PIPE if capture else None,
                          stderr=subprocess.PIPE if capture else None)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        out = ((proc.stdout or "") + (proc.stderr or "")).strip()[-4000:] if capture else "(output above)"
        raise CheckFailed(f"{what}: exit {proc.returncode}: {' '.join(map(str, cmd))}\n{out}")
    return proc, elapsed


def _du(path: Path) -> int:
    """Bytes of the files under ``path`` (0 if it does not exist)."""
    if path.is_file():
        return path.stat().st_size
    total = 0
    for dirpath, _, files in os.walk(path):
        for f in files:
            p = Path(dirpath) / f
            if not p.is_symlink():
                total += p.stat().st_size
    return total


def _env(base: dict, **changes) -> dict:
    env = dict(base)
    for k, v in changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = str(v)
    return env


def _compiler_line() -> str:
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        path = cand and shutil.which(cand)
        if path:
            out = subprocess.run([path, "--version"], capture_output=True, text=True).stdout.strip()
            return out.splitlines()[0] if out else path
    return "none"


def ship_check(work: Path, record: Path | None) -> dict:
    """Steps 1-3 of the module docstring in ``work``; returns the measurements."""
    measured: dict = {
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "python": platform.python_version(),
        "platform": f"{platform.system()} {platform.machine()}",
        "cpu_count": os.cpu_count(),
        "compiler": _compiler_line(),
    }
    base_env = _env(os.environ, PYTHONPATH=None, THRUSTVEC_CC=None, VIRTUAL_ENV=None, PIP_REQUIRE_VIRTUALENV=None)

    # 1. the README's main command in a fresh clone (a .venv that never saw an extra)
    clone = work / "clone"
    _log(f"1/3 fresh clone of {ROOT} -> {clone}")
    _run(["git", "clone", "-q", ROOT, clone], what="git clone")
    cache1 = work / "cache-clone"
    report1 = work / "report-clone"
    # pip's download cache off: the first run fetches every package, as on a new machine
    env1 = _env(base_env, THRUSTVEC_CACHE_DIR=cache1, PIP_NO_CACHE_DIR=1)
    _log("1/3 python3 run.py report --out ... (creates .venv, installs the base package, compiles, reports)")
    _, t_first = _run([sys.executable, "run.py", "report", "--out", report1], cwd=clone, env=env1,
                      what="the README's main command in a fresh clone")
    venv_py = clone / ".venv" / BIN / "python"
    extras = [n for n in ("scipy", "pytest", "mujoco", "toppra", "distributed")
              if subprocess.run([venv_py, "-c", f"import {n}"], capture_output=True).returncode == 0]
    if extras:
        raise CheckFailed(f"the fresh clone's .venv has packages of an extra: {extras}")
    _run([venv_py, Path(__file__), "--check-report", report1], what="report outputs (fresh clone)")
    _, t_warm = _run([clone / ".venv" / BIN / "thrustvec", "report", "--out", work / "report-warm"], cwd=work,
                     env=env1, what="the report again (warm)", capture=True)
    measured.update(first_run_s=round(t_first, 1), warm_report_s=round(t_warm, 1),
                    venv_mb=round(_du(clone / ".venv") / 1e6), cache_mb=round(_du(cache1) / 1e6, 2),
                    report_mb=round(_du(report1) / 1e6, 1))
    _log(f"1/3 ok: first run {t_first:.0f} s (warm report {t_warm:.0f} s); .venv {measured['venv_mb']} MB, "
         f"compiled cache {measured['cache_mb']} MB, report {measured['report_mb']} MB")

    # 2. a wheel, installed into a clean environment outside the repository, base dependencies only
    _log("2/3 wheel from the clone, installed into a new environment (base dependencies only)")
    wheels = work / "wheels"
    _run([venv_py, "-m", "pip", "wheel", "-q", "--disable-pip-version-check", "--no-deps", "-w", wheels, clone],
         what="pip wheel", capture=True)
    wheel = next(wheels.glob("thrustvec_opt-*.whl"))
    env_dir = work / "wheel-env"
    _run([sys.executable, "-m", "venv", env_dir], what="python3 -m venv")
    wpy = env_dir / BIN / "python"
    _, t_install = _run([wpy, "-m", "pip", "install", "-q", "--disable-pip-version-check", wheel], cwd=work,
                        what="pip install of the wheel", capture=True)
    outside = work / "outside"
    outside.mkdir()
    cache2 = work / "cache-wheel"
    env2 = _env(base_env, THRUSTVEC_CACHE_DIR=cache2)
    _run([wpy, Path(__file__), "--check-imports", "--help-of", env_dir / BIN / "thrustvec"], cwd=outside, env=env2,
         what="imports and --help in the wheel's environment")
    tv = env_dir / BIN / "thrustvec"
    _run([tv, "report", "--out", outside / "report"], cwd=outside, env=env2, what="thrustvec report (wheel)",
         capture=True)
    _run([wpy, Path(__file__), "--check-report", outside / "report"], cwd=outside, what="report outputs (wheel)")
    _run([tv, *PLAN_ARGS, "--out", outside / "plan"], cwd=outside, env=env2, what="thrustvec plan (wheel)",
         capture=True)
    _run([wpy, Path(__file__), "--check-plan", outside / "plan"], cwd=outside, what="plan outputs (wheel)")
    measured.update(wheel_install_s=round(t_install, 1), wheel_env_mb=round(_du(env_dir) / 1e6))
    _log(f"2/3 ok: install {t_install:.0f} s, environment {measured['wheel_env_mb']} MB; imports, --help, report, plan")

    # 3. no C compiler: PATH is the environment's bin only, CC and THRUSTVEC_CC unset, a new cache
    _log("3/3 the same without a C compiler (PATH = the environment's bin only, CC unset)")
    env3 = _env(base_env, PATH=env_dir / BIN, CC=None, THRUSTVEC_CACHE_DIR=work / "cache-nocc")
    proc, t_nocc = _run([tv, "report", "--out", outside / "report-nocc"], cwd=outside, env=env3,
                        what="thrustvec report without a compiler", capture=True)
    # stderr holds the progress lines of the slow steps and, without a compiler, one warning
    warnings = [ln for ln in proc.stderr.splitlines() if "warning" in ln.lower()]
    if len(warnings) != 1 or not warnings[0].startswith("thrustvec: warning:") or "no C compiler" not in warnings[0]:
        raise CheckFailed(f"without a compiler the report must say so in exactly one warning line, got {warnings}")
    if _du(work / "cache-nocc") != 0:
        raise CheckFailed("without a compiler something was written to the compiled cache")
    _run([wpy, Path(__file__), "--check-report", outside / "report-nocc", "--compare", outside / "report"],
         cwd=outside, what="no-compiler report vs the compiled one")
    _run([tv, *PLAN_ARGS, "--out", outside / "plan-nocc"], cwd=outside, env=env3,
         what="thrustvec plan without a compiler", capture=True)
    _run([wpy, Path(__file__), "--check-plan", outside / "plan-nocc", "--compare", outside / "plan"], cwd=outside,
         what="no-compiler plan vs the compiled one")
    measured.update(no_compiler_report_s=round(t_nocc, 1))
    _log(f"3/3 ok: report without a compiler {t_nocc:.0f} s, one warning line: {warnings[0]}")
    if record is not None:
        tmp = record.with_name(f".{record.name}.tmp")
        tmp.write_text(json.dumps(measured, indent=1, sort_keys=True) + "\n")
        os.replace(tmp, record)
        _log(f"recorded {record}; render the README block with: "
             f"{wpy} {ROOT / 'benchmarks' / 'run.py'} --docs-only")
        # the README block is rendered by the checkout's generator, with the wheel's package
        _run([wpy, ROOT / "benchmarks" / "run.py", "--docs-only"], cwd=ROOT, what="README blocks")
    return measured


# ---------------------------------------------------------------- checks run inside an environment

def _numbers(a, b, where: str, problems: list, rel: float, abso: float) -> None:
    """Compare two JSON values: numbers within (rel, abs), everything else equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            problems.append(f"{where}: keys differ: {sorted(set(a) ^ set(b))}")
        for k in set(a) & set(b):
            if where.endswith("manoeuvre") and k == "planned_duration_s":
                if not math.isclose(a[k], b[k], rel_tol=TOLERANCES["planned_duration"]):
                    problems.append(f"{where}.{k}: {a[k]!r} vs {b[k]!r}")
            elif where.endswith("manoeuvre") and k == "max_limit_ratio":
                if not (a[k] <= 1 + 1e-9 and b[k] <= 1 + 1e-9):
                    problems.append(f"{where}.{k}: {a[k]!r} / {b[k]!r} over 1 + 1e-9")
            elif where.endswith("manoeuvre") and k == "files":
                continue  # the setpoints' checksums: the plans differ within the duration tolerance
            else:
                _numbers(a[k], b[k], f"{where}.{k}", problems, rel, abso)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            _numbers(x, y, f"{where}[{i}]", problems, rel, abso)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not math.isclose(a, b, rel_tol=rel, abs_tol=abso):
            problems.append(f"{where}: {a!r} vs {b!r}")
    elif a != b:
        problems.append(f"{where}: {a!r} vs {b!r}")


def _csv_rows(path: Path) -> list[list[str]]:
    import csv  # noqa: PLC0415 - the checks run only inside an environment

    with open(path, newline="") as fh:
        return [row for row in csv.reader(fh) if row and not row[0].startswith("#")]


def check_report(folder: Path, compare: Path | None) -> None:
    """Every file the README lists is in ``folder``, non-empty and parseable (and, with
    ``compare``, matches that report within :data:`TOLERANCES`)."""
    from PIL import Image  # noqa: PLC0415 - matplotlib's dependency, present wherever the package is

    from thrustvec_opt.io.setpoints import read_setpoints  # noqa: PLC0415
    from thrustvec_opt.report import report_files  # noqa: PLC0415

    readme = ROOT / "README.md"
    listed = _readme_report_files(readme)
    if set(listed) != set(report_files()):
        raise CheckFailed(f"the README lists {sorted(listed)}, the report writes {sorted(report_files())}")
    found = sorted(p.name for p in folder.iterdir())
    if sorted(listed) != found:
        raise CheckFailed(f"{folder}: expected exactly {sorted(listed)}, found {found}")
    for name in listed:
        path = folder / name
        if path.stat().st_size == 0:
            raise CheckFailed(f"{path} is empty")
        suffix = path.suffix
        try:
            if suffix in (".png", ".gif"):
                with Image.open(path) as im:
                    im.verify()
                with Image.open(path) as im:
                    frames = getattr(im, "n_frames", 1)
                if suffix == ".gif" and frames < 2:
                    raise CheckFailed(f"{path}: an animation of {frames} frame")
            elif suffix == ".json" and name.startswith("setpoints"):
                read_setpoints(path)
            elif suffix == ".json":
                json.loads(path.read_text())
            elif name.startswith("setpoints"):
                read_setpoints(path)
            elif suffix == ".csv":
                rows = _csv_rows(path)
                if len(rows) < 2 or not all(any(_is_number(c) for c in r) for r in rows[1:]):
                    raise CheckFailed(f"{path}: a header and rows of numbers expected, got {len(rows)} rows")
            elif suffix == ".md":
                if not path.read_text().startswith("# "):
                    raise CheckFailed(f"{path}: not a Markdown document")
            else:
                raise CheckFailed(f"{path}: no check for this kind of file")
        except CheckFailed:
            raise
        except Exception as exc:
            raise CheckFailed(f"{path} does not parse: {type(exc).__name__}: {exc}") from None
    print(f"{folder}: {len(listed)} files, each non-empty and parseable")
    if compare is None:
        return
    problems: list[str] = []
    rel, abso = TOLERANCES["numbers"]
    _numbers(json.loads((folder / "summary.json").read_text()), json.loads((compare / "summary.json").read_text()),
             "summary", problems, rel, abso)
    for name in listed:
        if name.endswith(".csv") and not name.startswith("setpoints"):
            a, b = _csv_rows(folder / name), _csv_rows(compare / name)
            if len(a) != len(b):
                problems.append(f"{name}: {len(a)} vs {len(b)} rows")
                continue
            for i, (ra, rb) in enumerate(zip(a, b)):
                for ca_, cb in zip(ra, rb):
                    if _is_number(ca_) and _is_number(cb):
                        if not math.isclose(float(ca_), float(cb), rel_tol=rel, abs_tol=abso):
                            problems.append(f"{name} row {i}: {ca_} vs {cb}")
                    elif ca_ != cb:
                        problems.append(f"{name} row {i}: {ca_!r} vs {cb!r}")
    if problems:
        raise CheckFailed(f"{folder} differs from {compare}: " + "; ".join(problems[:20]))
    print(f"{folder} matches {compare} within {TOLERANCES}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _readme_report_files(readme: Path) -> list[str]:
    """The report's files as the README lists them (its generated ``report-files`` block)."""
    text = readme.read_text()
    begin, end = "<!-- report-files:begin -->", "<!-- report-files:end -->"
    if text.count(begin) != 1 or text.count(end) != 1:
        raise CheckFailed(f"{readme} has no single '{begin}' block")
    block = text[text.index(begin) + len(begin):text.index(end)]
    return re.findall(r"`([\w.-]+\.[a-z0-9]+)`", block)


def check_plan(folder: Path, compare: Path | None) -> None:
    """``thrustvec plan``'s outputs: a readable picture and a setpoint file that reads back."""
    from PIL import Image  # noqa: PLC0415

    from thrustvec_opt.io.setpoints import read_setpoints  # noqa: PLC0415

    names = sorted(p.name for p in folder.iterdir())
    if names != ["plan.csv", "plan.png"]:
        raise CheckFailed(f"{folder}: expected plan.csv and plan.png, found {names}")
    with Image.open(folder / "plan.png") as im:
        im.verify()
    sp = read_setpoints(folder / "plan.csv")
    duration = float(sp.time[-1])
    print(f"{folder}: plan.png and plan.csv ({sp.time.size} samples, {duration:.3f} s)")
    if compare is not None:
        other = float(read_setpoints(compare / "plan.csv").time[-1])
        # durations of the emitted setpoints: the plans agree within TOLERANCES, and the emitted
        # trajectory ends on a tick of the 1 kHz grid, so one tick more or less is the same plan
        if abs(duration - other) > TOLERANCES["planned_duration"] * other + 1.001e-3:
            raise CheckFailed(f"plan duration {duration} s without a compiler vs {other} s with one")


def check_imports(thrustvec: Path) -> None:
    """Every module of the installed package imports (from the environment, not a source tree),
    and every sub-command's ``--help`` exits 0."""
    import importlib  # noqa: PLC0415
    import pkgutil  # noqa: PLC0415

    import thrustvec_opt  # noqa: PLC0415
    from thrustvec_opt.cli import COMMANDS  # noqa: PLC0415

    where = Path(thrustvec_opt.__file__).resolve()
    if ROOT in where.parents or "site-packages" not in where.parts:
        raise CheckFailed(f"thrustvec_opt imported from {where}, not from the environment's site-packages")
    names = [m.name for m in pkgutil.walk_packages(thrustvec_opt.__path__, "thrustvec_opt.")]
    # importing a __main__ runs the program: those are run as programs below instead
    for name in names:
        if not name.endswith(".__main__"):
            importlib.import_module(name)
    for prog in ("thrustvec_opt", "thrustvec_opt.cli"):
        proc = subprocess.run([sys.executable, "-m", prog, "--help"], capture_output=True, text=True, timeout=120)
        if proc.returncode != 0 or "usage:" not in proc.stdout:
            raise CheckFailed(f"python -m {prog} --help: exit {proc.returncode}: {proc.stderr.strip()[-2000:]}")
    data = sorted(p.name for p in (where.parent / "native" / "csrc").glob("*.c"))
    if not data:
        raise CheckFailed("the wheel has no C sources (thrustvec_opt/native/csrc/*.c)")
    for cmd in ("--help", *[(c, "--help") for c in COMMANDS]):
        args = [cmd] if isinstance(cmd, str) else list(cmd)
        proc = subprocess.run([str(thrustvec), *args], capture_output=True, text=True, timeout=120)
        if proc.returncode != 0 or "usage:" not in proc.stdout:
            raise CheckFailed(f"thrustvec {' '.join(args)}: exit {proc.returncode}: {proc.stderr.strip()[-2000:]}")
    print(f"{len(names)} modules import from {where.parent}; C sources {data}; "
          f"--help of thrustvec and its {len(COMMANDS)} sub-commands exits 0")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--record", type=Path, help="write the measurements (JSON) to this file")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder (its path is printed)")
    parser.add_argument("--check-report", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--check-plan", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--compare", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--check-imports", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--help-of", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    def _terminated(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _terminated)
    try:
        if args.check_report:
            check_report(args.check_report, args.compare)
            return 0
        if args.check_plan:
            check_plan(args.check_plan, args.compare)
            return 0
        if args.check_imports:
            check_imports(args.help_of)
            return 0
        work = Path(tempfile.mkdtemp(prefix="thrustvec-ship-check-"))
        t0 = time.perf_counter()
        try:
            measured = ship_check(work, args.record)
        finally:
            if args.keep:
                _log(f"kept {work}")
            else:
                shutil.rmtree(work, ignore_errors=True)
        _log(f"all checks passed in {time.perf_counter() - t0:.0f} s: {json.dumps(measured, sort_keys=True)}")
        return 0
    except CheckFailed as exc:
        print(f"[ship-check] FAILED: {exc}", file=sys.stderr, flush=True)
        return 1
    except KeyboardInterrupt:
        print("[ship-check] interrupted", file=sys.stderr)
        return 130
    except subprocess.TimeoutExpired as exc:
        print(f"[ship-check] FAILED: {exc}", file=sys.stderr, flush=True)
        return 1


if __name__ == "__main__":
    sys.exit(main())

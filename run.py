#!/usr/bin/env python3
"""One-command set-up and run: ``python3 run.py report`` or ``python3 run.py test``.

Creates ``.venv`` beside this file if there is none, installs the package into it (with the
test extra for ``test``), then runs the job: the report, or the linter (ruff, configured in
pyproject.toml) and the whole test suite. Needs only Python >= 3.11 and pip.
"""
from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PY = BIN / ("python.exe" if os.name == "nt" else "python")


def ensure_env(extra: str | None) -> None:
    if sys.version_info < (3, 11):  # noqa: UP036 - run.py runs on whatever python3 the user has
        sys.exit(f"thrustvec_opt needs Python >= 3.11, this is {sys.version.split()[0]}")
    if not PY.exists():
        print(f"creating virtual environment {VENV}", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    target = f"{ROOT}[{extra}]" if extra else str(ROOT)
    stamp = VENV / f".installed-{extra or 'base'}"
    # pip is slow even when nothing changes: reinstall only when the project metadata changed.
    if not stamp.exists() or stamp.stat().st_mtime < (ROOT / "pyproject.toml").stat().st_mtime:
        subprocess.run([str(PY), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                        "-e", target], check=True)
        stamp.touch()


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in {"report", "test"}:
        print(__doc__)
        return 2
    job, rest = argv[0], argv[1:]
    if job == "report":
        ensure_env(None)
        cmd = [str(BIN / "thrustvec"), "report", *(rest or ["--out", "results"])]
    else:
        ensure_env("test")
        # the linter first (seconds): a finding fails the test command, after the tests have run
        # the whole repository (docs/ scripts, .ci/ included; notebooks are excluded in pyproject.toml)
        lint = subprocess.call([str(PY), "-m", "ruff", "check", "."], cwd=ROOT)
        tests = subprocess.call([str(PY), "-m", "pytest", *rest], cwd=ROOT)
        return tests or lint
    # the report writes relative to where the user stands
    return subprocess.call(cmd)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

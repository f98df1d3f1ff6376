"""Mutation testing of the safety nets: a curated catalogue of realistic bugs, each run against
the test files of its module in a scratch copy of the tree (issue 24).

    .venv/bin/python benchmarks/mutation.py [--only ID ...] [--module NAME ...] [--timeout S] [--out FILE]
                                            [--no-write] [--list]

What is mutated: the last lines of defence of the planner and of its exports -- the acceptance
test of every returned trajectory (``planning/acceptance.py``), ruckig's tick certificate and
point-to-point motion (``planning/enforce.py``), the rows and refusals of the v/a stage
(``planning/reachability.py``, ``planning/topp.py``), export's integrity checks
(``io/setpoints.py``) and atomic writes (``util/fileio.py``). Each entry of :data:`MUTANTS` is
one bug that looks like a real one (a dropped term, an off-by-one node, a tolerance loosened by
orders of magnitude, a check that ignores a sign or an axis), written as an exact text
replacement; the review of issue 24 found 27 of its 61 such mutants surviving, and its survivors
are in the catalogue with the others.

How: the tree (``src/``, ``tests/``, ``pyproject.toml``) is copied to a scratch folder; the
unmutated copy must pass every mapped test file first; then, one mutant at a time, the
replacement is applied to the copy (never to the repository: other work goes on there), the
module's test files (:data:`MODULE_TESTS`) run with ``PYTHONPATH`` at the copy, ``-x`` and a
timeout, and the file is restored. A mutant is *killed* when the tests fail (or time out),
*survived* when they pass. A mutant whose ``equivalent`` says why no test can tell it from the
original (same outputs on every input the code can receive) counts as *equivalent* when it
survives, and is left out of the score; one marked equivalent that the tests kill is reported
as killed (the mark was wrong). A replacement whose text is not found exactly once is
*stale* (the source changed): fix the entry, never the score.

Score per module = killed / (mutants - equivalent). ``benchmarks/mutation.md`` gets the
command, the machine, the per-module scores and every mutant's verdict; ``docs_tables.mutation_block``
renders the summary for the docs (``<!-- mutation:begin -->``).

Why not mutmut over ``planning/`` (measured on this 2-core machine, mutmut 3.10): it generates
8010 mutants for ``planning/``, ``io/setpoints.py`` and ``util/fileio.py`` (182 s to generate),
1390 for ``acceptance.py`` and ``enforce.py`` alone, and runs those at about 4 s each against
their two test files: about 1.5 h for two files, 9 h or more for all of them before the
planner's own test files (minutes per run) are mapped to the mutants of ``plan.py`` and
``planner.py``. Most of its mutants change message strings and docstring-adjacent literals,
which would all have to be argued equivalent by hand. A curated catalogue of the bugs that
matter runs in minutes and every verdict in it is read. mutmut remains usable on one file
(``[tool.mutmut]`` in a scratch copy; the ``mutation`` extra installs it).
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "mutation.md"
PACKAGE = Path("src") / "thrustvec_opt"

#: The test files of each module (named after it); a module's mutants run against these only.
MODULE_TESTS = {
    "planning/acceptance.py": ["tests/test_planning_acceptance.py"],
    "planning/enforce.py": ["tests/test_planning_enforce.py", "tests/test_planning_witness.py"],
    "planning/reachability.py": ["tests/test_planning_reachability.py", "tests/test_native_reachability.py"],
    "planning/topp.py": ["tests/test_planning_topp.py"],
    "io/setpoints.py": ["tests/test_io_setpoints.py"],
    "util/fileio.py": ["tests/test_util_fileio.py"],
}


@dataclass(frozen=True)
class Mutant:
    """One realistic bug: ``old`` (exactly once in ``module``) replaced by ``new``.

    ``what`` says what the bug would do; ``equivalent``, when set, argues why no test can
    distinguish it from the original (then a survivor is not counted against the score).
    ``origin`` names the review item it comes from (empty: added here).
    """

    id: str
    module: str
    what: str
    old: str
    new: str
    equivalent: str = ""
    origin: str = ""


M = Mutant
#: The catalogue (review items 19-23 of issue 24 and more of the same kind).
MUTANTS = [
    # ------------------------------------------------------------------ planning/acceptance.py
    M("acc-dense-once", "planning/acceptance.py", "the plan re-sampled once per tick, not `dense` times",
      "m = max(int(math.ceil(profile.duration / dt)) * dense, n * 4) + 1",
      "m = max(int(math.ceil(profile.duration / dt)), n * 4) + 1", origin="20"),
    M("acc-dense-end-sample", "planning/acceptance.py", "an interval's end-node sample not counted in it",
      "            o[k[opened] - 1] = np.maximum(o[k[opened] - 1], r[opened])\n", "            pass\n", origin="20"),
    M("acc-dense-jerk-3", "planning/acceptance.py", "the jerk's 3 d'' s_dot s_ddot term without its 3",
      "+ 3 * P.ddd * (sd * sdd)[:, None]", "+ P.ddd * (sd * sdd)[:, None]"),
    M("acc-dense-acc-sd", "planning/acceptance.py", "the acceleration's d'' s_dot^2 with s_dot",
      "P.dd * sdd[:, None] + P.ddd * (sd**2)[:, None]", "P.dd * sdd[:, None] + P.ddd * sd[:, None]"),
    M("acc-quick-look-full", "planning/acceptance.py", "the quick look samples like the full one (min -> max)",
      "m = min(m, n * max(per_interval, 4) + 1)", "m = max(m, n * max(per_interval, 4) + 1)"),
    M("acc-verdict-no-actuator", "planning/acceptance.py", "a plan judged by its planning limits only",
      "ok = max(ratios.values()) <= 1.0 + LIMIT_TOLERANCE and worst <= 1.0 + PLAN_TOLERANCE",
      "ok = worst <= 1.0 + PLAN_TOLERANCE"),
    M("acc-verdict-or", "planning/acceptance.py", "either tolerance enough (and -> or)",
      "ok = max(ratios.values()) <= 1.0 + LIMIT_TOLERANCE and worst <= 1.0 + PLAN_TOLERANCE",
      "ok = max(ratios.values()) <= 1.0 + LIMIT_TOLERANCE or worst <= 1.0 + PLAN_TOLERANCE"),
    M("acc-ratio-unscaled", "planning/acceptance.py", "the actuator ratios not rescaled from the planning limits",
      "float(per[name][:, j].max()) * plan_limits.field(name)[j] / limits.field(name)[j]",
      "float(per[name][:, j].max())"),
    M("acc-plan-tolerance", "planning/acceptance.py", "PLAN_TOLERANCE 1e-6 -> 1e-4",
      "PLAN_TOLERANCE = 1e-6", "PLAN_TOLERANCE = 1e-4", origin="20"),
    M("acc-limit-tolerance", "planning/acceptance.py", "LIMIT_TOLERANCE 1e-9 -> 1e-7",
      "LIMIT_TOLERANCE = 1e-9", "LIMIT_TOLERANCE = 1e-7"),
    M("acc-ticks-jerk-from-v", "planning/acceptance.py", "the ticks' jerk differenced from the velocities",
      '"j_max": enforced.acceleration}', '"j_max": enforced.velocity}',
      origin="20"),
    M("acc-ticks-no-jerk", "planning/acceptance.py", "the ticks' jerk not checked",
      'for name in ("v_max", "a_max", "j_max"):\n        lim', 'for name in ("v_max", "a_max"):\n        lim',
      origin="20"),
    M("acc-ticks-no-dense", "planning/acceptance.py", "ruckig's samples between the ticks ignored",
      "        if direct[name] is not None:\n            q = np.maximum(",
      "        if direct[name] is not None and False:\n            q = np.maximum("),
    M("acc-ticks-v-from-column", "planning/acceptance.py", "the velocity taken from the stated column only",
      '"v_max": enforced.position,', '"v_max": np.cumsum(enforced.velocity, axis=0) * dt,'),
    M("acc-stroke-min", "planning/acceptance.py", "the stroke range ratio against stroke_max twice",
      "np.max(enforced.position[:, k] / g.stroke_min)", "np.max(enforced.position[:, k] / g.stroke_max)"),
    M("acc-margin-slack", "planning/acceptance.py", "a margin down to -1e-3 accepted",
      "if val < 0.0:", "if val < -1e-3:", origin="20"),
    M("acc-emitted-tolerance", "planning/acceptance.py", "EMITTED_TOLERANCE 1e-6 -> 1e-2",
      "EMITTED_TOLERANCE = 1e-6", "EMITTED_TOLERANCE = 1e-2", origin="20"),
    M("acc-planned-ignored", "planning/acceptance.py", "the plan's ratios not merged where the ticks have one",
      "ratios[key] = max(ratios.get(key, 0.0), r)", "ratios[key] = ratios.get(key, r)"),
    M("acc-force-axis", "planning/acceptance.py", "both forces against axis 0's f_max",
      "/ self.limits.f_max[k])", "/ self.limits.f_max[0])"),
    M("acc-path-dev-dropped", "planning/acceptance.py", "the path-deviation test dropped (tracking only)",
      "if not (track <= PATH_TOLERANCE_DEG and path_dev <= PATH_TOLERANCE_DEG):",
      "if not (track <= PATH_TOLERANCE_DEG):", origin="20"),
    M("acc-path-tolerance", "planning/acceptance.py", "PATH_TOLERANCE_DEG 1e-6 -> 1e-2",
      "PATH_TOLERANCE_DEG = 1e-6", "PATH_TOLERANCE_DEG = 1e-2", origin="20"),
    M("acc-last-s", "planning/acceptance.py", "ticks past the plan's end measured from s = 0",
      "s_plan[np.minimum(idx, ms - 1)], path.length)", "s_plan[np.minimum(idx, ms - 1)], 0.0)"),
    M("acc-force-model-check", "planning/acceptance.py", "f_max without a force model not refused",
      "if self.limits.f_max is not None and self.forces is None:",
      "if self.limits.f_max is not None and self.forces is None and False:"),
    # ------------------------------------------------------------------ planning/enforce.py
    M("enf-ok-refused", "planning/enforce.py", "a refused tick certified (refused_tick ignored)",
      "return (self.refused_tick is None and self.position <= position_tol",
      "return (self.position <= position_tol", origin="19"),
    M("enf-ok-v-tol", "planning/enforce.py", "the certificate's velocity tolerance 1e-5 -> 1e-2 of v_max",
      "self.velocity <= 1e-5 * min(limits.v_max)", "self.velocity <= 1e-2 * min(limits.v_max)", origin="19"),
    M("enf-ok-a-tol", "planning/enforce.py", "the certificate's acceleration tolerance 1e-3 -> 1e-1 of a_max",
      "self.acceleration <= 1e-3 * min(limits.a_max)", "self.acceleration <= 1e-1 * min(limits.a_max)"),
    M("enf-ok-max-axis", "planning/enforce.py", "the larger axis's v_max sets the tolerance",
      "self.velocity <= 1e-5 * min(limits.v_max)", "self.velocity <= 1e-5 * max(limits.v_max)"),
    M("enf-ok-strict", "planning/enforce.py", "a deviation equal to the tolerance refused (<= -> <)",
      "and self.velocity <= 1e-5 * min(limits.v_max)", "and self.velocity < 1e-5 * min(limits.v_max)"),
    M("enf-v-axis0", "planning/enforce.py", "ruckig given axis 0's v_max for both axes",
      "inp.max_velocity = list(limits.v_max)", "inp.max_velocity = [limits.v_max[0]] * 2", origin="19"),
    M("enf-worst-tick", "planning/enforce.py", "the worst tick named one tick early",
      "ep, worst = dpos, k\n", "ep, worst = dpos, k - 1\n"),
    M("enf-witness-over", "planning/enforce.py", "the witness proves transitions up to 0.1 % over a limit",
      "NEAR_LIMIT = 1e-6", "NEAR_LIMIT = -1e-3"),
    M("enf-witness-rounding", "planning/enforce.py", "the witness's position residual without its rounding bound",
      "e_rp = _inexact(p0, p1, dp) + 4.0 * u * (", "e_rp = 0.0 * (",),
    M("enf-witness-vertex", "planning/enforce.py", "the velocity's vertex inside a phase not checked",
      "        worst = np.maximum(worst, np.where(cross, (np.abs(v_ext) + e_ext) * vlim, 0.0))\n", "        pass\n"),
    M("enf-witness-jerk-phase", "planning/enforce.py", "the witness's jerks checked on two phases of three",
      "        worst = np.maximum(worst, (np.abs(j) + ej) * jlim)\n",
      "        worst = np.maximum(worst, (np.abs(j) + ej) * jlim) if i < 2 else worst\n"),
    M("enf-witness-no-sample", "planning/enforce.py", "no regular sample of the bulk computed by ruckig",
      "proven &= (ticks % every != 0) & (ticks != 1)", "proven &= (ticks != 1)"),
    M("enf-start-sign", "planning/enforce.py", "a start velocity over -v_max not refused (abs dropped)",
      "if abs(v0[k]) > limits.v_max[k] * (1 + 1e-9):", "if v0[k] > limits.v_max[k] * (1 + 1e-9):"),
    M("enf-sample-cubic", "planning/enforce.py", "ruckig's phase cubic with j/3",
      "tau * (a0[i] / 2 + tau * j[i] / 6)", "tau * (a0[i] / 2 + tau * j[i] / 3)"),
    M("enf-ticks-short", "planning/enforce.py", "one tick too few (the motion cut before its end)",
      "n = int(math.ceil(T / dt - 1e-9)) + 1", "n = int(math.ceil(T / dt - 1e-9))"),
    M("enf-budget", "planning/enforce.py", "the tick budget compared with >= one tick late",
      "if n > max_samples:", "if n > max_samples + 1:"),
    # ------------------------------------------------------------------ planning/reachability.py
    M("rea-a-scale-shift", "planning/reachability.py", "per-node a_scale applied one node late",
      "C = [amax[:n], amax[:n]]", "C = [amax[1:], amax[1:]]", origin="21"),
    M("rea-a-scale-ignored", "planning/reachability.py", "a_scale ignored",
      "    if a_scale is not None:", "    if a_scale is not None and False:"),
    M("rea-v-scale-ignored", "planning/reachability.py", "v_scale ignored",
      "    if v_scale is not None:", "    if v_scale is not None and False:"),
    M("rea-end-clipped", "planning/reachability.py", "an end speed over v_max silently clipped",
      'for which, bval, node in (("start", b_start, 0), ("end", b_end, s.size - 1)):',
      'for which, bval, node in (("start", b_start, 0),):', origin="21"),
    M("rea-start-slack", "planning/reachability.py", "start/end speeds up to 10 % over v_max clipped",
      "bval > vb[node] * (1 + 1e-9)", "bval > vb[node] * (1 + 1e-1)"),
    M("rea-fmax-sign", "planning/reachability.py", "a load at vanishing speed below -f_max unnoticed",
      "over = np.argwhere(np.abs(D) > fm)", "over = np.argwhere(D > fm)", origin="21"),
    M("rea-fmax-flipped", "planning/reachability.py", "the vanishing-speed refusal's comparison flipped",
      "over = np.argwhere(np.abs(D) > fm)", "over = np.argwhere(np.abs(D) < fm)", origin="21"),
    M("rea-fmax-dropped", "planning/reachability.py", "no vanishing-speed refusal",
      "    if over.size:\n        k, j", "    if over.size and False:\n        k, j", origin="21"),
    M("rea-vbound-square", "planning/reachability.py", "the velocity bound v_max / d'^2 (no square)",
      "q = np.where(dd != 0.0, v**2 / (dd * dd), np.inf)", "q = np.where(dd != 0.0, v / (dd * dd), np.inf)"),
    M("rea-interp-2h", "planning/reachability.py", "the interpolation row's 2 h d'' without its 2",
      "a1 = dd[1:] + 2.0 * h[:, None] * ddd[1:]", "a1 = dd[1:] + h[:, None] * ddd[1:]"),
    M("rea-row-sign", "planning/reachability.py", "the lower acceleration row's d'' term with the wrong sign",
      "B = [ddd[:n], -ddd[:n]]", "B = [ddd[:n], ddd[:n]]"),
    M("rea-brake-status", "planning/reachability.py", "a start speed that cannot be braked returned as a profile",
      "if status == -2:", "if status == -3:"),
    # ------------------------------------------------------------------ planning/topp.py
    M("top-sample-half", "planning/topp.py", "s(t) with a tau^2 instead of a tau^2 / 2",
      "s = topp.s[k] + sdot[k] * tau + 0.5 * a * tau**2", "s = topp.s[k] + sdot[k] * tau + a * tau**2",
      origin="21"),
    M("top-sample-sdot", "planning/topp.py", "s_dot(t) held at the node's value",
      "sdot[k] + a * tau, a.copy()", "sdot[k] + 0 * tau, a.copy()"),
    M("top-finite-any", "planning/topp.py", "a node with one non-finite derivative taken as reachable",
      "ok = np.all(np.isfinite(d), axis=1)", "ok = np.any(np.isfinite(d), axis=1)", origin="21"),
    M("top-finite-outer-any", "planning/topp.py", "only a path with no finite node refused",
      "if not np.all(ok):", "if not np.any(ok):", origin="21"),
    M("top-node-times-2", "planning/topp.py", "node times without the 2 of 2 h / (sqrt b_k + sqrt b_k+1)",
      "2.0 * h / (rb[:-1] + rb[1:])", "h / (rb[:-1] + rb[1:])"),
    M("top-acc-2h", "planning/topp.py", "s_ddot per segment (b_k+1 - b_k) / h",
      "(x[1:] - x[:-1]) / (2 * h)", "(x[1:] - x[:-1]) / h"),
    # ------------------------------------------------------------------ io/setpoints.py
    M("exp-first-quantity", "io/setpoints.py", "the first failing quantity named, not the earliest sample",
      "if hit.size and (first is None or hit[0, 0] < first[0]):", "if hit.size and first is None:", origin="22"),
    M("exp-abs", "io/setpoints.py", "negative spikes pass (abs dropped)",
      "checks.append((np.abs(getattr(sp, q)) - limit", "checks.append((getattr(sp, q) - limit", origin="22"),
    M("exp-grid", "io/setpoints.py", "a time grid off by 1e-4 of a tick accepted",
      "> 1e-9 / rate + 1e-12 * sp.time[-1]:", "> 1e-4 / rate + 1e-12 * sp.time[-1]:", origin="22"),
    M("exp-h-power", "io/setpoints.py", "the strokes' k-th differences divided by h, not h^k",
      "fd = diff / h**k", "fd = diff / h", origin="22"),
    M("exp-trapezoid", "io/setpoints.py", "the strokes' trapezoid bound h^2 J / 6 (1000x loose)",
      '("strokes", "velocity", 2 * h**3 * J / 12, "m", 0)', '("strokes", "velocity", 2 * h**2 * J / 12, "m", 0)',
      origin="22"),
    M("exp-checksum-f4", "io/setpoints.py", "the checksum over float32 columns",
      'h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())',
      'h.update(np.ascontiguousarray(arr, dtype="<f4").tobytes())', origin="22"),
    M("exp-stroke-min", "io/setpoints.py", "no stroke_min check",
      'checks.append((g["stroke_min"] - sp.strokes - LIMIT_RTOL * span, "stroke_min", g["stroke_min"], "m"))',
      "pass", origin="22"),
    M("exp-read-checksum", "io/setpoints.py", "the stored checksum not verified on reading",
      'if _checksum(meta, {n: cols[n] for n in meta["columns"]}) != meta["checksum"]:', "if False:", origin="22"),
    M("exp-limit-rtol", "io/setpoints.py", "LIMIT_RTOL 1e-9 -> 1e-3",
      "LIMIT_RTOL = 1e-9", "LIMIT_RTOL = 1e-3"),
    M("exp-finite-any", "io/setpoints.py", "a sample with one non-finite column exported",
      "bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))",
      "bad = np.flatnonzero(~np.any(np.isfinite(arr), axis=1))"),
    M("exp-force-rtol", "io/setpoints.py", "forces up to 10 % over f_max exported",
      "bad = np.argwhere(ratio > 1.0 + 1e-6)", "bad = np.argwhere(ratio > 1.0 + 1e-1)"),
    M("exp-strokes-themselves", "io/setpoints.py", "the strokes' own finite differences not checked",
      "    _check_strokes_themselves(sp, rate, lim)\n", "    pass\n"),
    # ------------------------------------------------------------------ util/fileio.py
    M("fio-no-fsync", "util/fileio.py", "the data not on disk before the rename",
      "            os.fsync(fh.fileno())\n", "            pass\n", origin="23"),
    M("fio-no-checkpoint", "util/fileio.py", "a recorded signal does not stop the rename",
      "        checkpoint()  # an interrupt some library swallowed",
      "        pass  # an interrupt some library swallowed",
      origin="23"),
    M("fio-in-place", "util/fileio.py", "the target truncated and written in place",
      'fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}-", suffix=".tmp", dir=path.parent)',
      'tmp = str(path)\n    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)', origin="23"),
    M("fio-twice", "util/fileio.py", "a set naming a file twice accepted",
      "    if twice:\n        raise OutputPathError(f\"a file set names",
      "    if twice and False:\n        raise OutputPathError(f\"a file set names", origin="23"),
    M("fio-set-not-held", "util/fileio.py", "the set's renames not all-or-nothing (first rename before the checks)",
      "        checkpoint()\n        missing = [p.name for p, t in temps.items() if not t.is_file()]",
      "        for p, t in temps.items():\n            if t.is_file():\n                os.replace(t, dest[p])\n"
      "        checkpoint()\n        missing = [p.name for p, t in temps.items() if not t.is_file()]", origin="23"),
    M("fio-mode", "util/fileio.py", "an existing file's mode not kept",
      "        os.chmod(tmp, file_mode)\n", "        pass\n"),
    M("fio-read-only", "util/fileio.py", "a read-only target replaced",
      "        file_mode = stat.S_IMODE(os.stat(path).st_mode)\n        _refuse_read_only(path)\n",
      "        file_mode = stat.S_IMODE(os.stat(path).st_mode)\n"),
]


@dataclass
class Result:
    """A mutant's verdict: ``killed``, ``survived``, ``equivalent``, ``timeout`` (killed) or ``stale``."""

    mutant: Mutant
    verdict: str
    seconds: float
    detail: str = ""


def _copy_tree(dest: Path, src: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", "*.egg-info")
    shutil.copytree(src, dest / "src", ignore=ignore)
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")


def _pytest(copy: Path, files: list[str], timeout: float) -> tuple[int | None, str]:
    """(exit code or None on timeout, last output line) of the test files in the copy."""
    env = dict(os.environ, PYTHONPATH=str(copy / "src"), PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:randomly", *files]
    try:
        proc = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"timeout after {timeout:g} s"
    lines = [x for x in proc.stdout.splitlines() if x.strip()]
    failed = [x for x in lines if x.startswith("FAILED") or x.startswith("ERROR")]
    return proc.returncode, (failed[0] if failed else (lines[-1] if lines else proc.stderr.strip()[-200:]))


def run(mutants: list[Mutant], timeout: float, log=print, src: Path = ROOT / "src") -> tuple[list[Result], float]:
    """Every mutant against its module's test files in one scratch copy of ``src`` and the
    tests; (results, seconds)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="thrustvec-mutation-") as tmp:
        copy = Path(tmp)
        _copy_tree(copy, src)
        probe = subprocess.run([sys.executable, "-c", "import thrustvec_opt; print(thrustvec_opt.__file__)"],
                               cwd=copy, env=dict(os.environ, PYTHONPATH=str(copy / "src")), capture_output=True,
                               text=True, check=True)
        if not probe.stdout.strip().startswith(str(copy)):
            raise SystemExit(f"the scratch copy is not what Python imports: {probe.stdout.strip()}")
        for module in sorted({m.module for m in mutants}):
            code, last = _pytest(copy, MODULE_TESTS[module], timeout * 3)
            if code != 0:
                raise SystemExit(f"the unmutated tests of {module} do not pass: {last}")
            log(f"baseline {module}: {last}")
        results = []
        for m in mutants:
            path = copy / PACKAGE / m.module
            original = path.read_text()
            if original.count(m.old) != 1:
                results.append(Result(m, "stale", 0.0, f"replacement text found {original.count(m.old)} times"))
                log(f"{m.id:26s} stale")
                continue
            path.write_text(original.replace(m.old, m.new))
            t = time.perf_counter()
            try:
                code, last = _pytest(copy, MODULE_TESTS[m.module], timeout)
            finally:
                path.write_text(original)
            dt = time.perf_counter() - t
            if code is None:
                verdict = "timeout"
            elif code == 0:
                verdict = "equivalent" if m.equivalent else "survived"
            else:
                verdict = "killed"
            results.append(Result(m, verdict, dt, last))
            log(f"{m.id:26s} {verdict:10s} {dt:6.1f} s  {last[:110]}")
    return results, time.perf_counter() - t0


def scores(results: list[Result]) -> dict[str, tuple[int, int, int, int]]:
    """module -> (killed, survived, equivalent, total); timeouts count as killed, stale entries not at all."""
    out: dict[str, list[int]] = {}
    for r in results:
        if r.verdict == "stale":
            continue
        k = out.setdefault(r.mutant.module, [0, 0, 0, 0])
        k[0] += r.verdict in ("killed", "timeout")
        k[1] += r.verdict == "survived"
        k[2] += r.verdict == "equivalent"
        k[3] += 1
    return {m: tuple(v) for m, v in sorted(out.items())}


def _pct(killed: int, survived: int) -> str:
    return f"{100.0 * killed / (killed + survived):.0f} %" if killed + survived else "n/a"


def render(results: list[Result], seconds: float, command: str) -> str:
    """The text of ``benchmarks/mutation.md``."""
    when = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    sc = scores(results)
    tot = [sum(v[i] for v in sc.values()) for i in range(4)]
    lines = [
        "# Mutation testing of the safety nets",
        "",
        f"Command: `{command}` ({when}, {seconds:.0f} s). Generated by `benchmarks/mutation.py` (its docstring "
        "says how and why a curated catalogue); do not edit by hand.",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}. Each mutant runs against the test files of its module only "
        "(`MODULE_TESTS`), in a scratch copy of the tree.",
        "",
        "## Summary",
        "",
        "| module | test files | mutants | killed | survived | equivalent | score |",
        "|---|---|---|---|---|---|---|",
    ]
    for module, (k, s, e, n) in sc.items():
        files = ", ".join(f"`{Path(f).name}`" for f in MODULE_TESTS[module])
        lines.append(f"| `{module}` | {files} | {n} | {k} | {s} | {e} | {_pct(k, s)} |")
    lines.append(f"| all | | {tot[3]} | {tot[0]} | {tot[1]} | {tot[2]} | {_pct(tot[0], tot[1])} |")
    lines += ["", "Score = killed / (mutants - equivalent).", ""]
    survivors = [r for r in results if r.verdict == "survived"]
    lines.append("Surviving: " + (", ".join(f"`{r.mutant.id}`" for r in survivors) if survivors else "none") + ".")
    stale = [r for r in results if r.verdict == "stale"]
    if stale:
        lines.append("Stale (source changed, not run): " + ", ".join(f"`{r.mutant.id}`" for r in stale) + ".")
    lines += ["", "## Mutants", "",
              "| id | module | the bug | review item | verdict | s | first failing test, or why equivalent |",
              "|---|---|---|---|---|---|---|"]
    for r in results:
        m = r.mutant
        why = m.equivalent if r.verdict == "equivalent" else r.detail
        why = why.replace("|", "\\|")
        lines.append(f"| `{m.id}` | `{m.module}` | {m.what} | {m.origin or '-'} | {r.verdict} | {r.seconds:.1f} | "
                     f"{why} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", nargs="*", default=None, help="mutant ids")
    ap.add_argument("--module", nargs="*", default=None, help="modules (as in MODULE_TESTS)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per mutant (default 300)")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--list", action="store_true", help="list the catalogue and exit")
    ap.add_argument("--src", type=Path, default=ROOT / "src",
                    help="the source tree to copy and mutate (default: the repository's src/)")
    args = ap.parse_args(argv)
    ids = [m.id for m in MUTANTS]
    if len(set(ids)) != len(ids):
        raise SystemExit("duplicate mutant ids")
    chosen = [m for m in MUTANTS if (args.only is None or m.id in args.only)
              and (args.module is None or m.module in args.module)]
    if args.list:
        for m in chosen:
            print(f"{m.id:26s} {m.module:26s} {m.what}")
        return 0
    results, seconds = run(chosen, args.timeout, src=args.src)
    command = "python benchmarks/mutation.py" + "".join(
        f" {a}" for a in (argv if argv is not None else sys.argv[1:]))
    text = render(results, seconds, command)
    sc = scores(results)
    for module, (k, s, e, n) in sc.items():
        print(f"{module:26s} {k}/{n - e} killed ({_pct(k, s)}), {s} survived, {e} equivalent")
    if not args.no_write:
        from thrustvec_opt.util.fileio import atomic_write_text

        atomic_write_text(args.out, text)
        print(f"wrote {args.out}")
    return 0 if not any(r.verdict == "survived" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())

"""Regenerate the measured figures of docs/vehicle.md: ``.venv/bin/python docs/make_vehicle_checks.py``.

The block ``<!-- vehicle-checks:begin -->`` ... ``<!-- vehicle-checks:end -->`` of docs/vehicle.md
is :data:`TEMPLATE` filled with the measurements of ``tests/vehicle_checks.py`` -- the very
scenarios, independent references (``tests/oracles/vehicle_physics.py``) and tolerances the tests
assert on -- and written atomically (:func:`thrustvec_opt.util.docblocks.update_blocks`).
``--check`` measures and compares instead of writing (exit status 1 when the block is stale).

Timings are not measured here: the speed of ``simulate`` against ``scipy.integrate.solve_ivp``
(ratios in one process) comes from the benchmark run, ``benchmarks/bench_vehicle.py`` through
``benchmarks/results.md``, in the block ``bench:vehicle`` that ``benchmarks/docs_tables.py``
renders.

``tests/test_docs_vehicle.py`` re-measures and compares with :func:`compare`: the block's text
must be the template's, and every number in it must equal the fresh measurement to one unit in
its last printed digit (the rounding of the print; round-off figures, :data:`ROUNDOFF`, to
:data:`ROUNDOFF_TOL` absolute).
"""
from __future__ import annotations

import math
import re
import string
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "vehicle.md"
MARKER = "vehicle-checks"
REGENERATE = ".venv/bin/python docs/make_vehicle_checks.py"
# the checks live with the tests (tests/vehicle_checks.py and tests/oracles: not part of the package)
if str(ROOT / "tests") not in sys.path:
    sys.path.insert(0, str(ROOT / "tests"))

import vehicle_checks as vc  # noqa: E402

from thrustvec_opt.util.docblocks import read_block, update_blocks  # noqa: E402

#: Figures at the level of round-off (their exact value depends on the arithmetic: compiler,
#: flags, machine), compared within :data:`ROUNDOFF_TOL` instead of the printed rounding.
ROUNDOFF = frozenset({"rel_diff", "track", "m_eta", "m_nu", "asym", "cw_plain", "cw_munk"})
ROUNDOFF_TOL = 1e-12

TEMPLATE = """\
| check | measured (the test's tolerance) | test |
|---|---|---|
| straight line at n_max ({rpm:.0f} rpm), zero tilt, 60 s; shaft torque and rotor inertia off \
| {speed:.6f} m/s; a scalar root find of (1 − t) T(U) = X(U) from the published coefficients gives \
{reference:.6f} m/s, relative difference {rel_diff:e1} (tolerance {tol_speed:e1}); J = {J:.3f}, {j_side} \
J_max = {j_max:.4f}; lateral offset and heading at most {track:e1} (m, rad; tolerance {tol_track:e1}) \
| `test_vehicle_simulate.py::test_straight_line_speed` |
| turning circle at {tilt:g}° tilt, n_max, {circle_s:g} s \
| diameter 2U/r {diameter:.2f} m ({lengths:.2f} L), yaw rate {yaw:.3f} °/s, speed {speed_c:.4f} m/s; the track's \
extent after 60 s agrees with 2U/r to {extent_pct:.2f} % (tolerance {tol_extent_pct:g} %) \
| `test_turning_circle_at_10_degrees` |
| linearised sway-yaw model (central differences of the CasADi model about the trimmed straight \
run, steady state solved) \
| yaw rate within {lin0:.2f} % at {t0:g}° and {lin1:.2f} % at {t1:g}° tilt (tolerance {tol_lin:g} % at {t0:g}°), \
diameter within {dlin0:.2f} % and {dlin1:.2f} % (tolerance {tol_dlin:g} %); the difference grows {doubling:.2f}× \
for {tilt_ratio:g}× the tilt (tolerance {dbl_lo:g}-{dbl_hi:g}×; the quadratic cross-flow drag has no linear part), \
so this hull's linear range is small: at {tilt:g}° the circle is {wide:.2f}× as wide as the linear model says \
| `test_turning_circle_matches_linear_model` |
| mirrored commands (n_x, n_y) → (n_x, −n_y) at {mirror_tilt:g}°, {mirror_s:g} s; shaft torque and rotor \
inertia off (they break the symmetry) \
| y, φ, ψ, v, p, r mirrored, the others equal: largest difference {m_eta:e1} in η, {m_nu:e1} in ν \
(tolerances {tol_meta:e1}, {tol_mnu:e1}); heading change {heading:.1f}° \
| `test_mirrored_commands_mirror_track` |
| damping off, no thrust, {free_s:g} s at dt = {free_dt:g} s from a tumbling start \
| energy (kinetic incl. added mass, plus potential) drifts by {e_munk:e2} relative with the Munk terms, \
{e_plain:e2} without (tolerance {tol_e:e1}); with them (the ideal-fluid body) the linear impulse (NED) drifts by \
{imp:e2} N s and its vertical angular impulse by {ang:e2} relative (tolerances {tol_imp:e1}, {tol_ang:e1}) \
| `test_energy_and_momentum_without_damping` |
| M = M_RB + M_A \
| M − Mᵀ: largest entry {asym:e1}; eigenvalues {eig_min:.4f} to {eig_max:.2f} (kg, kg m, kg m²): positive \
definite \
| `test_vehicle.py::test_mass_matrix_spd` |
| C(ν), damping off \
| νᵀ C(ν) ν at {n_cor:d} random ν: largest {cw_plain:e1} without the Munk terms, {cw_munk:e1} with them, \
relative to 1 + ‖C(ν) ν‖∞ ‖ν‖∞ (tolerance {tol_cw:e1}) \
| `test_coriolis_does_no_work` |
| RK4 step halving, the {tilt:g}° turn \
| step error {step_error:e2} over {step_end:g} s at dt = {dt:g} s (tolerance {tol_step:e1}); halving the step \
again (20 s at dt = 0.04 s and 0.02 s) the error falls {ratio:.1f}× (RK4: 16×; tolerance {hv_lo:g}-{hv_hi:g}×) \
| `test_step_halving_and_timing` |"""


class _Formatter(string.Formatter):
    """``format`` with two more specs: ``e1`` and ``e2``, a number with 1 or 2 significant
    digits in compact scientific notation (``3.5e-8``; zero is ``0``)."""

    def format_field(self, value, spec):
        if spec in ("e1", "e2"):
            return sci(value, int(spec[1]))
        return super().format_field(value, spec)


def sci(x: float, digits: int) -> str:
    """``x`` with ``digits`` significant digits as ``m.me-k`` (no padding of the exponent)."""
    if x == 0:
        return "0"
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def measure() -> dict:
    """Every check of ``tests/vehicle_checks.py``, measured."""
    return {"straight": vc.straight_line(), "circle": vc.turning_circle(), "linear": vc.linear_model(),
            "mirror": vc.mirror(), "munk": vc.conservation(True), "plain": vc.conservation(False),
            "step": vc.step_halving(), "mass": vc.mass_matrix(), "cor_plain": vc.coriolis(False),
            "cor_munk": vc.coriolis(True)}


def values(m: dict) -> dict:
    """The template's fields from the measurements and the tests' tolerances."""
    tol, s, c, lin, st = vc.TOL, m["straight"], m["circle"], m["linear"], m["step"]
    t0, t1 = vc.LINEAR_TILTS_DEG
    return {
        "rpm": s["rpm"], "speed": s["speed"], "reference": s["reference"], "rel_diff": s["rel_diff"],
        "tol_speed": tol["speed_rel"], "J": s["J"], "j_max": s["j_max"],
        "j_side": "just past" if s["J"] > s["j_max"] else "below",
        "track": s["track"], "tol_track": tol["straight_track"],
        "tilt": vc.TILT_DEG, "circle_s": vc.CIRCLE_S, "diameter": c["diameter"], "lengths": c["lengths"],
        "yaw": c["yaw_rate_deg"], "speed_c": c["speed"], "extent_pct": 100 * c["extent_rel"],
        "tol_extent_pct": 100 * tol["circle_extent"],
        "lin0": 100 * lin["yaw_rel"][0], "lin1": 100 * lin["yaw_rel"][1], "t0": t0, "t1": t1,
        "tol_lin": 100 * tol["linear_yaw"], "dlin0": 100 * lin["diameter_rel"][0],
        "dlin1": 100 * lin["diameter_rel"][1], "tol_dlin": 100 * tol["linear_diameter"],
        "doubling": lin["doubling"], "tilt_ratio": t1 / t0, "dbl_lo": tol["linear_doubling"][0],
        "dbl_hi": tol["linear_doubling"][1], "wide": lin["wide"],
        "mirror_tilt": vc.MIRROR_TILT_DEG, "mirror_s": vc.MIRROR_S, "m_eta": m["mirror"]["eta"],
        "m_nu": m["mirror"]["nu"], "tol_meta": tol["mirror_eta"], "tol_mnu": tol["mirror_nu"],
        "heading": m["mirror"]["heading_deg"],
        "free_s": vc.FREE_S, "free_dt": vc.FREE_DT, "e_munk": m["munk"]["energy"], "e_plain": m["plain"]["energy"],
        "tol_e": tol["energy"], "imp": m["munk"]["impulse"], "ang": m["munk"]["angular_impulse"],
        "tol_imp": tol["impulse"], "tol_ang": tol["angular_impulse"],
        "asym": m["mass"]["asymmetry"], "eig_min": m["mass"]["eig_min"], "eig_max": m["mass"]["eig_max"],
        "n_cor": vc.CORIOLIS_SAMPLES, "cw_plain": m["cor_plain"]["work"], "cw_munk": m["cor_munk"]["work"],
        "tol_cw": tol["coriolis"],
        "step_error": st["step_error"], "step_end": st["end"], "dt": st["dt"],
        "tol_step": tol["step_error"], "ratio": st["ratio"], "hv_lo": tol["halving_ratio"][0],
        "hv_hi": tol["halving_ratio"][1],
    }


def render(m: dict) -> str:
    """The block's text from the measurements."""
    return _Formatter().format(TEMPLATE, **values(m))


_NUMBER = r"-?\d+(?:\.\d+)?(?:e-?\d+)?"


def _fields():
    """(literal text, field name, spec) of :data:`TEMPLATE`, in order."""
    return [(lit, name, spec) for lit, name, spec, _ in string.Formatter().parse(TEMPLATE)]


def _last_digit(text: str) -> float:
    """One unit in the last printed digit of a number's text (``2.554046`` -> 1e-6, ``3.5e-8`` -> 1e-9)."""
    mantissa, _, exponent = text.partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def compare(block: str, m: dict) -> list[str]:
    """What is stale in ``block`` against the measurements ``m`` (empty: up to date).

    The block must be :data:`TEMPLATE`'s text; each number must equal the measured value to one
    unit in its last printed digit (:data:`ROUNDOFF` fields: to :data:`ROUNDOFF_TOL`);
    integers and words exactly.
    """
    fresh = values(m)
    pattern, names = "", []
    for lit, name, spec in _fields():
        pattern += re.escape(lit)
        if name is not None:
            names.append((name, spec))
            pattern += "(.*?)" if isinstance(fresh[name], str) else f"({_NUMBER})"
    found = re.fullmatch(pattern, block, flags=re.S)
    if found is None:
        return ["the block's text is not the template's (wording or layout changed): regenerate it"]
    problems = []
    for (name, spec), text in zip(names, found.groups()):
        value = fresh[name]
        if isinstance(value, str) or spec.endswith("d"):
            ok = text == (value if isinstance(value, str) else f"{value:d}")
        else:
            tol = max(_last_digit(text), ROUNDOFF_TOL if name in ROUNDOFF else 0.0)
            ok = math.isfinite(value) and abs(float(text) - value) <= tol
        if not ok:
            problems.append(f"{name}: quoted {text}, measured {value!r}")
    return problems


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    t0 = time.perf_counter()
    m = measure()
    elapsed = time.perf_counter() - t0
    if "--check" in argv:
        problems = compare(read_block(DOC, MARKER), m)
        for p in problems:
            print(f"docs/vehicle.md is stale ({REGENERATE}): {p}")
        print(f"measured in {elapsed:.1f} s")
        return 1 if problems else 0
    changed = update_blocks({(str(DOC.relative_to(ROOT)), MARKER): render(m)}, ROOT)
    print(render(m))
    print(f"measured in {elapsed:.1f} s; " + (f"updated {DOC.relative_to(ROOT)}" if changed else "no change"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``thrustvec tolerances``: the prototype's misses explained by manufacturing tolerances, and the error budget."""
from __future__ import annotations

import math
import os

import numpy as np

from ..plotting import contributions_figure, error_budget_figure, save
from ..studies import sensitivity as sens
from ..studies.extended_model import EXTENDED_PARAMETER_NAMES, PARAMETER_UNITS
from ..util.fileio import check_writable
from . import print_json

NAME = "tolerances"
HELP = ("attitude-error budget of manufacturing tolerances on the paper geometry, and the parameter "
        "errors that explain the prototype's two measured misses (mm and degrees)")
FIGURES = ("tolerance_error_budget.png", "tolerance_contributions.png")


def configure(parser):
    parser.add_argument("--figures", metavar="DIR", help=f"also write {' and '.join(FIGURES)} to DIR")


def _unit(name: str, value: float) -> tuple[float, str]:
    return (value * 1e3, "mm") if PARAMETER_UNITS[name] == "m" else (math.degrees(value), "deg")


def run(args) -> int:
    paths = [os.path.join(args.figures, f) for f in FIGURES] if args.figures else []
    for path in paths:
        check_writable(path)
    study = sens.tolerance_study()
    eb = study.budget
    contrib_max = eb.contributions.reshape(-1, len(EXTENDED_PARAMETER_NAMES)).max(axis=0)
    out = {
        "tolerances": {n: dict(zip(("value", "unit"), _unit(n, v))) for n, v in study.tolerances.items()},
        "explanations": [{"parameters": label, "method": method, "max_scaled": ex.max_scaled,
                          "scaled": dict(zip(ex.free, ex.scaled.tolist())),
                          "predicted_deg": ex.predicted.tolist(), "measured_deg": ex.target.tolist()}
                         for (label, method), ex in study.explanations.items()],
        "budget": {"beta_max_deg": float(np.degrees(eb.beta.max())),
                   "worst_angle_max_deg": float(eb.worst_angle.max()), "rms_angle_max_deg": float(eb.rms_angle.max()),
                   "rms_contribution_max_deg": dict(zip(EXTENDED_PARAMETER_NAMES, contrib_max.tolist()))},
        "misses": [{"commanded_deg": list(cmd), "miss_deg": miss, "rms_budget_deg": float(b.rms_angle),
                    "worst_case_deg": float(b.worst_angle)} for cmd, miss, b in study.miss_budgets],
        "figures": paths,
    }
    if paths:
        for path, fig in zip(paths, (error_budget_figure(eb), contributions_figure(eb))):
            save(fig, path)
    if args.json:
        print_json(out)
        return 0
    print("Tolerance half-widths (paper geometry l = 140, r = 75, R = 150 mm):")
    for n, t in out["tolerances"].items():
        print(f"  {n:8s} +- {t['value']:.4g} {t['unit']}")
    for ex in out["explanations"]:
        print(f"{ex['parameters']}, {ex['method']}: largest |error / tolerance| = {ex['max_scaled']:.3f}; "
              f"predicted {np.round(ex['predicted_deg'], 3).tolist()} vs measured {ex['measured_deg']} deg")
    b = out["budget"]
    print(f"error budget over beta <= {b['beta_max_deg']:.1f} deg: worst-case angle up to "
          f"{b['worst_angle_max_deg']:.3f} deg, RMS up to {b['rms_angle_max_deg']:.3f} deg")
    for n, c in b["rms_contribution_max_deg"].items():
        print(f"   RMS contribution of {n:8s} up to {c:.4f} deg")
    for m in out["misses"]:
        print(f"miss at alpha, beta = {m['commanded_deg']} deg: measured {m['miss_deg']:.3f} deg; "
              f"RMS budget {m['rms_budget_deg']:.3f} deg, worst case {m['worst_case_deg']:.3f} deg")
    for path in paths:
        print(f"figure written to {path}")
    return 0

"""The main job: reproduce the paper and write tables, figures and a summary to a folder."""
from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from . import __version__, paper, plotting
from .fileio import atomic_savefig, atomic_write
from .geometry import Geometry
from .kinematics import Mechanism

__all__ = ["write_report"]


def _write_csv(path: Path, header: list[str], rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    with atomic_write(path) as fh:
        fh.write(buf.getvalue())


def write_report(out_dir, progress=print) -> dict:
    """Write the paper reproduction to ``out_dir``; return the summary (also saved as JSON).

    Files: ``table1.csv`` (printed, corrected and computed strokes [mm]), ``table1_typos.json``,
    ``table1_fit.json``, ``fig6_*.png``, ``fig7_*.png``, ``fig8_*.png``,
    ``stroke_convention.png``, ``summary.md`` and ``summary.json``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    geoms = {"paper": Geometry.paper(), "table1": Geometry.table1()}
    mechs = {k: Mechanism(g) for k, g in geoms.items()}
    summary: dict = {"version": __version__, "geometries": {k: g.to_dict() for k, g in geoms.items()}}

    progress("Table 1 ...")
    printed = paper.TABLE1_PRINTED
    corrected = paper.table1_corrected()
    computed = {k: paper.reproduce_table1(g) for k, g in geoms.items()}
    rows = []
    for i, row in enumerate(printed):
        rows.append([*(f"{v:g}" for v in row[:3]), *(f"{v:.4f}" for v in row[3:5]),
                     *(f"{v:.4f}" for v in corrected[i, 3:5]),
                     *(f"{v:.4f}" for v in computed["paper"][i]), *(f"{v:.4f}" for v in computed["table1"][i]),
                     *(f"{v:.2e}" for v in computed["table1"][i] - corrected[i, 3:5])])
    _write_csv(out / "table1.csv",
               ["time_s", "alpha_deg", "beta_deg", "printed_P2R2_mm", "printed_P3R3_mm",
                "corrected_P2R2_mm", "corrected_P3R3_mm", "stated_geometry_P2R2_mm", "stated_geometry_P3R3_mm",
                "table1_geometry_P2R2_mm", "table1_geometry_P3R3_mm", "table1_error_P2R2_mm",
                "table1_error_P3R3_mm"], rows)
    typos = paper.table1_symmetry_typos()
    with atomic_write(out / "table1_typos.json") as fh:
        json.dump(typos, fh, indent=2)

    progress("least-squares geometry fit ...")
    fits = {}
    for label, free in (("r_only", ("r",)), ("all", ("l1", "l2", "l3", "r", "R"))):
        fit = paper.fit_table1_geometry(free=free)
        fits[label] = {"free": list(free),
                       "fitted_mm": {n: getattr(fit.geometry, n) * 1e3 for n in ("l1", "l2", "l3", "r", "R")},
                       "max_residual_mm": fit.max_residual_mm,
                       "singular_values": fit.singular_values.tolist(),
                       "weakest_direction": dict(zip(free, fit.right_singular_vectors[-1].tolist()))}
    with atomic_write(out / "table1_fit.json") as fh:
        json.dump(fits, fh, indent=2)
    summary["table1_fit"] = fits
    summary["table1_typos"] = typos

    progress("figures 6-8 ...")
    for k, mech in mechs.items():
        atomic_savefig(plotting.figure6_sweep(mech), out / f"fig6_beta_vs_alpha_{k}.png")
        atomic_savefig(plotting.figure7_drift(mech), out / f"fig7_origin_drift_{k}.png")
        atomic_savefig(plotting.figure8_stroke_extremes(mech), out / f"fig8_stroke_extremes_{k}.png")
    atomic_savefig(plotting.stroke_convention_sketch(mechs["paper"]), out / "stroke_convention.png")

    claims = {k: [c.__dict__ for c in paper.check_claims(g)] for k, g in geoms.items()}
    summary["claims"] = claims
    with atomic_write(out / "summary.json") as fh:
        json.dump(summary, fh, indent=2)
    with atomic_write(out / "summary.md") as fh:
        fh.write(_markdown(summary))
    progress(f"report written to {out.resolve()}")
    return summary


def _markdown(summary: dict) -> str:
    lines = ["# thrustvec_opt: paper reproduction", "",
             f"thrustvec_opt {summary['version']}. Lengths in mm, angles in degrees.", ""]
    for k, claims in summary["claims"].items():
        g = summary["geometries"][k]
        lines += [f"## Geometry `{k}`: l = ({g['l1'] * 1e3:g}, {g['l2'] * 1e3:g}, {g['l3'] * 1e3:g}) mm, "
                  f"r = {g['r'] * 1e3:g} mm, R = {g['R'] * 1e3:g} mm", "",
                  "| claim | paper | ours | reproduced | note |", "|---|---|---|---|---|"]
        lines += [f"| {c['name']} | {c['paper']} | {c['ours']} | {'yes' if c['reproduced'] else '**no**'} | {c['note']} |"
                  for c in claims]
        lines.append("")
    lines += ["## Table 1 typos found by the table's own symmetries", ""]
    lines += [f"- alpha = {t['alpha_deg']:g} deg, {t['column']}: printed {t['printed_mm']}, implied "
              f"{t['implied_mm']} by rows at alpha = {t['witness_alphas_deg']} deg" for t in summary["table1_typos"]]
    fit = summary["table1_fit"]
    lines += ["", "## Geometry that reproduces Table 1 (least squares)", ""]
    for label, f in fit.items():
        vals = ", ".join(f"{n} = {v:.4f}" for n, v in f["fitted_mm"].items())
        lines.append(f"- free {f['free']}: {vals} mm; max residual {f['max_residual_mm']:.1e} mm; "
                     f"smallest singular value {min(f['singular_values']):.3g}")
    lines.append("")
    return "\n".join(lines)

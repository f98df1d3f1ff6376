"""Regenerate the pictures of the documentation: ``.venv/bin/python docs/make_figures.py``.

Writes docs/img/*.png (and the manoeuvre's GIF) from the package's own plotting functions, then
docs/img/MANIFEST.json: a digest of the code that draws them (src/thrustvec_opt/plotting/ and
this script) and of their inputs (the geometry presets, the default device limits, the report's
manoeuvre), and the SHA-256 of every picture. ``tests/test_docs_figures.py`` recomputes the
digest from the sources (without drawing anything), so a picture cannot go stale silently: change
a plotting module and the test asks for this script to be run.

The tolerance pictures of ``docs/beyond_paper.md`` are those of ``thrustvec tolerances --figures``,
the force map that of ``thrustvec forces --map --figure``.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

from thrustvec_opt import Geometry, Mechanism, plotting
from thrustvec_opt.analysis import singularity
from thrustvec_opt.analysis.constraints import DeviceLimits
from thrustvec_opt.analysis.workspace import workspace_boundary
from thrustvec_opt.dynamics import statics
from thrustvec_opt.planning import ActuatorLimits, GreatCirclePath, Planner
from thrustvec_opt.report import (
    ANIMATION_DPI,
    ANIMATION_FRAMES,
    MANOEUVRE_DEG,
    MANOEUVRE_LIMITS_MM,
    worst_case_attitude,
)
from thrustvec_opt.studies import paper, sensitivity
from thrustvec_opt.studies.sensitivity import PLAUSIBLE_TOLERANCES, PROTOTYPE_MISSES
from thrustvec_opt.util.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"
MANIFEST = IMG / "MANIFEST.json"
#: The code that draws the pictures: the plotting package and this script.
SOURCES = ("src/thrustvec_opt/plotting/*.py", "docs/make_figures.py")


def source_files() -> list[Path]:
    """The files whose content the manifest's digest covers, sorted."""
    return sorted({p for pattern in SOURCES for p in ROOT.glob(pattern)})


def inputs() -> dict:
    """The data the pictures are drawn from (geometry presets, default limits, the manoeuvre)."""
    return {"geometries": {k: Geometry.preset(k).to_dict() for k in ("paper", "table1")},
            "device_limits": repr(DeviceLimits()), "manoeuvre_deg": MANOEUVRE_DEG,
            "manoeuvre_limits_mm": MANOEUVRE_LIMITS_MM, "animation": [ANIMATION_FRAMES, ANIMATION_DPI],
            "tolerances": repr(sorted(PLAUSIBLE_TOLERANCES.items())), "misses": repr(PROTOTYPE_MISSES)}


def digest() -> str:
    """SHA-256 over the drawing code (:func:`source_files`, by path and content) and :func:`inputs`."""
    h = hashlib.sha256()
    for path in source_files():
        h.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(json.dumps(inputs(), sort_keys=True, default=str).encode())
    return h.hexdigest()


def make_all(out: Path = IMG) -> list[Path]:
    """Draw every picture into ``out``; returns the paths written."""
    mechs = {k: Mechanism(Geometry.preset(k)) for k in ("paper", "table1")}
    written = []

    def save(fig, name):
        written.append(plotting.save(fig, out / name))
        print(f"wrote {written[-1].relative_to(ROOT)}", flush=True)

    save(plotting.figure6_sweep(mechs["table1"]), "fig6_beta_vs_alpha_table1.png")
    save(plotting.figure7_drift(mechs["table1"]), "fig7_origin_drift_table1.png")
    for k, mech in mechs.items():
        save(plotting.figure8_stroke_extremes(mech), f"fig8_stroke_extremes_{k}.png")
    save(plotting.stroke_convention_sketch(mechs["paper"]), "stroke_convention.png")
    boundaries = {k: workspace_boundary(m.geometry) for k, m in mechs.items()}
    for k, wb in boundaries.items():
        save(plotting.workspace_figure(wb), f"workspace_{k}.png")
        mmap = singularity.measure_map(mechs[k], n=161)
        mmin = singularity.minimum_in_disc(mechs[k], math.radians(paper.BETA_MAX_DEG))
        save(plotting.measure_map_figure(mmap, minimum=mmin, stroke_limit=0.080),
             f"singularity_{k}.png")
    s5 = workspace_boundary(mechs["paper"].geometry, DeviceLimits().only("paper_s5").enabling("paper_s5"))
    save(plotting.workspace_figure(s5), "workspace_paper_s5.png")
    mech, wb = mechs["table1"], boundaries["table1"]
    save(plotting.mechanism_figure(mech, 0.0, 0.0, cone=wb.inscribed_cone), "mechanism_home.png")
    worst = worst_case_attitude(mech, wb)
    save(plotting.mechanism_figure(mech, *worst[:2], cone=wb.inscribed_cone), "mechanism_worst_case.png")
    (a0, b0), (a1, b1) = MANOEUVRE_DEG
    path = GreatCirclePath((math.radians(a0), math.radians(b0)), (math.radians(a1), math.radians(b1)),
                           name="great-circle slew through home")
    traj = Planner(mech, ActuatorLimits.from_mm(*MANOEUVRE_LIMITS_MM)).follow(path)
    save(plotting.trajectory_figure(traj), "manoeuvre.png")
    save(plotting.manoeuvre_figure(traj, mech, 0.3 * traj.duration, cone=wb.inscribed_cone),
         "manoeuvre_still.png")
    written.append(plotting.animate_trajectory(traj, mech, out / "manoeuvre.gif", frames=ANIMATION_FRAMES,
                                               dpi=ANIMATION_DPI, cone=wb.inscribed_cone))
    print(f"wrote {written[-1].relative_to(ROOT)}", flush=True)
    study = sensitivity.tolerance_study()  # the figures of `thrustvec tolerances --figures`
    save(plotting.error_budget_figure(study.budget), "tolerance_error_budget.png")
    save(plotting.contributions_figure(study.budget), "tolerance_contributions.png")
    fm = statics.force_map(Geometry.paper(), thrust=50.0, n_alpha=121, n_beta=25)
    save(plotting.force_map_figure(fm, title="Paper geometry at rest, thrust 50 N along the axis "
                                             "(f > 0: away from the bulkhead)"), "beyond_forces.png")
    return written


def write_manifest(paths) -> dict:
    """Write MANIFEST.json: the digest, the source list and each picture's SHA-256."""
    manifest = {"digest": digest(), "regenerate": ".venv/bin/python docs/make_figures.py",
                "sources": [str(p.relative_to(ROOT)) for p in source_files()],
                "images": {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(paths)}}
    atomic_write_text(MANIFEST, json.dumps(manifest, indent=1) + "\n")
    return manifest


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    write_manifest(make_all())
    print(f"wrote {MANIFEST.relative_to(ROOT)}")

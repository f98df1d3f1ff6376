"""The main job: reproduce the paper and write tables, figures and a summary to a folder."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from . import plotting
from .analysis import singularity
from .analysis.constraints import DeviceLimits
from .analysis.workspace import WorkspaceBoundary, workspace_boundary
from .io.setpoints import export_setpoints
from .kinematics.mechanism import Mechanism
from .model import attitude
from .model.drive import DriveTrain
from .model.geometry import Geometry
from .planning import ActuatorLimits, GreatCirclePath, Planner
from .plotting import save
from .studies import paper
from .util.docblocks import update_blocks
from .util.fileio import OutputPathError, atomic_directory, atomic_write, atomic_write_csv, check_writable
from .util.version import __version__
from .vehicle import Thruster, Vehicle
from .vehicle.goals import default_actuator_limits
from .vehicle.manoeuvre import trim
from .vehicle.simulate import simulate

#: The manoeuvre of the report: a slew of the thrust direction through the home pose, across the
#: paper's workspace, under these actuator limits (mm/s, mm/s^2, mm/s^3).
MANOEUVRE_DEG = ((40.0, 30.0), (220.0, 30.0))
MANOEUVRE_LIMITS_MM = (50.0, 200.0, 2000.0)
#: The report's animation of the manoeuvre: frames (evenly spaced in time) and resolution [dpi].
ANIMATION_FRAMES = 60
ANIMATION_DPI = 72

__all__ = ["write_report", "report_files", "check_report_folder", "docs_blocks", "update_docs",
           "worst_case_attitude"]


#: The report's vehicle manoeuvre: the REMUS 100 from a straight run at this speed [m/s], the
#: device tilted by this much towards starboard [deg] (the planner's point-to-point motion under
#: the manoeuvre limits) and held for this long [s], simulated at this step [s].
VEHICLE_SPEED = 1.5
VEHICLE_TILT_DEG = 10.0
VEHICLE_DURATION = 30.0
VEHICLE_DT = 0.02

#: The geometries of the report, by file-name key.
GEOMETRY_KEYS = ("paper", "table1")


def report_files() -> tuple[str, ...]:
    """The names of the files a report folder holds (and nothing else).

    Returns
    -------
    tuple of str
        File names (no folders): the shared files, then the per-geometry ones for each key of
        :data:`GEOMETRY_KEYS` (e.g. ``"workspace_paper.png"``).
    """
    per_geometry = ("fig6_beta_vs_alpha_{}.png", "fig7_origin_drift_{}.png", "fig8_stroke_extremes_{}.png",
                    "workspace_{}.csv", "workspace_{}.png", "singularity_{}.png")
    return ("table1.csv", "table1_typos.json", "table1_fit.json", "stroke_convention.png", "manoeuvre.png",
            "manoeuvre.gif", "mechanism_home.png", "mechanism_worst_case.png", "vehicle.png", "vehicle.csv",
            "setpoints.csv", "setpoints.json", "setpoints.npz", "summary.md", "summary.json",
            *(f.format(k) for k in GEOMETRY_KEYS for f in per_geometry))


def check_report_folder(out_dir) -> Path:
    """Check before any work that ``out_dir`` can take a report: a new folder, or one holding
    nothing but report files (a previous report, replaced as a whole).

    Parameters
    ----------
    out_dir : str or Path
        The report folder; need not exist. Creates nothing.

    Returns
    -------
    Path
        ``out_dir`` as a Path.

    Raises
    ------
    OutputPathError
        If ``out_dir`` cannot be written as a folder (e.g. it is a file), is the current folder
        or one of its parents, or holds an entry that is not a report file (the first foreign
        entry, alphabetically, is named).
    """
    out = Path(out_dir)
    check_writable(out, directory=True)
    absolute = out.absolute().resolve()
    if absolute == Path.cwd().resolve() or absolute in Path.cwd().resolve().parents:
        raise OutputPathError(f"the report replaces its folder as a whole: {str(out)!r} is the current folder "
                              f"(or holds it); choose a sub-folder, e.g. --out results")
    if out.is_dir():
        known = set(report_files())
        foreign = sorted(p.name for p in out.iterdir() if p.name not in known)
        if foreign:
            raise OutputPathError(f"{str(out)!r} holds {foreign[0]!r}, which is not a report file; the report "
                                  f"replaces its folder as a whole: choose a new or empty folder")
    return out


def write_report(out_dir, progress=print) -> dict:
    """Write the paper reproduction to ``out_dir``; return the summary (also saved as JSON).

    Files (:func:`report_files`): ``table1.csv`` (printed, corrected and computed strokes [mm]),
    ``table1_typos.json``, ``table1_fit.json``, ``fig6_*.png``, ``fig7_*.png``, ``fig8_*.png``,
    ``stroke_convention.png``, ``workspace_*.csv|png`` (boundary at 0.1 deg under the default
    device constraints), ``singularity_*.png``, ``manoeuvre.png|gif`` and ``setpoints.csv|json|npz``
    (a jerk-limited slew through home, drawn and animated), ``mechanism_home.png`` and
    ``mechanism_worst_case.png`` (the ``table1`` mechanism in 3-D at home and at
    :func:`worst_case_attitude`), ``vehicle.png`` and ``vehicle.csv`` (the REMUS 100 turning at a
    constant device tilt: :data:`VEHICLE_TILT_DEG`), ``summary.md`` and ``summary.json``.

    The report is one set: it is written into a temporary sibling folder that then replaces
    ``out_dir`` (:func:`~thrustvec_opt.util.fileio.atomic_directory`), so an interrupted run leaves
    the previous report complete. ``out_dir`` must be new or hold only report files
    (:func:`check_report_folder`, checked before any work).

    Parameters
    ----------
    out_dir : str or Path
        The report folder (new, or holding a previous report); replaced as a whole.
    progress : callable
        Called with one ``str`` per stage (``"Table 1 ..."``, ...) and a last line naming the
        written folder; default :func:`print`.

    Returns
    -------
    dict
        The summary, as saved in ``summary.json`` (JSON types only): ``version``,
        ``geometries`` (in m, as :meth:`~thrustvec_opt.model.geometry.Geometry.to_dict`),
        ``table1_fit`` (fitted lengths and residuals in mm), ``table1_typos``, ``workspace`` and
        ``singularity`` per geometry key, ``claims``, ``worst_case_attitude``, ``manoeuvre`` and
        ``vehicle`` (angles in deg, limits in mm/s, mm/s^2, mm/s^3, durations in s: the units are in the key
        names).

    Raises
    ------
    OutputPathError
        From :func:`check_report_folder`, before any work, if ``out_dir`` cannot take a report.
    """
    final = check_report_folder(out_dir)
    with atomic_directory(final) as out:
        summary = _write_report(out, progress)
    progress(f"report written to {final.resolve()}")
    return summary


def _write_report(out: Path, progress) -> dict:
    geoms = {k: Geometry.preset(k) for k in GEOMETRY_KEYS}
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
    atomic_write_csv(out / "table1.csv",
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
        save(plotting.figure6_sweep(mech), out / f"fig6_beta_vs_alpha_{k}.png")
        save(plotting.figure7_drift(mech), out / f"fig7_origin_drift_{k}.png")
        save(plotting.figure8_stroke_extremes(mech), out / f"fig8_stroke_extremes_{k}.png")
    save(plotting.stroke_convention_sketch(mechs["paper"]), out / "stroke_convention.png")

    claims = {k: [dataclasses.asdict(c) for c in paper.check_claims(g)] for k, g in geoms.items()}

    progress("workspace boundaries and singularity maps ...")
    summary["workspace"] = {}
    boundaries = {}
    for k, g in geoms.items():
        wb = boundaries[k] = workspace_boundary(g)
        wb.to_csv(out / f"workspace_{k}.csv")
        plotting.plot_workspace(wb, out / f"workspace_{k}.png")
        criteria = {name: math.degrees(workspace_boundary(g, DeviceLimits().only(name).enabling(name),
                                                          resolution=math.radians(0.5)).inscribed_cone)
                    for name in ("paper_s5", "paper_s5_spindle")}
        summary["workspace"][k] = {**wb.summary(), "paper_criteria_inscribed_cone_deg": criteria}
        best = min(criteria.values(), key=lambda v: abs(v - paper.BETA_MAX_DEG))
        claims[k].append(dataclasses.asdict(paper.Claim(
            "maximum nutation angle beta_max", f"{paper.BETA_MAX_DEG} deg (Section 5 criterion)",
            "Section-5 criterion: " + ", ".join(f"{n} {v:.2f} deg" for n, v in criteria.items())
            + f"; all device constraints: {math.degrees(wb.inscribed_cone):.2f} deg",
            abs(best - paper.BETA_MAX_DEG) <= 0.05, "see docs/workspace.md")))
        mech = mechs[k]
        mmap = singularity.measure_map(mech, n=161)
        mmin = singularity.minimum_in_disc(mech, math.radians(paper.BETA_MAX_DEG))
        plotting.plot_measure_map(mmap, out / f"singularity_{k}.png", minimum=mmin)
        summary.setdefault("singularity", {})[k] = {
            "min_measure_in_paper_disc": mmin.mu, "at_alpha_deg": math.degrees(mmin.alpha),
            "at_beta_deg": math.degrees(mmin.beta)}
    summary["claims"] = claims

    progress("the mechanism in 3-D ...")
    mech, wb = mechs["table1"], boundaries["table1"]
    worst = worst_case_attitude(mech, wb)
    save(plotting.mechanism_figure(mech, 0.0, 0.0, cone=wb.inscribed_cone), out / "mechanism_home.png")
    save(plotting.mechanism_figure(mech, *worst[:2], cone=wb.inscribed_cone),
         out / "mechanism_worst_case.png")
    summary["worst_case_attitude"] = {"geometry": mech.geometry.name, "alpha_deg": math.degrees(worst[0]),
                                      "beta_deg": math.degrees(worst[1]), "singularity_measure": worst[2],
                                      "rule": "lowest singularity measure on the workspace boundary"}

    progress("planned manoeuvre and its animation ...")
    summary["manoeuvre"] = _manoeuvre(mech, out, wb.inscribed_cone)
    progress("a vehicle manoeuvre: the turning circle at a constant tilt ...")
    summary["vehicle"] = _vehicle(mechs["paper"], boundaries["paper"], out)
    with atomic_write(out / "summary.json") as fh:
        json.dump(summary, fh, indent=2)
    with atomic_write(out / "summary.md") as fh:
        fh.write(_markdown(summary))
    return summary


def worst_case_attitude(mech: Mechanism, wb: WorkspaceBoundary) -> tuple[float, float, float]:
    """The attitude of the workspace boundary where the mechanism is closest to a singularity.

    Worst case = the boundary sample (alpha, beta_max(alpha)) with the lowest singularity
    measure mu (:func:`~thrustvec_opt.analysis.singularity.singularity_measure`): the boundary is where
    the device works hardest, and the lowest mu there is where it is weakest (the largest
    actuator force per unit of thrust torque).

    Parameters
    ----------
    mech : Mechanism
        The mechanism whose singularity measure is evaluated.
    wb : WorkspaceBoundary
        Its boundary (same geometry): samples ``alpha`` and ``beta_max`` [rad].

    Returns
    -------
    (float, float, float)
        alpha [rad], beta [rad] and mu [-] there.
    """
    mu = singularity.singularity_measure(mech, attitude.euler_to_chart(wb.alpha, wb.beta_max))
    i = int(np.argmin(mu))
    return float(wb.alpha[i]), float(wb.beta_max[i]), float(mu[i])


def _manoeuvre(mech: Mechanism, out: Path, cone: float) -> dict:
    """Plan the report's slew through home, plot and animate it and export its setpoints."""
    (a0, b0), (a1, b1) = MANOEUVRE_DEG
    path = GreatCirclePath((math.radians(a0), math.radians(b0)), (math.radians(a1), math.radians(b1)),
                           name="great-circle slew through home")
    traj = Planner(mech, ActuatorLimits.from_mm(*MANOEUVRE_LIMITS_MM)).follow(path)
    save(plotting.trajectory_figure(traj), out / "manoeuvre.png")
    plotting.animate_trajectory(traj, mech, out / "manoeuvre.gif", frames=ANIMATION_FRAMES, dpi=ANIMATION_DPI,
                                cone=cone)
    files = {}
    for suffix in (".csv", ".json", ".npz"):
        files[f"setpoints{suffix}"] = export_setpoints(traj, out / f"setpoints{suffix}", drive=DriveTrain())
    return {"path": path.name, "from_deg": [a0, b0], "to_deg": [a1, b1], "geometry": mech.geometry.name,
            "limits_mm": dict(zip(("v_max", "a_max", "j_max"), MANOEUVRE_LIMITS_MM)),
            "duration_s": traj.duration, "planned_duration_s": traj.planned_duration,
            "max_limit_ratio": traj.verification.max_ratio, "min_workspace_margin": traj.verification.min_margin,
            "path_deviation_deg": traj.path_deviation_deg, "route": traj.route, "files": files}


def _vehicle(mech: Mechanism, wb: WorkspaceBoundary, out: Path) -> dict:
    """The REMUS 100 turning at a constant device tilt: simulated, drawn and its track written."""
    vehicle = Vehicle.remus100()
    thruster = Thruster.for_vehicle(vehicle)
    start = trim(vehicle, thruster, VEHICLE_SPEED)
    rpm = min(60.0 * float(start[12]), 60.0 * thruster.n_max)
    traj = Planner(mech, default_actuator_limits()).point_to_point((0.0, 0.0), (0.5 * math.pi,
                                                                                math.radians(VEHICLE_TILT_DEG)))
    run = simulate(vehicle, mech, traj, VEHICLE_DURATION, thruster=thruster, dt=VEHICLE_DT, x0=start, rpm=rpm)
    U, r = float(np.linalg.norm(run.nu[-1, :3])), float(run.nu[-1, 5])
    diameter = 2.0 * U / abs(r)
    title = (f"REMUS 100, device tilt {VEHICLE_TILT_DEG:g} deg to starboard from {VEHICLE_SPEED:g} m/s: "
             f"turning circle {diameter:.2f} m, yaw rate {math.degrees(r):.2f} deg/s")
    save(plotting.vehicle_figure(run, mech, wb, title=title), out / "vehicle.png")
    run.to_csv(out / "vehicle.csv")
    return {"manoeuvre": "turning circle at a constant device tilt", "geometry": mech.geometry.name,
            "tilt_deg": VEHICLE_TILT_DEG, "alpha_deg": 90.0, "speed_start_m_s": VEHICLE_SPEED, "rpm": rpm,
            "duration_s": run.duration, "dt_s": run.dt, "diameter_m": diameter,
            "diameter_body_lengths": diameter / vehicle.length, "yaw_rate_deg_s": math.degrees(r),
            "speed_m_s": U, "depth_change_m": float(run.eta[-1, 2] - run.eta[0, 2]),
            "step_error": run.step_error, "device_motion_s": traj.duration}


def _claims_table(claims: list[dict]) -> list[str]:
    return ["| claim | paper | ours | reproduced | note |", "|---|---|---|---|---|",
            *[f"| {c['name']} | {c['paper']} | {c['ours']} | {'yes' if c['reproduced'] else '**no**'} | {c['note']} |"
              for c in claims]]


def docs_blocks() -> dict[tuple[str, str], str]:
    """Generated blocks of the documentation: the paper's quantitative claims checked on both
    geometries, as in the report's summary.md (without the workspace claim, which needs the full
    boundary), and the report's file list in the README.

    Returns
    -------
    dict of {(str, str): str}
        ``{(file relative to the checkout, marker): Markdown text}`` (see
        :mod:`thrustvec_opt.util.docblocks`); the claims tables (lengths in mm, angles in deg) of
        ``Geometry.table1()`` and ``Geometry.paper()`` under ``("docs/paper.md", "claims")``, and
        the list of :func:`report_files` under ``("README.md", "report-files")``.
    """
    parts = []
    for g in (Geometry.table1(), Geometry.paper()):
        parts += [f"`Geometry.{g.name}()`:", "",
                  *_claims_table([dataclasses.asdict(c) for c in paper.check_claims(g)]), ""]
    files = ("The report folder holds exactly these files (`.ci/ship_check.py` checks each: present, "
             "non-empty, parseable): " + ", ".join(f"`{name}`" for name in report_files()) + ".")
    return {("docs/paper.md", "claims"): "\n".join(parts).rstrip("\n"), ("README.md", "report-files"): files}


def update_docs(root=None) -> list[Path]:
    """Rewrite the generated blocks of :func:`docs_blocks` in the documentation under ``root``;
    run ``thrustvec report --update-docs``.

    Parameters
    ----------
    root : str or Path, optional
        Folder the block files are relative to (default: the source checkout, two levels above
        the package folder).

    Returns
    -------
    list of Path
        The files whose text changed (unchanged files are not rewritten).

    Raises
    ------
    DocsBlockError
        From :func:`~thrustvec_opt.util.docblocks.update_blocks`, if a file lacks exactly one
        well-formed block of a marker (nothing is written then).
    """
    return update_blocks(docs_blocks(), Path(root) if root else Path(__file__).resolve().parents[2])


def _markdown(summary: dict) -> str:
    lines = ["# thrustvec_opt: paper reproduction", "",
             f"thrustvec_opt {summary['version']}. Lengths in mm, angles in degrees.", ""]
    for k, claims in summary["claims"].items():
        g = summary["geometries"][k]
        lines += [f"## Geometry `{k}`: l = ({g['l1'] * 1e3:g}, {g['l2'] * 1e3:g}, {g['l3'] * 1e3:g}) mm, "
                  f"r = {g['r'] * 1e3:g} mm, R = {g['R'] * 1e3:g} mm", "", *_claims_table(claims), ""]
    lines += ["## Table 1 typos found by the table's own symmetries", ""]
    lines += [f"- alpha = {t['alpha_deg']:g} deg, {t['column']}: printed {t['printed_mm']}, implied "
              f"{t['implied_mm']} by rows at alpha = {t['witness_alphas_deg']} deg" for t in summary["table1_typos"]]
    lines += ["", "## Workspace (default device constraints, docs/workspace.md)", ""]
    for k, w in summary["workspace"].items():
        sing = summary["singularity"][k]
        lines.append(f"- `{k}`: inscribed cone {w['inscribed_cone_deg']:.3f} deg at alpha = "
                     f"{w['inscribed_alpha_deg']:.1f} deg ({w['inscribed_active']}), solid angle "
                     f"{w['solid_angle_sr']:.3f} sr; smallest singularity measure in beta <= 36.6 deg: "
                     f"{sing['min_measure_in_paper_disc']:.4f} at ({sing['at_alpha_deg']:.1f}, "
                     f"{sing['at_beta_deg']:.1f}) deg")
    m = summary["manoeuvre"]
    lim = m["limits_mm"]
    w = summary["worst_case_attitude"]
    lines += ["", "## The mechanism in 3-D (mechanism_home.png, mechanism_worst_case.png)", "",
              f"Geometry `{w['geometry']}` at home and at its worst-case attitude ({w['rule']}): alpha = "
              f"{w['alpha_deg']:.1f} deg, beta = {w['beta_deg']:.2f} deg, "
              f"mu = {w['singularity_measure']:.4f}."]
    lines += ["", "## A planned manoeuvre (manoeuvre.png, manoeuvre.gif, setpoints.*)", "",
              f"{m['path']} from {tuple(m['from_deg'])} to {tuple(m['to_deg'])} deg on `{m['geometry']}`, limits "
              f"{lim['v_max']:g} mm/s, {lim['a_max']:g} mm/s^2, {lim['j_max']:g} mm/s^3: {m['duration_s']:.3f} s "
              f"after the ruckig pass at 1 kHz (plan {m['planned_duration_s']:.3f} s); largest limit ratio "
              f"{m['max_limit_ratio']:.6f}; deviation from the geometric path {m['path_deviation_deg']:.2g} deg."]
    v = summary["vehicle"]
    lines += ["", "## A vehicle manoeuvre (vehicle.png, vehicle.csv)", "",
              f"The REMUS 100 (docs/vehicle.md) from a straight run at {v['speed_start_m_s']:g} m/s, the device "
              f"(`{v['geometry']}`) tilted by {v['tilt_deg']:g} deg towards starboard and held: after "
              f"{v['duration_s']:g} s a turning circle of {v['diameter_m']:.2f} m ({v['diameter_body_lengths']:.1f} "
              f"body lengths) at {v['yaw_rate_deg_s']:.2f} deg/s and {v['speed_m_s']:.3f} m/s; depth change "
              f"{v['depth_change_m']:.2f} m."]
    fit = summary["table1_fit"]
    lines += ["", "## Geometry that reproduces Table 1 (least squares)", ""]
    for f in fit.values():
        vals = ", ".join(f"{n} = {v:.4f}" for n, v in f["fitted_mm"].items())
        lines.append(f"- free {f['free']}: {vals} mm; max residual {f['max_residual_mm']:.1e} mm; "
                     f"smallest singular value {min(f['singular_values']):.3g}")
    lines.append("")
    return "\n".join(lines)

"""``thrustvec calibrate``: identify the geometry from measurements (Table 1 and synthetic prototypes)."""
from __future__ import annotations

import math

from ..errors import InputError
from ..studies.calibration_studies import MAX_SYNTHETIC_SEEDS, SENSOR_SIGMA_RANGE, synthetic_study, table1_study
from ..studies.extended_model import PARAMETER_UNITS, ExtendedModel
from . import print_json

NAME = "calibrate"
HELP = ("kinematic calibration: Table 1 read as measurements, and random prototypes of known truth "
        "(lengths in mm, angles in degrees)")


def configure(parser):
    lo, hi = (math.degrees(v) for v in SENSOR_SIGMA_RANGE)
    parser.add_argument("--seeds", type=int, default=5, metavar="N",
                        help=f"number of synthetic prototypes, 0 for none, at most {MAX_SYNTHETIC_SEEDS} "
                             f"(default 5; ~0.6 s each)")
    parser.add_argument("--sensor-sigma", type=float, default=0.05, metavar="DEG",
                        help=f"tilt-sensor noise of the synthetic measurements [deg], {lo:g} to {hi:g} "
                             f"(default 0.05)")


def _mm_or_deg(name: str, value: float) -> tuple[float, str]:
    return (value * 1e3, "mm") if PARAMETER_UNITS[name] == "m" else (math.degrees(value), "deg")


def _result_json(res) -> dict:
    out = {"free": list(res.free), "kind": res.kind, "condition_number": res.condition_number,
           "parameters": {}, "weak_directions": res.weak_directions(1e-2)}
    scale = 1e3 if res.kind == "strokes" else math.degrees(1.0)
    out["rms"] = res.rms * scale
    out["max_abs"] = res.max_abs * scale
    out["residual_unit"] = "mm" if res.kind == "strokes" else "deg"
    for name in res.free:
        v, unit = _mm_or_deg(name, res.value(name))
        sd, _ = _mm_or_deg(name, res.uncertainty(name))
        out["parameters"][name] = {"value": v, "std": sd, "unit": unit}
    return out


def run(args) -> int:
    if not 0 <= args.seeds <= MAX_SYNTHETIC_SEEDS:
        raise InputError(f"--seeds must be in [0, {MAX_SYNTHETIC_SEEDS}] (~0.6 s per prototype), got {args.seeds}")
    lo, hi = (math.degrees(v) for v in SENSOR_SIGMA_RANGE)
    if not lo <= args.sensor_sigma <= hi:
        raise InputError(f"--sensor-sigma must be in [{lo:g}, {hi:g}] deg (finer than any tilt sensor to a poor "
                         f"MEMS inclinometer), got {args.sensor_sigma:g} deg")
    model = ExtendedModel()
    table1 = table1_study(model)
    study = (synthetic_study(args.seeds, sensor_sigma=math.radians(args.sensor_sigma), model=model)
             if args.seeds else None)
    if args.json:
        out = {"table1": [_result_json(r) for r in table1]}
        if study is not None:
            out["synthetic"] = {"sensor_sigma_deg": args.sensor_sigma, "chi2": study.chi2.tolist(),
                                "chi2_total": float(study.chi2.sum()), "dof": study.dof,
                                "attitudes": len(study.attitudes),
                                "results": [_result_json(r) for r in study.results]}
        print_json(out)
        return 0
    print("Table 1 as measurements (strokes, rounding sigma = 1e-4 mm / sqrt(12)):")
    for res in table1:
        vals = ", ".join(f"{n} = {res.value(n) * 1e3:.5f} mm +- {res.uncertainty(n) * 1e6:.3f} um" for n in res.free)
        print(f"  free {', '.join(res.free)}: {vals}; residual rms {res.rms * 1e3:.2e} mm, "
              f"max {res.max_abs * 1e3:.2e} mm, condition {res.condition_number:.3g}")
        for wd in res.weak_directions(1e-2):
            print("    weak direction:", {k: round(v, 3) for k, v in wd["combination"].items()})
    if study is not None:
        print(f"Synthetic prototypes: paper geometry + random errors (+-0.4 mm lengths, +-0.5 mm offsets, "
              f"+-0.5 deg angles), {len(study.attitudes)} attitudes, sensor noise {args.sensor_sigma:g} deg, "
              f"all 14 parameters free:")
        for k, (res, c) in enumerate(zip(study.results, study.chi2)):
            print(f"  prototype {k}: chi2 = {c:.1f} (14 dof), residual rms {math.degrees(res.rms):.4f} deg, "
                  f"std r {res.uncertainty('r') * 1e6:.1f} um, o2 {res.uncertainty('o2') * 1e6:.0f} um, "
                  f"tilt_x {math.degrees(res.uncertainty('tilt_x')):.3f} deg")
        print(f"  total chi2 = {study.chi2.sum():.1f} for {study.dof} dof (honest uncertainties: about the dof)")
    return 0

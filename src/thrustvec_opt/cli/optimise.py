"""``thrustvec optimise``: design optimisation of the geometry (CasADi NLP, IPOPT).

Lengths in mm, angles in degrees at this interface (the Python API is SI). Example::

    thrustvec optimise --free r=60:90 --free l1=120:160 --objective cone --json

Exit status 0 when IPOPT converged and the workspace solver verified the optimum, 1 when it
did not (the result is still printed), 2 on bad input (one-line message).
"""
from __future__ import annotations

import math

from ..optimise import FREE_PARAMETERS, OBJECTIVES, DesignSpaceError, optimise_design
from ..errors import InputError
from ..geometry import validate_geometry
from ..workspace import check_resolution
from . import add_constraint_options, limits_from_args, add_geometry_options, geometry_from_args, print_json

NAME = "optimise"
HELP = "optimise free geometry parameters for the inscribed cone or the reachable solid angle"


def parse_free(text: str) -> tuple[str, tuple[float, float]]:
    """Parse ``NAME=LOWER:UPPER`` (mm) into (name, (lower, upper)) in metres."""
    if "=" not in text:
        raise DesignSpaceError(f"--free expects NAME=LOWER:UPPER (mm), got {text!r}")
    name, spec = (x.strip() for x in text.split("=", 1))
    if name not in FREE_PARAMETERS:
        raise DesignSpaceError(f"unknown free parameter {name!r}; choose from {', '.join(FREE_PARAMETERS)}",
                               parameter=name)
    try:
        lo, hi = (float(x) for x in spec.split(":"))
    except ValueError:
        raise DesignSpaceError(f"bad bounds for {name}: {spec!r} (use LOWER:UPPER in mm)", parameter=name) from None
    return name, (lo / 1000.0, hi / 1000.0)


def _check_free_mm(free: dict, geom) -> None:
    """The bound checks of optimise_design, stated in mm and option names for the CLI user."""
    for name, (lo, hi) in free.items():
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise DesignSpaceError(f"--free {name}: bounds must be finite, got {lo * 1000:g}:{hi * 1000:g} mm",
                                   parameter=name)
        if not lo < hi:
            raise DesignSpaceError(f"--free {name}={lo * 1000:g}:{hi * 1000:g}: the lower bound must be below "
                                   f"the upper bound (mm)", parameter=name)
        for which, v in (("lower", lo), ("upper", hi)):
            validate_geometry({name: v}, label=lambda n, w=which: f"--free {n} {w} bound", unit="mm", scale=1000.0)
    # optimise_design starts from the base geometry with the free values clipped into their bounds
    start = {k: min(max(getattr(geom, k), lo), hi) for k, (lo, hi) in free.items()}
    fields = ("l1", "l2", "l3", "r", "R", "stroke_min", "stroke_max")
    validate_geometry({k: start.get(k, getattr(geom, k)) for k in fields},
                      label=lambda n: f"{n} (start value, clipped into --free {n})" if n in free else n,
                      unit="mm", scale=1000.0)


def configure(parser):
    parser.add_argument("--free", action="append", required=True, metavar="NAME=LOWER:UPPER",
                        help=f"free parameter and bounds in mm, e.g. r=60:90; repeat for more "
                             f"({', '.join(FREE_PARAMETERS)})")
    parser.add_argument("--objective", default="cone", choices=OBJECTIVES,
                        help="cone: inscribed cone (default); solid_angle: reachable solid angle")
    add_geometry_options(parser)
    add_constraint_options(parser)
    parser.add_argument("--alpha-step", type=float, default=5.0, metavar="DEG",
                        help="spacing of the initial precession set / solid-angle rays [deg] (default 5)")
    parser.add_argument("--resolution", type=float, default=0.1, metavar="DEG",
                        help="precession step of the verifying workspace boundary [deg] (default 0.1)")


def run(args) -> int:
    free = {}
    for text in args.free:
        name, bounds = parse_free(text)
        if name in free:
            raise DesignSpaceError(f"--free {name} given twice", parameter=name)
        free[name] = bounds
    limits = limits_from_args(args)
    if not 0.0 < args.resolution <= 10.0:
        raise InputError(f"--resolution must be in (0, 10] deg, got {args.resolution!r}")
    check_resolution(math.radians(args.resolution))
    geom = geometry_from_args(args)
    _check_free_mm(free, geom)
    res = optimise_design(free, objective=args.objective, geometry=geom, limits=limits,
                          alpha_step=math.radians(args.alpha_step), resolution=math.radians(args.resolution))
    s = res.summary()
    if args.json:
        print_json(s)
        return 0 if res.success else 1
    unit = "deg" if res.objective == "cone" else "sr"
    print(f"objective {res.objective}: {s[f'value_{unit}']:.6f} {unit} (start {s[f'start_value_{unit}']:.6f} {unit}), "
          f"verified by the workspace solver; NLP value {s[f'nlp_value_{unit}']:.6f} {unit}")
    print("optimal geometry [mm]: " + ", ".join(f"{k}={v:.4f}" for k, v in s["geometry_mm"].items()
                                                 if k in free or k in ("l1", "l2", "l3", "r", "R")))
    print(f"inscribed cone {s['inscribed_cone_deg']:.6f} deg at alpha = {s['inscribed_alpha_deg']:.3f} deg "
          f"({s['inscribed_active']}); solid angle {s['solid_angle_sr']:.5f} sr")
    print(f"IPOPT {res.status}, {res.iterations} iterations in the last of {res.rounds} round(s) "
          f"({res.total_iterations} in all); {len(res.alphas)} precession samples")
    print("active at the optimum (largest multiplier first):")
    for a in res.active[:12]:
        where = "" if math.isnan(a.alpha) else f" at alpha={math.degrees(a.alpha):.3f} deg, beta={math.degrees(a.beta):.3f} deg"
        print(f"  {a.name}{where} (multiplier {a.multiplier:.4g})")
    if len(res.active) > 12:
        print(f"  ... and {len(res.active) - 12} more (see --json)")
    if not res.success:
        print("WARNING: the optimisation did not verify (see ipopt status and gap)")
    return 0 if res.success else 1

"""``thrustvec optimise``: design optimisation of the geometry (CasADi NLP, IPOPT).

Lengths in mm, angles in degrees at this interface (the Python API is SI). Example::

    thrustvec optimise --free r=60:90 --free l1=120:160 --objective cone --json

Exit status 0 when IPOPT converged and the workspace solver verified the optimum, 1 when it
did not (the result is still printed), 2 on bad input (one-line message).
"""
from __future__ import annotations

import math

from ..optimise import FREE_PARAMETERS, OBJECTIVES, DesignSpaceError, optimise_design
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
        raise ValueError(f"--resolution must be in (0, 10] deg, got {args.resolution!r}")
    check_resolution(math.radians(args.resolution))
    res = optimise_design(free, objective=args.objective, geometry=geometry_from_args(args), limits=limits,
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

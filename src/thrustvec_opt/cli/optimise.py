"""``thrustvec optimise``: design optimisation of the geometry (CasADi NLP, IPOPT).

Lengths in mm, angles in degrees at this interface (the Python API is SI). Example::

    thrustvec optimise --free r=60:90 --free l1=120:160 --objective cone --json
    thrustvec optimise --free r=60:90 --free R=120:180 --starts 16 [--workers 2 | --scheduler ADDRESS]

Exit status 0 when IPOPT converged and the workspace solver verified the optimum (with
``--starts``: at least one start did), 1 when it did not (the result is still printed), 2 on
bad input (one-line message).
"""
from __future__ import annotations

import math

from ..analysis.workspace import check_resolution
from ..errors import InputError
from ..model.geometry import validate_geometry
from ..studies.multistart import PARAM_TOL, VALUE_TOL, optimise_multistart
from ..studies.optimise import ALPHA_STEP_RANGE, FREE_PARAMETERS, OBJECTIVES, DesignSpaceError, optimise_design
from . import add_constraint_options, add_geometry_options, geometry_from_args, limits_from_args, print_json
from .sweep import connect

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
    parser.add_argument("--starts", type=int, default=1, metavar="N",
                        help="multistart: N starts (the base geometry and a Latin hypercube over the bounds), "
                             "reporting the distinct local optima (default 1: one start)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the multistart's hypercube (default 0)")
    parser.add_argument("--workers", type=int, help="multistart: local processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="multistart on the Dask cluster of this scheduler (pip install 'thrustvec_opt[cluster]')")


def run(args) -> int:
    free = {}
    for text in args.free:
        name, bounds = parse_free(text)
        if name in free:
            raise DesignSpaceError(f"--free {name} given twice", parameter=name)
        free[name] = bounds
    limits = limits_from_args(args)
    lo, hi = (math.degrees(v) for v in ALPHA_STEP_RANGE)
    if not lo <= args.alpha_step <= hi:
        raise InputError(f"--alpha-step must be in [{lo:g}, {hi:g}] deg, got {args.alpha_step:g} deg")
    if not 0.0 < args.resolution <= 10.0:
        raise InputError(f"--resolution must be in (0, 10] deg, got {args.resolution:g} deg")
    check_resolution(math.radians(args.resolution))
    geom = geometry_from_args(args)
    _check_free_mm(free, geom)
    if not 1 <= args.starts <= 10_000:
        raise InputError(f"--starts must be in [1, 10000], got {args.starts}")
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.starts == 1 and (args.workers is not None or args.scheduler):
        raise InputError("--workers and --scheduler distribute the starts of --starts N (N > 1)")
    if args.workers is not None and args.scheduler:
        raise InputError("--workers and --scheduler exclude each other (the cluster has its own workers)")
    if args.starts > 1:
        return _multistart(args, free, geom, limits)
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
        where = ("" if math.isnan(a.alpha) else
                 f" at alpha={math.degrees(a.alpha):.3f} deg, beta={math.degrees(a.beta):.3f} deg")
        print(f"  {a.name}{where} (multiplier {a.multiplier:.4g})")
    if len(res.active) > 12:
        print(f"  ... and {len(res.active) - 12} more (see --json)")
    if not res.success:
        print("WARNING: the optimisation did not verify (see ipopt status and gap)")
    return 0 if res.success else 1


def _multistart(args, free, geom, limits) -> int:
    client = connect(args.scheduler) if args.scheduler else None
    try:
        ms = optimise_multistart(free, starts=args.starts, seed=args.seed, geometry=geom, limits=limits,
                                 objective=args.objective, alpha_step=math.radians(args.alpha_step),
                                 resolution=math.radians(args.resolution), max_workers=args.workers,
                                 executor=client.get_executor() if client is not None else None)
    finally:
        if client is not None:
            client.close()
    code = 0 if ms.optima else 1
    if args.json:
        print_json(ms.summary())
        return code
    angle = args.objective == "cone"
    unit = "deg" if angle else "sr"
    conv = math.degrees if angle else float
    tol = f"{math.degrees(VALUE_TOL):.2g} deg" if angle else f"{VALUE_TOL:g} sr"
    print(f"{len(ms.optima)} distinct local optim{'um' if len(ms.optima) == 1 else 'a'} from {args.starts} starts "
          f"(same optimum: objective within {tol} and every free parameter within {PARAM_TOL:g} of its bound "
          f"width), best first:")
    for k, opt in enumerate(ms.optima):
        r = opt.result
        params = ", ".join(f"{n}={1000 * getattr(r.geometry, n):.4f}" for n in free)
        print(f"  {k + 1}. {args.objective} {conv(r.value):.6f} {unit} at {params} mm; "
              f"reached from {len(opt.starts)} start(s) {list(opt.starts)}")
    for i, r in ms.unverified:
        print(f"  start {i}: not verified (IPOPT {r.status}, {args.objective} {conv(r.value):.6f} {unit})")
    for i, err in ms.failures:
        print(f"  start {i}: failed: {err}")
    if not ms.optima:
        print("WARNING: no start gave a verified optimum")
    return code

"""The geometry-independent planner library: its kernels as CasADi Functions, its C, its loading.

The kernels are CasADi functions of the closed-form kinematics (:mod:`thrustvec_opt.model.symbolic`)
with the geometry (l1, l2, l3, r, R) as an *input*, so one library serves every geometry and a
design sweep never waits for a compiler:

* :func:`jet_function` - the strokes and their first three derivatives along a chart curve
  (called by :func:`thrustvec_opt.native.jets.stroke_jets`);
* :func:`point_functions` - single-point inverse kinematics and the chart Jacobian (for
  :class:`thrustvec_opt.native.points.PointKernels`);
* :func:`jerk_node_functions` - the jerk stage's limit rows of one node with their derivatives
  (:mod:`thrustvec_opt.native.jerk`).

CasADi generates their C; the hand-written loops around them are ``csrc/tvn_glue.c`` (single
points, jets, node rows, the reachability passes of :mod:`thrustvec_opt.native.reachability`) and
``csrc/tvn_jerk.c`` (the jerk stage's interior point). The constants the C shares with Python
reach it in a generated header, ``tvn_config.h`` (:func:`config_header`). Everything is compiled
into one shared library by :func:`thrustvec_opt.native.toolchain.open_library` (cached on disk,
keyed by its sources, the compiler and its version, the flags, the platform and the CasADi and
package versions: a change of any rebuilds it) and called through ctypes. Without a compiler
:func:`planner_library` is None and the callers run the same algorithms in Python (the CasADi VM
for the jets and node rows, a Python loop for the passes): same results to rounding, slower;
``THRUSTVEC_CC=none`` forces that path, and the tests compare the two.
"""
from __future__ import annotations

import ctypes
import functools
import importlib.resources
import threading

import casadi as ca

from ..model.symbolic import FK_HALVINGS, axis_expressions, chart_axis, euler_axis
from .codegen import casadi_c_source  # the generator shared with thrustvec codegen
from .toolchain import open_library

__all__ = ["jet_function", "point_functions", "jerk_node_functions", "JET_ORDER", "JERK_NODE_ROWS", "JERK_FORCE_ROWS",
           "REACH_MAX_ROWS", "config_header", "planner_sources", "planner_library", "native_available"]

#: Highest stroke derivative delivered by :func:`~thrustvec_opt.native.jets.stroke_jets`.
JET_ORDER = 3
#: Limit rows of one node of the jerk stage (see :func:`jerk_node_functions`).
JERK_NODE_ROWS = 14
#: Rows per node of the jerk stage's NLP with the actuator-force rows (two more: f / f_max per axis).
JERK_FORCE_ROWS = 16
#: Most rows per step of the reachability passes (the fixed buffers of ``tvn_interval``).
REACH_MAX_ROWS = 19


@functools.lru_cache(maxsize=1)
def jet_function() -> ca.Function:
    """The CasADi Function of the stroke jets along a chart curve (built once, cached).

    ``jets(u, u1, u2, u3, p) -> (d, d1, d2, d3, margins)``: strokes [m] and their derivatives
    along a chart curve with jet (u, u', u'', u''') per unit of the curve parameter, for the
    geometry p = (l1, l2, l3, r, R) [m]; margins as in :mod:`thrustvec_opt.model.symbolic` [m^2].

    Returns
    -------
    casadi.Function
        Named ``tvn_jets``; inputs u, u1, u2, u3 (2x1, dimensionless per parameter unit^k) and
        p (5x1) [m]; outputs d, d1, d2, d3 (2x1) [m per parameter unit^k], margins (3x1) [m^2].
    """
    u = ca.SX.sym("u", 2)
    u1 = ca.SX.sym("u1", 2)
    u2 = ca.SX.sym("u2", 2)
    u3 = ca.SX.sym("u3", 2)
    p = ca.SX.sym("p", 5)
    t = ca.SX.sym("t")
    # the Taylor curve through u with the given derivatives: d^k/dt^k at t = 0 are the jets
    curve = u + u1 * t + u2 * (t**2 / 2) + u3 * (t**3 / 6)
    e = axis_expressions(*chart_axis(curve), [p[i] for i in range(5)])
    d0 = e["strokes"]
    d1 = ca.jacobian(d0, t)
    d2 = ca.jacobian(d1, t)
    d3 = ca.jacobian(d2, t)
    outs = [ca.substitute(x, t, 0) for x in (d0, d1, d2, d3, e["margins"])]
    return ca.Function("tvn_jets", [u, u1, u2, u3, p], outs, ["u", "u1", "u2", "u3", "p"],
                       ["d", "d1", "d2", "d3", "margins"], {"cse": True})


@functools.lru_cache(maxsize=1)
def point_functions() -> dict[str, ca.Function]:
    """Single-point kernels with the geometry p = (l1, l2, l3, r, R) [m] as an input (cached).

    Returns
    -------
    dict of str to casadi.Function
        ``tvn_ike(alpha, beta, p) -> (d, margins)`` (angles [rad]), ``tvn_ikc(u, p) -> (d,
        margins)``, ``tvn_jacc(u, p) -> dd/du`` (2x2) [m]; strokes d [m], margins [m^2].
    """
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p", 5)
    pl = [p[i] for i in range(5)]
    ee = axis_expressions(*euler_axis(a, b), pl)
    ec = axis_expressions(*chart_axis(u), pl)
    opts = {"cse": True}
    return {"tvn_ike": ca.Function("tvn_ike", [a, b, p], [ee["strokes"], ee["margins"]], opts),
            "tvn_ikc": ca.Function("tvn_ikc", [u, p], [ec["strokes"], ec["margins"]], opts),
            "tvn_jacc": ca.Function("tvn_jacc", [u, p], [ca.jacobian(ec["strokes"], u)], opts)}


def jerk_node_functions(forces: bool = False) -> dict[str, ca.Function]:
    """The limit rows of one node of the jerk stage's NLP and their derivatives (cached).

    The rows of :mod:`thrustvec_opt.planning.jerk` with midpoint limits, for one node k, in the
    NLP's scaled variables z = (S, SD, SDD, SG after, SG before, TT) (s / L, s_dot T1 / L,
    s_ddot T1^2 / L, the path jerk of the intervals after and before the node times T1^3 / L,
    T / T1) and the node's parameters q = (centre s_bar [rad], first, second and third stroke
    derivatives at the centre (2 each) [m/rad, m/rad^2, m/rad^3], v_max (2) [m/s], a_max (2)
    [m/s^2], j_max (2) [m/s^3], L [rad], T1 [s], N): per axis v, a, the jerk after and before
    the node, each over its limit; then per axis v, a, j at the middle of the interval after
    the node (with node k's Taylor model of the stroke derivatives about s_bar).

    Parameters
    ----------
    forces : bool
        Also the actuator-force rows (default False): q gains the force coefficients at the
        centre A, B, C, D (2 each: f = A s_ddot + B s_dot^2 + C s_dot + D [N]) and the node's
        f_max (2) [N], 26 in all, and g two rows, f / f_max per axis (:data:`JERK_FORCE_ROWS`).

    Returns
    -------
    dict of str to casadi.Function
        ``tvn_jnode(z, q, y) -> (g, dg/dz, d2(y.g)/dz2)`` with g the 14 rows (dimensionless),
        the 14 x 6 Jacobian and the 6 x 6 Hessian of y.g (dense, column-major);
        ``tvn_jnodeg(z, q) -> g``; with ``forces`` the same as ``tvn_jnodef`` / ``tvn_jnodefg``
        with 16 rows.
    """
    return _jerk_node_functions(bool(forces))


@functools.lru_cache(maxsize=2)
def _jerk_node_functions(forces: bool) -> dict[str, ca.Function]:
    rows = JERK_FORCE_ROWS if forces else JERK_NODE_ROWS
    z = ca.SX.sym("z", 6)
    q = ca.SX.sym("q", 26 if forces else 16)
    y = ca.SX.sym("y", rows)
    S, SD, SDD, SGa, SGb, TT = (z[i] for i in range(6))
    SB = q[0]
    J1, J2, J3, KV, KA, KJ = ((q[1 + 2 * i], q[2 + 2 * i]) for i in range(6))
    L, T1, N = q[13], q[14], q[15]
    s_, sd_, sdd_ = S * L, SD * (L / T1), SDD * (L / T1**2)
    sga, sgb = SGa * (L / T1**3), SGb * (L / T1**3)
    h = TT * T1 / N / 2
    ds = s_ - SB
    s_m = s_ + sd_ * h + sdd_ * h**2 / 2 + sga * h**3 / 6
    sd_m = sd_ + sdd_ * h + sga * h**2 / 2
    sdd_m = sdd_ + sga * h
    dm = s_m - SB
    node, mid = [], []
    for j in range(2):
        d3 = J3[j]
        d2 = J2[j] + d3 * ds
        d1 = J1[j] + J2[j] * ds + d3 * ds**2 / 2
        common = 3 * d2 * sd_ * sdd_ + d3 * sd_**3
        node += [d1 * sd_ / KV[j], (d1 * sdd_ + d2 * sd_**2) / KA[j],
                 (d1 * sga + common) / KJ[j], (d1 * sgb + common) / KJ[j]]
        d2m = J2[j] + d3 * dm
        d1m = J1[j] + J2[j] * dm + d3 * dm**2 / 2
        mid += [d1m * sd_m / KV[j], (d1m * sdd_m + d2m * sd_m**2) / KA[j],
                (d1m * sga + 3 * d2m * sd_m * sdd_m + d3 * sd_m**3) / KJ[j]]
    force = []
    if forces:
        # the coefficients at the centre, as the IPOPT instance's force rows (exact at
        # convergence, when the centres are the nodes)
        FA, FB, FC, FD, KF = ((q[16 + 2 * i], q[17 + 2 * i]) for i in range(5))
        force = [(FA[j] * sdd_ + FB[j] * sd_**2 + FC[j] * sd_ + FD[j]) / KF[j] for j in range(2)]
    g = ca.vertcat(*node, *mid, *force)
    opts = {"cse": True}
    suffix = "f" if forces else ""
    full = ca.Function(f"tvn_jnode{suffix}", [z, q, y],
                       [g, ca.densify(ca.jacobian(g, z)), ca.densify(ca.hessian(ca.dot(y, g), z)[0])], opts)
    return {f"tvn_jnode{suffix}": full, f"tvn_jnode{suffix}g": ca.Function(f"tvn_jnode{suffix}g", [z, q], [g], opts)}


def config_header() -> str:
    """The text of ``tvn_config.h``: the constants the library's C shares with Python.

    Returns
    -------
    str
        ``#define`` lines of ``TVN_FK_HALVINGS`` (:data:`~thrustvec_opt.model.symbolic.FK_HALVINGS`,
        step halvings per Newton iteration of the single-point forward kinematics),
        ``TVN_JERK_NODE_ROWS`` (:data:`JERK_NODE_ROWS`) and ``TVN_REACH_MAX_ROWS``
        (:data:`REACH_MAX_ROWS`); all dimensionless counts.
    """
    return ("/* tvn_config.h -- generated by thrustvec_opt.native.kernels from the Python constants. */\n"
            "#ifndef TVN_CONFIG_H\n#define TVN_CONFIG_H\n"
            f"#define TVN_FK_HALVINGS {int(FK_HALVINGS)}\n"
            f"#define TVN_JERK_NODE_ROWS {int(JERK_NODE_ROWS)}\n"
            f"#define TVN_REACH_MAX_ROWS {int(REACH_MAX_ROWS)}\n"
            "#endif\n")


def planner_sources() -> dict[str, str]:
    """The C sources of the planner library, by file name (generating them takes about a second).

    Returns
    -------
    dict of str to str
        ``tvn_kin.c`` / ``tvn_kin.h`` (CasADi's C of the three kernel families), ``tvn_config.h``
        (:func:`config_header`), ``tvn_glue.c``, ``tvn_jerk.c`` and ``tvn_jerk_f.c`` (its variant with
        the force rows) (``csrc/`` of this package).
    """
    src, hdr = casadi_c_source({"tvn_jets": jet_function(), **point_functions(), **jerk_node_functions(),
                                **jerk_node_functions(forces=True)}, "tvn_kin")
    csrc = importlib.resources.files("thrustvec_opt.native") / "csrc"
    return {"tvn_kin.c": src, "tvn_kin.h": hdr, "tvn_config.h": config_header(),
            "tvn_glue.c": (csrc / "tvn_glue.c").read_text(), "tvn_jerk.c": (csrc / "tvn_jerk.c").read_text(),
            "tvn_jerk_f.c": (csrc / "tvn_jerk_f.c").read_text()}


def _declare(lib: ctypes.CDLL) -> None:
    vp, i64, dbl = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.tvn_batch_jets.argtypes = [vp, vp, vp, vp, vp, i64, vp]
    lib.tvn_batch_jets.restype = None
    lib.tvn_reach.argtypes = [i64, ctypes.c_int, vp, vp, vp, vp, vp, dbl, dbl, dbl, vp, vp, vp]
    lib.tvn_reach.restype = i64
    lib.tvn_ik_euler.argtypes = [dbl, dbl, vp, vp, vp]
    lib.tvn_ik_euler.restype = ctypes.c_int
    lib.tvn_fk.argtypes = [vp, vp, dbl, ctypes.c_int, vp, vp, vp, vp]
    lib.tvn_fk.restype = ctypes.c_int
    lib.tvn_fk_halvings.argtypes = []
    lib.tvn_fk_halvings.restype = ctypes.c_int
    lib.tvn_batch_jnode.argtypes = [vp, vp, vp, i64, vp, vp, vp]
    lib.tvn_batch_jnode.restype = None
    lib.tvn_batch_jnode_g.argtypes = [vp, vp, i64, vp]
    lib.tvn_batch_jnode_g.restype = None
    lib.tvn_jerk_ipm.argtypes = [i64, vp, vp, vp, vp, vp, vp, vp, vp, vp]
    lib.tvn_jerk_ipm.restype = ctypes.c_int
    lib.tvn_jerk_ipm_f.argtypes = [i64, vp, vp, vp, vp, vp, vp, vp, vp, vp]
    lib.tvn_jerk_ipm_f.restype = ctypes.c_int
    lib.tvn_profile_sample.argtypes = [vp, vp, vp, vp, vp, i64, i64, i64, dbl, dbl, ctypes.c_int, vp, vp, vp, vp, vp]
    lib.tvn_profile_sample.restype = None
    lib.tvn_dense_ratios.argtypes = [vp, vp, vp, vp, vp, vp, vp, vp, vp, i64, i64, vp, vp]
    lib.tvn_dense_ratios.restype = None
    lib.tvn_witness.argtypes = [vp, vp, vp, i64, vp, vp, dbl, vp]
    lib.tvn_witness.restype = None


_lib = None
_lib_lock = threading.Lock()


def planner_library() -> ctypes.CDLL | None:
    """The loaded planner library, or None without one.

    Built (or found in the cache) and loaded on the first call; later calls return the same
    object. None when there is no C compiler or the build or the cache failed: the process's
    one :class:`~thrustvec_opt.errors.CompiledFallbackWarning` says which, and the answer stays
    None for the process.

    Returns
    -------
    ctypes.CDLL or None
        The library with its ctypes signatures declared (``tvn_batch_jets``, ``tvn_reach``,
        ``tvn_ik_euler``, ``tvn_fk``, ``tvn_fk_halvings``, ``tvn_batch_jnode``,
        ``tvn_batch_jnode_g``, ``tvn_jerk_ipm``, ``tvn_jerk_ipm_f``, ``tvn_profile_sample``,
        ``tvn_dense_ratios``, ``tvn_witness``; see ``csrc/tvn_glue.c`` and ``csrc/tvn_jerk.c``).
    """
    global _lib
    if _lib is not None:
        return _lib or None
    with _lib_lock:
        if _lib is None:
            opened = open_library("thrustvec_native", planner_sources, _declare, what="the planner kernels")
            _lib = False if opened is None else opened[0]
        return _lib or None


def native_available() -> bool:
    """True when the compiled kernels are in use (else the Python fallbacks run).

    Returns
    -------
    bool
        Whether the shared library is built (or found in the cache) and loaded; the first call
        may compile it.
    """
    return planner_library() is not None

"""The fixed-step RK4 roll of the 13-state vehicle model: compiled C, or the CasADi VM.

One classical RK4 step of :func:`~thrustvec_opt.vehicle.system.auv_system` (the inputs at t,
t + h/2, t + h; the step h an input, so one library serves dt and the dt/2 check) goes through
CasADi's C generator (``tvv_rk4.c``); the loop over the steps is
``native/csrc/tvv_roll.c``, whose work sizes come from ``tvv_roll_sizes.h``, written next to it
at build time. Every number of the vehicle, its thruster and fins is a literal of the generated
code, so a library is one (vehicle, thruster, fins): the cache key of
:func:`thrustvec_opt.native.toolchain.open_library` holds the generated source and the three
objects' ``repr``. It is built once per machine (about 1 s: 3300 operations per step), then
loaded from the disk cache (about 0.05 s: generating the source for the key) and kept for the
process.

Without a compiler (``THRUSTVEC_CC=none``, or one that fails: the process's one
:class:`~thrustvec_opt.errors.CompiledFallbackWarning`) the same step Function is rolled by
``mapaccum`` in the CasADi virtual machine: the same operations in the same order, so the same
numbers (measured bit-identical; the tests hold them to 1e-12 relative), about 15x slower.
Both roll in chunks of :data:`CHUNK_STEPS` steps and act on a Ctrl-C between chunks.
"""
from __future__ import annotations

import ctypes
import importlib.resources
import threading
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import BackendError
from ..native.codegen import casadi_c_source
from ..native.toolchain import cache_directory, find_compiler, open_library
from ..util.interrupt import call_solver, checkpoint
from .fins import Fins
from .hull import Vehicle
from .system import auv_system
from .thruster import Thruster

__all__ = ["CHUNK_STEPS", "step_function", "thrust_function", "roll_sources", "roll_library", "roll",
           "thrust_samples"]

#: Steps per call of the roll (a Ctrl-C is acted on between calls).
CHUNK_STEPS = 2000

_SIZES = (("SZ_ARG", "sz_arg"), ("SZ_RES", "sz_res"), ("SZ_IW", "sz_iw"), ("SZ_W", "sz_w"))
_lock = threading.Lock()
_libraries: dict = {}


@lru_cache(maxsize=32)
def step_function(vehicle: Vehicle, thruster: Thruster, fins: Fins | None) -> ca.Function:
    """``rk4_step(x[13], w0[7], w1[7], w2[7], v_c[3], h) -> x_next[13]`` (SX, cached).

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.
    fins : Fins or None
        Rudder and stern planes (None: none).

    Returns
    -------
    casadi.Function
        One classical RK4 step of length h [s]; ``w0``, ``w1``, ``w2`` are the inputs at t,
        t + h/2 and t + h: chart point (2), chart rate (2), shaft acceleration, fins (2).
    """
    system = auv_system(vehicle, thruster, fins)
    x = ca.SX.sym("x", 13)
    w0, w1, w2 = ca.SX.sym("w0", 7), ca.SX.sym("w1", 7), ca.SX.sym("w2", 7)
    vc, h = ca.SX.sym("v_c", 3), ca.SX.sym("h")

    def f(xx, w):
        return system(xx, w[0:2], w[2:4], w[4], w[5:7], vc)

    k1 = f(x, w0)
    k2 = f(x + 0.5 * h * k1, w1)
    k3 = f(x + 0.5 * h * k2, w1)
    k4 = f(x + h * k3, w2)
    xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4_step", [x, w0, w1, w2, vc, h], [xn], ["x", "w0", "w1", "w2", "v_c", "h"], ["x_next"])


@lru_cache(maxsize=32)
def thrust_function(vehicle: Vehicle, thruster: Thruster) -> ca.Function:
    """``rk4_thrust(x[13], u_chart[2], v_c[3]) -> thrust[3]``: the propeller's thrust vector T a
    in the body frame [N] of a state, chart point and current (SX, cached).

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.

    Returns
    -------
    casadi.Function
        :attr:`Thruster.thrust` at the velocity relative to the water
        (:attr:`Vehicle.relative_velocity`), times :meth:`Thruster.axis_body`.
    """
    x, uc, vc = ca.SX.sym("x", 13), ca.SX.sym("u_chart", 2), ca.SX.sym("v_c", 3)
    a = thruster.axis_body(uc)
    T = thruster.thrust(vehicle.relative_velocity(x[:12], vc), x[12], a)[0]
    return ca.Function("rk4_thrust", [x, uc, vc], [T * a], ["x", "u_chart", "v_c"], ["thrust"])


def roll_sources(vehicle: Vehicle, thruster: Thruster, fins: Fins | None) -> dict[str, str]:
    """The C sources of the roll library of one vehicle.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.
    fins : Fins or None
        Rudder and stern planes (None: none).
        Their numbers are baked into the code.

    Returns
    -------
    dict of str to str
        File name -> text: ``tvv_rk4.c`` and ``tvv_rk4.h`` (CasADi's code of
        :func:`step_function` and :func:`thrust_function` as ``tvv_rk4_step`` and
        ``tvv_rk4_thrust``), ``tvv_roll_sizes.h`` (their largest work sizes) and ``tvv_roll.c``
        (the loops, the packaged ``native/csrc/tvv_roll.c``).
    """
    kernels = {"tvv_rk4_step": step_function(vehicle, thruster, fins),
               "tvv_rk4_thrust": thrust_function(vehicle, thruster)}
    src, hdr = casadi_c_source(kernels, "tvv_rk4")
    sizes = "".join(f"#define {macro} {max(max(getattr(f, m)() for f in kernels.values()), 1)}\n"
                    for macro, m in _SIZES)
    loop = (importlib.resources.files("thrustvec_opt.native") / "csrc" / "tvv_roll.c").read_text()
    return {"tvv_rk4.c": src, "tvv_rk4.h": hdr,
            "tvv_roll_sizes.h": f"/* Work sizes of tvv_rk4_step, for tvv_roll.c. */\n{sizes}", "tvv_roll.c": loop}


def _declare(lib: ctypes.CDLL) -> None:
    vp = ctypes.c_void_p
    lib.tvv_roll.argtypes = [vp, vp, vp, ctypes.c_double, ctypes.c_int64, vp]
    lib.tvv_roll.restype = ctypes.c_int64
    lib.tvv_thrust.argtypes = [vp, vp, vp, ctypes.c_int64, vp]
    lib.tvv_thrust.restype = ctypes.c_int64


def roll_library(vehicle: Vehicle, thruster: Thruster, fins: Fins | None, *, compiler: str | None = None,
                 cache_dir=None) -> ctypes.CDLL | None:
    """The compiled roll of one vehicle, cached on disk and in the process.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.
    fins : Fins or None
        Rudder and stern planes (None: none).
    compiler : str, optional
        Default :func:`~thrustvec_opt.native.toolchain.find_compiler` (``THRUSTVEC_CC=none``:
        no compiler).
    cache_dir : path, optional
        Default :func:`~thrustvec_opt.native.toolchain.cache_directory`.

    Returns
    -------
    ctypes.CDLL or None
        The library with ``tvv_roll`` declared, or None without one (no compiler, or it
        failed: the process's one fallback warning says which).
    """
    compiler = compiler if compiler is not None else find_compiler()
    cache = str(cache_dir if cache_dir is not None else cache_directory())
    key = (vehicle, thruster, fins, compiler, cache)
    if key in _libraries:  # without the lock: a dict read is atomic, and the common case
        return _libraries[key]
    with _lock:
        if key not in _libraries:
            # without a compiler open_library warns and returns None before asking for sources
            opened = open_library("thrustvec_rk4", lambda: roll_sources(vehicle, thruster, fins), _declare,
                                  what="the vehicle's RK4 roll", compiler=compiler, cache_dir=cache,
                                  parts=(repr(vehicle), repr(thruster), repr(fins)))
            _libraries[key] = None if opened is None else opened[0]
        return _libraries[key]


@lru_cache(maxsize=32)
def _vm_roll(step: ca.Function, steps: int) -> ca.Function:
    return step.mapaccum("rk4_roll", steps)


def roll(vehicle: Vehicle, thruster: Thruster, fins: Fins | None, h: float, x0, W, vc, *,
         library: ctypes.CDLL | None | bool = True) -> np.ndarray:
    """Integrate from ``x0`` with the stage inputs ``W``; nothing is checked here.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.
    fins : Fins or None
        Rudder and stern planes (None: none).
    h : float
        Step [s].
    x0 : array_like (13,)
        Start state.
    W : ndarray (3, steps, 7)
        Inputs at t, t + h/2, t + h of every step (see :func:`step_function`).
    vc : array_like (3,)
        Ocean current (NED) [m/s].
    library : ctypes.CDLL, None or True
        True (default): :func:`roll_library` (the VM when it is None); None: the CasADi VM;
        or a library of :func:`roll_library`.

    Returns
    -------
    numpy.ndarray (steps + 1, 13)
        x0 and the state after every step.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C (between chunks of :data:`CHUNK_STEPS` steps).
    BackendError
        If the compiled step reports a failure (it has no failing operation).
    """
    lib = roll_library(vehicle, thruster, fins) if library is True else library
    steps = W.shape[1]
    X = np.empty((steps + 1, 13))
    X[0] = x0
    if lib is not None:
        Ws = np.ascontiguousarray(np.transpose(W, (1, 0, 2)), dtype=np.float64)   # (steps, 3, 7)
        v = np.ascontiguousarray(vc, dtype=np.float64)
        for start in range(0, steps, CHUNK_STEPS):
            k = min(CHUNK_STEPS, steps - start)
            bad = lib.tvv_roll(X[start].ctypes.data, Ws[start].ctypes.data, v.ctypes.data, float(h), k,
                               X[start + 1].ctypes.data)
            if bad >= 0:  # CasADi's generated step has no failing operation; kept as a guard
                raise BackendError(f"the compiled RK4 step failed at step {start + bad}")
            checkpoint()
        return X
    step = step_function(vehicle, thruster, fins)
    x = ca.DM(X[0])
    for start in range(0, steps, CHUNK_STEPS):
        k = min(CHUNK_STEPS, steps - start)
        sl = slice(start, start + k)
        res = call_solver(_vm_roll(step, k), x=x, w0=ca.DM(W[0, sl].T), w1=ca.DM(W[1, sl].T),
                          w2=ca.DM(W[2, sl].T), v_c=ca.repmat(ca.DM(vc), 1, k), h=ca.repmat(float(h), 1, k))
        checkpoint()
        Xk = np.asarray(res["x_next"], float)
        X[start + 1:start + 1 + k] = Xk.T
        x = ca.DM(Xk[:, -1])
    return X


def thrust_samples(vehicle: Vehicle, thruster: Thruster, X, U, vc, *,
                   library: ctypes.CDLL | None | bool = True) -> np.ndarray:
    """:func:`thrust_function` at every sample; nothing is checked here.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    thruster : Thruster
        The vectored propeller and its mounting.
    X : ndarray (N, 13)
        States.
    U : ndarray (N, 2)
        Chart points.
    vc : array_like (3,)
        Ocean current (NED) [m/s].
    library : ctypes.CDLL, None or True
        As in :func:`roll` (the library of any fins of this vehicle and thruster serves).

    Returns
    -------
    numpy.ndarray (N, 3)
        Thrust vectors T a in the body frame [N].

    Raises
    ------
    BackendError
        If the compiled function reports a failure (it has no failing operation).
    """
    lib = roll_library(vehicle, thruster, None) if library is True else library
    n = X.shape[0]
    if lib is not None:
        out = np.empty((n, 3))
        Xc, Uc = (np.ascontiguousarray(a, dtype=np.float64) for a in (X, U))
        v = np.ascontiguousarray(vc, dtype=np.float64)
        if lib.tvv_thrust(Xc.ctypes.data, Uc.ctypes.data, v.ctypes.data, n, out.ctypes.data) >= 0:
            raise BackendError("the compiled thrust function failed")
        return out
    out = thrust_function(vehicle, thruster).map(n)(X.T, U.T, ca.repmat(ca.DM(vc), 1, n))
    return np.asarray(out, float).T

"""Simulation of the vehicle driven by the device's commanded strokes (fixed-step RK4).

The strokes (d2, d3) -- the very setpoints an export sends -- go through the mechanism's
forward kinematics (batched, on the home side of every singularity) to the chart point u, and
through the exact stroke Jacobian to the chart rate u_dot = (dd/du)^-1 d_dot; the thruster maps
them to its body axis and rate (:mod:`.thruster`). The shaft speed follows a constant rpm
command at the thruster's rate limit ``ndot_max`` (a linear ramp from the initial rpm), or a
given rpm profile.

The integrator is the classical RK4 with the inputs evaluated at the stage times (t, t + h/2,
t + h), one step rolled over chunks of steps by :mod:`.rk4`: compiled C (CasADi's generator, one
cached library per vehicle), else the CasADi VM with the same numbers (a Ctrl-C stops the run
between chunks). ``check_step=True`` repeats the run at h/2 and reports the largest
difference of the 12 vehicle states at the common times as ``step_error`` (RK4's error falls
16-fold per halving, so this is about 16/15 of the error of the h/2 run and an upper bound for
it); the run raises when it exceeds ``step_tol``.
"""
from __future__ import annotations

import io
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, InputError, InputTypeError, ShapeError
from ..kinematics.mechanism import mechanism_of
from ..planning.trajectory import Trajectory
from ..util.fileio import atomic_write_bytes, atomic_write_csv
from ..util.resources import check_memory
from .checks import number
from .fins import Fins
from .hull import Vehicle
from .rk4 import CHUNK_STEPS, roll, roll_library, thrust_samples
from .thruster import Thruster

__all__ = ["simulate", "VehicleRun", "STEP_TOLERANCE", "CHUNK_STEPS"]

#: Default largest allowed step-halving difference of the vehicle states (m, rad, m/s, rad/s).
STEP_TOLERANCE = 1e-3
#: Planned memory per RK4 step [bytes]: inputs at 3 stage times, states, FK work arrays.
_BYTES_PER_STEP = 8 * (3 * 10 + 2 * 13 + 40)


@dataclass(frozen=True)
class VehicleRun:
    """A simulated run, sampled at the integration step (SI units, angles in radians).

    Parameters
    ----------
    t : ndarray (N,)
        Times [s], t[0] = 0.
    eta : ndarray (N, 6)
        x, y, z [m, NED], phi, theta, psi [rad, ZYX].
    nu : ndarray (N, 6)
        u, v, w [m/s], p, q, r [rad/s], body frame (velocity over ground).
    rpm : ndarray (N,)
        Shaft speed [rev/min].
    thrust : ndarray (N, 3)
        The propeller's thrust vector T a in the body frame [N] (the hull feels (1 - t) T a).
    strokes : ndarray (N, 2)
        Commanded strokes (d2, d3) [m].
    chart : ndarray (N, 2)
        Chart point u = (n_x, n_y) of the strokes (forward kinematics).
    step_error : float
        Largest state difference to the run at dt/2 (m, rad, m/s, rad/s), NaN when not checked.
    dt : float
        Integration step [s].
    current : tuple
        Ocean current (NED) [m/s].
    notes : tuple of str
        How the run was made.
    """

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    rpm: np.ndarray
    thrust: np.ndarray
    strokes: np.ndarray
    chart: np.ndarray
    step_error: float
    dt: float
    current: tuple = (0.0, 0.0, 0.0)
    notes: tuple = field(default_factory=tuple)

    COLUMNS = ("t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "rpm",
               "thrust_x", "thrust_y", "thrust_z", "d2", "d3", "n_x", "n_y")
    UNITS = ("s", "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
             "rev/min", "N", "N", "N", "m", "m", "1", "1")

    @property
    def duration(self) -> float:
        """t[-1] [s]."""
        return float(self.t[-1])

    def table(self) -> np.ndarray:
        """All columns as one array.

        Returns
        -------
        numpy.ndarray (N, 21)
            The columns of :attr:`COLUMNS`, units :attr:`UNITS`.
        """
        return np.column_stack([self.t, self.eta, self.nu, self.rpm, self.thrust, self.strokes, self.chart])

    def summary(self) -> dict:
        """The run's figures as plain floats.

        Returns
        -------
        dict
            ``duration`` [s], ``distance`` over ground [m], final ``speed`` [m/s],
            ``heading_change`` [rad], ``depth_change`` [m], ``step_error``, ``dt`` [s].
        """
        d = np.linalg.norm(np.diff(self.eta[:, :3], axis=0), axis=1).sum()
        return {"duration": self.duration, "distance": float(d), "speed": float(np.linalg.norm(self.nu[-1, :3])),
                "heading_change": float(self.eta[-1, 5] - self.eta[0, 5]),
                "depth_change": float(self.eta[-1, 2] - self.eta[0, 2]), "step_error": float(self.step_error),
                "dt": self.dt}

    def to_csv(self, path):
        """Write the run as CSV atomically (``# column [unit]`` comments, then header and rows).

        Parameters
        ----------
        path : str or pathlib.Path
            Target file.

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        OutputPathError
            If ``path`` cannot be written.
        """
        comments = [f"vehicle run: dt = {self.dt:g} s, step_error = {self.step_error:.3g}, "
                    f"current = {list(self.current)} m/s (NED)",
                    "units: " + ", ".join(f"{c} [{u}]" for c, u in zip(self.COLUMNS, self.UNITS, strict=True))]
        rows = ([repr(float(v)) for v in row] for row in self.table())
        return atomic_write_csv(path, self.COLUMNS, rows, comments=comments)

    def to_npz(self, path):
        """Write the run as a NumPy ``.npz`` atomically (one array per attribute).

        Parameters
        ----------
        path : str or pathlib.Path
            Target file.

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        OutputPathError
            If ``path`` cannot be written.
        """
        buf = io.BytesIO()
        np.savez(buf, t=self.t, eta=self.eta, nu=self.nu, rpm=self.rpm, thrust=self.thrust, strokes=self.strokes,
                 chart=self.chart, step_error=self.step_error, dt=self.dt, current=np.asarray(self.current),
                 notes=np.asarray(self.notes, dtype=str))
        return atomic_write_bytes(path, buf.getvalue())


# ----------------------------------------------------------------------------- commands
def _stroke_sampler(commands):
    """(times -> strokes (M, 2), times -> stroke rates (M, 2), description)."""
    if isinstance(commands, Trajectory):
        tt = np.asarray(commands.time, float)
        d, v = np.asarray(commands.strokes, float), np.asarray(commands.velocity, float)

        def hermite(times, rate: bool):
            # cubic Hermite on the emitted samples and their velocity column: C^1, the
            # trajectory's own derivative; held at the last sample after the end
            t = np.clip(times, tt[0], tt[-1])
            i = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2)
            h = tt[i + 1] - tt[i]
            s = ((t - tt[i]) / h)[:, None]
            p0, p1, m0, m1 = d[i], d[i + 1], v[i] * h[:, None], v[i + 1] * h[:, None]
            if not rate:
                return ((2 * s**3 - 3 * s**2 + 1) * p0 + (s**3 - 2 * s**2 + s) * m0
                        + (-2 * s**3 + 3 * s**2) * p1 + (s**3 - s**2) * m1)
            dv = ((6 * s**2 - 6 * s) * p0 + (3 * s**2 - 4 * s + 1) * m0 + (-6 * s**2 + 6 * s) * p1
                  + (3 * s**2 - 2 * s) * m1) / h[:, None]
            return np.where((times > tt[-1])[:, None], 0.0, dv)

        return (lambda t: hermite(t, False)), (lambda t: hermite(t, True)), f"trajectory of {len(tt)} samples"
    if callable(commands):
        def strokes(t):
            out = np.asarray(commands(t), float)
            if out.shape != (len(t), 2):
                raise ShapeError(f"commands(t) must return strokes of shape ({len(t)}, 2) for {len(t)} times, "
                                 f"got {out.shape}")
            if not np.all(np.isfinite(out)):
                raise InputError("commands(t) returned non-finite strokes")
            return out

        def rates(t):
            # central differences: the callable gives no derivative; h small against any
            # actuator motion time, large against round-off of strokes ~0.1 m
            h = 1e-5
            return (strokes(t + h) - strokes(t - h)) / (2 * h)

        return strokes, rates, "callable"
    try:
        arr = np.asarray(commands, float)
    except (TypeError, ValueError):
        raise InputTypeError(f"commands must be a Trajectory, a callable t -> strokes or a stroke pair, "
                             f"got {type(commands).__name__}") from None
    if arr.shape != (2,):
        raise ShapeError(f"constant commands must be one stroke pair (d2, d3) of shape (2,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"commands must be finite strokes, got {arr.tolist()}")
    return ((lambda t: np.broadcast_to(arr, (len(t), 2)).copy()), (lambda t: np.zeros((len(t), 2))),
            f"constant strokes ({arr[0]:.6g}, {arr[1]:.6g}) m")


def _charts(mech, strokes, rates):
    """Chart points and rates of stroke samples (forward kinematics, exact Jacobian)."""
    strokes = np.ascontiguousarray(strokes, dtype=np.float64)
    if np.all(strokes == strokes[0]):   # constant commands: one forward kinematics, no rates
        uniq, inverse = strokes[:1], np.zeros(len(strokes), dtype=np.intp)
    else:
        # the rows as complex numbers: a 1-D sort, several times faster than np.unique(axis=0)
        keys, inverse = np.unique(strokes.view(np.complex128).reshape(-1), return_inverse=True)
        uniq, inverse = np.column_stack([keys.real, keys.imag]), np.asarray(inverse).reshape(-1)
    uu = np.asarray(mech.forward(uniq).chart, float)
    u = uu[inverse]
    if not np.any(rates):
        return u, np.zeros_like(u)
    J = mech.jacobian_chart(uu)[inverse]
    ud = np.linalg.solve(J, rates[..., None])[..., 0]
    return u, ud


def _rpm_profile(n0: float, target: float, rate: float):
    """Continuous rate-limited ramp n(t) [rev/s] from n0 to target."""
    span = abs(target - n0) / rate
    sgn = math.copysign(1.0, target - n0)

    def n(t):
        return n0 + sgn * rate * np.minimum(t, span)

    return n


def simulate(vehicle: Vehicle, device, commands, duration: float, *, thruster: Thruster | None = None,
             current=(0.0, 0.0, 0.0), dt: float = 0.01, rpm: float | None = None, fins=None, x0=None,
             check_step: bool = True, step_tol: float = STEP_TOLERANCE) -> VehicleRun:
    """Simulate ``vehicle`` steered by ``device`` driven with the commanded strokes.

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    device : Mechanism or Geometry
        The vectoring mechanism (its forward kinematics and exact Jacobian map strokes to the
        chart).
    commands : Trajectory, callable or array_like (2,)
        The strokes (d2, d3) [m]: a planned :class:`~thrustvec_opt.planning.Trajectory` (cubic
        Hermite between its samples with its velocity column, held after its end), a callable
        ``t -> strokes`` (times (M,) [s] -> (M, 2) [m]; rates by central differences) or one
        constant stroke pair.
    duration : float
        Simulated time [s] (> 0).
    thruster : Thruster, optional
        Default :meth:`Thruster.for_vehicle`.
    current : array_like (3,)
        Constant ocean current (north, east, down) [m/s].
    dt : float
        RK4 step [s] (default 0.01); ``duration`` is rounded up to whole steps.
    rpm : float or callable, optional
        Constant shaft speed command [rev/min], |rpm| <= n_max (default n_max); reached from the
        initial rpm at the rate limit ``ndot_max``. Or a shaft speed profile: a callable
        ``t -> rpm`` (times (M,) [s] -> (M,) [rev/min], continuous), followed exactly (the
        RK4 steps integrate its mean rate over each step); it must stay within +-n_max and its
        rate within ``ndot_max`` (checked on the run's quarter-step grid), and the initial shaft
        speed is its value at t = 0.
    fins : array_like (2,), optional
        Constant (rudder, stern plane) deflections [rad], within +-``Fins.max_deflection``
        (the remus100.m fins of the vehicle); None: no fins.
    x0 : array_like (12,) or (13,), optional
        Initial state (see :attr:`Vehicle.dynamics`; 13th entry the shaft speed [rev/s]);
        default at rest at the origin with the shaft at the rpm command.
    check_step : bool
        Repeat at dt/2 and store the largest difference as ``step_error`` (default True).
    step_tol : float
        Largest accepted ``step_error`` (m, rad, m/s, rad/s; default :data:`STEP_TOLERANCE`).

    Returns
    -------
    VehicleRun
        Samples at every step.

    Raises
    ------
    InputError, InputTypeError, ShapeError
        Bad arguments (names the value and the limit).
    WorkspaceError
        A commanded stroke pair that the device cannot reach.
    ResourceLimitError
        A run too large for the available memory (says what would fit).
    ConvergenceError
        ``step_error`` above ``step_tol`` (carries it as ``residual``): take a smaller dt.
    KeyboardInterrupt
        On Ctrl-C (acted on between chunks of :data:`CHUNK_STEPS` steps).
    """
    if not isinstance(vehicle, Vehicle):
        raise InputTypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    mech = mechanism_of(device)
    thruster = Thruster.for_vehicle(vehicle) if thruster is None else thruster
    if not isinstance(thruster, Thruster):
        raise InputTypeError(f"thruster must be a Thruster, got {type(thruster).__name__}")
    duration = number("simulate", "duration", duration, positive=True)
    dt = number("simulate", "dt", dt, positive=True)
    step_tol = number("simulate", "step_tol", step_tol, positive=True)
    vc = np.asarray(current, float) if not isinstance(current, (str, bytes)) else None
    if vc is None or vc.shape != (3,) or not np.all(np.isfinite(vc)):
        raise InputError(f"current must be a finite (north, east, down) vector [m/s], got {current!r}")
    steps = math.ceil(duration / dt - 1e-9)
    factor = 3 if check_step else 1
    check_memory(steps * factor * _BYTES_PER_STEP, f"simulating {duration:g} s at dt = {dt:g} s ({steps} steps)",
                 lambda budget: f"at most {int(budget // (factor * _BYTES_PER_STEP))} steps (a larger dt or "
                                f"a shorter run)")
    n_max = thruster.n_max
    profile = rpm if callable(rpm) else None
    if profile is not None:
        n0 = np.asarray(profile(np.zeros(1)), float).reshape(-1)
        if n0.shape != (1,) or not np.isfinite(n0[0]):
            raise InputError("rpm profile must map times (M,) [s] to finite rpm (M,) [rev/min]")
        target = float(n0[0]) / 60.0
    else:
        target = n_max if rpm is None else number("simulate", "rpm", rpm) / 60.0
    if abs(target) > n_max * (1 + 1e-12):
        raise InputError(f"rpm = {target * 60:g} rev/min exceeds n_max = {n_max * 60:g} rev/min")
    if x0 is None:
        x0 = np.zeros(13)
        x0[12] = target
    else:
        x0 = np.asarray(x0, float)
        if x0.shape == (12,):
            x0 = np.append(x0, target)
        if x0.shape != (13,):
            raise ShapeError(f"x0 must have shape (12,) or (13,), got {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise InputError("x0 must be finite")
        if abs(x0[12]) > n_max * (1 + 1e-12):
            raise InputError(f"x0 shaft speed {x0[12] * 60:g} rev/min exceeds n_max = {n_max * 60:g} rev/min")
    fin_model, fin_cmd = None, np.zeros(2)
    if fins is not None:
        fin_model = Fins.for_vehicle(vehicle)
        fin_cmd = np.asarray(fins, float)
        if fin_cmd.shape != (2,) or not np.all(np.isfinite(fin_cmd)):
            raise ShapeError(f"fins must be (rudder, stern plane) [rad], got {fins!r}")
        if np.max(np.abs(fin_cmd)) > fin_model.max_deflection:
            raise InputError(f"fin deflection {math.degrees(float(np.max(np.abs(fin_cmd)))):.4g} deg exceeds "
                             f"+-{math.degrees(fin_model.max_deflection):.4g} deg")
    d_of, dd_of, what = _stroke_sampler(commands)
    if profile is None:
        n_of = _rpm_profile(float(x0[12]), target, thruster.ndot_max)
    else:
        if abs(float(x0[12]) - target) > 1e-9 * max(n_max, 1.0):
            raise InputError(f"x0 shaft speed {x0[12] * 60:g} rev/min differs from the rpm profile's "
                             f"{target * 60:g} rev/min at t = 0")

        def n_of(t):
            return np.asarray(profile(np.asarray(t, float)), float).reshape(np.shape(t)) / 60.0

    # every stage time of the run at dt (and at dt/2): the quarter-step grid holds them all
    sub = 4 if check_step else 2
    tq = np.arange(steps * sub + 1) * (dt / sub)
    d_all = d_of(tq)
    u_all, ud_all = _charts(mech, d_all, dd_of(tq))
    n_all = n_of(tq)
    if profile is not None:
        if not np.all(np.isfinite(n_all)) or np.max(np.abs(n_all)) > n_max * (1 + 1e-9):
            bad = float(np.nanmax(np.abs(n_all))) if np.any(np.isfinite(n_all)) else float("nan")
            raise InputError(f"the rpm profile reaches {bad * 60:g} rev/min, beyond n_max = {n_max * 60:g} rev/min "
                             "(or is not finite)")
        rate = np.abs(np.diff(n_all)) / np.diff(tq)
        if np.max(rate) > thruster.ndot_max * (1 + 1e-6):
            k = int(np.argmax(rate))
            raise InputError(f"the rpm profile changes at {rate[k] * 60:g} rev/min/s at t = {tq[k]:g} s, beyond "
                             f"ndot_max = {thruster.ndot_max * 60:g} rev/min/s")
    W_all = np.column_stack([u_all, ud_all, np.zeros(len(tq)), np.broadcast_to(fin_cmd, (len(tq), 2))])

    def stages(stride):
        # stage inputs of the steps of length stride * dt / sub at t, t + h/2, t + h
        half = stride // 2
        idx = np.arange(0, len(tq) - 1, stride)
        out = np.stack([W_all[idx], W_all[idx + half], W_all[idx + stride]])
        # the shaft speed's mean rate over each step: RK4 then integrates the piecewise-linear
        # ramp exactly at the steps, also across its corner
        out[:, :, 4] = (n_all[idx + stride] - n_all[idx]) / (tq[idx + stride] - tq[idx])
        return out

    lib = roll_library(vehicle, thruster, fin_model)
    X = roll(vehicle, thruster, fin_model, dt, x0, stages(sub), vc, library=lib)
    step_error = float("nan")
    if check_step:
        Xh = roll(vehicle, thruster, fin_model, dt / 2, x0, stages(sub // 2), vc, library=lib)
        step_error = float(np.max(np.abs(Xh[::2, :12] - X[:, :12])))
        if not step_error <= step_tol:
            raise ConvergenceError(f"RK4 step halving: the runs at dt = {dt:g} s and dt/2 differ by "
                                   f"{step_error:.3g} (m, rad, m/s, rad/s), above step_tol = {step_tol:g}: "
                                   f"take a smaller dt", residual=step_error)
    if not np.all(np.isfinite(X)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(X), axis=1))[0])
        raise ConvergenceError(f"the simulation diverged at t = {bad * dt:g} s (non-finite state); "
                               f"take a smaller dt", residual=float("inf"))
    t = np.arange(steps + 1) * dt
    grid = slice(0, None, sub)
    u, nr = u_all[grid], X[:, 12]
    thrust = thrust_samples(vehicle, thruster, X, u, vc, library=lib)
    notes = (f"commands: {what}", f"RK4, dt = {dt:g} s, {steps} steps, "
             f"{'compiled C' if lib is not None else 'CasADi VM (no compiler)'}",
             f"rpm command {target * 60:g} rev/min at <= {thruster.ndot_max * 60:g} rev/min/s" if profile is None
             else "rpm: the given profile")
    return VehicleRun(t=t, eta=X[:, :6], nu=X[:, 6:12], rpm=nr * 60.0, thrust=thrust,
                      strokes=d_all[grid], chart=u, step_error=step_error, dt=dt,
                      current=tuple(float(c) for c in vc), notes=notes)


"""The vehicle's turning performance with the device, and the same hull's rudder for comparison.

What a designer of the device asks of the vehicle (issue 27, section 6), for one geometry, its
device limits, the sliders' limits, a vehicle and a speed (SI throughout):

* the workspace's ``beta_max``: the inscribed cone [rad] (the largest tilt reachable in every
  direction, :func:`~thrustvec_opt.analysis.workspace.workspace_boundary` at 1 deg rays);
* the **steady turning circle at full tilt** (:func:`steady_turn`): from the straight trimmed
  run at the speed (the propeller rate where thrust equals drag, held), the device is set to
  constant strokes at the workspace boundary towards pure yaw (alpha = 90 deg, starboard, or
  270 deg, port) less the planner's margin (:func:`yaw_tilt`: every workspace constraint
  g >= ``margin`` along the ray, as the manoeuvre OCP demands), and
  :func:`~thrustvec_opt.vehicle.simulate.simulate` flies it until the turn is steady. The
  diameter is measured on the track: a least-squares circle through the horizontal positions of
  the last full revolution of heading; the turn counts as steady when the previous revolution's
  circle has the same diameter and the last revolution's points lie on their circle, both within
  ``tol`` (relative), else the run is extended, up to ``max_duration`` (then
  :class:`~thrustvec_opt.errors.ConvergenceError`). The better of the two yaw directions is
  reported (they differ a little: the shaft torque rolls the hull);
* the **same hull's rudder** (the remus100.m fins of :class:`~thrustvec_opt.vehicle.fins.Fins`)
  at +-15 deg with the device at home, measured the same way;
* the **90 deg heading-change time**: the minimum-time optimal control of
  :func:`~thrustvec_opt.vehicle.manoeuvre.plan_manoeuvre` (``HeadingChange(pi/2)`` at the speed,
  the turn stopped at the end: r = 0) under the sliders' v/a/j limits and the real workspace
  (with the same margin), its stroke setpoints simulated back, on ``intervals`` = 30
  collocation intervals (the planner's default is 50; 30 keeps a sweep point's solve short).
  By default the propeller keeps the straight run's rate (``rpm_max`` = the trim's), as in the
  steady circles, so that the time measures the device's steering alone; ``spin_up=True`` lets
  the OCP spin it up to n_max (the thrust, and with it the yaw moment, then grows with n^2).
  Also the peak actuator force along its setpoints (:func:`~thrustvec_opt.dynamics.forces.actuator_forces`
  with the propeller's thrust as the load, the assumed prototype :class:`~thrustvec_opt.dynamics.Payload`).

:class:`VehicleMetrics` bundles these as a picklable metrics object of
:func:`thrustvec_opt.studies.design.sweep` (``sweep(grid, metrics=VehicleMetrics(...))``), whose
grid may then vary the vehicle ``speed`` [m/s] and the sliders' ``v_max`` [m/s], ``a_max``
[m/s^2], ``j_max`` [m/s^3] besides the design's parameters.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..analysis.constraints import DeviceLimits, default_constraints
from ..analysis.workspace import beta_max as _beta_max
from ..analysis.workspace import workspace_boundary
from ..dynamics import Payload, PropellerLoad, actuator_forces
from ..errors import ConvergenceError, InputError, InputTypeError
from ..kinematics.mechanism import mechanism_of
from ..model.geometry import Geometry
from ..planning.limits import ActuatorLimits
from .checks import number
from .fins import Fins
from .goals import SPEED_RANGE, HeadingChange, ManoeuvreLimits, default_actuator_limits
from .hull import Vehicle
from .manoeuvre import plan_manoeuvre, trim
from .simulate import VehicleRun, simulate
from .thruster import Thruster

__all__ = ["SteadyTurn", "steady_turn", "yaw_tilt", "turning_performance", "VehicleMetrics", "METRIC_UNITS",
           "YAW_DIRECTIONS"]

#: Precession angles of pure yaw [rad]: starboard (the thrust axis towards device +y) and port.
YAW_DIRECTIONS = (0.5 * math.pi, 1.5 * math.pi)
#: Every metric of :func:`turning_performance` and its SI unit.
METRIC_UNITS = {
    "beta_max": "rad", "yaw_tilt": "rad",
    "diameter": "m", "diameter_L": "1", "yaw_rate": "rad/s", "turn_speed": "m/s", "sink_rate": "m/s",
    "quarter_time": "s",
    "rudder_diameter": "m", "rudder_diameter_L": "1", "rudder_yaw_rate": "rad/s", "rudder_speed": "m/s",
    "rudder_quarter_time": "s",
    "heading_time": "s", "heading_slack": "1", "peak_force": "N",
}
_TURN = ("heading_time", "heading_slack", "peak_force")
_RUDDER = ("rudder_diameter", "rudder_diameter_L", "rudder_yaw_rate", "rudder_speed", "rudder_quarter_time")


# ----------------------------------------------------------------------------- the tilt
def yaw_tilt(device, limits: DeviceLimits | None = None, *, alpha: float = YAW_DIRECTIONS[0],
             margin: float = 2e-3) -> float:
    """The largest tilt towards ``alpha`` with every workspace constraint at least ``margin`` on the way.

    Parameters
    ----------
    device : Geometry or Mechanism
        The device.
    limits : DeviceLimits, optional
        Its workspace constraints (default ``DeviceLimits()``).
    alpha : float
        Precession of the tilt [rad] (default 90 deg: pure yaw to starboard).
    margin : float
        Every constraint g(u) >= margin from home to the tilt (each constraint's unit: m, rad
        or 1; default 2e-3, the manoeuvre OCP's ``workspace_margin``), in [0, 0.05].

    Returns
    -------
    float
        The tilt beta [rad], below the boundary beta_max(alpha) of the workspace (equal for
        ``margin = 0``).

    Raises
    ------
    InputError
        A margin out of range, a non-finite alpha, or a home pose without the margin.
    """
    margin = number("yaw_tilt", "margin", margin, minimum=0.0, maximum=0.05)
    alpha = number("yaw_tilt", "alpha", alpha)
    mech = mechanism_of(device)
    cs = default_constraints(mech.geometry, limits if limits is not None else DeviceLimits())
    edge = float(_beta_max(cs, np.array([alpha]))[0][0])
    if margin == 0.0:
        return edge
    direction = np.array([math.cos(alpha), math.sin(alpha)])

    def worst(beta: float) -> float:
        return float(np.min(np.asarray(cs.function_chart(math.sin(beta) * direction))))

    if worst(0.0) < margin:
        raise InputError(f"yaw_tilt: the home pose holds the workspace constraints with only {worst(0.0):.3g} "
                         f"(margin = {margin:g})")
    # the first crossing of g = margin along the ray (before the boundary, where some g = 0)
    grid = np.linspace(0.0, edge, max(2, int(math.ceil(edge / math.radians(0.25))) + 1))
    lo, hi = 0.0, edge
    for b in grid[1:]:
        if worst(float(b)) < margin:
            hi = float(b)
            break
        lo = float(b)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if worst(mid) >= margin else (lo, mid)
    return lo


# ----------------------------------------------------------------------------- the steady turn
@dataclass(frozen=True)
class SteadyTurn:
    """A steady turning circle measured on a simulated track (SI).

    Parameters
    ----------
    diameter : float
        Diameter of the least-squares circle through the last revolution's horizontal track [m].
    yaw_rate : float
        Heading rate over the last revolution, 2 pi / its duration, signed (+: starboard) [rad/s].
    speed : float
        Mean speed over ground in the last revolution [m/s].
    sink_rate : float
        Mean dz/dt in the last revolution (NED: + is sinking) [m/s].
    quarter_time : float
        Time from the command (t = 0, the straight run) to a 90 deg heading change [s].
    mismatch : float
        Relative difference of the diameters of the last two revolutions.
    roundness : float
        Largest distance of the last revolution's points from their circle, over its radius.
    revolutions : float
        Heading change of the whole run, in turns.
    run : VehicleRun
        The simulated run.
    """

    diameter: float
    yaw_rate: float
    speed: float
    sink_rate: float
    quarter_time: float
    mismatch: float
    roundness: float
    revolutions: float
    run: VehicleRun = field(repr=False)

    @property
    def period(self) -> float:
        """Time of one revolution in the steady turn [s]."""
        return 2 * math.pi / abs(self.yaw_rate)


def _circle(xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares circle (Kasa) through points (n, 2): centre, radius, largest |distance - R| / R."""
    c0 = xy.mean(axis=0)
    p = xy - c0   # centred for conditioning
    A = np.column_stack([p, np.ones(len(p))])
    sol = np.linalg.lstsq(A, np.sum(p * p, axis=1), rcond=None)[0]
    centre = 0.5 * sol[:2]
    radius = math.sqrt(max(sol[2] + centre @ centre, 0.0))
    dev = float(np.max(np.abs(np.linalg.norm(p - centre, axis=1) - radius))) / max(radius, 1e-300)
    return centre + c0, radius, dev


def _revolution(run: VehicleRun, k: int) -> np.ndarray:
    """Indices of the k-th revolution counted back from the end (k = 0: the last one)."""
    psi = run.eta[:, 5]
    back = np.abs(psi[-1] - psi)
    return np.flatnonzero((back >= 2 * math.pi * k) & (back <= 2 * math.pi * (k + 1)))


def _measure(run: VehicleRun):
    """(SteadyTurn fields but run) of a run with at least two revolutions."""
    last, before = _revolution(run, 0), _revolution(run, 1)
    _, r_last, roundness = _circle(run.eta[last, :2])
    _, r_before, _ = _circle(run.eta[before, :2])
    span = float(run.t[last[-1]] - run.t[last[0]])
    psi = run.eta[:, 5]
    # the revolution's duration to the step: interpolate where the heading is exactly one turn back
    turn = math.copysign(2 * math.pi, psi[-1] - psi[0])
    i = last[0]
    if i > 0:
        s = (psi[-1] - turn - psi[i - 1]) / (psi[i] - psi[i - 1])
        span = float(run.t[-1] - (run.t[i - 1] + s * (run.t[i] - run.t[i - 1])))
    speed = float(np.mean(np.linalg.norm(run.nu[last, :3], axis=1)))
    sink = float((run.eta[last[-1], 2] - run.eta[last[0], 2]) / (run.t[last[-1]] - run.t[last[0]]))
    q = np.flatnonzero(np.abs(psi - psi[0]) >= 0.5 * math.pi)[0]
    s = (0.5 * math.pi - abs(psi[q - 1] - psi[0])) / (abs(psi[q] - psi[0]) - abs(psi[q - 1] - psi[0]))
    quarter = float(run.t[q - 1] + s * (run.t[q] - run.t[q - 1]))
    return (2 * r_last, turn / span, speed, sink, quarter, abs(r_last - r_before) / r_last, roundness)


def steady_turn(vehicle: Vehicle, device, *, strokes=None, fins=None, speed: float = 1.0,
                thruster: Thruster | None = None, dt: float = 0.05, tol: float = 2e-3,
                max_duration: float = 3600.0) -> SteadyTurn:
    """Fly a constant command from the straight run at ``speed`` until the turn is steady; measure it.

    The run starts from the trimmed straight run (:func:`~thrustvec_opt.vehicle.manoeuvre.trim`)
    with the propeller rate held; the command is applied as a step at t = 0. It is simulated for
    three revolutions (estimated from a first run), then extended (doubled) until the circles of
    its last two revolutions agree within ``tol`` and the last one's points lie on their circle
    within ``tol`` (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The hull.
    device : Geometry or Mechanism
        The device.
    strokes : array_like (2,), optional
        Constant strokes (d2, d3) [m] (default: home, the thrust along the hull).
    fins : array_like (2,), optional
        Constant (rudder, stern plane) deflections [rad] (default: no fins).
    speed : float
        Surge speed of the straight run before the command [m/s], in :data:`~thrustvec_opt.vehicle.goals.SPEED_RANGE`.
    thruster : Thruster, optional
        Default ``Thruster.for_vehicle(vehicle)``.
    dt : float
        RK4 step [s] (checked by step halving in :func:`~thrustvec_opt.vehicle.simulate.simulate`).
    tol : float
        Relative steadiness and roundness tolerance (default 2e-3), in (0, 0.1].
    max_duration : float
        Longest run tried [s] (default 1 h, whose simulation at dt = 0.05 s plans ~170 MB).

    Returns
    -------
    SteadyTurn
        The measured circle and the run.

    Raises
    ------
    InputError
        Bad arguments (names the value and the range).
    InputTypeError
        ``vehicle`` is not a Vehicle (and the other type checks of ``simulate``).
    PlanningError
        No straight run at ``speed`` below the propeller's n_max (from the trim).
    ConvergenceError
        The turn is not steady within ``max_duration`` (names the heading change and the
        mismatch); also the simulation's own step check.
    """
    if not isinstance(vehicle, Vehicle):
        raise InputTypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    speed = number("steady_turn", "speed", speed, minimum=SPEED_RANGE[0], maximum=SPEED_RANGE[1])
    tol = number("steady_turn", "tol", tol, positive=True, maximum=0.1)
    max_duration = number("steady_turn", "max_duration", max_duration, positive=True)
    thruster = thruster if thruster is not None else Thruster.for_vehicle(vehicle)
    mech = mechanism_of(device)
    d = np.zeros(2) if strokes is None else np.asarray(strokes, dtype=float)
    x0 = trim(vehicle, thruster, speed)
    rpm = 60.0 * float(x0[12])

    def fly(duration):
        return simulate(vehicle, mech, d, duration, thruster=thruster, dt=dt, rpm=rpm, fins=fins, x0=x0)

    duration = min(max(60.0, 20.0 * vehicle.length / speed), max_duration)
    mismatch = roundness = float("nan")
    while True:
        run = fly(duration)
        turns = abs(run.eta[-1, 5] - run.eta[0, 5]) / (2 * math.pi)
        if turns >= 3.0:
            D, r, U, sink, quarter, mismatch, roundness = _measure(run)
            if mismatch <= tol and roundness <= tol:
                return SteadyTurn(D, r, U, sink, quarter, mismatch, roundness, turns, run)
            longer = 2.0 * duration
        else:
            # three revolutions at the yaw rate reached, and a little more for the transient
            rate = abs(float(run.eta[-1, 5] - run.eta[-2, 5])) / run.dt
            longer = max(2.0 * duration, 3.3 * 2 * math.pi / rate if rate > 0 else math.inf)
        if duration >= max_duration:
            what = (f"the last two revolutions' diameters differ by {100 * mismatch:.3g} % and the last one is "
                    f"round within {100 * roundness:.3g} %" if turns >= 3.0 else
                    f"the heading changed by only {360 * turns:.4g} deg (three turns are needed)")
            raise ConvergenceError(f"steady_turn: no steady turn within {duration:g} s at {speed:g} m/s: {what} "
                                   f"(tol {100 * tol:g} %); allow a longer max_duration", residual=mismatch)
        duration = min(longer, max_duration)


# ----------------------------------------------------------------------------- all metrics
def _peak_force(device, plan) -> float:
    """Largest |actuator force| [N] along a plan's setpoints, the run's thrust as the load.

    A simpler model than the OCP's force rows (``f_max`` in :func:`plan_manoeuvre`): thrust
    only (no shaft torque, rotor spin or gravity), the default :class:`Payload`; a figure for
    the sweep, not a check of a force limit.
    """
    traj, run = plan.trajectory, plan.run
    thrust = np.interp(np.asarray(traj.time, float), run.t, np.linalg.norm(run.thrust, axis=1))
    payload = Payload()
    f0 = actuator_forces(device, payload, PropellerLoad(thrust=0.0), traj)
    f1 = actuator_forces(device, payload, PropellerLoad(thrust=1.0), traj)
    return float(np.max(np.abs(f0 + thrust[:, None] * (f1 - f0))))


def turning_performance(device, limits: DeviceLimits | None = None, *, vehicle: Vehicle | None = None,
                        thruster: Thruster | None = None, speed: float = 1.0,
                        actuators: ActuatorLimits | None = None, rudder: float = math.radians(15.0),
                        margin: float = 2e-3, intervals: int = 30, turn: bool = True, compare_rudder: bool = True,
                        spin_up: bool = False, dt: float = 0.05) -> dict:
    """Turning performance of a vehicle steered by the device, and of its rudder (see the module docstring).

    Parameters
    ----------
    device : Geometry or Mechanism
        The device's design (SI).
    limits : DeviceLimits, optional
        Its workspace constraints (default ``DeviceLimits()``).
    vehicle : Vehicle, optional
        The hull (default :meth:`Vehicle.remus100`).
    thruster : Thruster, optional
        The propulsion (default ``Thruster.for_vehicle(vehicle)``).
    speed : float
        Surge speed of the straight run the turns start from [m/s].
    actuators : ActuatorLimits, optional
        The sliders' v/a/j limits of the 90 deg turn (default 50 mm/s, 200 mm/s^2, 2000 mm/s^3).
    rudder : float
        Rudder deflection of the comparison [rad] (default 15 deg, the fins' limit).
    margin : float
        Workspace margin of the held tilt and of the OCP (constraint units; default 2e-3).
    intervals : int
        Collocation intervals N of the 90 deg heading-change OCP (default 30).
    turn : bool
        Plan the 90 deg heading change (the slow part: one optimal control solve).
    compare_rudder : bool
        Measure the rudder's steady turn too.
    spin_up : bool
        Let the 90 deg OCP spin the propeller up to the thruster's n_max (default False: it keeps
        the straight run's rate).
    dt : float
        RK4 step of the steady-turn simulations [s].

    Returns
    -------
    dict
        Name -> float, units :data:`METRIC_UNITS`: ``beta_max`` (inscribed cone), ``yaw_tilt``
        (the tilt held), ``diameter`` [m] and ``diameter_L`` (in body lengths), ``yaw_rate``
        (|heading rate|), ``turn_speed``, ``sink_rate``, ``quarter_time`` (90 deg with the tilt
        held from t = 0, the turn not stopped) of the device's steady turn in the better yaw
        direction; with ``compare_rudder`` the rudder's ``rudder_diameter``, ``rudder_diameter_L``,
        ``rudder_yaw_rate``, ``rudder_speed``, ``rudder_quarter_time``; with ``turn`` the optimal
        90 deg ``heading_time``, the fraction of every slider limit the accepted plan kept free
        (``heading_slack``: the planner re-solves with more when its dense check finds a limit
        exceeded between the nodes) and the ``peak_force`` of the sliders along it.

    Raises
    ------
    InputTypeError, InputError
        Bad arguments.
    PlanningError
        No straight run at the speed, or no plan of the 90 deg turn under the limits.
    ConvergenceError
        A turn that does not become steady (:func:`steady_turn`).
    ManoeuvreConsistencyError
        The 90 deg plan's setpoints miss its prediction (from :func:`plan_manoeuvre`).
    """
    mech = mechanism_of(device)
    limits = limits if limits is not None else DeviceLimits()
    if not isinstance(limits, DeviceLimits):
        raise InputTypeError(f"limits must be a DeviceLimits, got {type(limits).__name__}")
    vehicle = vehicle if vehicle is not None else Vehicle.remus100()
    if not isinstance(vehicle, Vehicle):
        raise InputTypeError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    thruster = thruster if thruster is not None else Thruster.for_vehicle(vehicle)
    actuators = actuators if actuators is not None else default_actuator_limits()
    if not isinstance(actuators, ActuatorLimits):
        raise InputTypeError(f"actuators must be an ActuatorLimits, got {type(actuators).__name__}")
    out = {"beta_max": float(workspace_boundary(mech.geometry, limits, resolution=math.radians(1.0)).inscribed_cone)}
    best = None
    for alpha in YAW_DIRECTIONS:
        beta = yaw_tilt(mech, limits, alpha=alpha, margin=margin)
        u = math.sin(beta) * np.array([math.cos(alpha), math.sin(alpha)])
        st = steady_turn(vehicle, mech, strokes=mech.inverse_chart(u), speed=speed, thruster=thruster, dt=dt)
        if best is None or st.diameter < best[1].diameter:
            best = (beta, st)
    beta, st = best
    L = vehicle.length
    out.update(yaw_tilt=beta, diameter=st.diameter, diameter_L=st.diameter / L, yaw_rate=abs(st.yaw_rate),
               turn_speed=st.speed, sink_rate=st.sink_rate, quarter_time=st.quarter_time)
    if compare_rudder:
        rudder = number("turning_performance", "rudder", rudder, positive=True,
                        maximum=Fins.for_vehicle(vehicle).max_deflection)
        rs = min((steady_turn(vehicle, mech, fins=(s * rudder, 0.0), speed=speed, thruster=thruster, dt=dt)
                  for s in (1.0, -1.0)), key=lambda t: t.diameter)
        out.update(rudder_diameter=rs.diameter, rudder_diameter_L=rs.diameter / L, rudder_yaw_rate=abs(rs.yaw_rate),
                   rudder_speed=rs.speed, rudder_quarter_time=rs.quarter_time)
    if turn:
        goal = HeadingChange(math.copysign(0.5 * math.pi, st.yaw_rate), speed=speed)
        # the straight run's rate (a hair above: the trim inside the planner must fit under it)
        rpm_max = None if spin_up else 60.0 * float(trim(vehicle, thruster, speed)[12]) * (1 + 1e-9)
        plan = plan_manoeuvre(vehicle, mech, goal, thruster=thruster, N=intervals,
                              limits=ManoeuvreLimits(actuators=actuators, device=limits, workspace_margin=margin,
                                                     rpm_max=rpm_max))
        out.update(heading_time=float(plan.duration), heading_slack=float(plan.stats.slack),
                   peak_force=_peak_force(mech, plan))
    return out


# ----------------------------------------------------------------------------- the sweep's metrics object
@dataclass(frozen=True)
class VehicleMetrics:
    """:func:`turning_performance` as a metrics object of :func:`thrustvec_opt.studies.design.sweep`.

    ``sweep(grid, metrics=VehicleMetrics(...))`` evaluates it at every point; the grid may vary
    :attr:`parameters` (``speed`` [m/s] and the sliders' ``v_max`` [m/s], ``a_max`` [m/s^2],
    ``j_max`` [m/s^3], both axes alike) besides the design's. A frozen dataclass of frozen
    dataclasses: it pickles (a Dask worker rebuilds it) and its repr is its identity in the store.

    Parameters
    ----------
    vehicle : Vehicle, optional
        The hull (default :meth:`Vehicle.remus100`).
    thruster : Thruster, optional
        The propulsion (default None: ``Thruster.for_vehicle(vehicle)``).
    speed : float
        Surge speed of the straight run [m/s] where the grid does not vary it (default 1).
    actuators : ActuatorLimits, optional
        The sliders' limits where the grid does not vary them (default 50 mm/s, 200 mm/s^2,
        2000 mm/s^3).
    rudder : float
        Rudder deflection of the comparison [rad] (default 15 deg).
    margin : float
        Workspace margin (constraint units, default 2e-3).
    intervals : int
        Collocation intervals of the 90 deg OCP (default 30), in [5, 1000].
    turn : bool
        Plan the 90 deg heading change (``heading_time``, ``heading_slack``, ``peak_force``); default True.
    compare_rudder : bool
        Measure the rudder's turn (the ``rudder_*`` metrics); default True.
    spin_up : bool
        Let the 90 deg OCP spin the propeller up to n_max (default False: the straight run's rate).
    dt : float
        RK4 step of the steady-turn simulations [s] (default 0.05), in (0, 0.2].

    Raises
    ------
    InputTypeError, InputError
        A field of the wrong type or out of range (names it and the range).
    """

    vehicle: Vehicle = field(default_factory=Vehicle.remus100)
    thruster: Thruster | None = None
    speed: float = 1.0
    actuators: ActuatorLimits = field(default_factory=default_actuator_limits)
    rudder: float = math.radians(15.0)
    margin: float = 2e-3
    intervals: int = 30
    turn: bool = True
    compare_rudder: bool = True
    spin_up: bool = False
    dt: float = 0.05

    #: The extra grid parameters and their SI units.
    parameters: ClassVar[tuple] = ("speed", "v_max", "a_max", "j_max")
    parameter_units: ClassVar[tuple] = ("m/s", "m/s", "m/s^2", "m/s^3")

    def __post_init__(self) -> None:
        own = "VehicleMetrics"
        if not isinstance(self.vehicle, Vehicle):
            raise InputTypeError(f"{own}.vehicle must be a Vehicle, got {type(self.vehicle).__name__}")
        if self.thruster is not None and not isinstance(self.thruster, Thruster):
            raise InputTypeError(f"{own}.thruster must be a Thruster or None, got {type(self.thruster).__name__}")
        if not isinstance(self.actuators, ActuatorLimits):
            raise InputTypeError(f"{own}.actuators must be an ActuatorLimits, got {type(self.actuators).__name__}")
        put = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen: set once, here)
        put("speed", number(own, "speed", self.speed, minimum=SPEED_RANGE[0], maximum=SPEED_RANGE[1]))
        put("rudder", number(own, "rudder", self.rudder, positive=True,
                             maximum=Fins.for_vehicle(self.vehicle).max_deflection))
        put("margin", number(own, "margin", self.margin, minimum=0.0, maximum=0.05))
        put("dt", number(own, "dt", self.dt, positive=True, maximum=0.2))
        n = self.intervals
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 5 <= n <= 1000:
            raise InputError(f"{own}.intervals must be an integer in [5, 1000], got {n!r}")
        put("intervals", int(n))
        for f in ("turn", "compare_rudder", "spin_up"):
            if not isinstance(getattr(self, f), (bool, np.bool_)):
                raise InputTypeError(f"{own}.{f} must be True or False, got {getattr(self, f)!r}")
            put(f, bool(getattr(self, f)))

    @property
    def names(self) -> tuple:
        """The metrics it returns, in table order (those of :data:`METRIC_UNITS` its flags select)."""
        return tuple(n for n in METRIC_UNITS if (self.turn or n not in _TURN)
                     and (self.compare_rudder or n not in _RUDDER))

    @property
    def units(self) -> tuple:
        """The SI units of :attr:`names`."""
        return tuple(METRIC_UNITS[n] for n in self.names)

    def _actuators(self, values: dict) -> ActuatorLimits:
        changes = {k: float(values[k]) for k in ("v_max", "a_max", "j_max") if k in values}
        return dataclasses.replace(self.actuators, **changes) if changes else self.actuators

    def check_parameters(self, values: dict) -> None:
        """Refuse grid values before any work (the sweep calls it once).

        Parameters
        ----------
        values : dict
            Parameter name (of :attr:`parameters`) -> array of its grid values (SI).

        Raises
        ------
        InputError
            An unknown parameter, or a speed outside :data:`~thrustvec_opt.vehicle.goals.SPEED_RANGE`
            (names the value).
        ActuatorLimitsError
            A v_max, a_max or j_max that ActuatorLimits refuses (names the value and the range).
        """
        for name, a in values.items():
            if name not in self.parameters:
                raise InputError(f"VehicleMetrics has no parameter {name!r}; choose from {', '.join(self.parameters)}")
            a = np.asarray(a, dtype=float)
            if name == "speed":
                lo, hi = SPEED_RANGE
                bad = a[(a < lo) | (a > hi)]
                if bad.size:
                    raise InputError(f"sweep value speed: {float(bad[0]):g} m/s is outside [{lo:g}, {hi:g}] m/s")
        for k in ("v_max", "a_max", "j_max"):
            if k in values:
                for v in (float(np.min(values[k])), float(np.max(values[k]))):
                    self._actuators({k: v})

    def __call__(self, geometry: Geometry, limits: DeviceLimits, **values) -> dict:
        """The metrics of one design point (:func:`turning_performance`).

        Parameters
        ----------
        geometry : Geometry
            The device's design.
        limits : DeviceLimits
            Its workspace constraints.
        **values : float
            The point's ``speed`` [m/s], ``v_max`` [m/s], ``a_max`` [m/s^2], ``j_max`` [m/s^3]
            (those given replace the object's own).

        Returns
        -------
        dict
            :attr:`names` -> float (SI).

        Raises
        ------
        InputError
            An unknown parameter.
        PlanningError, ConvergenceError
            As :func:`turning_performance`.
        """
        unknown = [k for k in values if k not in self.parameters]
        if unknown:
            raise InputError(f"VehicleMetrics has no parameter {unknown[0]!r}; choose from "
                             f"{', '.join(self.parameters)}")
        return turning_performance(geometry, limits, vehicle=self.vehicle, thruster=self.thruster,
                                   speed=values.get("speed", self.speed), actuators=self._actuators(values),
                                   rudder=self.rudder, margin=self.margin, intervals=self.intervals,
                                   turn=self.turn, compare_rudder=self.compare_rudder, spin_up=self.spin_up,
                                   dt=self.dt)

"""The planner's result: a sampled stroke trajectory with its attitude and a verification report."""
from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import WorkspaceError
from ..model import attitude
from ..util.interrupt import checkpoint
from .limits import AXES, ActuatorLimits, PlanningError

__all__ = ["Trajectory", "Verification", "forward_attitudes", "forward_blocks"]


@dataclass(frozen=True)
class Verification:
    """Limits checked on a dense re-sampling of a trajectory.

    The constructor's parameters are the attributes.

    Parameters
    ----------
    ratios : dict[str, float]
        max |quantity| / limit per limit name (``"v_max[d2]"``, ``"a_max[d3]"``, ``"j_max[d2]"``...);
        <= 1 means the limit holds. Stroke range as ``"stroke[d2]"``: max of d/stroke_max,
        d/stroke_min.
    min_margin : float
        Smallest workspace margin over the dense samples (>= 0 feasible; the constraint's units).
    min_margin_constraint : str
        The constraint where it occurs.
    min_margin_time : float
        Time of that sample [s].
    samples : int
        Number of dense samples checked.
    """

    ratios: dict
    min_margin: float
    min_margin_constraint: str
    min_margin_time: float
    samples: int

    @property
    def max_ratio(self) -> float:
        """The largest limit ratio of any quantity."""
        return max(self.ratios.values())

    def ok(self, rtol: float = 1e-6) -> bool:
        """Whether every limit and the workspace hold.

        Parameters
        ----------
        rtol : float, optional
            Relative slack on the limit ratios (default 1e-6).

        Returns
        -------
        bool
            True when every ratio <= 1 + ``rtol`` and the workspace margin >= 0.
        """
        return self.max_ratio <= 1.0 + rtol and self.min_margin >= 0.0

    def as_dict(self) -> dict:
        """JSON-serialisable summary.

        Returns
        -------
        dict
            The fields by name (``ratios`` copied as a dict; margin in the constraint's units,
            time [s]).
        """
        return {"ratios": dict(self.ratios), "min_margin": self.min_margin,
                "min_margin_constraint": self.min_margin_constraint, "min_margin_time": self.min_margin_time,
                "samples": self.samples}


#: Strokes solved per call of the forward kinematics in :func:`forward_attitudes` (~5 us each,
#: compiled: a block takes ~0.25 s, so a signal is acted on between blocks, not after a
#: million-tick trajectory's ~5 s).
FORWARD_BLOCK = 50_000


def forward_attitudes(mechanism, strokes, guess, times=None):
    """Chart points of strokes by warm-started forward kinematics.

    Solved :data:`FORWARD_BLOCK` strokes at a time (each point by its own warm-started Newton,
    so the blocks give the same numbers as one call).

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism (:meth:`~thrustvec_opt.kinematics.mechanism.Mechanism.forward` is used).
    strokes : array_like [N, 2]
        (d2, d3) [m].
    guess : array_like [2] or [N, 2]
        Chart point(s) (n_x, n_y) to start Newton's method from.
    times : array_like [N], optional
        Sample times [s], only to name the failing sample in the message.

    Returns
    -------
    ndarray [N, 2]
        Chart points u = (n_x, n_y).

    Raises
    ------
    PlanningError
        Naming the first unreachable sample (and its time when given); its ``constraint`` is
        the kinematic failure's branch, or ``"reachable set"``.
    """
    strokes = np.asarray(strokes, dtype=float)
    guess = np.asarray(guess, dtype=float)
    if strokes.ndim != 2 or strokes.shape[0] <= FORWARD_BLOCK:
        return _forward(mechanism, strokes, guess, times, 0)
    guesses = np.broadcast_to(guess, strokes.shape)
    out = np.empty_like(strokes)
    for i0 in range(0, strokes.shape[0], FORWARD_BLOCK):
        i1 = min(i0 + FORWARD_BLOCK, strokes.shape[0])
        out[i0:i1] = _forward(mechanism, strokes[i0:i1], guesses[i0:i1], times, i0)
        checkpoint()
    return out


def forward_blocks(mechanism, strokes, guess, times=None):
    """:func:`forward_attitudes` a block at a time, for a caller that checks each block and keeps
    only what it needs (memory bounded by the block; a signal is acted on between blocks).

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism (:meth:`~thrustvec_opt.kinematics.mechanism.Mechanism.forward` is used).
    strokes : array_like [N, 2]
        (d2, d3) [m].
    guess : callable
        ``guess(i0, i1) -> ndarray [i1 - i0, 2]``: the chart points (n_x, n_y) to start Newton's
        method from for strokes i0 .. i1 - 1.
    times : array_like [N], optional
        Sample times [s], only to name the failing sample in the message.

    Yields
    ------
    (int, int, ndarray [i1 - i0, 2])
        i0, i1 and the chart points u = (n_x, n_y) of strokes i0 .. i1 - 1, :data:`FORWARD_BLOCK`
        strokes at a time (the same numbers as one call: each point is its own Newton solve).

    Raises
    ------
    PlanningError
        As :func:`forward_attitudes` (the index and time are the trajectory's, not the block's).
    """
    strokes = np.asarray(strokes, dtype=float)
    n = strokes.shape[0]
    for i0 in range(0, n, FORWARD_BLOCK):
        i1 = min(i0 + FORWARD_BLOCK, n)
        yield i0, i1, _forward(mechanism, strokes[i0:i1], np.asarray(guess(i0, i1), float), times, i0)
        checkpoint()


def _forward(mechanism, strokes, guess, times, offset: int):
    try:
        return mechanism.forward(strokes, guess=guess).chart
    except WorkspaceError as exc:
        i = exc.index if exc.index is not None else 0
        # the index in the kinematics' message is the block's; the trajectory's is offset + i
        text = re.sub(rf"\bat index {i}\b", f"at index {offset + i}", str(exc)) if offset else str(exc)
        when = f" at t={times[offset + i]:.6g} s" if times is not None else f" at sample {offset + i}"
        raise PlanningError(f"the stroke trajectory leaves the reachable set{when}: {text}",
                            constraint=exc.branch or "reachable set") from None


@dataclass(frozen=True)
class Trajectory:
    """A planned manoeuvre sampled at the control rate (SI units; angles in radians).

    The constructor's parameters are the attributes; :attr:`duration` is ``time[-1]`` [s].

    Parameters
    ----------
    time : ndarray [N]
        Sample times [s], step 1 / rate.
    strokes, velocity, acceleration, jerk : ndarray [N, 2]
        (d2, d3) [m], [m/s], [m/s^2], [m/s^3] as emitted by the ruckig pass.
    alpha, beta : ndarray [N]
        Attitude [rad] (forward kinematics of the emitted strokes; alpha = 0 at home).
    axis : ndarray [N, 3]
        Thrust direction (unit vectors, bulkhead frame).
    chart : ndarray [N, 2]
        Chart point u = (n_x, n_y).
    limits : ActuatorLimits
        The limits the trajectory was planned under.
    rate : float
        Control rate [Hz].
    planned_duration : float
        Duration of the plan before the ruckig pass [s].
    verification : Verification
        Finite differences of the emitted ticks and their velocity / acceleration columns against
        the limits, the stroke range, and the smallest workspace margin of the emitted attitudes
        (point to point: also ruckig's profile ``dense`` times per tick).
    planned_verification : Verification | None
        Path plans: the plan's |v|, |a|, |j| / limit re-sampled ``dense`` times per control
        tick with the exact path derivatives (margin fields: those of ``verification``);
        None for a direct point-to-point motion.
    path_deviation_deg : float
        Largest angle between an emitted attitude and the planned geometric path [deg].
    tracking_deviation_deg : float
        Largest angle between the emitted and the planned attitude at the same time [deg].
    route : str
        How the manoeuvre was planned (``"ruckig direct"``, ``"path"``, ``"detour: ..."``).
    notes : tuple[str, ...], optional
        Human-readable remarks (detours, lag, ...).
    solve_time : float, optional
        Planner wall time in the optimisation(s) [s].
    geometry : Geometry, optional
        The mechanism's geometry (for export metadata).
    forces : ndarray [N, 2] or None, optional
        Actuator forces [N] at the samples when the planner had a force limit (f_max), else None;
        the verification's ``f_max[d2]``, ``f_max[d3]`` ratios are their max |f| / f_max.
    """

    time: np.ndarray
    strokes: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    axis: np.ndarray
    chart: np.ndarray
    limits: ActuatorLimits
    rate: float
    planned_duration: float
    verification: Verification
    planned_verification: Verification | None
    path_deviation_deg: float
    tracking_deviation_deg: float
    route: str
    notes: tuple = field(default_factory=tuple)
    solve_time: float = 0.0
    geometry: object = None
    forces: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """Duration of the emitted trajectory [s]."""
        return float(self.time[-1])

    def summary(self) -> dict:
        """JSON-serialisable summary (SI and degrees).

        Returns
        -------
        dict
            ``route``, ``notes``, ``duration_s``, ``planned_duration_s``, ``samples``, ``rate_hz``,
            ``solve_time_s``, the deviations [deg], both verifications (``as_dict``, or None) and
            the limits (SI).
        """
        return {
            "route": self.route, "notes": list(self.notes), "duration_s": self.duration,
            "planned_duration_s": self.planned_duration, "samples": int(self.time.size), "rate_hz": self.rate,
            "solve_time_s": self.solve_time, "path_deviation_deg": self.path_deviation_deg,
            "tracking_deviation_deg": self.tracking_deviation_deg,
            "verification": self.verification.as_dict(),
            "planned_verification": self.planned_verification.as_dict() if self.planned_verification else None,
            "limits": self.limits.as_dict(),
        }

    # ------------------------------------------------------------------ composition
    def with_route(self, route: str, notes=()) -> Trajectory:
        """The same samples under another ``route`` and ``notes``.

        Parameters
        ----------
        route : str
            The new route description.
        notes : iterable of str, optional
            The new notes (replacing the old ones; default none).

        Returns
        -------
        Trajectory
            A copy with ``route`` and ``notes`` replaced.
        """
        return dataclasses.replace(self, route=route, notes=tuple(notes))

    def cut(self, index: int) -> Trajectory:
        """The first ``index + 1`` samples (up to and including tick ``index``).

        Parameters
        ----------
        index : int
            Last tick kept, 0 <= index < N.

        Returns
        -------
        Trajectory
            The samples 0..index (``forces`` cut alike); ``planned_duration`` capped at
            ``time[index]`` [s]; the verifications, limits and route unchanged.

        Raises
        ------
        PlanningError
            If ``index`` is outside the trajectory (``constraint="time"``).
        """
        if not 0 <= index < self.time.size:
            raise PlanningError(f"tick {index} is outside the trajectory (0..{self.time.size - 1})", constraint="time")
        k = index + 1
        return dataclasses.replace(self, time=self.time[:k], strokes=self.strokes[:k], velocity=self.velocity[:k],
                                   acceleration=self.acceleration[:k], jerk=self.jerk[:k], alpha=self.alpha[:k],
                                   beta=self.beta[:k], axis=self.axis[:k], chart=self.chart[:k],
                                   planned_duration=min(self.planned_duration, float(self.time[index])),
                                   forces=None if self.forces is None else self.forces[:k])

    def then(self, other: Trajectory, *, route: str, notes=()) -> Trajectory:
        """``other`` appended after this trajectory.

        ``other`` must start at this one's last stroke state (position, velocity, acceleration
        to 1e-9 SI). The jerk across the splice is checked against the limits (finite
        difference of the accelerations at the rate).

        Parameters
        ----------
        other : Trajectory
            The continuation, at the same rate.
        route : str
            Route description of the result.
        notes : iterable of str, optional
            Notes of the result (default none).

        Returns
        -------
        Trajectory
            N + M - 1 samples (``other``'s first sample is this one's last) on one time grid
            from 0 [s]; verification ratios the larger of both (and the splice jerk), the
            smaller workspace margin; ``forces`` only when both have them; this one's limits,
            rate and geometry.

        Raises
        ------
        PlanningError
            If the rates differ (``constraint="rate"``), the states at the junction differ by
            more than 1e-9 SI (``"splice"``), or the splice needs more than j_max (``"j_max"``).
        """
        if abs(other.rate - self.rate) > 1e-9 * self.rate:
            raise PlanningError(f"cannot splice trajectories at {self.rate:g} Hz and {other.rate:g} Hz",
                                constraint="rate")
        for name in ("strokes", "velocity", "acceleration"):
            gap = float(np.max(np.abs(getattr(other, name)[0] - getattr(self, name)[-1])))
            if gap > 1e-9:
                raise PlanningError(f"cannot splice: the {name} differ by {gap:.3g} (SI) at the junction",
                                    constraint="splice")
        dt = 1.0 / self.rate
        acc = np.vstack([self.acceleration, other.acceleration[1:]])
        jerk = np.vstack([self.jerk, other.jerk[1:]])
        k = self.time.size - 1
        if other.time.size > 1:
            jerk[k + 1] = (acc[k + 1] - acc[k]) / dt
        jr = np.abs(jerk[k + 1]) / np.asarray(self.limits.j_max) if other.time.size > 1 else np.zeros(2)
        if np.max(jr) > 1.0 + 1e-6:
            raise PlanningError(f"the splice needs jerk {np.max(jr):.4g} x j_max", constraint="j_max")
        ratios = {key: max(self.verification.ratios.get(key, 0.0), other.verification.ratios.get(key, 0.0))
                  for key in {**self.verification.ratios, **other.verification.ratios}}
        for j, ax in enumerate(AXES):
            ratios[f"j_max[{ax}]"] = max(ratios.get(f"j_max[{ax}]", 0.0), float(jr[j]))
        first = self.verification.min_margin <= other.verification.min_margin
        src = self.verification if first else other.verification
        ver = Verification(ratios, src.min_margin, src.min_margin_constraint,
                           src.min_margin_time + (0.0 if first else float(self.time[-1])),
                           self.verification.samples + other.verification.samples)

        def cat(a, b):
            return np.concatenate([a, b[1:]])

        return Trajectory(time=np.arange(self.time.size + other.time.size - 1) * dt,
                          strokes=cat(self.strokes, other.strokes), velocity=cat(self.velocity, other.velocity),
                          acceleration=acc, jerk=jerk, alpha=cat(self.alpha, other.alpha),
                          beta=cat(self.beta, other.beta), axis=cat(self.axis, other.axis),
                          chart=cat(self.chart, other.chart), limits=self.limits, rate=self.rate,
                          planned_duration=float(self.time[-1]) + other.planned_duration, verification=ver,
                          planned_verification=other.planned_verification,
                          path_deviation_deg=max(self.path_deviation_deg, other.path_deviation_deg),
                          tracking_deviation_deg=max(self.tracking_deviation_deg, other.tracking_deviation_deg),
                          route=route, notes=tuple(notes), solve_time=self.solve_time + other.solve_time,
                          geometry=self.geometry,
                          forces=(None if self.forces is None or other.forces is None
                                  else cat(self.forces, other.forces)))


def axes_and_euler(u):
    """Thrust directions and Euler angles of chart points.

    Parameters
    ----------
    u : array_like [N, 2]
        Chart points (n_x, n_y).

    Returns
    -------
    axis : ndarray [N, 3]
        Unit thrust directions n.
    alpha, beta : ndarray [N]
        Attitude angles [rad] (:func:`thrustvec_opt.model.attitude.axis_to_euler`).
    """
    n = attitude.chart_to_axis(u)
    a, b = attitude.axis_to_euler(n)
    return n, a, b

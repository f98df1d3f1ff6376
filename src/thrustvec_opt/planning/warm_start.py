"""Warm-start shaping: the start guess of the jerk stage (:func:`~.jerk.solve_jerk`).

A guess is a callable ``warm(t) -> (s, s_dot, s_ddot)`` over [0, ``warm.duration``] [s]. The
jerk stage starts from

* :func:`va_guess` - the v/a optimum stretched in time, made dynamically consistent and
  jerk-bounded (:func:`smoothed`) and, from a moving start, corrected to start in that state
  (:func:`started`); or
* :func:`profile_guess` - a coarser jerk-limited solution (coarse to fine).
"""
from __future__ import annotations

import math

import numpy as np

from .jerk import TimeProfile, sample_time_profile
from .topp import ToppResult, sample_parameterisation

__all__ = ["va_guess", "profile_guess", "smoothed", "started"]


def va_guess(va: ToppResult, length: float, width: float, state=None, stretch: float = 1.05):
    """The jerk stage's start guess from the v/a optimum ``va``.

    ``va`` slowed down to ``stretch`` times its duration (its speeds / stretch, its path
    accelerations / stretch^2), then :func:`smoothed` over ``width``, then :func:`started` in
    ``state`` when that is a moving start.

    Parameters
    ----------
    va : ToppResult
        The v/a optimum along the path (s [rad]).
    length : float
        Path length [rad].
    width : float
        Smoothing window and start blend [s] (the planner: the shortest jerk phase a_max / j_max
        of its planning limits).
    state : StartState, optional
        s_dot [rad/s] and s_ddot [rad/s^2] at the start (default, or (0, 0): from rest).
    stretch : float
        Time stretch of the v/a profile (default 1.05, dimensionless).

    Returns
    -------
    callable
        ``warm(t [s]) -> (s [rad], s_dot [rad/s], s_ddot [rad/s^2])`` with ``warm.duration`` [s].
    """
    T0 = va.duration * stretch

    def warm(t):
        s, sd, sdd, _ = sample_parameterisation(va, t * va.duration / T0)
        c = va.duration / T0
        return s, sd * c, sdd * c * c
    warm.duration = T0
    warm = smoothed(warm, length, width)
    if state is not None and (state.speed or state.acceleration):
        warm = started(warm, state, width)
    return warm


def profile_guess(profile: TimeProfile):
    """A jerk-limited solution as the start guess of another solve (a finer time grid).

    Parameters
    ----------
    profile : TimeProfile
        The solution (s [rad] over t [s]).

    Returns
    -------
    callable
        ``warm(t [s]) -> (s [rad], s_dot [rad/s], s_ddot [rad/s^2])`` sampled from ``profile``,
        with ``warm.duration`` = ``profile.duration`` [s].
    """
    def warm(t, coarse=profile):
        return sample_time_profile(coarse, t)[:3]
    warm.duration = profile.duration
    return warm


def started(warm, state, width: float):
    """``warm`` corrected to start in the moving ``state``: a Hermite blend of the speed error
    over the first ``width`` [s].

    The blend leaves the rest of the profile's speeds as they are (shifted by the blend's small
    distance). The stretched and smoothed v/a profile starts slower than a moving start; from
    that inconsistent guess both jerk-stage solvers were measured to end at a locally infeasible
    point on one in four re-targets of a cruising cone.

    Parameters
    ----------
    warm : callable
        ``warm(t [s]) -> (s [rad], s_dot [rad/s], s_ddot [rad/s^2])`` with ``warm.duration`` [s].
    state : StartState
        s_dot [rad/s] and s_ddot [rad/s^2] the guess must start with.
    width : float
        Length of the blend [s] (at most half of ``warm.duration``).

    Returns
    -------
    callable
        The corrected guess (same signature and duration), or ``warm`` itself when it already
        starts in ``state`` or ``width`` is not positive.
    """
    _, sd0, sdd0 = (float(v[0]) for v in warm(np.array([0.0])))
    dv, da = state.speed - sd0, state.acceleration - sdd0
    w = min(width, 0.5 * warm.duration)
    if w <= 0.0 or (dv == 0.0 and da == 0.0):
        return warm

    def blended(t):
        s, sd, sdd = warm(t)
        u = np.clip(np.asarray(t, dtype=float) / w, 0.0, 1.0)
        # e(u) = dv h00(u) + da w h10(u): e(0) = dv, e'(0) = da, e(1) = e'(1) = 0
        e = dv * (2 * u**3 - 3 * u**2 + 1) + da * w * (u**3 - 2 * u**2 + u)
        de = (dv * (6 * u**2 - 6 * u) + da * w * (3 * u**2 - 4 * u + 1)) / w
        ie = w * (dv * (u**4 / 2 - u**3 + u) + da * w * (u**4 / 4 - 2 * u**3 / 3 + u**2 / 2))
        return s + ie, sd + e, sdd + de
    blended.duration = warm.duration
    return blended


def smoothed(warm, length: float, width: float, samples: int = 4000):
    """The start profile ``warm`` made dynamically consistent and jerk-bounded.

    Extended before its start at its start speed and after its end at rest, its s_ddot is
    averaged over a window of ``width`` (one jerk phase a_max / j_max) and integrated again,
    then scaled to end at ``length``. The result lasts ``warm.duration + width`` and ends at
    rest: s_ddot exactly, s_dot to the trapezoidal integration of the averaged s_ddot (exact
    where the profile's switches fall on the averaging grid; measured 4e-4 of the peak speed on
    a v/a optimum, which the jerk stage's fixed end conditions then override).

    The v/a profile's s_ddot jumps at its switches (unbounded jerk) and at its two ends (from
    the start state and to rest). Averaged with edge padding, as the first version did, the
    guess kept a_max at its last node, where the plan must be at rest: the last interval's
    dynamics row was off by 30 (scaled) and IPOPT's cold solve spent ~45 iterations on steps of
    1e-7 before it reached that state. Padded with the states the profile is really in before
    (its own start speed) and after (rest), every row of the guess holds to the discretisation
    error; measured once (2026-12-15) over the six benchmark paths, with the coarse stage
    solved once instead of re-centred: 678 -> 426 IPOPT iterations in all, same durations.

    Parameters
    ----------
    warm : callable
        ``warm(t [s]) -> (s [rad], s_dot [rad/s], s_ddot [rad/s^2])`` over [0, ``warm.duration``] [s].
    length : float
        Path length [rad] the result ends at.
    width : float
        Averaging window [s].
    samples : int
        Resolution: about this many averaging steps over the longer of ``warm.duration`` and
        ``width`` (default 4000), so at most ~3 ``samples`` steps in all.

    Returns
    -------
    callable
        The smoothed guess (same signature) with ``duration`` [s]; ``warm`` itself when the
        window is shorter than two steps or the profile does not move.
    """
    T0 = warm.duration
    w = float(width)
    # the step is a ``samples``-th of the longer of the profile and the window: a step of T0 /
    # samples alone made the grid 4000 w / T0 long and the box average O(grid x window), which
    # on a tiny path (a 1e-7 deg cone: T0 ~ 1e-6 s against a 0.1 s jerk phase) ran for minutes
    # and on a 1e-10 deg cone allocated gigabytes
    m = int(round(w / (max(T0, w) / samples)))
    if m < 2:
        return warm
    h = w / m
    t = -w + h * np.arange(int(math.ceil((T0 + 2 * w) / h)) + 1)
    _, sd_w, sdd = warm(np.clip(t, 0.0, T0))
    sdd[(t < 0.0) | (t > T0)] = 0.0
    sd0 = float(sd_w[0])  # the profile's own start speed (t[0] < 0 is clipped to 0)
    # window centred on each output time: averages over [t - w/2, t + w/2)
    sdd = np.convolve(sdd, np.ones(m) / m, mode="valid")
    sd = sd0 + np.concatenate([[0.0], np.cumsum((sdd[1:] + sdd[:-1]) * (h / 2))])
    sd = np.maximum(sd, 0.0)
    s = np.concatenate([[0.0], np.cumsum((sd[1:] + sd[:-1]) * (h / 2))])
    if not s[-1] > 0.0:
        return warm
    c = length / s[-1]
    tt = h * np.arange(s.size)
    prof = (s * c, sd * c, sdd * c)

    def smooth(tq):
        return tuple(np.interp(tq, tt, q) for q in prof)
    smooth.duration = float(tt[-1])
    return smooth

"""Sampling a time parameterisation s(t) of a path at given times.

Stage-1 profiles (constant s_ddot per segment, b = s_dot^2 linear in s) are integrated exactly:
s = s_k + s_dot_k tau + a_k tau^2 / 2. Jerk-limited profiles (constant path jerk per time
interval) are integrated exactly as cubics in time.
"""
from __future__ import annotations

import numpy as np

from .jerk import sample_time_profile
from .topp import ToppResult

__all__ = ["sample_parameterisation", "sample_profile"]


def sample_parameterisation(topp: ToppResult, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(s, s_dot, s_ddot, s_dddot) at times t [s] (clipped to [0, duration]) of a TOPP result.

    Units: rad, rad/s, rad/s^2, rad/s^3.
    """
    t = np.clip(np.asarray(t, dtype=float), 0.0, topp.duration)
    nodes_t = topp.t
    k = np.clip(np.searchsorted(nodes_t, t, side="right") - 1, 0, nodes_t.size - 2)
    tau = t - nodes_t[k]
    sdot = np.sqrt(np.maximum(topp.b, 0.0))
    a = topp.a[k]
    s = topp.s[k] + sdot[k] * tau + 0.5 * a * tau**2
    return np.minimum(s, topp.s[-1]), sdot[k] + a * tau, a.copy(), np.zeros_like(t)


def sample_profile(profile, t):
    """(s, s_dot, s_ddot, s_dddot) at times t [s] of a ToppResult or a TimeProfile (exact)."""
    if isinstance(profile, ToppResult):
        return sample_parameterisation(profile, t)
    return sample_time_profile(profile, t)

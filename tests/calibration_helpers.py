"""Prototypes of known truth for the tests of the extended model and its calibration."""
from __future__ import annotations

import numpy as np

from thrustvec_opt import Geometry
from thrustvec_opt.studies.extended_model import nominal_parameters


def perturbed(geometry=None, seed=0):
    """Extended parameters of a random prototype: lengths +-0.4 mm, offsets +-0.5 mm, angles +-0.5 deg."""
    rng = np.random.default_rng(seed)
    p = nominal_parameters(geometry or Geometry.paper())
    p[:5] += rng.uniform(-4e-4, 4e-4, 5)
    p[5:7] += rng.uniform(-5e-4, 5e-4, 2)
    p[7:14] += np.radians(rng.uniform(-0.5, 0.5, 7))
    return p

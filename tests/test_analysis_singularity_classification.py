"""Singularity classification: each kind found exactly on its singular set, located by
root-finding on independent quantities (closure margins, det A of the six-DOF model)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis import singularity as sg
from thrustvec_opt.model import attitude

GEOMS = {"paper": Geometry.paper(), "table1": Geometry.table1()}


def ray(alpha, beta):
    return attitude.euler_to_chart(alpha, beta)


def margin_root(mech, alpha, bar, lo, hi):
    return brentq(lambda b: mech.margins(alpha, b)[bar], lo, hi, xtol=1e-15, rtol=1e-15)


@pytest.mark.parametrize("name", GEOMS)
@pytest.mark.parametrize("alpha_deg, bar, kind", [(120.0, 1, "inverse"), (240.0, 2, "inverse"), (0.0, 0, "bar1_fold")])
def test_zero_at_closure_boundaries(name, alpha_deg, bar, kind):
    mech = Mechanism(GEOMS[name])
    alpha = math.radians(alpha_deg)
    beta = margin_root(mech, alpha, bar, math.radians(50), math.radians(80))
    while mech.margins(alpha, beta)[bar] < 0:  # step onto the reachable side of the root
        beta = np.nextafter(beta, 0.0)
    u = ray(alpha, beta)
    c = sg.classify(mech, u)
    assert bool(getattr(c, kind)) and c.singular
    assert c.mu < 1e-6  # mu ~ sqrt(margin) and the margin is ~1e-17 m^2 here
    # nearby inside: regular and positive
    inside = sg.classify(mech, ray(alpha, beta - math.radians(2)))
    assert not inside.singular and inside.mu > 1e-3
    if kind == "inverse":
        # B = dPhi/dd loses its column of the perpendicular bar
        assert c.B_rank_margin < 1e-7
    else:
        # bar 1 horizontal: the six-DOF model is regular (the pose continues into the
        # S1-above-R1 mode); the axis map folds, which is what mu measures
        assert abs(c.det_A) > 1e-2 and c.B_rank_margin > 0.1


@pytest.mark.parametrize("name", GEOMS)
@pytest.mark.parametrize("alpha_deg", [60.0, 180.0, 300.0, 30.0])
def test_zero_at_direct_singularity(name, alpha_deg):
    mech = Mechanism(GEOMS[name])
    alpha = math.radians(alpha_deg)
    # root of det dPhi/dx of the six-DOF model: independent of the measure's closed form
    f = lambda b: float(sg.classify(mech, ray(alpha, b)).det_A)  # noqa: E731
    bs = np.radians(np.linspace(1.0, 60.0, 60))
    vals = [f(b) for b in bs]
    k = next(i for i, v in enumerate(vals) if v <= 0)
    beta = brentq(f, bs[k - 1], bs[k], xtol=1e-14)
    c = sg.classify(mech, ray(alpha, beta), tol=1e-8)
    assert c.direct and c.mu < 1e-8
    assert sg.singularity_measure(mech, ray(alpha, beta - 1e-3)) > 1e-5
    # the ray search of nearest_singularity finds the same curve by the sign of det J_t
    near = sg.nearest_singularity(mech, n_alpha=12)
    i = int(np.argmin(np.abs(near.alpha - alpha)))
    assert near.kind[i] == "direct" and near.beta[i] == pytest.approx(beta, abs=1e-9)

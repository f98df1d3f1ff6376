"""Stroke extremes on a cone: the paper's D = 80.063 mm, brute-force sampling, stationarity, the
mechanism's mirror symmetry, and the kinematic (not the stroke-range) extreme."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.analysis.strokes import stroke_extreme_on_cone
from thrustvec_opt.errors import InputError

BETA = math.radians(36.6)


def test_the_papers_maximum_stroke_at_beta_max():
    # Section 6.1: D = 80.063 mm at alpha = 127.5 deg (the 0.1-deg sweep of the paper)
    d, alpha = stroke_extreme_on_cone(Mechanism(Geometry.table1()), BETA, 2, "max")
    assert d * 1e3 == pytest.approx(80.063, abs=1e-3)
    assert math.degrees(alpha) == pytest.approx(127.5, abs=0.1)


@pytest.mark.parametrize("slider", [2, 3])
@pytest.mark.parametrize("kind", ["max", "min"])
def test_extremes_agree_with_dense_sampling_and_are_stationary(slider, kind):
    mech = Mechanism(Geometry.paper())
    beta = math.radians(25.0)
    d, alpha = stroke_extreme_on_cone(mech, beta, slider, kind)
    assert 0.0 <= alpha < 2 * math.pi
    a = np.linspace(0.0, 2 * np.pi, 360_000, endpoint=False)
    sampled = mech.inverse(a, beta)[:, slider - 2]
    best = sampled.max() if kind == "max" else sampled.min()
    # no sample beats the refined extreme; the best sample is within its quadratic error of it
    assert (best <= d + 1e-15) if kind == "max" else (best >= d - 1e-15)
    assert abs(best - d) < 1e-9
    k = int(np.argmax(sampled) if kind == "max" else np.argmin(sampled))
    assert abs((a[k] - alpha + np.pi) % (2 * np.pi) - np.pi) < math.radians(0.01)
    # stationary there: the central difference of the stroke in alpha vanishes
    h = 1e-5
    slope = (mech.inverse(alpha + h, beta)[slider - 2] - mech.inverse(alpha - h, beta)[slider - 2]) / (2 * h)
    assert abs(slope) < 1e-8


def test_the_mirror_symmetry_swaps_the_sliders():
    # equal bars: mirrored in the plane y = 0 the mechanism swaps sliders 2 and 3, d2(a) = d3(-a)
    mech = Mechanism(Geometry.table1())
    for kind in ("max", "min"):
        d2, a2 = stroke_extreme_on_cone(mech, BETA, 2, kind)
        d3, a3 = stroke_extreme_on_cone(mech, BETA, 3, kind)
        assert d3 == pytest.approx(d2, abs=1e-12)
        assert abs((a2 + a3 + math.pi) % (2 * math.pi) - math.pi) < 1e-6  # a3 = -a2


def test_the_extreme_is_the_kinematics_not_the_stroke_range_and_a_geometry_is_accepted():
    tight = Geometry.table1().replace(stroke_max=0.05, stroke_min=-0.05)
    d, _ = stroke_extreme_on_cone(Mechanism(tight), BETA, 2, "max")
    assert d > 0.05  # beyond the range: what the range would have to be to sweep this cone
    assert stroke_extreme_on_cone(tight, BETA, 2, "max") == stroke_extreme_on_cone(Mechanism(tight), BETA, 2, "max")


@pytest.mark.parametrize("slider, kind", [(1, "max"), (4, "min"), (2, "mean")])
def test_bad_slider_or_kind_is_refused(slider, kind):
    with pytest.raises(InputError, match="slider must be 2 or 3 and kind 'max' or 'min'"):
        stroke_extreme_on_cone(Geometry.paper(), BETA, slider, kind)

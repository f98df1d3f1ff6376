"""Least-squares calibration of the extended model (issue 9): Table 1 to its rounding, what it
cannot separate, honest uncertainties on synthetic prototypes, refused input."""
from __future__ import annotations

import math

import numpy as np
import pytest
from calibration_helpers import perturbed
from scipy import stats

from thrustvec_opt.errors import GeometryError
from thrustvec_opt.studies.calibration import calibrate
from thrustvec_opt.studies.calibration_studies import synthetic_measurements, table1_measurements
from thrustvec_opt.studies.extended_model import EXTENDED_PARAMETER_NAMES, ExtendedModel, nominal_parameters


@pytest.fixture(scope="module")
def model():
    return ExtendedModel()


def test_table1_calibration_of_r(model):
    d, ab = table1_measurements()
    res = calibrate(d, ab, free=("r",), kind="strokes", sigma=1e-7 / math.sqrt(12), model=model)
    # The table is printed to 1e-4 mm: the fit reproduces every value to within one unit of
    # the last digit (0.53e-4 mm at worst: the authors' own rounding is not exact to 0.5e-4).
    assert res.max_abs < 1e-7
    assert res.value("r") == pytest.approx(0.06841, abs=5e-8)
    # The residual scatter is that of uniform rounding (sigma = 1e-4 mm / sqrt(12)).
    assert 0.6 < res.rms / (1e-7 / math.sqrt(12)) < 1.4


def test_table1_cannot_separate_bar_lengths_from_R(model):
    d, ab = table1_measurements()
    res = calibrate(d, ab, free=("l1", "l2", "l3", "r", "R"), kind="strokes", model=model)
    assert res.max_abs < 1e-7
    # r is pinned to micrometres while l and R wander together along one weak direction.
    assert res.value("r") == pytest.approx(0.06841, abs=1e-7)
    assert res.uncertainty("r") < 1e-7
    assert min(res.uncertainty(n) for n in ("l1", "l2", "l3", "R")) > 10 * res.uncertainty("r")
    weak = res.weak_directions(1e-2)
    assert len(weak) == 1
    assert set(weak[0]["combination"]) == {"l1", "l2", "l3", "R"}
    corr = res.correlation
    assert corr[0, 4] > 0.9 and corr[1, 4] > 0.9


def test_synthetic_calibration_recovers_truth_within_uncertainty(model):
    sigma_deg = 0.05
    A, B = np.meshgrid(np.radians(np.arange(0, 360, 30.0)), np.radians([10.0, 22.0, 36.6]))
    ab = np.vstack([[0.0, 0.0], np.stack([A.ravel(), B.ravel()], axis=-1)])
    chi2, k, z_all = 0.0, 0, []
    seeds = range(5)
    for seed in seeds:
        p_true = perturbed(seed=100 + seed)
        d, meas = synthetic_measurements(p_true, ab, sigma_deg, seed, model=model)
        res = calibrate(d, meas, free=EXTENDED_PARAMETER_NAMES, kind="attitude", sigma=math.radians(sigma_deg),
                        model=model)
        e = res.parameters - p_true
        chi2 += float(e @ np.linalg.solve(res.covariance, e))
        k += e.size
        z_all.append(e / res.std)
        # the residual-based sigma estimate agrees with the noise that was added
        assert 0.7 < math.sqrt(res.rms**2 * 2 * ab.shape[0] / res.dof) / math.radians(sigma_deg) < 1.3
    lo, hi = stats.chi2.ppf([0.001, 0.999], k)
    assert lo < chi2 < hi
    z = np.concatenate(z_all)
    assert np.mean(np.abs(z) < 2.0) > 0.85  # ~95 % coverage of the 2-sigma intervals


def test_calibrate_rejects_bad_input(model):
    d, ab = table1_measurements()
    with pytest.raises(ValueError, match="free"):
        calibrate(d, ab, free=("r", "bogus"), model=model)
    with pytest.raises(ValueError, match="kind"):
        calibrate(d, ab, free=("r",), kind="angles", model=model)
    with pytest.raises(ValueError, match="same number"):
        calibrate(d[:5], ab, free=("r",), model=model)
    with pytest.raises(GeometryError, match="unknown extended parameter"):
        nominal_parameters(lengths=1.0)
    with pytest.raises(GeometryError, match="l2"):
        model.inverse(np.zeros(2), nominal_parameters(l2=-0.1))

"""The calibration studies: Table 1 as data (the paper module's corrected table, nothing typed
twice), simulated prototype data, and the two studies ``thrustvec calibrate`` prints."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.errors import InputError
from thrustvec_opt.model import attitude
from thrustvec_opt.studies import paper
from thrustvec_opt.studies.calibration_studies import (
    SYNTHETIC_ERRORS,
    TABLE1_FREE_SETS,
    synthetic_measurements,
    synthetic_study,
    table1_measurements,
    table1_study,
)
from thrustvec_opt.studies.extended_model import EXTENDED_PARAMETER_NAMES, ExtendedModel, nominal_parameters


@pytest.fixture(scope="module")
def model():
    return ExtendedModel()


def test_table1_typo_row_fixed_by_mirror_symmetry():
    rows = {int(r[0]): r for r in paper.table1_corrected()[:, 1:]}
    pairs = [(a, 360 - a) for a in rows if 360 - a in rows]
    assert len(pairs) >= 16
    for a, b in pairs:
        assert rows[a][2] == rows[b][3] and rows[a][3] == rows[b][2], (a, b)
    assert (rows[190][2], rows[190][3]) == (34.7984, 52.8458)


def test_calibration_data_are_the_paper_modules_corrected_table():
    strokes, attitudes = table1_measurements()
    corrected = paper.table1_corrected()
    np.testing.assert_array_equal(strokes, corrected[:, 3:5] / 1000.0)
    np.testing.assert_array_equal(attitudes, np.radians(corrected[:, 1:3]))
    # the correction touches exactly the two cells documented (row alpha = 190 deg), by the
    # amounts the mirror rows give; every other cell is the printed one
    printed = paper.TABLE1_PRINTED
    changed = np.argwhere(corrected != printed)
    assert changed.tolist() == [[12, 3], [12, 4]] and printed[12, 1] == 190
    assert (printed[12, 3], printed[12, 4]) == (37.7984, 52.5458)
    assert (corrected[12, 3], corrected[12, 4]) == (34.7984, 52.8458)
    np.testing.assert_allclose(strokes[12], [0.0347984, 0.0528458], rtol=0, atol=1e-16)


def test_synthetic_measurements_without_noise_are_the_kinematics(model):
    a = np.radians([10.0, 127.5, 232.7, 300.0])
    b = np.radians([5.0, 36.6, 36.6, 20.0])
    ab = np.stack([a, b], axis=-1)
    d, meas = synthetic_measurements(nominal_parameters(), ab, 0.0, seed=1, model=model)
    # nominal parameters: the closed-form strokes, and the sensor reads the true attitude
    np.testing.assert_allclose(d, Mechanism(Geometry.paper()).inverse(a, b), atol=1e-13)
    np.testing.assert_allclose(meas, ab, atol=1e-12)
    # with noise: the strokes stay exact, the tilt error has the stated size, the seed fixes it
    sigma_deg = 0.05
    d1, m1 = synthetic_measurements(nominal_parameters(), ab, sigma_deg, seed=1, model=model)
    _, m2 = synthetic_measurements(nominal_parameters(), ab, sigma_deg, seed=1, model=model)
    np.testing.assert_array_equal(d1, d)
    np.testing.assert_array_equal(m1, m2)
    err = attitude.euler_to_tilt(m1[:, 0], m1[:, 1]) - attitude.euler_to_tilt(a, b)
    expected = np.random.default_rng(1).normal(0.0, math.radians(sigma_deg), size=(4, 2))
    np.testing.assert_allclose(err, expected, atol=1e-12)


def test_table1_study_fits_each_free_set_to_the_rounding(model):
    results = table1_study(model)
    assert [r.free for r in results] == [tuple(f) for f in TABLE1_FREE_SETS]
    for r in results:
        # Table 1 is printed to 1e-4 mm: every fit explains it to about one unit of the last digit
        assert r.kind == "strokes" and r.max_abs < 1e-7
        assert r.sigma == pytest.approx(1e-7 / math.sqrt(12), rel=1e-15)
        assert r.value("r") == pytest.approx(0.06841, abs=1e-7)


def test_synthetic_study_prototypes_lie_in_their_error_box(model):
    study = synthetic_study(1, first_seed=100, model=model)
    assert study.dof == 14 and study.chi2.shape == (1,) and study.attitudes.shape == (37, 2)
    assert study.results[0].free == EXTENDED_PARAMETER_NAMES and study.results[0].kind == "attitude"
    e = study.true_parameters[0] - nominal_parameters()
    box = np.repeat([SYNTHETIC_ERRORS["lengths"], SYNTHETIC_ERRORS["offsets"], SYNTHETIC_ERRORS["angles"]],
                    [5, 2, 7])
    assert np.all(np.abs(e) <= box) and np.all(e != 0.0)
    # the chi-square is the error against the reported covariance (recomputed here)
    err = study.results[0].parameters - study.true_parameters[0]
    assert study.chi2[0] == pytest.approx(err @ np.linalg.solve(study.results[0].covariance, err), rel=1e-12)
    # commanded attitudes: home and a 12 x 3 grid up to the paper's beta_max
    assert np.degrees(study.attitudes[:, 1]).max() == pytest.approx(paper.BETA_MAX_DEG)


@pytest.mark.parametrize("kwargs, match", [
    ({"seeds": 0}, "seeds must be an integer >= 1"),
    ({"seeds": True}, "seeds must be an integer >= 1"),
    ({"seeds": 1, "sensor_sigma": 0.0}, "sensor_sigma must be a positive number"),
    ({"seeds": 1, "sensor_sigma": float("nan")}, "sensor_sigma must be a positive number"),
])
def test_synthetic_study_refuses_bad_options(kwargs, match):
    with pytest.raises(InputError, match=match):
        synthetic_study(**kwargs)

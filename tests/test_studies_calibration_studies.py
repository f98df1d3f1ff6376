"""The calibration studies: Table 1 as data (the paper module's corrected table, nothing typed
twice), simulated prototype data, and the two studies ``thrustvec calibrate`` prints."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.errors import InputError, WorkspaceError
from thrustvec_opt.model import attitude
from thrustvec_opt.studies import calibration_studies, paper
from thrustvec_opt.studies.calibration_studies import (
    SYNTHETIC_ERRORS,
    TABLE1_FREE_SETS,
    synthetic_measurements,
    synthetic_study,
    table1_measurements,
    table1_study,
)
from thrustvec_opt.studies.extended_model import EXTENDED_PARAMETER_NAMES, ExtendedModel, nominal_parameters
from thrustvec_opt.util import resources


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


# the seeds 100..139 of the issue whose fits failed or printed CasADi warnings: the symmetric model's
# forward kinematics, the start of the fit (120, 122, 126) and of its final Jacobians (with the fitted
# lengths: 125, 139), did not reach their strokes at beta = 36.6 deg; 107 and 117 printed NaN
# evaluations of the fit started there
RIM_SEEDS = (107, 117, 120, 122, 125, 126, 139)


def test_prototypes_whose_strokes_the_start_geometry_cannot_reach_calibrate(model, capfd):
    chi2 = []
    for seed in RIM_SEEDS:
        study = synthetic_study(1, first_seed=seed, model=model)
        chi2.append(study.chi2[0])
        if seed == 120:
            # what made the old start fail is still true: the start geometry (the paper's) has no
            # pose for this prototype's strokes at sample 31 (beta = 36.6 deg), the prototype has
            p_true = study.true_parameters[0]
            d, _ = synthetic_measurements(p_true, study.attitudes, 0.0, seed, model=model)
            with pytest.raises(WorkspaceError, match="not reachable"):
                Mechanism(Geometry.paper()).forward(d[31] - p_true[5:7])
            assert np.degrees(study.attitudes[31, 1]) == pytest.approx(36.6)
        # the fit finds the truth within the uncertainty it reports (5 sigma per parameter)
        err = study.results[0].parameters - study.true_parameters[0]
        assert np.all(np.abs(err) < 5 * study.results[0].std), (seed, err / study.results[0].std)
    # honest uncertainties over these fits: chi-square of 7 x 14 dof, a two-sided 99.9 % interval
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], 14 * len(RIM_SEEDS))
    assert lo < sum(chi2) < hi, chi2
    captured = capfd.readouterr()
    assert "WARNING" not in captured.err + captured.out


@pytest.mark.parametrize("sigma_deg, seed", [(1e-4, 100), (0.5, 125)])
def test_the_ends_of_the_noise_range_calibrate(model, sigma_deg, seed):
    # 1e-4 deg: IPOPT stalls at a round-off floor of the dual infeasibility (~2e-10) short of its
    # tol 1e-12 (it gave up with Error_In_Step_Computation); 0.5 deg: noisy samples near the rim
    study = synthetic_study(1, first_seed=seed, sensor_sigma=math.radians(sigma_deg), model=model)
    rms_deg = math.degrees(study.results[0].rms)
    # the residual rms is the noise less the share of the 14 fitted dof (74 residuals)
    assert 0.6 * sigma_deg < rms_deg < 1.2 * sigma_deg, rms_deg
    assert stats.chi2.ppf(0.0005, 14) < study.chi2[0] < stats.chi2.ppf(0.9995, 14)


def test_synthetic_study_shows_progress_when_it_takes_long(model, monkeypatch, capsys):
    monkeypatch.setattr(resources, "LOG_INTERVAL", 0.0)
    synthetic_study(1, model=model, progress=True)
    assert "synthetic prototypes: 1/1 prototypes (100 %" in capsys.readouterr().err
    assert 5 * calibration_studies._SECONDS_PER_PROTOTYPE > 2.0  # the default five: progress shown


@pytest.mark.parametrize("kwargs, match", [
    ({"seeds": 0}, r"seeds must be an integer in \[1, 100\]"),
    ({"seeds": True}, r"seeds must be an integer in \[1, 100\]"),
    ({"seeds": 101}, r"seeds must be an integer in \[1, 100\] \(~0.6 s each\), got 101"),
    ({"seeds": 10**9}, r"seeds must be an integer in \[1, 100\]"),
    ({"seeds": 1, "sensor_sigma": 0.0}, r"sensor_sigma must be a number in \[1.74533e-06, 0.00872665\] rad"),
    ({"seeds": 1, "sensor_sigma": float("nan")}, "sensor_sigma must be a number in"),
    ({"seeds": 1, "sensor_sigma": 1e308}, r"\(1e-4 to 0.5 deg\), got 1e\+308"),
    ({"seeds": 1, "sensor_sigma": "0.1"}, "sensor_sigma must be a number in"),
    ({"seeds": 1, "first_seed": -1}, "first_seed must be an integer >= 0, got -1"),
])
def test_synthetic_study_refuses_bad_options(kwargs, match):
    with pytest.raises(InputError, match=match):
        synthetic_study(**kwargs)

"""Extended parametric model and least-squares calibration (issue 9)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, stats

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.errors import GeometryError
from thrustvec_opt.model import attitude
from thrustvec_opt.studies.calibration import (
    EXTENDED_PARAMETER_NAMES,
    TABLE1,
    ExtendedModel,
    calibrate,
    nominal_parameters,
    synthetic_measurements,
    table1_measurements,
)

IDX = {n: i for i, n in enumerate(EXTENDED_PARAMETER_NAMES)}


@pytest.fixture(scope="module")
def model():
    return ExtendedModel()


def _grid():
    a = np.radians([0.0, 47.0, 127.5, 200.0, 232.7, 300.0, 350.0])
    b = np.radians([0.0, 12.0, 25.0, 36.6, 8.0, 33.0, 20.0])
    return a, b


def _perturbed(geometry=None, seed=0):
    rng = np.random.default_rng(seed)
    p = nominal_parameters(geometry or Geometry.paper())
    p[:5] += rng.uniform(-4e-4, 4e-4, 5)
    p[5:7] += rng.uniform(-5e-4, 5e-4, 2)
    p[7:14] += np.radians(rng.uniform(-0.5, 0.5, 7))
    return p


def _reference_strokes(p, alpha, beta):
    """Independent solve of the same physical mechanism: ZYZ Euler rotation (paper eq. 1) with a
    free spin gamma, origin free, by scipy on the raw constraint equations."""
    l1, l2, l3, r, R, o2, o3, th2, th3, ph2, ph3, tx, ty, az = p
    th = (0.0, 2 * np.pi / 3 + th2, 4 * np.pi / 3 + th3)
    ph = (0.0, 2 * np.pi / 3 + ph2, 4 * np.pi / 3 + ph3)

    def rz(x):
        return np.array([[np.cos(x), -np.sin(x), 0], [np.sin(x), np.cos(x), 0], [0, 0, 1]])

    def ry(x):
        return np.array([[np.cos(x), 0, np.sin(x)], [0, 1, 0], [-np.sin(x), 0, np.cos(x)]])

    def joints(x):
        T = rz(alpha) @ ry(beta) @ rz(x[0])
        return T, [T @ np.array([r * np.cos(f), r * np.sin(f), 0]) + x[1:4] for f in ph]

    def residual(x):
        _, S = joints(x)
        res = [S[i] @ np.array([-np.sin(th[i]), np.cos(th[i]), 0]) for i in range(3)]
        res.append(np.sum((S[0] - np.array([R, 0, 0])) ** 2) - l1**2)
        return res

    x0 = np.array([-alpha, 0.0, 0.0, -math.sqrt(l1**2 - (R - r) ** 2)])
    x, *_ = optimize.fsolve(residual, x0, xtol=1e-14, full_output=True)
    assert np.max(np.abs(residual(x))) < 1e-14
    T, S = joints(x)
    d = []
    zh1 = math.sqrt(l1**2 - (R - r) ** 2)
    for i, (li, oi) in zip((1, 2), ((l2, o2), (l3, o3))):
        h = (S[i] - R * np.array([np.cos(th[i]), np.sin(th[i]), 0])) @ np.array([np.cos(th[i]), np.sin(th[i]), 0])
        z = S[i][2] + math.sqrt(li**2 - h**2)
        d.append(math.sqrt(li**2 - (R - r) ** 2) - zh1 - z + oi)
    m = np.array([tx, ty, math.sqrt(1 - tx**2 - ty**2)])
    return np.array(d), rz(az) @ T @ m


def test_nominal_extended_model_matches_closed_form(model):
    for g in (Geometry.paper(), Geometry.table1()):
        a, b = _grid()
        u = attitude.euler_to_chart(a, b)
        d, h = model.inverse(u, nominal_parameters(g))
        np.testing.assert_allclose(d, Mechanism(g).inverse(a, b), atol=1e-13)
        np.testing.assert_allclose(h, attitude.euler_to_axis(a, b), atol=1e-13)


def test_extended_model_matches_independent_euler_solve(model):
    for seed in range(3):
        p = _perturbed(seed=seed)
        a, b = _grid()
        d, h = model.inverse(attitude.euler_to_chart(a, b), p)
        for i in range(a.size):
            d_ref, h_ref = _reference_strokes(p, a[i], b[i])
            np.testing.assert_allclose(d[i], d_ref, atol=1e-11)
            np.testing.assert_allclose(h[i], h_ref, atol=1e-11)


def test_angular_offsets_produce_twist_only_when_asymmetric(model):
    # Symmetric joints: zero twist (the paper's gamma = -alpha); asymmetric: non-zero twist.
    u = attitude.euler_to_chart(np.radians(70.0), np.radians(30.0))
    assert abs(model.pose(u, nominal_parameters())["twist"]) < 1e-14
    assert abs(model.pose(u, nominal_parameters(theta2=0.01))["twist"]) > 1e-4


def test_forward_inverts_inverse_with_offsets(model):
    p = _perturbed(seed=4)
    a, b = _grid()
    u = attitude.euler_to_chart(a, b)
    d, h = model.inverse(u, p)
    u_back, h_back = model.forward(d, p)
    np.testing.assert_allclose(u_back, u, atol=1e-12)
    np.testing.assert_allclose(h_back, h, atol=1e-12)


def test_forward_jacobians_match_finite_differences(model):
    p = _perturbed(seed=5)
    d = Mechanism(Geometry.paper()).inverse(np.radians([127.5, 232.7]), np.radians([36.6, 20.0]))
    Ju, Jh, _ = model.forward_jacobians(d, p)
    for j in range(len(p)):
        eps = 1e-6 if j < 7 else 1e-6
        pp, pm = p.copy(), p.copy()
        pp[j] += eps
        pm[j] -= eps
        up, hp = model.forward(d, pp)
        um, hm = model.forward(d, pm)
        np.testing.assert_allclose(Ju[..., j], (up - um) / (2 * eps), atol=2e-7, err_msg=EXTENDED_PARAMETER_NAMES[j])
        np.testing.assert_allclose(Jh[..., j], (hp - hm) / (2 * eps), atol=2e-7, err_msg=EXTENDED_PARAMETER_NAMES[j])


def test_table1_typo_row_fixed_by_mirror_symmetry():
    rows = {int(r[0]): r for r in TABLE1}
    pairs = [(a, 360 - a) for a in rows if 360 - a in rows]
    assert len(pairs) >= 16
    for a, b in pairs:
        assert rows[a][2] == rows[b][3] and rows[a][3] == rows[b][2], (a, b)
    assert (rows[190][2], rows[190][3]) == (34.7984, 52.8458)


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
        p_true = _perturbed(seed=100 + seed)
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

"""Tolerance sensitivity, error budget and the prototype's misses (issue 9)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.errors import GeometryError
from thrustvec_opt.model import attitude
from thrustvec_opt.studies.extended_model import EXTENDED_PARAMETER_NAMES, ExtendedModel, nominal_parameters
from thrustvec_opt.studies.sensitivity import (
    PLAUSIBLE_TOLERANCES,
    attitude_sensitivity,
    error_budget,
    explain_misses,
    tangent_basis,
    tolerance_vector,
)

IDX = {n: i for i, n in enumerate(EXTENDED_PARAMETER_NAMES)}
ALPHA = np.radians([0.0, 127.5, 232.7, 300.0, 45.0])
BETA = np.radians([20.0, 36.6, 36.6, 30.0, 3.0])


@pytest.fixture(scope="module")
def model():
    return ExtendedModel()


def _tangent_error(n, alpha, beta):
    e_b, e_a = tangent_basis(alpha, beta)
    return np.stack([np.sum(e_b * n, -1), np.sum(e_a * n, -1)], -1)


def test_geometry_sensitivity_matches_perturbed_mechanism_forward(model):
    g = Geometry.paper()
    G = attitude_sensitivity(g, ALPHA, BETA, measured=False, model=model)
    d_cmd = Mechanism(g).inverse(ALPHA, BETA)
    eps = 1e-6
    for j, name in enumerate(("l1", "l2", "l3", "r", "R")):
        axes = []
        for sgn in (1, -1):
            gp = g.replace(**{name: getattr(g, name) + sgn * eps})
            res = Mechanism(gp).forward(d_cmd)
            axes.append(attitude.euler_to_axis(res.alpha, res.beta))
        fd = _tangent_error((axes[0] - axes[1]) / (2 * eps), ALPHA, BETA)
        np.testing.assert_allclose(G[..., j], fd, atol=1e-6, err_msg=name)


def test_zero_offset_sensitivity_matches_shifted_strokes(model):
    g = Geometry.paper()
    G = attitude_sensitivity(g, ALPHA, BETA, measured=False, model=model)
    mech = Mechanism(g)
    d_cmd = mech.inverse(ALPHA, BETA)
    eps = 1e-6
    for k, name in ((0, "o2"), (1, "o3")):
        shift = np.zeros(2)
        shift[k] = eps
        # reading = model stroke + o: the slider is really at d_cmd - o.
        ap = mech.forward(d_cmd - shift)
        am = mech.forward(d_cmd + shift)
        fd = _tangent_error((attitude.euler_to_axis(ap.alpha, ap.beta) - attitude.euler_to_axis(am.alpha, am.beta))
                            / (2 * eps), ALPHA, BETA)
        np.testing.assert_allclose(G[..., IDX[name]], fd, atol=1e-6, err_msg=name)


def test_joint_and_sensor_sensitivity_matches_extended_forward(model):
    g = Geometry.paper()
    G = attitude_sensitivity(g, ALPHA, BETA, measured=True, model=model)
    p0 = nominal_parameters(g)
    d_cmd = Mechanism(g).inverse(ALPHA, BETA)
    eps = 1e-7
    for name in ("theta2", "theta3", "phi2", "phi3", "tilt_x", "tilt_y", "azimuth"):
        hs = []
        for sgn in (1, -1):
            p = p0.copy()
            p[IDX[name]] += sgn * eps
            hs.append(model.forward(d_cmd, p)[1])
        fd = _tangent_error((hs[0] - hs[1]) / (2 * eps), ALPHA, BETA)
        np.testing.assert_allclose(G[..., IDX[name]], fd, atol=1e-6, err_msg=name)


def test_sensor_sensitivity_analytic(model):
    G = attitude_sensitivity(None, ALPHA, BETA, model=model)
    # An azimuth error rotates the reported axis about z: d alpha = 1, d beta = 0.
    np.testing.assert_allclose(G[:, 0, IDX["azimuth"]], 0.0, atol=1e-12)
    np.testing.assert_allclose(G[:, 1, IDX["azimuth"]], np.sin(BETA), atol=1e-12)
    # A mounting tilt is an angle error of its own size in the platform frame (norm 1).
    for name in ("tilt_x", "tilt_y"):
        np.testing.assert_allclose(np.linalg.norm(G[:, :, IDX[name]], axis=1), 1.0, atol=1e-12)
    # The true axis does not depend on how the sensor is mounted.
    Gt = attitude_sensitivity(None, ALPHA, BETA, measured=False, model=model)
    np.testing.assert_allclose(Gt[:, :, [IDX["tilt_x"], IDX["tilt_y"], IDX["azimuth"]]], 0.0, atol=1e-14)


def test_error_budget_against_monte_carlo(model):
    g = Geometry.paper()
    a, b = np.radians(300.0), np.radians(36.6)
    eb = error_budget(g, a, b, PLAUSIBLE_TOLERANCES, model=model)
    t = tolerance_vector(PLAUSIBLE_TOLERANCES)
    p0 = nominal_parameters(g)
    d_cmd = Mechanism(g).inverse(a, b)[None, :]
    n_cmd = attitude.euler_to_axis(a, b)
    rng = np.random.default_rng(7)

    def angle(dp):
        h = model.forward(d_cmd, p0 + dp, guess=n_cmd[:2])[1][0]
        return math.degrees(float(attitude.angle_between(h, n_cmd)))

    uniform = [angle(rng.uniform(-t, t)) for _ in range(150)]
    rms = math.sqrt(np.mean(np.square(uniform)))
    assert rms == pytest.approx(float(eb.rms_angle), rel=0.2)
    # The first-order worst case is the maximum over the box of the linearised error; at this
    # most sensitive attitude the nonlinear error at random box vertices exceeds it by up to
    # ~15 % (second-order terms of a 4 deg error), so the check is to 25 %.
    vertices = [angle(t * rng.choice([-1.0, 1.0], size=t.size)) for _ in range(150)]
    assert 0.75 * float(eb.worst_angle) < max(vertices) < 1.25 * float(eb.worst_angle)
    # Component bounds: |d beta| <= worst_beta, and the angle bound sits between the
    # component bounds and their root-sum-square.
    wb, wa = float(eb.worst_beta), float(eb.worst_alpha) * math.sin(b)
    assert max(wb, wa) <= float(eb.worst_angle) <= math.hypot(wb, wa) + 1e-12


def test_explain_misses_reproduces_the_measured_attitudes(model):
    ln = explain_misses(method="least-norm", model=model)
    mm = explain_misses(method="min-max", model=model)
    for ex in (ln, mm):
        # "predicted" comes from the nonlinear model at p_nom + dp
        np.testing.assert_allclose(ex.predicted, ex.target, atol=1e-6)
        assert np.all(np.abs(ex.scaled) <= ex.max_scaled + 1e-12)
    # the min-max solution cannot need a larger worst parameter than the least-norm one
    assert mm.max_scaled <= ln.max_scaled + 1e-9
    # and the least-norm one has the smaller 2-norm
    assert np.linalg.norm(ln.scaled) <= np.linalg.norm(mm.scaled) + 1e-9


def test_sensor_only_cannot_fit_four_numbers_exactly(model):
    ex = explain_misses(free=("tilt_x", "tilt_y", "azimuth"), model=model)
    # 3 parameters, 4 equations: a least-squares fit that leaves a residual
    assert np.max(np.abs(ex.predicted - ex.target)) > 1e-3
    with pytest.raises(ValueError, match="min-max"):
        explain_misses(free=("tilt_x", "tilt_y", "azimuth"), method="min-max", model=model)


def test_bad_tolerances_rejected():
    with pytest.raises(GeometryError, match="bogus"):
        tolerance_vector({"bogus": 1e-3})
    with pytest.raises(GeometryError, match="r"):
        tolerance_vector({"r": -1e-3})
    with pytest.raises(ValueError, match="method"):
        explain_misses(method="fancy")

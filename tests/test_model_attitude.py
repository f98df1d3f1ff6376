"""attitude: the conversions between (alpha, beta), the axis n, the chart u and the tilt q.

Expected values from geometry: unit length, inverse-then-forward round trips, the chart's
smoothness through home (where the Euler angles are singular), and tiny angles.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrustvec_opt import InputTypeError, WorkspaceError
from thrustvec_opt.model import attitude

alphas = st.floats(0.0, 2 * math.pi, exclude_max=True)
betas = st.floats(1e-6, math.radians(89.0))


@given(alphas, betas)
def test_euler_axis_round_trip(a, b):
    n = attitude.euler_to_axis(a, b)
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-15)
    a2, b2 = attitude.axis_to_euler(n)
    assert float(b2) == pytest.approx(b, abs=1e-12)
    # precession is defined up to 2 pi; compare on the circle
    assert abs(math.remainder(float(a2) - a, 2 * math.pi)) * math.sin(b) < 1e-12


@given(alphas, betas)
def test_chart_is_the_axis_projection_and_round_trips(a, b):
    u = attitude.euler_to_chart(a, b)
    np.testing.assert_allclose(u, math.sin(b) * np.array([math.cos(a), math.sin(a)]), atol=1e-15)
    np.testing.assert_allclose(attitude.chart_to_axis(u), attitude.euler_to_axis(a, b), atol=1e-14)
    np.testing.assert_allclose(attitude.axis_to_chart(attitude.chart_to_axis(u)), u, atol=1e-15)


@given(alphas, betas)
def test_tilt_round_trip_and_length_is_nutation(a, b):
    q = attitude.euler_to_tilt(a, b)
    assert np.linalg.norm(q) == pytest.approx(b, rel=1e-15)
    a2, b2 = attitude.tilt_to_euler(q)
    assert float(b2) == pytest.approx(b, rel=1e-14)
    assert abs(math.remainder(float(a2) - a, 2 * math.pi)) * b < 1e-13


def test_home_is_regular_in_the_chart_and_conventional_in_euler():
    # two precessions at the same tiny nutation are the same axis up to beta: the chart sees
    # nearby points, the Euler angles see alpha jump by pi (the singularity of the description)
    u1 = attitude.euler_to_chart(0.0, 1e-9)
    u2 = attitude.euler_to_chart(math.pi, 1e-9)
    assert np.linalg.norm(u1 - u2) == pytest.approx(2e-9, rel=1e-9)
    a, b = attitude.chart_to_euler(np.zeros(2))
    assert float(a) == 0.0 and float(b) == 0.0


def test_angle_between_is_accurate_for_tiny_angles():
    b = 1e-10
    n1 = attitude.euler_to_axis(0.3, 0.0)
    n2 = attitude.euler_to_axis(0.3, b)
    # arccos(dot) would give 0 here (dot rounds to 1); the cross/dot form keeps 1e-10
    assert float(attitude.angle_between(n1, n2)) == pytest.approx(b, rel=1e-6)
    assert float(attitude.angle_between(n1, -n1)) == pytest.approx(math.pi)


def test_broadcasting_shapes():
    a = np.linspace(0, 1, 4)[:, None]
    b = np.linspace(0.1, 0.5, 3)[None, :]
    assert attitude.euler_to_axis(a, b).shape == (4, 3, 3)
    assert attitude.euler_to_chart(a, b).shape == (4, 3, 2)
    assert attitude.axis_to_euler(np.ones((5, 3)))[0].shape == (5,)


@pytest.mark.parametrize("call, match", [
    (lambda: attitude.chart_to_axis([0.8, 0.7]), r"\|u\| = 1.063\d* must be < 1"),
    (lambda: attitude.axis_to_chart([0.0, 1.0, -0.1]), "n_z > 0 only"),
    (lambda: attitude.euler_to_chart(0.0, math.radians(90.0)), "beta| < 90 deg"),
    (lambda: attitude.axis_to_euler([0.0, 0.0, 0.0]), "non-zero vector"),
    (lambda: attitude.euler_to_axis(float("nan"), 0.1), "alpha must be finite"),
])
def test_out_of_chart_and_non_finite_input_is_refused_by_name(call, match):
    with pytest.raises(WorkspaceError, match=match):
        call()


def test_non_numeric_input_is_a_type_error():
    with pytest.raises(InputTypeError, match="alpha"):
        attitude.euler_to_axis("10", 0.1)

"""The input rules and refusals of the kinematics, one function at a time: what passes, what is
refused with which error, and which sample and branch the message names."""
from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, InputError, InputTypeError, ShapeError, WorkspaceError
from thrustvec_opt.kinematics import arrays
from thrustvec_opt.model.symbolic import build_functions


@pytest.mark.parametrize("bad", [True, "0.1", None, 1 + 2j, [0.1, "x"]])
def test_only_real_numbers_pass(bad):
    with pytest.raises(InputTypeError):
        arrays.finite_array("alpha", bad)


def test_finite_array_converts_and_names_the_first_non_finite_value():
    out = arrays.finite_array("beta", [1, 2])
    assert out.dtype == np.float64 and out.tolist() == [1.0, 2.0]
    with pytest.raises(WorkspaceError, match=r"beta must be a finite number, got inf at index 2") as err:
        arrays.finite_array("beta", [0.0, 1.0, np.inf, np.nan])
    assert err.value.index == 2


def test_options():
    arrays.check_option("tol [m]", 0.0)
    arrays.check_option("max_iter", np.int64(3), integer=True, minimum=1)
    with pytest.raises(InputTypeError, match="max_iter must be an integer"):
        arrays.check_option("max_iter", 3.0, integer=True, minimum=1)
    with pytest.raises(InputTypeError, match="a real number"):
        arrays.check_option("tol [m]", True)
    with pytest.raises(InputError, match=r"tol \[m\] must be finite and >= 0"):
        arrays.check_option("tol [m]", -1e-9)


def test_attitudes_broadcast_flat_and_are_refused_outside_the_hemisphere():
    a, b, shape = arrays.euler_inputs(np.zeros((3, 1)), np.array([0.1, 0.2]))
    assert shape == (3, 2) and a.shape == b.shape == (6,) and b.tolist() == [0.1, 0.2] * 3
    with pytest.raises(WorkspaceError, match="outside the mechanism's hemisphere") as err:
        arrays.euler_inputs(0.0, [0.1, math.pi / 2])
    assert err.value.branch == "hemisphere" and err.value.index == 1
    with pytest.raises(InputError, match="too large"):
        arrays.euler_inputs(arrays.ALPHA_LIMIT * 1.01, 0.1)
    with pytest.raises(ShapeError, match="alpha of shape \\(2,\\) and beta of shape \\(3,\\)"):
        arrays.euler_inputs([0.0, 1.0], [0.1, 0.2, 0.3])


def test_chart_points_and_guesses():
    flat, shape = arrays.chart_inputs(np.zeros((2, 3, 2)))
    assert flat.shape == (6, 2) and shape == (2, 3)
    with pytest.raises(WorkspaceError, match=r"\|u\| >= 1") as err:
        arrays.chart_inputs([[0.1, 0.0], [0.6, 0.8]])
    assert err.value.index == 1
    with pytest.raises(ShapeError, match="last dimension of 2"):
        arrays.chart_inputs([0.1, 0.2, 0.3])
    assert arrays.guess_inputs(None, (2, 2)).tolist() == [[0.0, 0.0]] * 4
    guess = np.array([0.1, -0.2])
    g = arrays.guess_inputs(guess, (3,))
    assert g.tolist() == [[0.1, -0.2]] * 3
    g[0, 0] = 5.0   # a new array: Newton writes its iterates there, not into the caller's guess
    assert guess.tolist() == [0.1, -0.2]
    with pytest.raises(ShapeError, match="guess must be chart points"):
        arrays.guess_inputs(np.zeros((2, 2)), (3,))


def test_refusals_name_the_first_sample_and_its_branch():
    margins = np.array([[1.0, 1.0, -1.0], [1.0, -2.0, -1.0], [1.0, 1.0, 1.0]])   # 3 bars x 3 samples
    a, b = np.array([0.0, 0.5, 1.0]), np.array([0.1, 0.2, 0.3])
    with pytest.raises(WorkspaceError, match=r"bar 2 \(P2-R2-S2\) cannot close") as err:
        arrays.check_margins(margins, arrays.describe_euler(a, b))
    assert err.value.index == 1 and err.value.attitude == (0.5, 0.2)
    g = Geometry.paper()
    d = np.array([[0.0, 0.0], [0.01, g.stroke_max + 1e-6]])
    with pytest.raises(WorkspaceError, match="stroke_max") as err:
        arrays.check_stroke_range(g, d, arrays.describe_chart(np.array([[0.0, 0.0], [0.3, 0.0]])))
    assert err.value.index == 1 and err.value.branch == "stroke_max d3"
    assert arrays.check_stroke_range(g, d[:1], arrays.describe_euler(a, b)) is not None


def test_casadi_columns_in_and_out():
    A, B = np.arange(4.0).reshape(2, 2), np.arange(4.0, 8.0).reshape(2, 2)
    np.testing.assert_array_equal(arrays.unstack(np.hstack([A, B]), 2, 2, 2), [A, B])
    fns = build_functions(Geometry.paper().parameters)
    d, m = arrays.eval_columns(fns.ik_chart, np.zeros((2, 0)))
    assert d.shape == (2, 0) and m.shape == (3, 0)
    J = arrays.eval_columns(fns.jac_chart, np.zeros((2, 3)))
    assert arrays.unstack(J, 3, 2, 2).shape == (3, 2, 2)

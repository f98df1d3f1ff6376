"""The lazy grid of a sweep: product order, keys that follow the exact values, no expansion."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from thrustvec_opt.errors import InputError
from thrustvec_opt.studies.grid import Grid


def test_grid_indexes_points_in_product_order_without_expanding():
    g = Grid.from_dict({"a": [1.0, 2.0, 3.0], "b": [10.0, 20.0], "c": 7.5})
    assert g.shape == (3, 2, 1) and g.size == 6
    expected = np.array(list(itertools.product([1.0, 2.0, 3.0], [10.0, 20.0], [7.5])))
    assert np.array_equal(g.points(np.arange(6)), expected)
    assert np.array_equal(g.points(np.array([5, 0])), expected[[5, 0]])
    # the key follows the exact values (one ulp) and the context, not the object
    same = Grid.from_dict({"a": [1.0, 2.0, 3.0], "b": [10.0, 20.0], "c": [7.5]})
    ulp = Grid.from_dict({"a": [1.0, 2.0, np.nextafter(3.0, 4.0)], "b": [10.0, 20.0], "c": 7.5})
    assert g.key("x") == same.key("x") != ulp.key("x") and g.key("x") != g.key("y")
    # a 10^12-point grid is only its value lists
    huge = Grid.from_dict({"a": np.arange(1e6), "b": np.arange(1e6)})
    assert huge.size == 10**12 and np.array_equal(huge.points(np.array([10**12 - 1])), [[999999.0, 999999.0]])


def test_grid_refuses_empty_or_non_finite_values_and_describes_itself():
    with pytest.raises(InputError, match="at least one parameter"):
        Grid.from_dict({})
    with pytest.raises(InputError, match="'r' must be a non-empty list of finite numbers"):
        Grid.from_dict({"r": []})
    with pytest.raises(InputError, match="'r' must be a non-empty list of finite numbers"):
        Grid.from_dict({"r": [0.07, float("nan")]})
    g = Grid.from_dict({"r": [0.06, 0.09, 0.075], "cone_limit": 0.785})
    assert g.describe() == "r: 3 values 0.06..0.09 x cone_limit: 1 value 0.785"
    # the point of index i is that of itertools.product, also out of order and repeated
    idx = np.array([2, 0, 2, 1])
    assert g.points(idx).tolist() == [list(p) for p in np.array(list(itertools.product(*g.values)))[idx]]

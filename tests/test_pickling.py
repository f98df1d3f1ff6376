"""Mechanism and CompiledKinematics pickle, deepcopy and cross a spawned process whatever their history."""
import copy
import multiprocessing
import pickle

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.kinematics.compiled import CompiledKinematics, find_compiler

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
A, B = np.full(20000, 0.1), np.full(20000, 0.2)  # a batch large enough for the compiled hook


@needs_compiler
def test_mechanism_pickles_and_deepcopies_after_the_compiled_hook_is_attached():
    m = Mechanism(Geometry.paper())
    expected = m.inverse(A, B)
    assert m._ck  # the hook is attached now
    for clone in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m)):
        assert clone.geometry == m.geometry
        assert np.array_equal(clone.inverse(A, B), expected)  # re-attaches the hook lazily
        assert clone._ck and clone._ck is not m._ck
        assert np.array_equal(clone.forward(expected[:5]).alpha, m.forward(expected[:5]).alpha)
    assert m._ck and np.array_equal(m.inverse(A, B), expected)  # the original still works


@needs_compiler
def test_compiled_kinematics_pickles_and_reattaches_its_library_on_first_use():
    ck = CompiledKinematics(Geometry.table1())
    d = ck.inverse(A[:10], B[:10])
    clone = pickle.loads(pickle.dumps(ck))
    assert "_lib" not in clone.__dict__ and clone.backend == "c"
    assert np.array_equal(clone.inverse(A[:10], B[:10]), d)
    assert clone.mechanism._ck is clone._lib  # one library, shared with its mechanism
    deep = copy.deepcopy(clone)
    assert np.array_equal(deep.forward(d).beta, ck.forward(d).beta)


def test_mechanism_crosses_a_spawned_process():
    m = Mechanism(Geometry.paper())
    expected = m.inverse(A, B)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        got = pool.apply(m.inverse, (A, B))
    assert np.array_equal(got, expected)


def test_planner_and_trajectory_pickle_and_plan_the_same_after():
    import math

    from thrustvec_opt.planning import ActuatorLimits, Planner

    pl = Planner(Mechanism(Geometry.table1()), ActuatorLimits.from_mm(50, 200, 2000))
    pl.mechanism.inverse(0.3, 0.2)  # attach the single-point native kernels (ctypes)
    traj = pl.point_to_point((0.0, 0.0), (math.radians(30), math.radians(20)))
    again = pickle.loads(pickle.dumps(pl)).point_to_point((0.0, 0.0), (math.radians(30), math.radians(20)))
    np.testing.assert_array_equal(again.strokes, traj.strokes)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(traj)).strokes, traj.strokes)
    assert copy.deepcopy(pl).limits == pl.limits

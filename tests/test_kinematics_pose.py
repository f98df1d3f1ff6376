"""The pose record from the pose Functions' outputs: each point's matrices in place, joints as
rows, gamma = -alpha, any leading shape."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import WorkspaceError
from thrustvec_opt.kinematics.pose import Pose, pose_from_outputs
from thrustvec_opt.model import attitude


def test_outputs_of_two_points_land_in_their_places():
    n = 2
    rot = [np.arange(9.0).reshape(3, 3), -np.eye(3)]
    S = [np.arange(9.0).reshape(3, 3) + 10, np.arange(9.0).reshape(3, 3) + 20]   # column i = joint S_i
    Rj = [np.eye(3) * 3, np.eye(3) * 4]
    # CasADi's layout of N evaluations: 3 x 3N side by side for matrices, 3 x N for vectors
    outs = [np.hstack(rot), np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]), np.hstack(S), np.hstack(Rj),
            np.array([[0.01, 0.02], [0.03, 0.04]]), np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]) * 1e-3,
            np.array([[0.0, 0.1], [0.0, 0.2], [1.0, 0.97]])]
    p = pose_from_outputs(outs, n, (2,), np.array([0.5, 1.0]), np.array([0.1, 0.2]))
    assert isinstance(p, Pose)
    np.testing.assert_array_equal(p.rotation[1], -np.eye(3))
    np.testing.assert_array_equal(p.rotation[0], rot[0])
    np.testing.assert_array_equal(p.spherical_joints[1], S[1].T)   # row i = S_{i+1}
    np.testing.assert_array_equal(p.bulkhead_joints[0], Rj[0].T)
    np.testing.assert_array_equal(p.origin, [[1.0, 3.0, 5.0], [2.0, 4.0, 6.0]])
    np.testing.assert_array_equal(p.strokes, [[0.01, 0.03], [0.02, 0.04]])
    np.testing.assert_array_equal(p.axis[1], [0.1, 0.2, 0.97])
    np.testing.assert_array_equal(p.gamma, [-0.5, -1.0])
    one = pose_from_outputs([np.asarray(o)[:, : (3 if k in (0, 2, 3) else 1)] for k, o in enumerate(outs)], 1, (),
                            0.5, 0.1)
    assert one.rotation.shape == (3, 3) and one.strokes.shape == (2,) and one.alpha.shape == ()


def test_pose_of_the_mechanism_agrees_in_both_descriptions(table1_mech):
    a, b = np.array([[0.3, 2.0, 4.0]]), np.array([[0.2, 0.5, 0.1]])
    pe = table1_mech.pose(a, b)
    pc = table1_mech.pose_chart(attitude.euler_to_chart(a, b))
    assert pe.rotation.shape == (1, 3, 3, 3) and pc.strokes.shape == (1, 3, 2)
    for name in ("rotation", "origin", "spherical_joints", "bulkhead_joints", "strokes", "margins", "axis"):
        np.testing.assert_allclose(getattr(pc, name), getattr(pe, name), atol=1e-13, err_msg=name)
    with pytest.raises(WorkspaceError, match="cannot close"):
        table1_mech.pose(0.0, np.radians(80.0))

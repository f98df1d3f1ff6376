"""The measure over the workspace: the smallest value in the paper's disc against a dense scan,
and a map masked exactly where the mechanism cannot reach."""
from __future__ import annotations

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism, plotting
from thrustvec_opt.analysis import singularity as sg
from thrustvec_opt.model import attitude

GEOMS = {"paper": Geometry.paper(), "table1": Geometry.table1()}


def ray(alpha, beta):
    return attitude.euler_to_chart(alpha, beta)


@pytest.mark.parametrize("name", GEOMS)
def test_minimum_in_paper_disc_matches_dense_scan(name):
    g = GEOMS[name]
    res = sg.minimum_in_disc(g)
    # independent dense polar scan of the disc
    a = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    b = np.linspace(0, sg.PAPER_BETA_MAX, 150)
    A, B = np.meshgrid(a, b)
    mu = sg.singularity_measure(g, ray(A, B))
    assert mu.min() > 0.1  # no singularity inside beta <= 36.6 deg
    assert res.mu <= mu.min() + 1e-12 and res.mu >= mu.min() - 1e-4
    assert res.beta <= sg.PAPER_BETA_MAX + 1e-12
    assert sg.singularity_measure(g, res.u) == pytest.approx(res.mu, abs=1e-15)


def test_map_masks_exactly_the_unreachable_nodes(tmp_path):
    mech = Mechanism(GEOMS["paper"])
    mmap = sg.measure_map(mech, n=61)
    qx, qy = np.meshgrid(mmap.q, mmap.q)
    al, be = attitude.tilt_to_euler(np.stack([qx, qy], -1))
    reach = mech.is_reachable(al, np.minimum(be, 1.5))
    np.testing.assert_array_equal(~np.ma.getmaskarray(mmap.mu), reach)
    assert mmap.mu.shape == (61, 61) and mmap.strokes.shape == (61, 61, 2)
    assert (mmap.det_sign[30, 30] == 1.0) and np.any(mmap.det_sign < 0)
    fig = plotting.plot_measure_map(mmap, tmp_path / "m.png", stroke_limit=0.08)
    assert (tmp_path / "m.png").stat().st_size > 10_000 and fig is not None
    assert [p.name for p in tmp_path.iterdir()] == ["m.png"]  # no temp file left behind

"""The planner library's kernels and sources: the node rows at hand-computed points, the chart
Jacobian against finite differences, and one source for every constant the C shares with Python
(the generated tvn_config.h, and the built library reporting the number it was compiled with)."""
from __future__ import annotations

import importlib.resources
import re

import numpy as np
import pytest

from thrustvec_opt import Geometry
from thrustvec_opt.model.symbolic import FK_HALVINGS
from thrustvec_opt.native import kernels
from thrustvec_opt.native.toolchain import find_compiler

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")


def _q(sdd_limit=1.0):
    # s_bar 0.5 rad; d' = (0.1, -0.2) m/rad, d'' = d''' = 0; v_max 0.2 m/s, a_max, j_max 10 m/s^3;
    # L = 1 rad, T1 = 1 s, N = 10 intervals
    return np.array([0.5, 0.1, -0.2, 0, 0, 0, 0, 0.2, 0.2, sdd_limit, sdd_limit, 10, 10, 1.0, 1.0, 10])


def test_node_rows_at_constant_speed_are_the_speed_over_its_limit():
    g = np.asarray(kernels.jerk_node_functions()["tvn_jnodeg"]([0.5, 1.0, 0, 0, 0, 1.0], _q())).ravel()
    # per axis at the node: v = d' s_dot / v_max = (0.5, -1), a = 0, both jerks 0; the same v at
    # the middle of the next interval (d' is constant), a and j 0 there
    expected = [0.5, 0, 0, 0, -1.0, 0, 0, 0, 0.5, 0, 0, -1.0, 0, 0]
    np.testing.assert_allclose(g, expected, atol=1e-15)
    assert g.size == kernels.JERK_NODE_ROWS


def test_node_rows_with_path_acceleration():
    # s_ddot = 2 rad/s^2: a = d' s_ddot / a_max = (0.2, -0.4) at the node and the middle; at the
    # middle (h = T / N / 2 = 0.05 s) s_dot = 1 + 2 h = 1.1 rad/s
    g = np.asarray(kernels.jerk_node_functions()["tvn_jnodeg"]([0.5, 1.0, 2.0, 0, 0, 1.0], _q())).ravel()
    np.testing.assert_allclose(g[[1, 5]], [0.2, -0.4], atol=1e-15)
    np.testing.assert_allclose(g[[8, 9, 11, 12]], [0.55, 0.2, -1.1, -0.4], atol=1e-15)


def test_chart_jacobian_kernel_against_finite_differences():
    f = kernels.point_functions()
    p = Geometry.table1().parameters
    u, h = np.array([0.21, -0.13]), 1e-6
    J = np.asarray(f["tvn_jacc"](u, p))
    fd = np.stack([(np.asarray(f["tvn_ikc"](u + h * e, p)[0]) - np.asarray(f["tvn_ikc"](u - h * e, p)[0])).ravel()
                   / (2 * h) for e in np.eye(2)], axis=1)
    np.testing.assert_allclose(J, fd, atol=1e-8)


def test_the_config_header_holds_the_python_constants():
    text = kernels.config_header()
    defines = dict(re.findall(r"^#define (TVN_\w+) (\d+)$", text, flags=re.M))
    assert defines == {"TVN_FK_HALVINGS": str(FK_HALVINGS), "TVN_JERK_NODE_ROWS": str(kernels.JERK_NODE_ROWS),
                       "TVN_REACH_MAX_ROWS": str(kernels.REACH_MAX_ROWS)}


def test_the_sources_are_the_shipped_c_files_and_take_the_constants_from_the_header():
    sources = kernels.planner_sources()
    csrc = importlib.resources.files("thrustvec_opt.native") / "csrc"
    for name in ("tvn_glue.c", "tvn_jerk.c"):
        assert sources[name] == (csrc / name).read_text()
        assert '#include "tvn_config.h"' in sources[name]
    assert sources["tvn_config.h"] == kernels.config_header()
    # the step halvings of the single-point Newton come from the header, not a number in the loop
    glue = sources["tvn_glue.c"]
    assert "k <= TVN_FK_HALVINGS" in glue and not re.search(r"for \(k = 0; k < \d+; \+\+k\)", glue)


@needs_cc
def test_the_built_library_was_compiled_with_the_python_constant():
    lib = kernels.planner_library()
    assert lib is not None and kernels.native_available()
    assert lib.tvn_fk_halvings() == FK_HALVINGS

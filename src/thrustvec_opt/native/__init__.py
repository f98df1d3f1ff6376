"""Compiled code: the C toolchain and the one loader of every compiled library
(``toolchain``), the C generators (``codegen``: dependency-free C99 for firmware, and the
CasADi-generated C of the kernels), the planner's geometry-independent kernels (``kernels``:
stroke jets, reachability passes, single-point IK/FK, the jerk stage's node rows and interior
point), the per-geometry batch kinematics (``batch``) and the C sources (``csrc/``).

May import: ``errors``, ``util``, ``model``.

The names of the former module ``thrustvec_opt.native`` are importable from here.
"""
from __future__ import annotations

from .kernels import (
    JERK_IPM_STATUS,
    JERK_NODE_ROWS,
    JET_ORDER,
    PointKernels,
    jerk_ipm,
    jerk_node_functions,
    jerk_nodes,
    jet_function,
    native_available,
    point_functions,
    reach,
    stroke_jets,
)

__all__ = ["jet_function", "point_functions", "stroke_jets", "reach", "native_available", "PointKernels",
           "JET_ORDER", "jerk_node_functions", "jerk_nodes", "JERK_NODE_ROWS", "jerk_ipm", "JERK_IPM_STATUS"]

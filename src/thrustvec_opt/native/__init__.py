"""Compiled code: the C toolchain and the one loader of every compiled library
(``toolchain``), the C generators (``codegen``: dependency-free C99 for firmware, and the
CasADi-generated C of the kernels), the geometry-independent planner library (``kernels``: its
kernels as CasADi Functions, its C sources and its loading) and what calls it (``jets``: the
stroke jets; ``points``: single-point IK/FK; ``reachability``: the reachability passes;
``jerk``: the jerk stage's node rows and interior point; ``dense``: the dense re-sampling of a
plan; ``witness``: the tick witness of the ruckig pass), the per-geometry batch kinematics
(``batch``) and the C sources (``csrc/``).

May import: ``errors``, ``util``, ``model``.

The names of the former module ``thrustvec_opt.native`` are importable from here.
"""
from __future__ import annotations

from .jerk import JERK_IPM_STATUS, jerk_ipm, jerk_nodes
from .jets import stroke_jets
from .kernels import JERK_NODE_ROWS, JET_ORDER, jerk_node_functions, jet_function, native_available, point_functions
from .points import PointKernels
from .reachability import reach

__all__ = ["jet_function", "point_functions", "stroke_jets", "reach", "native_available", "PointKernels",
           "JET_ORDER", "jerk_node_functions", "jerk_nodes", "JERK_NODE_ROWS", "jerk_ipm", "JERK_IPM_STATUS"]

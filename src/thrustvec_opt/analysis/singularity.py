"""Singularities of the mechanism, in one place: the measure, the classification, the maps.

The names of three modules, importable from here (the flat layout's ``thrustvec_opt.singularity``
held them all):

* :mod:`.singularity_measure` -- the normalised measure mu in [0, 1], its CasADi expression
  (also of a symbolic geometry) and the tangent-frame Jacobian J_t [m/rad];
* :mod:`.singularity_classification` -- the Gosselin-Angeles classification (type 1, type 2,
  the bar-1 fold) on the six-DOF loop-closure model;
* :mod:`.singularity_maps` -- mu over the workspace: grid maps, the smallest mu in a disc,
  the first singularity along every ray from home.
"""
from __future__ import annotations

from .singularity_classification import Classification, classify
from .singularity_maps import (
    PAPER_BETA_MAX,
    MeasureMap,
    MinimumResult,
    NearestSingularity,
    check_map_grid,
    measure_map,
    minimum_in_disc,
    nearest_singularity,
)
from .singularity_measure import (
    MeasureFunctions,
    check_reachable,
    inverse_condition_number,
    measure_expression,
    measure_functions,
    singularity_measure,
    tangent_frame_expression,
    tangent_jacobian,
)

__all__ = [
    "measure_expression", "tangent_frame_expression", "MeasureFunctions", "measure_functions",
    "check_reachable", "singularity_measure", "tangent_jacobian", "inverse_condition_number",
    "Classification", "classify",
    "MeasureMap", "check_map_grid", "measure_map", "MinimumResult", "minimum_in_disc", "PAPER_BETA_MAX",
    "NearestSingularity", "nearest_singularity",
]

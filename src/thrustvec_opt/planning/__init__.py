"""Time-optimal, jerk-limited attitude manoeuvres in stroke space (SI units).

* :class:`ActuatorLimits` - per-axis v_max, a_max, j_max (validated).
* Paths in the axis chart: :class:`WaypointPath`, :class:`GreatCirclePath`, :class:`ConingPath`,
  or any :class:`ChartPath` u(s).
* :class:`Planner` - ``follow(path)`` (TOPP as CasADi/IPOPT NLPs, then jerk limits) and
  ``point_to_point(start, goal)`` (ruckig, with a detour through the chart where the direct
  motion leaves the workspace); every result is run through ruckig at the control rate and
  verified on a dense re-sampling: a :class:`Trajectory`.

See ``docs/planning.md`` for the formulations and measured figures.
"""
from .limits import AXES, ActuatorLimits, LimitError, PlanningError
from .path import BoundPath, ChartPath, ConingPath, GreatCirclePath, PathSamples, WaypointPath
from .planner import Planner, plan_path, plan_point_to_point
from .topp import ToppResult, solve_topp
from .trajectory import Trajectory, Verification
from .workspace import WorkspaceModel

__all__ = [
    "ActuatorLimits", "LimitError", "PlanningError", "AXES",
    "ChartPath", "WaypointPath", "GreatCirclePath", "ConingPath", "BoundPath", "PathSamples",
    "Planner", "plan_path", "plan_point_to_point", "ToppResult", "solve_topp",
    "Trajectory", "Verification", "WorkspaceModel",
]

"""Time-optimal, jerk-limited attitude manoeuvres in stroke space (SI units).

* :class:`ActuatorLimits` - per-axis v_max, a_max, j_max (validated).
* Paths in the axis chart: :class:`WaypointPath`, :class:`GreatCirclePath`, :class:`ConingPath`,
  or any :class:`ChartPath` u(s); exact stroke derivatives by compiled AD (:mod:`.path`).
* :class:`Planner` - ``follow(path, start_state=...)`` (v/a stage by reachability, O(N); jerk
  stage as a structured time-domain NLP; limits verified between the nodes), ``point_to_point``
  (ruckig, with a detour where the direct motion leaves the workspace) and ``retarget``
  (leave a running trajectory for a new goal). Every result passes ruckig at the control rate,
  reproduces its plan and is verified: a :class:`Trajectory`, or a :class:`PlanningError`.
  The planner is a facade over one module per concept: the start (:mod:`.start`), ruckig's
  margins (:mod:`.margins`), the jerk stage's start guess (:mod:`.warm_start`), the plan and its
  refinement between the nodes (:mod:`.plan`), the acceptance test of plans and emitted samples
  (:mod:`.acceptance`, with :mod:`.deviation` and the force model of :mod:`.forces`) and the
  direct motion's workspace check and detours (:mod:`.point_to_point`).

See ``docs/planning.md`` for the formulations and measured figures.

May import: ``errors``, ``util``, ``model``, ``native``, ``kinematics``, ``analysis``, ``dynamics``.
"""

from ..errors import renamed
from .acceptance import LIMIT_TOLERANCE, PATH_TOLERANCE_DEG
from .deviation import path_deviation
from .jerk import TimeProfile, solve_jerk
from .limits import AXES, ActuatorLimits, ActuatorLimitsError, PlanningError
from .path import BoundPath, ChartPath, ConingPath, GreatCirclePath, PathSamples, WaypointPath
from .plan import Plan
from .planner import Planner, plan_path, plan_point_to_point
from .reachability import solve_reachability
from .start import StartState
from .topp import ToppResult, solve_topp
from .trajectory import Trajectory, Verification
from .workspace import ChartConstraints, WorkspaceModel

__all__ = [
    "ActuatorLimits", "ActuatorLimitsError", "PlanningError", "AXES",
    "ChartPath", "WaypointPath", "GreatCirclePath", "ConingPath", "BoundPath", "PathSamples",
    "Planner", "Plan", "StartState", "plan_path", "plan_point_to_point", "path_deviation",
    "PATH_TOLERANCE_DEG", "LIMIT_TOLERANCE",
    "ToppResult", "TimeProfile", "solve_topp", "solve_reachability", "solve_jerk",
    "Trajectory", "Verification", "WorkspaceModel", "ChartConstraints",
]


# The old name stays importable for one release; it said less about which limits it meant.
__getattr__ = renamed(__name__, LimitError=ActuatorLimitsError)

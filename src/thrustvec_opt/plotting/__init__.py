"""All figures of the package, one module per concern; the only importer of matplotlib.

Analyses return data (:class:`~thrustvec_opt.analysis.workspace.WorkspaceBoundary`,
:class:`~thrustvec_opt.analysis.singularity.MeasureMap`, :class:`~thrustvec_opt.planning.Trajectory`);
the functions here take that data and return a :class:`matplotlib.figure.Figure` (never pyplot
state, never a backend change). Axes speak mm and degrees. Modules:

- :mod:`.style`: the one figure style (dpi, fonts, legends outside the data, angle axes, labels)
- :mod:`.paper`: Figs. 6-8 and the stroke-convention sketch
- :mod:`.workspace`: the workspace boundary (polar)
- :mod:`.singularity`: the singularity measure map
- :mod:`.planning`: a planned trajectory over time
- :mod:`.mechanism3d`: the mechanism in 3-D at any attitude
- :mod:`.animation`: a planned manoeuvre animated (GIF, MP4 when ffmpeg is present)
- :mod:`.tolerances`: the tolerance study's error budget and its contributions
- :mod:`.dynamics`: force maps over the workspace, actuator forces along a manoeuvre
- :mod:`.vehicle`: a vehicle run (track, attitude, thrust direction in the workspace, strokes,
  forces) and its animation

Add a module per new concern (statics, sensitivity, ...) and re-export its figures here.

May import: ``errors``, ``util``, ``model``, ``kinematics``, ``analysis``, ``dynamics``, ``studies``
(the data it draws; planning results arrive as arguments).
"""
from __future__ import annotations

from .animation import animate_trajectory, animation_frames, manoeuvre_figure
from .dynamics import force_history_figure, force_map_figure
from .mechanism3d import mechanism_figure
from .paper import figure6_sweep, figure7_drift, figure8_stroke_extremes, stroke_convention_sketch
from .planning import trajectory_figure
from .singularity import measure_map_figure, plot_measure_map
from .style import DPI, save
from .tolerances import contributions_figure, error_budget_figure
from .vehicle import animate_vehicle, vehicle_figure
from .workspace import plot_workspace, workspace_figure

__all__ = ["figure6_sweep", "figure7_drift", "figure8_stroke_extremes", "stroke_convention_sketch",
           "workspace_figure", "plot_workspace", "measure_map_figure", "plot_measure_map",
           "trajectory_figure", "mechanism_figure", "animate_trajectory", "animation_frames",
           "manoeuvre_figure", "error_budget_figure", "contributions_figure", "force_map_figure",
           "force_history_figure", "vehicle_figure", "animate_vehicle", "save", "DPI"]

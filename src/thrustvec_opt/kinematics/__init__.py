"""The mechanism computed: ``Mechanism`` (``mechanism``: inverse and forward kinematics, exact
Jacobians, poses, in Euler angles and in the axis chart), its parts (``arrays``: the input rules
and messages; ``pose``: the pose record; ``forward``: Newton in the chart, the home-side check
and the multistart) and the compiled array API for large batches (``compiled``:
``CompiledKinematics``).

May import: ``errors``, ``util``, ``model``, ``native``.

The names of the former module ``thrustvec_opt.kinematics`` are importable from here.
"""
from __future__ import annotations

from .arrays import broadcast_pair
from .forward import ForwardResult
from .mechanism import Mechanism, mechanism_of
from .pose import Pose

__all__ = ["Mechanism", "Pose", "ForwardResult", "mechanism_of", "broadcast_pair"]

"""The mechanism computed: ``Mechanism`` (``mechanism``: inverse and forward kinematics, exact
Jacobians, poses, in Euler angles and in the axis chart) and the compiled array API for large
batches (``compiled``: ``CompiledKinematics``).

May import: ``errors``, ``util``, ``model``, ``native``.

The names of the former module ``thrustvec_opt.kinematics`` are importable from here.
"""
from __future__ import annotations

from .mechanism import ForwardResult, Mechanism, Pose, broadcast_pair, mechanism_of

__all__ = ["Mechanism", "Pose", "ForwardResult", "mechanism_of", "broadcast_pair"]

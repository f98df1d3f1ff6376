"""What the mechanism can do: the device limits (``device_limits``: ``DeviceLimits``, the
platform bodies, the constraint names) and the named constraints g(u) >= 0 they define
(``constraints``), singularities (``singularity``, which re-exports ``singularity_measure``:
the normalised measure; ``singularity_classification``: the Gosselin-Angeles types;
``singularity_maps``: maps and searches over the workspace), stroke extremes (``strokes``) and
the workspace boundary beta_max(alpha) with its inscribed cone (``workspace``).

May import: ``errors``, ``util``, ``model``, ``native``, ``kinematics``.
"""

"""What the mechanism can do: the device limits and named constraints g(u) >= 0
(``constraints``), singularities and the normalised measure (``singularity``) and the
workspace boundary beta_max(alpha) with its inscribed cone (``workspace``).

May import: ``errors``, ``util``, ``model``, ``native``, ``kinematics``.
"""

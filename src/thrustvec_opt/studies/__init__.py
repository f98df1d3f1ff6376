"""Studies over the device: the sweep engine and its resumable store (``sweeps``), design
metrics and sweeps on any executor (``design``), design optimisation (``optimise``), geometry
identification (``calibration``), tolerance budgets (``sensitivity``) and the paper's data and
reproduction (``paper``).

May import: everything below it: ``errors``, ``util``, ``model``, ``native``, ``kinematics``,
``analysis``, ``dynamics``, ``io``, ``planning``.
"""

"""Studies over the device: the sweep engine (``sweeps``: the bounded task stream, on the lazy
``grid``, the ``executors`` and the resumable ``sweep_store``), design metrics and sweeps
(``design``, with the caller's ``metrics`` objects), design optimisation (``optimise``) from
many starts (``multistart``), geometry identification (the ``extended_model``, its fit
``calibration`` and the ``calibration_studies`` of Table 1 and synthetic prototypes), tolerance
budgets (``sensitivity``) and the paper's data and reproduction (``paper``).

May import: everything below it: ``errors``, ``util``, ``model``, ``native``, ``kinematics``,
``analysis``, ``dynamics``, ``io``, ``planning``.
"""

"""The device as data and symbols: the frozen ``Geometry`` (``geometry``), the closed-form
kinematics as CasADi expressions (``symbolic``), the attitude descriptions and their
conversions, including the non-singular axis chart (``attitude``), the six-DOF loop-closure
model (``loop_closure``) and the sliders' drive trains (``drive``).

May import: ``errors``, ``util``.
"""

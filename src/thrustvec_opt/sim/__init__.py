"""Simulation in other engines: the mechanism as a MuJoCo model (``mujoco_model``; the
optional ``sim`` extra), whose replay of planned setpoints checks the inverse dynamics.

May import: ``errors``, ``util``, ``model``, ``kinematics``, ``dynamics``.
"""

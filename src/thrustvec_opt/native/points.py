"""Single-point inverse and forward kinematics through the planner library, for control loops.

A control loop calls the kinematics once per tick: the CasADi VM and numpy cost tens of
microseconds per call there, the compiled kernels (``tvn_ik_euler`` and ``tvn_fk`` of
``csrc/tvn_glue.c``, around :func:`thrustvec_opt.native.kernels.point_functions`) about one.
:class:`PointKernels` holds the ctypes buffers of one geometry so that a call allocates nothing.
``tvn_fk`` is the loop of :func:`thrustvec_opt.kinematics.forward.newton_chart` for one point,
with the same number of step halvings (``TVN_FK_HALVINGS``, generated from
:data:`~thrustvec_opt.model.symbolic.FK_HALVINGS`).
"""
from __future__ import annotations

import ctypes

from .kernels import planner_library

__all__ = ["PointKernels"]


class PointKernels:
    """Single-point inverse and forward kinematics of one geometry through the native library.

    With the least Python around them (for a control loop that calls once per tick). Callers
    (``Mechanism``) keep every check and every error message: any result that is not a clean
    success goes to the reference path. Check :attr:`available` first: without the library,
    ``inverse`` and ``forward`` cannot be called.

    Parameters
    ----------
    params : sequence of 5 float
        Geometry (l1, l2, l3, r, R) [m].
    """

    def __init__(self, params):
        self._lib = planner_library()
        self._p = (ctypes.c_double * 5)(*[float(x) for x in params])
        self._d = (ctypes.c_double * 2)()
        self._m = (ctypes.c_double * 3)()
        self._u = (ctypes.c_double * 2)()
        self._t = (ctypes.c_double * 2)()
        self._r = ctypes.c_double()
        self._det = ctypes.c_double()
        self._it = ctypes.c_int()

    @property
    def available(self) -> bool:
        """True when the compiled library is loaded."""
        return self._lib is not None

    def inverse(self, alpha: float, beta: float):
        """Inverse kinematics of one attitude by the native kernel.

        Parameters
        ----------
        alpha, beta : float
            Precession and nutation [rad].

        Returns
        -------
        tuple
            ``(code, d2, d3, m1, m2, m3)``: code 0 when every bar closes, strokes [m], closure
            margins [m^2].
        """
        code = self._lib.tvn_ik_euler(alpha, beta, self._p, self._d, self._m)
        return code, self._d[0], self._d[1], self._m[0], self._m[1], self._m[2]

    def forward(self, d2: float, d3: float, u0, tol: float, max_iter: int):
        """Forward kinematics of one stroke pair by the native Newton kernel (``tvn_fk`` of the C source).

        Parameters
        ----------
        d2, d3 : float
            Target strokes [m].
        u0 : sequence of 2 float
            Start chart point (dimensionless).
        tol : float
            Convergence tolerance on the stroke residual [m].
        max_iter : int
            Iteration budget.

        Returns
        -------
        tuple
            ``(code, u_x, u_y, residual, iterations, det_J)``: code 0 on a clean solve (1 stalled,
            2 budget exhausted, 3 unreachable start), the final chart point, the stroke residual
            [m], the iteration count and det of the chart Jacobian [m^2] at the solution (its sign
            tells the side of the singularity; written only with code 0 and 2).
        """
        self._t[0], self._t[1] = d2, d3
        self._u[0], self._u[1] = u0
        code = self._lib.tvn_fk(self._t, self._p, tol, max_iter, self._u, ctypes.byref(self._r),
                                ctypes.byref(self._it), ctypes.byref(self._det))
        return code, self._u[0], self._u[1], self._r.value, self._it.value, self._det.value

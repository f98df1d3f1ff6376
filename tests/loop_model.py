"""An independent, generic loop-closure model of the RS+2PRS mechanism, for the tests only.

The platform is a free rigid body with a six-DOF pose x = (origin o, rotation vector w). It is
constrained only by the six loop-closure equations of its joints:

* S1 in the plane Y = 0 and |S1 - R1| = l1;
* S2, S3 in the radial planes of their sliders and at distance l2, l3 from their slider
  revolute joints, which sit on the vertical lines through P2, P3.

It uses none of the paper's closed-form results (gamma = -alpha, x_o, y_o, z_o); the poses are
found by a batched Newton iteration with a finite-difference Jacobian.
"""
from __future__ import annotations

import numpy as np

ANGLES = np.radians([0.0, 120.0, 240.0])
DIRS = np.stack([np.cos(ANGLES), np.sin(ANGLES), np.zeros(3)], axis=1)   # radial unit vectors
NORMALS = np.stack([-np.sin(ANGLES), np.cos(ANGLES), np.zeros(3)], axis=1)  # radial-plane normals


def rotation(w: np.ndarray) -> np.ndarray:
    """Rotation matrices [N, 3, 3] of rotation vectors w [N, 3] (Rodrigues)."""
    th = np.linalg.norm(w, axis=1)
    k = w / np.where(th > 0, th, 1.0)[:, None]
    K = np.zeros((w.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def joints(x: np.ndarray, r: float) -> np.ndarray:
    """Spherical-joint positions [N, 3 joints, 3] of poses x = (o, w) [N, 6]."""
    T = rotation(x[:, 3:])
    local = r * DIRS
    return np.einsum("nij,kj->nki", T, local) + x[:, None, :3]


def newton(residual, x0: np.ndarray, tol: float = 1e-14, max_iter: int = 60) -> np.ndarray:
    """Batched Newton with a central finite-difference Jacobian; returns the converged x."""
    x = x0.copy()
    h = 1e-7
    for _ in range(max_iter):
        F = residual(x)
        if np.max(np.abs(F)) < tol:
            return x
        J = np.empty((x.shape[0], F.shape[1], x.shape[1]))
        for j in range(x.shape[1]):
            e = np.zeros(x.shape[1])
            e[j] = h
            J[:, :, j] = (residual(x + e) - residual(x - e)) / (2 * h)
        x = x - np.linalg.solve(J, F[..., None])[..., 0]
    raise RuntimeError(f"loop-closure Newton did not converge: residual {np.max(np.abs(residual(x))):.3g}")


class LoopModel:
    """Generic numerical model of one geometry given by (l1, l2, l3, r, R) [m]."""

    def __init__(self, l1, l2, l3, r, R):
        self.l = np.array([l1, l2, l3])
        self.r = r
        self.R = R
        self.bulk = R * DIRS  # R1, P2, P3 at z = 0
        self.z_home = None
        home = self.solve_axis(np.array([[0.0, 0.0, 1.0]]), rng=None)
        self.z_home = self._slider_z(joints(home, r))[0]

    def _bar1(self, S):
        return np.sum((S[:, 0] - self.bulk[0]) ** 2, axis=1) - self.l[0] ** 2

    def _planes(self, S):
        return np.einsum("nki,ki->nk", S, NORMALS)

    def _slider_z(self, S):
        """z of the slider revolute joints R2, R3 at distance l_i from S_i, on the bulkhead side."""
        h2 = np.sum((S[:, 1:, :2] - self.bulk[None, 1:, :2]) ** 2, axis=2)
        return S[:, 1:, 2] + np.sqrt(self.l[1:] ** 2 - h2)

    def solve_axis(self, n: np.ndarray, rng=None) -> np.ndarray:
        """Poses [N, 6] whose platform z-axis is n [N, 3] with S1 in Y=0, |S1R1| = l1, S2, S3 in
        their planes. The start is perturbed (twist and origin) when ``rng`` is given."""
        N = n.shape[0]
        beta = np.arccos(np.clip(n[:, 2], -1, 1))
        rho = np.hypot(n[:, 0], n[:, 1])
        k = np.stack([-n[:, 1], n[:, 0], np.zeros(N)], axis=1) / np.where(rho > 0, rho, 1.0)[:, None]
        x0 = np.zeros((N, 6))
        x0[:, 2] = -np.sqrt(self.l[0] ** 2 - (self.R - self.r) ** 2)
        x0[:, 3:] = k * beta[:, None]
        if rng is not None:
            x0[:, 3:] += rng.normal(0, 0.05, (N, 3))
            x0[:, :3] += rng.normal(0, 0.005, (N, 3))

        def residual(x):
            S = joints(x, self.r)
            z_axis = rotation(x[:, 3:])[:, :, 2]
            return np.column_stack([z_axis[:, 0] - n[:, 0], z_axis[:, 1] - n[:, 1],
                                    self._bar1(S), self._planes(S)])

        return newton(residual, x0)

    def strokes_of_axis(self, n: np.ndarray, rng=None) -> np.ndarray:
        """Strokes [N, 2] (zero at home, positive towards -z) at axes n [N, 3]."""
        S = joints(self.solve_axis(n, rng), self.r)
        return self.z_home - self._slider_z(S)

    def solve_strokes(self, d: np.ndarray, x0: np.ndarray) -> np.ndarray:
        """Poses [N, 6] for strokes d [N, 2]: bar lengths and planes only (forward kinematics)."""
        zr = self.z_home - d

        def residual(x):
            S = joints(x, self.r)
            h2 = np.sum((S[:, 1:, :2] - self.bulk[None, 1:, :2]) ** 2, axis=2)
            bars = h2 + (S[:, 1:, 2] - zr) ** 2 - self.l[1:] ** 2
            return np.column_stack([self._bar1(S), bars, self._planes(S)])

        return newton(residual, x0)

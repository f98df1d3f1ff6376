"""Batch inverse kinematics over many attitudes: the project's compiled path against a plain
vectorised NumPy closed form and a plain C loop of the same formulas (the speed of light)."""
from __future__ import annotations

import ctypes
import warnings

import numpy as np
from common import Row, best_time, build_shared, c_compiler

from thrustvec_opt import Geometry
from thrustvec_opt.kinematics.compiled import CompiledFallbackWarning, CompiledKinematics
from thrustvec_opt.kinematics.mechanism import COMPILED_IK_MIN

NAME = "ik"
DESCRIPTION = "batch inverse kinematics (alpha, beta) -> (d2, d3)"

N = {"tiny": 1_000, "small": 100_000, "full": 1_000_000}
REPEAT = {"tiny": 1, "small": 3, "full": 5}

C120, S120 = -0.5, 3.0**0.5 / 2.0


def numpy_closed_form(alpha, beta, g: Geometry):
    """The paper's closed form (Sections 3-4) written directly in NumPy: strokes [n, 2] and
    a flag telling whether every bar closes. Rotation T = Rz(a) Ry(b) Rz(-a) (zero twist)."""
    ca_, sa = np.cos(alpha), np.sin(alpha)
    cb, sb = np.cos(beta), np.sin(beta)
    omc = 1.0 - cb
    t11 = 1.0 - omc * ca_ * ca_
    t12 = -omc * ca_ * sa
    t22 = 1.0 - omc * sa * sa
    t31, t32 = -ca_ * sb, -sa * sb
    c2a = ca_ * ca_ - sa * sa
    s2a = 2.0 * sa * ca_
    xo = -0.5 * g.r * omc * c2a
    yo = 0.5 * g.r * omc * s2a
    # bar 1 in the plane y = 0
    a1 = g.r * t11 + xo - g.R
    m1 = g.l1 * g.l1 - a1 * a1
    zo = -np.sqrt(np.maximum(m1, 0.0)) - g.r * t31
    z1 = np.sqrt(g.l1 * g.l1 - (g.R - g.r) ** 2)
    ok = m1 >= 0.0
    out = np.empty(alpha.shape + (2,))
    for k, (c, s, length) in enumerate(((C120, S120, g.l2), (C120, -S120, g.l3))):
        sx = g.r * (t11 * c + t12 * s) + xo
        sy = g.r * (t12 * c + t22 * s) + yo
        sz = g.r * (t31 * c + t32 * s) + zo
        hx = sx - g.R * c
        hy = sy - g.R * s
        m = length * length - hx * hx - hy * hy
        ok &= m >= 0.0
        out[..., k] = (np.sqrt(length * length - (g.R - g.r) ** 2) - z1) - (sz + np.sqrt(np.maximum(m, 0.0)))
    return out, ok


C_LOOP = r"""
#include <math.h>
#include <stdint.h>
/* The same closed form as numpy_closed_form, as a plain C loop. Returns the number of
 * attitudes at which a bar cannot close. */
int64_t ik_loop(const double *al, const double *be, int64_t n, const double *p, double *d)
{
    const double l1 = p[0], l2 = p[1], l3 = p[2], r = p[3], R = p[4];
    const double c = -0.5, s = 0.86602540378443864676;
    const double z1 = sqrt(l1 * l1 - (R - r) * (R - r));
    const double h2 = sqrt(l2 * l2 - (R - r) * (R - r)) - z1, h3 = sqrt(l3 * l3 - (R - r) * (R - r)) - z1;
    int64_t i, bad = 0;
    for (i = 0; i < n; ++i) {
        double ca = cos(al[i]), sa = sin(al[i]), cb = cos(be[i]), sb = sin(be[i]);
        double omc = 1.0 - cb;
        double t11 = 1.0 - omc * ca * ca, t12 = -omc * ca * sa, t22 = 1.0 - omc * sa * sa;
        double t31 = -ca * sb, t32 = -sa * sb;
        double xo = -0.5 * r * omc * (ca * ca - sa * sa), yo = r * omc * sa * ca;
        double a1 = r * t11 + xo - R, m1 = l1 * l1 - a1 * a1;
        double zo = -sqrt(m1) - r * t31;
        double sx, sy, sz, hx, hy, m2, m3;
        sx = r * (t11 * c + t12 * s) + xo; sy = r * (t12 * c + t22 * s) + yo; sz = r * (t31 * c + t32 * s) + zo;
        hx = sx - R * c; hy = sy - R * s; m2 = l2 * l2 - hx * hx - hy * hy;
        d[2 * i] = h2 - (sz + sqrt(m2));
        sx = r * (t11 * c - t12 * s) + xo; sy = r * (t12 * c - t22 * s) + yo; sz = r * (t31 * c - t32 * s) + zo;
        hx = sx - R * c; hy = sy + R * s; m3 = l3 * l3 - hx * hx - hy * hy;
        d[2 * i + 1] = h3 - (sz + sqrt(m3));
        bad += (m1 < 0.0) | (m2 < 0.0) | (m3 < 0.0);
    }
    return bad;
}
"""


def attitudes(n: int, seed: int = 0):
    """Uniform attitudes inside the paper's workspace (beta <= 36.6 deg), plus the home pose."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.0, 2 * np.pi, n)
    b = np.radians(36.6) * np.sqrt(rng.uniform(0.0, 1.0, n))
    b[0] = 0.0
    return a, b


def run(size: str) -> list[Row]:
    g = Geometry.paper()
    n = N[size]
    a, b = attitudes(n)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always", CompiledFallbackWarning)
        ck = CompiledKinematics(g)
    note = f"backend={ck.backend}" + (f" ({rec[0].message})" if rec and ck.backend != "c" else "")
    mech = ck.mechanism
    d_proj = ck.inverse(a, b)
    d_np, ok = numpy_closed_form(a, b, g)
    ref = mech.inverse(a[:2000], b[:2000])
    # The baselines compute the same thing: check before timing (1e-12 m absolute).
    assert ok.all() and np.max(np.abs(d_np - d_proj)) < 1e-12, np.max(np.abs(d_np - d_proj))
    assert np.max(np.abs(d_proj[:2000] - ref)) < 1e-12
    out = np.empty((n, 2))
    t_proj = best_time(lambda: ck.inverse(a, b, out=out), REPEAT[size])
    t_np = best_time(lambda: numpy_closed_form(a, b, g), REPEAT[size])
    rows = [Row(NAME, f"batch IK, {n:.0e} attitudes", n, "CompiledKinematics.inverse", t_proj / n,
                "NumPy closed form", t_np / n, goal=3.0, note=note)]
    if c_compiler() is not None:
        lib = build_shared(C_LOOP, "ik_loop")
        lib.ik_loop.argtypes = [ctypes.c_void_p] * 2 + [ctypes.c_int64, ctypes.c_void_p, ctypes.c_void_p]
        lib.ik_loop.restype = ctypes.c_int64
        p = np.array(g.parameters)
        d_c = np.empty((n, 2))

        def c_loop():
            return lib.ik_loop(a.ctypes.data, b.ctypes.data, n, p.ctypes.data, d_c.ctypes.data)

        assert c_loop() == 0 and np.max(np.abs(d_c - d_proj)) < 1e-12
        t_c = best_time(c_loop, REPEAT[size])
        rows.append(Row(NAME, f"batch IK, {n:.0e} attitudes", n, "CompiledKinematics.inverse", t_proj / n,
                        "plain C loop (speed of light)", t_c / n, goal=0.5, note=note))
    # Below COMPILED_IK_MIN points Mechanism.inverse stays on the CasADi VM: time it there (a
    # larger batch would measure the compiled hook under the VM's name).
    m_vm = min(n, COMPILED_IK_MIN - 1)
    t_vm = best_time(lambda: mech.inverse(a[:m_vm], b[:m_vm]), 1 if size != "full" else 3)
    rows.append(Row(NAME, f"batch IK, {m_vm:.0e} attitudes", m_vm, "Mechanism.inverse (CasADi VM)", t_vm / m_vm,
                    "NumPy closed form", t_np / n, note="the path the compiled hook replaces"))
    return rows

"""Cost per call of the generated C (thrustvec codegen), timed by a C driver program."""
from __future__ import annotations

import subprocess
import time

import numpy as np
from common import Row, best_time, build_program, c_compiler

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.native.codegen import c_sources

NAME = "codegen"
DESCRIPTION = "generated C99: cost per IK call, Jacobian call and FK solve"

N = {"tiny": 2_000, "small": 50_000, "full": 200_000}
N_PY = {"tiny": 20, "small": 200, "full": 1_000}

HAND = r"""
#include <math.h>
#include "hand.h"
/* The closed form written by hand (same formulas as benchmarks/bench_ik.py), per call. */
int hand_ik(double al, double be, double d[2])
{
    const double l1 = HAND_L1, l2 = HAND_L2, l3 = HAND_L3, r = HAND_RP, R = HAND_RB;
    const double c = -0.5, s = 0.86602540378443864676;
    const double z1 = sqrt(l1 * l1 - (R - r) * (R - r));
    const double h2 = sqrt(l2 * l2 - (R - r) * (R - r)) - z1, h3 = sqrt(l3 * l3 - (R - r) * (R - r)) - z1;
    double ca = cos(al), sa = sin(al), cb = cos(be), sb = sin(be);
    double omc = 1.0 - cb;
    double t11 = 1.0 - omc * ca * ca, t12 = -omc * ca * sa, t22 = 1.0 - omc * sa * sa;
    double t31 = -ca * sb, t32 = -sa * sb;
    double xo = -0.5 * r * omc * (ca * ca - sa * sa), yo = r * omc * sa * ca;
    double a1 = r * t11 + xo - R, m1 = l1 * l1 - a1 * a1;
    double zo = -sqrt(m1) - r * t31;
    double sx, sy, sz, hx, hy, m2, m3;
    sx = r * (t11 * c + t12 * s) + xo; sy = r * (t12 * c + t22 * s) + yo; sz = r * (t31 * c + t32 * s) + zo;
    hx = sx - R * c; hy = sy - R * s; m2 = l2 * l2 - hx * hx - hy * hy;
    d[0] = h2 - (sz + sqrt(m2));
    sx = r * (t11 * c - t12 * s) + xo; sy = r * (t12 * c - t22 * s) + yo; sz = r * (t31 * c - t32 * s) + zo;
    hx = sx - R * c; hy = sy + R * s; m3 = l3 * l3 - hx * hx - hy * hy;
    d[1] = h3 - (sz + sqrt(m3));
    return (m1 < 0.0) | (m2 < 0.0) | (m3 < 0.0);
}
"""

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <math.h>
#include "thrustvec.h"
#include "hand.h"

static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 100000, i;
    int rep, fails = 0;
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b), *d = malloc(2 * n * sizeof *d);
    double *pa = malloc(n * sizeof *pa), *pb = malloc(n * sizeof *pb), *pd = malloc(2 * n * sizeof *pd);
    double sink = 0.0, t0, best[5] = {1e9, 1e9, 1e9, 1e9, 1e9}, J[2][2], s[2];
    long iters_cold = 0, iters_warm = 0;
    thrustvec_fk_result r;
    unsigned long long x = 88172645463325252ULL;
    if (!a || !b || !d || !pa || !pb || !pd) return 3;
    for (i = 0; i < n; ++i) {   /* xorshift: uniform attitudes in the paper's workspace */
        x ^= x << 13; x ^= x >> 7; x ^= x << 17; a[i] = 6.283185307179586 * (x >> 11) * (1.0 / 9007199254740992.0);
        x ^= x << 13; x ^= x >> 7; x ^= x << 17; b[i] = 0.6387905 * sqrt((x >> 11) * (1.0 / 9007199254740992.0));
        /* a slew: one revolution of alpha while beta rises to 30 deg, sampled n times */
        pa[i] = 6.283185307179586 * i / n; pb[i] = 0.5235987755982988 * sin(1.5707963267948966 * i / n);
    }
    for (i = 0; i < n; ++i) {
        fails += thrustvec_ik_euler(a[i], b[i], d + 2 * i, 0) != THRUSTVEC_OK;
        fails += thrustvec_ik_euler(pa[i], pb[i], pd + 2 * i, 0) != THRUSTVEC_OK;
    }
    for (rep = 0; rep < 5; ++rep) {
        t0 = now();
        for (i = 0; i < n; ++i) { thrustvec_ik_euler(a[i], b[i], s, 0); sink += s[0]; }
        if (now() - t0 < best[0]) best[0] = now() - t0;
        t0 = now();
        for (i = 0; i < n; ++i) { hand_ik(a[i], b[i], s); sink += s[0]; }
        if (now() - t0 < best[1]) best[1] = now() - t0;
        t0 = now();
        for (i = 0; i < n; ++i) { thrustvec_jacobian_euler(a[i], b[i], J); sink += J[0][1]; }
        if (now() - t0 < best[2]) best[2] = now() - t0;
        iters_cold = 0;
        t0 = now();
        for (i = 0; i < n; ++i) {
            fails += thrustvec_fk(d[2 * i], d[2 * i + 1], 0, THRUSTVEC_FK_TOL, THRUSTVEC_FK_MAX_ITER,
                                  &r) != THRUSTVEC_OK;
            sink += r.beta; iters_cold += r.iterations;
        }
        if (now() - t0 < best[3]) best[3] = now() - t0;
        iters_warm = 0;
        r.u[0] = sin(pb[0]) * cos(pa[0]); r.u[1] = sin(pb[0]) * sin(pa[0]);
        t0 = now();
        for (i = 1; i < n; ++i) {
            double g[2]; g[0] = r.u[0]; g[1] = r.u[1];
            fails += thrustvec_fk(pd[2 * i], pd[2 * i + 1], g, THRUSTVEC_FK_TOL, THRUSTVEC_FK_MAX_ITER,
                                  &r) != THRUSTVEC_OK;
            sink += r.beta; iters_warm += r.iterations;
        }
        if (now() - t0 < best[4]) best[4] = now() - t0;
    }
    printf("%.6e %.6e %.6e %.6e %.6e %.4f %.4f %d %g\n", best[0] / n, best[1] / n, best[2] / n, best[3] / n,
           best[4] / (n - 1), (double)iters_cold / n, (double)iters_warm / (n - 1), fails, sink);
    return fails ? 1 : 0;
}
"""


def run(size: str) -> list[Row]:
    if c_compiler() is None:
        return [Row(NAME, "skipped", 0, "-", float("nan"), "no C compiler", float("nan"))]
    g = Geometry.paper()
    mech = Mechanism(g)
    files = c_sources(g, functions=mech.functions)
    files["hand.h"] = (f"#define HAND_L1 {g.l1!r}\n#define HAND_L2 {g.l2!r}\n#define HAND_L3 {g.l3!r}\n"
                       f"#define HAND_RP {g.r!r}\n#define HAND_RB {g.R!r}\nint hand_ik(double, double, double d[2]);\n")
    files["hand.c"] = HAND
    files["driver.c"] = DRIVER
    flags = ("-std=c99", "-O2")
    exe = build_program(files, "codegen_driver", flags)
    n = N[size]
    out = subprocess.run([str(exe), str(n)], capture_output=True, text=True, check=True).stdout.split()
    ik_c, hand_c, jac_c, fk_cold, fk_warm = map(float, out[:5])
    it_cold, it_warm = float(out[5]), float(out[6])
    assert int(out[7]) == 0

    # Python per-call baselines on the same kind of inputs.
    rng = np.random.default_rng(5)
    m = N_PY[size]
    a = rng.uniform(0, 2 * np.pi, m)
    b = np.radians(36.6) * np.sqrt(rng.uniform(0, 1, m))
    t_py_ik = best_time(lambda: [mech.inverse(a[i], b[i]) for i in range(m)], 3) / m
    d = mech.inverse(a, b)
    t0 = time.perf_counter()
    for i in range(m):
        mech.forward(d[i])
    t_py_fk = (time.perf_counter() - t0) / m
    t = np.linspace(0, 1, m + 1)
    dp = mech.inverse(2 * np.pi * t, np.radians(30) * np.sin(np.pi * t / 2))
    u = mech.forward(dp[0]).chart
    t0 = time.perf_counter()
    for i in range(1, m + 1):
        u = mech.forward(dp[i], guess=u).chart
    t_py_warm = (time.perf_counter() - t0) / m
    note = f"cc {' '.join(flags)}; {n} calls"
    return [
        Row(NAME, "IK per call (generated C)", n, "thrustvec_ik_euler", ik_c, "hand-written C closed form", hand_c,
            note=note),
        Row(NAME, "IK per call (generated C)", n, "thrustvec_ik_euler", ik_c, "Mechanism.inverse, 1 point", t_py_ik),
        Row(NAME, "Jacobian per call (generated C)", n, "thrustvec_jacobian_euler", jac_c,
            "Mechanism.inverse, 1 point", t_py_ik, note="includes the margin check (one IK)"),
        Row(NAME, "FK per solve from home (generated C)", n, "thrustvec_fk", fk_cold, "Mechanism.forward, 1 point",
            t_py_fk, note=f"{it_cold:.2f} Newton iterations on average"),
        Row(NAME, "FK per solve, warm-started (generated C)", n - 1, "thrustvec_fk(guess=previous)", fk_warm,
            "Mechanism.forward(guess=previous)", t_py_warm, note=f"{it_warm:.2f} iterations on average, slew"),
    ]

/* The jerk stage's structured interior point (thrustvec_opt.planning.structured), in C.
 * Compiled into the native library next to the CasADi-generated node rows (tvn_kin.h). */
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "tvn_config.h"
#include "tvn_kin.h"

#define TVN_CALL_(F, ARGS, RESS) do { \
    const double *arg_[F##_SZ_ARG + 1]; double *res_[F##_SZ_RES + 1]; \
    int iw_[F##_SZ_IW + 1]; double w_[F##_SZ_W + 1]; \
    ARGS; RESS; F(arg_, res_, iw_, w_, 0); } while (0)
/* one level more, so that F (TVJ_NODE, a macro) is expanded before the ## above */
#define TVN_CALL(F, ARGS, RESS) TVN_CALL_(F, ARGS, RESS)

/* The kinematic variant by default (14 limit rows per node, 16 node parameters, entry point
 * tvn_jerk_ipm); tvn_jerk_f.c includes this file with the force rows (16 rows: two more, the
 * actuator forces per axis; 26 parameters; tvn_jerk_ipm_f). Row r of a node: 0-7 the node's
 * v, a, jerk after, jerk before per axis, 8-13 the interval middle's v, a, j per axis, 14-15
 * the forces. */
#ifndef TVJ_NR
#define TVJ_NR TVN_JERK_NODE_ROWS
#define TVJ_NQ 16
#define TVJ_NODE tvn_jnode
#define TVJ_NODEG tvn_jnodeg
#define TVJ_ENTRY tvn_jerk_ipm
#if TVN_JERK_NODE_ROWS != 14
#error "the kinematic variant of tvn_jerk.c has 14 limit rows per node"
#endif
#endif
/* a node's Jacobian: TVJ_NR rows x 6 */
#define TVJ_JN (6 * TVJ_NR)

/* ---- the Newton system of thrustvec_opt.planning.structured (banded, T as a border) ----
 * Unknowns of the band, node by node: S_k, SD_k, SDD_k, SG_k (k < n), then the three
 * multipliers of interval k's dynamics; node n: S_n, SD_n, SDD_n; nb = 7 n + 3; T is the
 * border (index nb of rhs and sol). Band half-width 7; storage of the LU: column-major,
 * ld = 3 * 7 + 1 rows, A(i, j) at ab[(14 + i - j) + j * ld].
 * Jn: (n+1) x TVJ_NR x 6 row-major, Hn: (n+1) x 6 x 6, sig: (n+1) x TVJ_NR (zero on inactive rows),
 * Jw: n x 3 x 8, cross: n x 3, tt2: n. Writes sol (nb + 1) and curv[0] = d'Md (with delta_w),
 * curv[1] = |d|^2 over the free unknowns. Returns 0, or 1 when the matrix is singular. */
#define TVJ_B 7
#define TVJ_KV 14
#define TVJ_LD 22
#define TVJ_A(ab, i, j) ((ab)[(TVJ_KV + (i) - (j)) + (int64_t)(j) * TVJ_LD])

static int tvj_fixed(int64_t i, int64_t n)
{
    return i < 3 || (i >= 7 * n && i < 7 * n + 3);
}

static void tvj_zidx(int64_t k, int64_t n, int64_t *z)
{
    int64_t ka = k < n - 1 ? k : n - 1, kb = k > 0 ? k - 1 : 0;
    z[0] = 7 * k; z[1] = 7 * k + 1; z[2] = 7 * k + 2; z[3] = 7 * ka + 3; z[4] = 7 * kb + 3; z[5] = -1;
}

static void tvj_widx(int64_t k, int64_t *w)
{
    w[0] = 7 * k; w[1] = 7 * k + 1; w[2] = 7 * k + 2; w[3] = 7 * k + 3;
    w[4] = 7 * k + 7; w[5] = 7 * k + 8; w[6] = 7 * k + 9; w[7] = -1;
}

static int tvj_lu(int64_t nb, double *ab, int64_t *ipiv)
{
    int64_t j, t, c, ju = 0;
    for (j = 0; j < nb; ++j) {
        int64_t km = nb - 1 - j < TVJ_B ? nb - 1 - j : TVJ_B, jp = 0;
        double best = fabs(TVJ_A(ab, j, j)), piv;
        for (t = 1; t <= km; ++t) {
            double v = fabs(TVJ_A(ab, j + t, j));
            if (v > best) { best = v; jp = t; }
        }
        ipiv[j] = j + jp;
        if (!(best > 0.0) || !isfinite(best)) return 1;
        {
            int64_t last = j + TVJ_B + jp;
            if (last > nb - 1) last = nb - 1;
            if (last > ju) ju = last;
        }
        if (jp != 0)
            for (c = j; c <= ju; ++c) {
                double tmp = TVJ_A(ab, j, c);
                TVJ_A(ab, j, c) = TVJ_A(ab, j + jp, c);
                TVJ_A(ab, j + jp, c) = tmp;
            }
        piv = TVJ_A(ab, j, j);
        for (t = 1; t <= km; ++t) TVJ_A(ab, j + t, j) /= piv;
        for (c = j + 1; c <= ju; ++c) {
            double f = TVJ_A(ab, j, c);
            if (f != 0.0)
                for (t = 1; t <= km; ++t) TVJ_A(ab, j + t, c) -= TVJ_A(ab, j + t, j) * f;
        }
    }
    return 0;
}

static void tvj_lus(int64_t nb, const double *ab, const int64_t *ipiv, double *b)
{
    int64_t j, t;
    for (j = 0; j < nb; ++j) {
        int64_t lm = nb - 1 - j < TVJ_B ? nb - 1 - j : TVJ_B, l = ipiv[j];
        if (l != j) { double tmp = b[l]; b[l] = b[j]; b[j] = tmp; }
        for (t = 1; t <= lm; ++t) b[j + t] -= TVJ_A(ab, j + t, j) * b[j];
    }
    for (j = nb - 1; j >= 0; --j) {
        int64_t i0 = j - TVJ_KV > 0 ? j - TVJ_KV : 0, i;
        b[j] /= TVJ_A(ab, j, j);
        for (i = i0; i < j; ++i) b[i] -= TVJ_A(ab, i, j) * b[j];
    }
}

static int tvn_jerk_newton(int64_t n, const double *Jn, const double *Hn, const double *sig, const double *Jw,
                    const double *cross, const double *tt2, double delta_w, const double *rhs, double *sol,
                    double *curv, double *ab, int64_t *ipiv, double *B, double *ecol, double *erow,
                    double *y2)
{
    int64_t nb = 7 * n + 3, k, a, b, r, c, i, j, z[6], w[8];
    double d = 0.0, den, dT, e1, e2;
    memset(ab, 0, sizeof(double) * (size_t)(TVJ_LD * nb));
    memset(ecol, 0, sizeof(double) * (size_t)nb);
    memset(erow, 0, sizeof(double) * (size_t)nb);
    /* node blocks B = H + J' diag(sig) J */
    for (k = 0; k <= n; ++k) {
        const double *J = Jn + TVJ_JN * k, *H = Hn + 36 * k, *s = sig + TVJ_NR * k;
        double *Bk = B + 36 * k;
        for (a = 0; a < 6; ++a)
            for (b = 0; b < 6; ++b) {
                double v = H[6 * a + b];
                for (r = 0; r < TVJ_NR; ++r) v += J[6 * r + a] * s[r] * J[6 * r + b];
                Bk[6 * a + b] = v;
            }
        tvj_zidx(k, n, z);
        for (a = 0; a < 5; ++a) {
            if (tvj_fixed(z[a], n)) continue;
            for (b = 0; b < 5; ++b) TVJ_A(ab, z[a], z[b]) += Bk[6 * a + b];
            ecol[z[a]] += Bk[6 * a + 5];
        }
        for (b = 0; b < 5; ++b) erow[z[b]] += Bk[30 + b];
        d += Bk[35];
    }
    /* path dynamics: J_c, J_c', and their T column / row; second derivatives with T */
    for (k = 0; k < n; ++k) {
        const double *Jk = Jw + 24 * k;
        tvj_widx(k, w);
        for (r = 0; r < 3; ++r) {
            i = 7 * k + 4 + r;
            for (c = 0; c < 7; ++c) {
                j = w[c];
                TVJ_A(ab, i, j) += Jk[8 * r + c];
                if (!tvj_fixed(j, n)) TVJ_A(ab, j, i) += Jk[8 * r + c];
            }
            ecol[i] += Jk[8 * r + 7];
            erow[i] += Jk[8 * r + 7];
        }
        for (c = 0; c < 3; ++c) {
            j = w[1 + c];
            if (!tvj_fixed(j, n)) ecol[j] += cross[3 * k + c];
            erow[j] += cross[3 * k + c];
        }
        d += tt2[k];
    }
    for (i = 0; i < nb; ++i) {
        int64_t m = i % 7;
        if (tvj_fixed(i, n)) { TVJ_A(ab, i, i) = 1.0; ecol[i] = 0.0; }
        else if (m < 4 || i >= 7 * n) TVJ_A(ab, i, i) += delta_w;
    }
    d += delta_w;
    if (tvj_lu(nb, ab, ipiv)) return 1;
    memcpy(sol, rhs, sizeof(double) * (size_t)nb);
    for (i = 0; i < nb; ++i) sol[i] = tvj_fixed(i, n) ? 0.0 : sol[i];
    memcpy(y2, ecol, sizeof(double) * (size_t)nb);
    tvj_lus(nb, ab, ipiv, sol);
    tvj_lus(nb, ab, ipiv, y2);
    e1 = 0.0; e2 = 0.0;
    for (i = 0; i < nb; ++i) { e1 += erow[i] * sol[i]; e2 += erow[i] * y2[i]; }
    den = d - e2;
    if (!(fabs(den) > 0.0) || !isfinite(den)) return 1;
    dT = (rhs[nb] - e1) / den;
    for (i = 0; i < nb; ++i) sol[i] -= y2[i] * dT;
    sol[nb] = dT;
    /* curvature of the step: d' M d with M the (regularised) Hessian block */
    {
        double q = 0.0, nn = dT * dT, dz[6], dw[8];
        for (k = 0; k <= n; ++k) {
            const double *Bk = B + 36 * k;
            tvj_zidx(k, n, z);
            for (a = 0; a < 6; ++a) dz[a] = z[a] < 0 ? dT : sol[z[a]];
            for (a = 0; a < 6; ++a)
                for (b = 0; b < 6; ++b) q += dz[a] * Bk[6 * a + b] * dz[b];
        }
        for (k = 0; k < n; ++k) {
            tvj_widx(k, w);
            for (c = 0; c < 8; ++c) dw[c] = w[c] < 0 ? dT : sol[w[c]];
            for (c = 0; c < 3; ++c) q += 2.0 * cross[3 * k + c] * dw[1 + c] * dT;
            q += tt2[k] * dT * dT;
        }
        for (i = 0; i < nb; ++i) {
            int64_t m = i % 7;
            if (!tvj_fixed(i, n) && (m < 4 || i >= 7 * n)) nn += sol[i] * sol[i];
        }
        q += delta_w * nn;
        curv[0] = q;
        curv[1] = nn;
    }
    return 0;
}


/* ---- the whole interior-point iteration of thrustvec_opt.planning.structured ----
 * Primal-dual barrier method on the jerk stage's NLP (see structured.py for the algorithm and
 * the meaning of every quantity). x: 4n+4 scaled variables (S, SD, SDD, SG, TT), lam: n x 3,
 * y, s, zl, zu: (n+1) x TVJ_NR (zero on inactive rows), all in/out; q: (n+1) x TVJ_NQ node
 * parameters. opt: [mu, tol, max_iter, mu_min, mu_factor, mu_power, trace]. info (out):
 * [iterations, mu, error, T].
 * Returns 0 converged, 1 iteration budget spent, 2 no usable Newton step, 3 line search
 * failed, 4 out of memory, 6 stalled (no halving of the error in TVJ_STALL iterations at one
 * barrier parameter), 7 non-finite values (NaN or inf in the rows or T). */
#define TVJ_STALL 25
/* curvature test d'Md >= TVJ_CURV |d|^2 (Chiang and Zavala's inertia-free test) */
#define TVJ_CURV 1e-12
#define TVJ_LS_RETRIES 4


static int tvj_act(int64_t n, int64_t k, int r)
{
    if (k == n && ((r >= 8 && r < 14) || r == 2 || r == 6)) return 0;
    if (k == 0 && (r == 3 || r == 7)) return 0;
    return 1;
}

static void tvj_z(const double *x, int64_t n, int64_t k, double *z)
{
    int64_t ka = k < n - 1 ? k : n - 1, kb = k > 0 ? k - 1 : 0;
    z[0] = x[k]; z[1] = x[n + 1 + k]; z[2] = x[2 * n + 2 + k];
    z[3] = x[3 * n + 3 + ka]; z[4] = x[3 * n + 3 + kb]; z[5] = x[4 * n + 3];
}

static void tvj_g(const double *x, const double *q, int64_t n, double *g)
{
    int64_t k;
    double z[6];
    for (k = 0; k <= n; ++k) {
        tvj_z(x, n, k, z);
        TVN_CALL(TVJ_NODEG, (arg_[0] = z, arg_[1] = q + TVJ_NQ * k), (res_[0] = g + TVJ_NR * k));
    }
}

/* residuals R (n x 3) and, with Jw, their Jacobians (n x 3 x 8 over S0 SD0 SDD0 SG S1 SD1 SDD1 TT) */
static void tvj_dyn(const double *x, int64_t n, double *R, double *Jw)
{
    int64_t k;
    double TT = x[4 * n + 3], h = TT / (double)n;
    for (k = 0; k < n; ++k) {
        double S0 = x[k], SD0 = x[n + 1 + k], SDD0 = x[2 * n + 2 + k], SG = x[3 * n + 3 + k];
        double S1 = x[k + 1], SD1 = x[n + 2 + k], SDD1 = x[2 * n + 3 + k];
        R[3 * k] = S1 - (S0 + SD0 * h + SDD0 * h * h / 2 + SG * h * h * h / 6);
        R[3 * k + 1] = SD1 - (SD0 + SDD0 * h + SG * h * h / 2);
        R[3 * k + 2] = SDD1 - (SDD0 + SG * h);
        if (Jw) {
            double *J = Jw + 24 * k;
            memset(J, 0, sizeof(double) * 24);
            J[0] = -1.0; J[1] = -h; J[2] = -h * h / 2; J[3] = -h * h * h / 6; J[4] = 1.0;
            J[7] = -(SD0 + SDD0 * h + SG * h * h / 2) / (double)n;
            J[9] = -1.0; J[10] = -h; J[11] = -h * h / 2; J[13] = 1.0;
            J[15] = -(SDD0 + SG * h) / (double)n;
            J[18] = -1.0; J[19] = -h; J[22] = 1.0;
            J[23] = -SG / (double)n;
        }
    }
}

static double tvj_theta(const double *R, const double *g, const double *s, const double *act, int64_t n)
{
    int64_t i;
    double t = 0.0;
    for (i = 0; i < 3 * n; ++i) t += fabs(R[i]);
    for (i = 0; i < TVJ_NR * (n + 1); ++i) if (act[i] != 0.0) t += fabs(g[i] - s[i]);
    return t;
}

static double tvj_phi(double TT, const double *s, const double *act, int64_t n, double mu)
{
    int64_t i;
    double b = 0.0;
    for (i = 0; i < TVJ_NR * (n + 1); ++i)
        if (act[i] != 0.0) {
            double gl = s[i] + 1.0, gu = 1.0 - s[i];
            if (!(gl > 0.0) || !(gu > 0.0)) return NAN;
            b += log(gl) + log(gu);
        }
    return TT - mu * b;
}

static int tvj_free(int64_t i, int64_t n)
{
    return !tvj_fixed(i, n) && (i % 7 < 4 || i >= 7 * n);
}

/* right-hand side of the condensed Newton system (band order, T last); cl, cu are the
 * centring terms of the lower and upper slack bounds (mu / (s+1), mu / (1-s) plain) */
static void tvj_rhs(int64_t n, const double *Jn, const double *Jw, const double *lam, const double *R,
                    const double *g, const double *s, const double *sig, const double *cl, const double *cu,
                    const double *act, double *rhs)
{
    int64_t nb = 7 * n + 3, k, a, r, c, i, z6[6], w8[8];
    memset(rhs, 0, sizeof(double) * (size_t)(nb + 1));
    rhs[nb] = -1.0;
    for (k = 0; k < n; ++k) {
        tvj_widx(k, w8);
        for (c = 0; c < 8; ++c) {
            double v = 0.0;
            for (r = 0; r < 3; ++r) v += Jw[24 * k + 8 * r + c] * lam[3 * k + r];
            rhs[w8[c] < 0 ? nb : w8[c]] -= v;
        }
    }
    for (k = 0; k <= n; ++k) {
        tvj_zidx(k, n, z6);
        for (a = 0; a < 6; ++a) {
            double v = 0.0;
            for (r = 0; r < TVJ_NR; ++r) {
                int64_t j = TVJ_NR * k + r;
                if (act[j] != 0.0) v += Jn[TVJ_JN * k + 6 * r + a] * (cl[j] - cu[j] - sig[j] * (g[j] - s[j]));
            }
            rhs[z6[a] < 0 ? nb : z6[a]] += v;
        }
    }
    for (k = 0; k < n; ++k)
        for (r = 0; r < 3; ++r) rhs[7 * k + 4 + r] = -R[3 * k + r];
    for (i = 0; i < nb; ++i) if (tvj_fixed(i, n)) rhs[i] = 0.0;
}

/* slack and bound-multiplier steps of a Newton solution, and the largest primal and dual step
 * sizes that keep a fraction tau of the distance to the bounds */
static void tvj_steps(int64_t n, const double *Jn, const double *sol, const double *g, const double *s,
                      const double *zl, const double *zu, const double *sigl, const double *sigu, const double *cl,
                      const double *cu, const double *act, double tau, double *ds, double *dzl, double *dzu,
                      double *a_p, double *a_d)
{
    int64_t nb = 7 * n + 3, k, a, r, z6[6];
    *a_p = 1.0;
    *a_d = 1.0;
    for (k = 0; k <= n; ++k) {
        double dz[6];
        tvj_zidx(k, n, z6);
        for (a = 0; a < 6; ++a) dz[a] = z6[a] < 0 ? sol[nb] : sol[z6[a]];
        for (r = 0; r < TVJ_NR; ++r) {
            int64_t j = TVJ_NR * k + r;
            double jd = 0.0, gl, gu;
            if (act[j] == 0.0) { ds[j] = dzl[j] = dzu[j] = 0.0; continue; }
            for (a = 0; a < 6; ++a) jd += Jn[TVJ_JN * k + 6 * r + a] * dz[a];
            gl = s[j] + 1.0; gu = 1.0 - s[j];
            ds[j] = jd + (g[j] - s[j]);
            dzl[j] = cl[j] - zl[j] - sigl[j] * ds[j];
            dzu[j] = cu[j] - zu[j] + sigu[j] * ds[j];
            if (ds[j] < 0.0 && -tau * gl / ds[j] < *a_p) *a_p = -tau * gl / ds[j];
            if (ds[j] > 0.0 && tau * gu / ds[j] < *a_p) *a_p = tau * gu / ds[j];
            if (dzl[j] < 0.0 && -tau * zl[j] / dzl[j] < *a_d) *a_d = -tau * zl[j] / dzl[j];
            if (dzu[j] < 0.0 && -tau * zu[j] / dzu[j] < *a_d) *a_d = -tau * zu[j] / dzu[j];
        }
    }
}

/* bump allocation from one calloc'd block */
static double *tvj_take(double **p, int64_t count)
{
    double *r = *p;
    *p += count;
    return r;
}

int TVJ_ENTRY(int64_t n, const double *q, double *x, double *lam, double *y, double *s, double *zl,
                 double *zu, const double *opt, double *info)
{
    const int64_t m = TVJ_NR * (n + 1), nx = 4 * n + 4, nb = 7 * n + 3;
    const int64_t max_iter = (int64_t)opt[2];
    const double tol = opt[1], mu_min = opt[3];
    double mu = opt[0], theta_max = INFINITY, filter_mu = -1.0, delta_w_last = 0.0, err0 = INFINITY;
    int64_t it = 0, nf = 0, stall_it = 0, k, i, a, r, c, z6[6], w8[8];
    double stall_mu = -1.0, stall_err = INFINITY;
    int code = 1;
    const int64_t total = 14 * m + 2 * TVJ_JN * (n + 1) + 2 * 36 * (n + 1) + 37 * n + 3 * (nb + 1) + 2 * nx
                          + TVJ_LD * nb + 3 * nb + 2 + 2 * (max_iter + 1);
    double *mem = (double *)calloc((size_t)total, sizeof(double)), *p = mem;
    int64_t *ipiv = (int64_t *)calloc((size_t)nb, sizeof(int64_t));
    double *act, *ya, *g, *gt, *sig, *sigl, *sigu, *cl, *cu, *ds, *dzl, *dzu, *st, *Jraw, *Jn, *Hn, *B, *R, *Rt, *Jw,
        *cross, *tt2, *dlam, *grad, *rhs, *sol, *xt, *dxv, *ab, *ecol, *erow, *y2, *curv, *filt;
    if (!mem || !ipiv) { free(mem); free(ipiv); return 4; }
    act = tvj_take(&p, m); ya = tvj_take(&p, m); g = tvj_take(&p, m); gt = tvj_take(&p, m);
    sig = tvj_take(&p, m); sigl = tvj_take(&p, m); sigu = tvj_take(&p, m);
    ds = tvj_take(&p, m); dzl = tvj_take(&p, m); dzu = tvj_take(&p, m); st = tvj_take(&p, m);
    cl = tvj_take(&p, m); cu = tvj_take(&p, m);
    Jraw = tvj_take(&p, TVJ_JN * (n + 1)); Jn = tvj_take(&p, TVJ_JN * (n + 1));
    Hn = tvj_take(&p, 36 * (n + 1)); B = tvj_take(&p, 36 * (n + 1));
    R = tvj_take(&p, 3 * n); Rt = tvj_take(&p, 3 * n); Jw = tvj_take(&p, 24 * n); cross = tvj_take(&p, 3 * n);
    tt2 = tvj_take(&p, n); dlam = tvj_take(&p, 3 * n);
    grad = tvj_take(&p, nb + 1); rhs = tvj_take(&p, nb + 1); sol = tvj_take(&p, nb + 1);
    xt = tvj_take(&p, nx); dxv = tvj_take(&p, nx); ab = tvj_take(&p, TVJ_LD * nb);
    ecol = tvj_take(&p, nb); erow = tvj_take(&p, nb); y2 = tvj_take(&p, nb); curv = tvj_take(&p, 2);
    filt = tvj_take(&p, 2 * (max_iter + 1));
    for (k = 0; k <= n; ++k)
        for (r = 0; r < TVJ_NR; ++r) act[TVJ_NR * k + r] = tvj_act(n, k, r) ? 1.0 : 0.0;
    for (it = 1; it <= max_iter; ++it) {
        double TT = x[4 * n + 3], dual_inf = 0.0, primal_inf = 0.0, compl = 0.0, sum_m = 0.0, s_d, dTT;
        double delta_w = 0.0, tau, a_p = 1.0, a_d = 1.0, theta0, phi0, Db, alpha;
        int64_t m_tot = 0, attempt, ls_try;
        double dw_min;
        int found = 0, accepted = 0;
        /* node rows with derivatives, path dynamics with theirs */
        for (i = 0; i < m; ++i) ya[i] = act[i] != 0.0 ? y[i] : 0.0;
        for (k = 0; k <= n; ++k) {
            double z[6];
            tvj_z(x, n, k, z);
            TVN_CALL(TVJ_NODE, (arg_[0] = z, arg_[1] = q + TVJ_NQ * k, arg_[2] = ya + TVJ_NR * k),
                     (res_[0] = g + TVJ_NR * k, res_[1] = Jraw + TVJ_JN * k, res_[2] = Hn + 36 * k));
            /* CasADi's TVJ_NR x 6 Jacobian is column-major; the Newton step reads it row-major */
            for (r = 0; r < TVJ_NR; ++r)
                for (a = 0; a < 6; ++a) Jn[TVJ_JN * k + 6 * r + a] = Jraw[TVJ_JN * k + r + TVJ_NR * a];
        }
        tvj_dyn(x, n, R, Jw);
        for (k = 0; k < n; ++k) {
            double h = TT / (double)n, l1 = lam[3 * k], l2 = lam[3 * k + 1], l3 = lam[3 * k + 2];
            double SDD0 = x[2 * n + 2 + k], SG = x[3 * n + 3 + k];
            cross[3 * k] = -l1 / (double)n;
            cross[3 * k + 1] = -l1 * h / (double)n - l2 / (double)n;
            cross[3 * k + 2] = -l1 * h * h / (2.0 * (double)n) - l2 * h / (double)n - l3 / (double)n;
            tt2[k] = -l1 * (SDD0 + SG * h) / ((double)n * (double)n) - l2 * SG / ((double)n * (double)n);
        }
        /* optimality error (IPOPT's, scaled) */
        memset(grad, 0, sizeof(double) * (size_t)(nb + 1));
        grad[nb] = 1.0;
        for (k = 0; k <= n; ++k) {
            tvj_zidx(k, n, z6);
            for (a = 0; a < 6; ++a) {
                double v = 0.0;
                for (r = 0; r < TVJ_NR; ++r) v += Jn[TVJ_JN * k + 6 * r + a] * ya[TVJ_NR * k + r];
                grad[z6[a] < 0 ? nb : z6[a]] += v;
            }
        }
        for (k = 0; k < n; ++k) {
            tvj_widx(k, w8);
            for (c = 0; c < 8; ++c) {
                double v = 0.0;
                for (r = 0; r < 3; ++r) v += Jw[24 * k + 8 * r + c] * lam[3 * k + r];
                grad[w8[c] < 0 ? nb : w8[c]] += v;
            }
        }
        for (i = 0; i < nb; ++i) if (tvj_free(i, n) && fabs(grad[i]) > dual_inf) dual_inf = fabs(grad[i]);
        if (fabs(grad[nb]) > dual_inf) dual_inf = fabs(grad[nb]);
        for (i = 0; i < 3 * n; ++i) {
            if (fabs(R[i]) > primal_inf) primal_inf = fabs(R[i]);
            sum_m += fabs(lam[i]);
        }
        for (i = 0; i < m; ++i) {
            if (act[i] == 0.0) continue;
            ++m_tot;
            if (fabs(g[i] - s[i]) > primal_inf) primal_inf = fabs(g[i] - s[i]);
            if (fabs((s[i] + 1.0) * zl[i]) > compl) compl = fabs((s[i] + 1.0) * zl[i]);
            if (fabs((1.0 - s[i]) * zu[i]) > compl) compl = fabs((1.0 - s[i]) * zu[i]);
            sum_m += fabs(zl[i]) + fabs(zu[i]);
        }
        s_d = sum_m / (double)(3 * n + 2 * m_tot);
        s_d = (s_d > 100.0 ? s_d : 100.0) / 100.0;
        err0 = fmax(dual_inf / s_d, fmax(primal_inf, compl / s_d));
        /* the maxima above skip NaN (fabs(NaN) > v is false): a sum does not */
        {
            double probe = x[4 * n + 3];
            for (i = 0; i < m; ++i) probe += g[i];
            for (i = 0; i <= nb; ++i) probe += grad[i];
            if (!isfinite(probe) || !isfinite(err0)) { code = 7; break; }
        }
        if (err0 <= tol && primal_inf <= tol / 10.0) { code = 0; break; }
        /* stalled: on a flat optimum (a long cruise at v_max) the regularised full steps can
         * drift for hundreds of iterations at one barrier parameter with the error constant
         * (measured: 1.9e-7 at mu = 1.3e-8 from iteration 65 to the budget of 200); a barrier
         * problem that Newton does not halve in TVJ_STALL steps is given up, so that the
         * caller's fallback starts sooner */
        if (mu != stall_mu) { stall_mu = mu; stall_it = 0; stall_err = err0; }
        if (++stall_it % TVJ_STALL == 0) {
            if (err0 > 0.5 * stall_err) { code = 6; break; }
            stall_err = err0;
        }
        for (i = 0; i < m; ++i) {
            if (act[i] == 0.0) { sigl[i] = sigu[i] = sig[i] = 0.0; continue; }
            sigl[i] = zl[i] / (s[i] + 1.0);
            sigu[i] = zu[i] / (1.0 - s[i]);
            sig[i] = sigl[i] + sigu[i];
        }
        /* monotone barrier parameter, lowered while the barrier problem is solved well enough */
        for (;;) {
            double cm = 0.0, err_mu;
            for (i = 0; i < m; ++i) {
                if (act[i] == 0.0) continue;
                if (fabs((s[i] + 1.0) * zl[i] - mu) > cm) cm = fabs((s[i] + 1.0) * zl[i] - mu);
                if (fabs((1.0 - s[i]) * zu[i] - mu) > cm) cm = fabs((1.0 - s[i]) * zu[i] - mu);
            }
            err_mu = fmax(dual_inf / s_d, fmax(primal_inf, cm / s_d));
            if (err_mu > 10.0 * mu || mu <= mu_min) break;
            mu = fmax(mu_min, fmin(opt[4] * mu, pow(mu, opt[5])));
        }
        for (i = 0; i < m; ++i) {
            cl[i] = act[i] != 0.0 ? mu / (s[i] + 1.0) : 0.0;
            cu[i] = act[i] != 0.0 ? mu / (1.0 - s[i]) : 0.0;
        }
        tvj_rhs(n, Jn, Jw, lam, R, g, s, sig, cl, cu, act, rhs);
        /* Newton step with the inertia-free curvature test for the regularisation; a step the
         * line search cannot use (the test passed on a nearly singular matrix) is computed
         * again with a larger regularisation, TVJ_LS_RETRIES times */
        for (ls_try = 0, dw_min = 0.0; ; ++ls_try) {
            delta_w = dw_min;
            found = 0;
            accepted = 0;
            for (attempt = 0; attempt < 12; ++attempt) {
                int bad = tvn_jerk_newton(n, Jn, Hn, sig, Jw, cross, tt2, delta_w, rhs, sol, curv, ab, ipiv, B,
                                          ecol, erow, y2);
                if (!bad) {
                    for (i = 0; i <= nb; ++i) if (!isfinite(sol[i])) { bad = 1; break; }
                }
                if (!bad && (curv[0] >= TVJ_CURV * curv[1] || curv[1] == 0.0)) { found = 1; break; }
                /* IPOPT's rule: a third of the last regularisation (1e-4 the first time), then x8
                 * (x100 while none has been needed before) */
                if (delta_w == 0.0) delta_w = delta_w_last == 0.0 ? 1e-4 : fmax(1e-20, delta_w_last / 3.0);
                else delta_w *= delta_w_last == 0.0 ? 100.0 : 8.0;
            }
            if (!found) { code = 2; break; }
            if (delta_w > 0.0) delta_w_last = delta_w;
            dTT = sol[nb];
            for (k = 0; k < n; ++k)
                for (r = 0; r < 3; ++r) dlam[3 * k + r] = sol[7 * k + 4 + r];
            for (k = 0; k <= n; ++k) {
                dxv[k] = sol[7 * k]; dxv[n + 1 + k] = sol[7 * k + 1]; dxv[2 * n + 2 + k] = sol[7 * k + 2];
                if (k < n) dxv[3 * n + 3 + k] = sol[7 * k + 3];
            }
            dxv[4 * n + 3] = dTT;
            dxv[0] = dxv[n] = dxv[n + 1] = dxv[2 * n + 1] = dxv[2 * n + 2] = dxv[3 * n + 2] = 0.0;
            /* slack and bound-multiplier steps; fraction to the boundary */
            tau = fmax(0.99, 1.0 - mu);
            tvj_steps(n, Jn, sol, g, s, zl, zu, sigl, sigu, cl, cu, act, tau, ds, dzl, dzu, &a_p, &a_d);
            /* filter line search (Waechter and Biegler's, without second-order corrections) */
            theta0 = tvj_theta(R, g, s, act, n);
            phi0 = tvj_phi(TT, s, act, n, mu);
            Db = dTT;
            for (i = 0; i < m; ++i)
                if (act[i] != 0.0) Db -= mu * (ds[i] / (s[i] + 1.0) - ds[i] / (1.0 - s[i]));
            if (mu != filter_mu) {
                nf = 0;
                filter_mu = mu;
                theta_max = 1e4 * fmax(1.0, theta0);
            }
            alpha = a_p;
            for (c = 0; c < 40; ++c) {
                double tht, pht;
                int ok = 1;
                for (i = 0; i < nx; ++i) xt[i] = x[i] + alpha * dxv[i];
                for (i = 0; i < m; ++i) st[i] = s[i] + alpha * ds[i];
                tvj_g(xt, q, n, gt);
                tvj_dyn(xt, n, Rt, NULL);
                tht = tvj_theta(Rt, gt, st, act, n);
                pht = tvj_phi(xt[4 * n + 3], st, act, n, mu);
                for (i = 0; i < nf && ok; ++i) ok = tht < filt[2 * i] || pht < filt[2 * i + 1];
                if (isfinite(pht) && tht <= theta_max && ok) {
                    int switching = Db < 0.0 && alpha * pow(-Db, 2.3) > pow(theta0, 1.1);
                    int armijo = 0;
                    if (switching && theta0 <= 1e-4 * fmax(1.0, theta_max / 1e4)) {
                        accepted = pht <= phi0 + 1e-4 * alpha * Db;
                        armijo = 1;
                    } else {
                        accepted = tht <= (1.0 - 1e-5) * theta0 || pht <= phi0 - 1e-8 * theta0;
                    }
                    if (accepted) {
                        if (!armijo && nf <= max_iter) {
                            filt[2 * nf] = (1.0 - 1e-5) * theta0;
                            filt[2 * nf + 1] = phi0 - 1e-8 * theta0;
                            ++nf;
                        }
                        break;
                    }
                }
                alpha *= 0.5;
                if (alpha < 1e-14) break;
            }
            if (opt[6] != 0.0)
                fprintf(stderr, "%3d T=%.8f mu=%.2e err=%.2e dual=%.2e primal=%.2e compl=%.2e a_p=%.2e a_d=%.2e alpha=%.2e dw=%.1e acc=%d\n",
                        (int)it, TT, mu, err0, dual_inf, primal_inf, compl, a_p, a_d, alpha, delta_w, accepted);
            if (accepted || code == 2 || ls_try >= TVJ_LS_RETRIES) break;
            dw_min = fmax(1e-4, 100.0 * fmax(delta_w, dw_min));
        }
        if (code == 2) break;
        if (!accepted) { code = 3; break; }
        memcpy(x, xt, sizeof(double) * (size_t)nx);
        for (i = 0; i < 3 * n; ++i) lam[i] += alpha * dlam[i];
        for (k = 0; k <= n; ++k)
            for (r = 0; r < TVJ_NR; ++r) {
                int64_t j = TVJ_NR * k + r;
                double gl, gu, dy;
                if (act[j] == 0.0) { s[j] = y[j] = zl[j] = zu[j] = 0.0; continue; }
                dy = sig[j] * ds[j] - (y[j] + cl[j] - cu[j]);
                s[j] = st[j];
                y[j] += alpha * dy;
                zl[j] += a_d * dzl[j];
                zu[j] += a_d * dzu[j];
                /* keep the bound multipliers near the central path (IPOPT's kappa_sigma) */
                gl = s[j] + 1.0; gu = 1.0 - s[j];
                zl[j] = fmin(fmax(zl[j], mu / (1e10 * gl)), 1e10 * mu / gl);
                zu[j] = fmin(fmax(zu[j], mu / (1e10 * gu)), 1e10 * mu / gu);
            }
    }
    if (it > max_iter) it = max_iter;
    info[0] = (double)it;
    info[1] = mu;
    info[2] = err0;
    info[3] = x[4 * n + 3];
    free(mem);
    free(ipiv);
    return code;
}

/* The v/a plan's dense check (thrustvec_opt.native.va, for thrustvec_opt.planning.plan.va_plan):
 * the stroke derivatives d', d'' at the check points from the path's chart jet (the
 * CasADi-generated tva_j2 of tva_kin.h, the closed-form inverse kinematics differentiated twice
 * along the curve, the geometry an input), and the largest speed and acceleration ratios of
 * every segment of a v/a profile at those points. */
#include <math.h>
#include <stdint.h>
#include "tva_kin.h"

/* n points: u, u1, u2 are n x 2 (row-major) chart points and their first two derivatives
 * along the path, p the geometry (l1, l2, l3, r, R) [m]; out is n x 4: d'(2) d''(2). */
void tva_jets2(const double *u, const double *u1, const double *u2, const double *p, int64_t n, double *out)
{
    const double *arg[tva_j2_SZ_ARG + 1];
    double *res[tva_j2_SZ_RES + 1];
    int iw[tva_j2_SZ_IW + 1];
    double w[tva_j2_SZ_W + 1];
    int64_t i;
    arg[3] = p;
    for (i = 0; i < n; ++i) {
        arg[0] = u + 2 * i; arg[1] = u1 + 2 * i; arg[2] = u2 + 2 * i;
        res[0] = out + 4 * i; res[1] = out + 4 * i + 2;
        tva_j2(arg, res, iw, w, 0);
    }
}

/* The ratios of a v/a profile (b = s_dot^2 linear in s on each of the n segments, slope 2 a)
 * at m check points per segment: ds (n x m) their offsets s - s_k [rad] from the segment's
 * first node, dd and ddd (n x m x 2) d' [m/rad] and d'' [m/rad^2] there; v, acc the limits
 * (2 each) [m/s, m/s^2]. rv[k], ra[k]: the largest |d'| sqrt(b) / v and |d' a + d'' b| / acc over
 * the segment's points and both axes, b = max(b_k + 2 a_k ds, 0); NaN when any is NaN (numpy's
 * max propagates it; a NaN ratio is never below a limit). The same operations as the numpy twin:
 * the largest numerator of an axis is divided by its limit once, which is the largest of the
 * quotients exactly (a correctly rounded division by a positive number is monotone). */
void tva_ratios(int64_t n, int64_t m, const double *b, const double *a, const double *ds, const double *dd,
                const double *ddd, const double *v, const double *acc, double *rv, double *ra)
{
    int64_t k, i, j;
    for (k = 0; k < n; ++k) {
        double mv[2] = {-INFINITY, -INFINITY}, ma[2] = {-INFINITY, -INFINITY}, r0, r1;
        int nan_v = 0, nan_a = 0;
        for (i = 0; i < m; ++i) {
            const int64_t q = k * m + i;
            double bb = b[k] + 2.0 * a[k] * ds[q];
            double sb;
            if (bb < 0.0) bb = 0.0;
            sb = sqrt(bb);
            for (j = 0; j < 2; ++j) {
                const double d1 = dd[2 * q + j], d2 = ddd[2 * q + j];
                const double xv = fabs(d1) * sb;
                const double xa = fabs(d1 * a[k] + d2 * bb);
                if (isnan(xv)) nan_v = 1; else if (xv > mv[j]) mv[j] = xv;
                if (isnan(xa)) nan_a = 1; else if (xa > ma[j]) ma[j] = xa;
            }
        }
        r0 = mv[0] / v[0]; r1 = mv[1] / v[1];
        rv[k] = nan_v ? NAN : (r1 > r0 ? r1 : r0);
        r0 = ma[0] / acc[0]; r1 = ma[1] / acc[1];
        ra[k] = nan_a ? NAN : (r1 > r0 ? r1 : r0);
    }
}

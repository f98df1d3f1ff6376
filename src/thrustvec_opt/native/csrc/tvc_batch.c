/* Batch loops over the generated kernels, for thrustvec_opt.native.batch (ctypes). */
#include <math.h>
#include <stdint.h>
#include "tvc.h"
#include "tvc_kin.h"

/* Each loop returns -1 when every point is valid and closes; else the first index i at which
 * the input is invalid (*kind = 1), a bar cannot close (*kind = 2, margins in mbad) or, when
 * check_range is set, a stroke is outside [TVC_STROKE_MIN, TVC_STROKE_MAX] (*kind = 3). */
#define TVC_BATCH(NAME, KERNEL, SETARG, VALID)                                             \
int64_t NAME(const double *x0, const double *x1, int64_t n, double *d, double *mbad, int *kind, \
             int check_range)                                                             \
{                                                                                         \
    const double *arg[KERNEL##_SZ_ARG + 2];                                               \
    double *res[KERNEL##_SZ_RES + 2];                                                     \
    int iw[KERNEL##_SZ_IW + 1];                                                           \
    double w[KERNEL##_SZ_W + 1];                                                          \
    double m[3];                                                                          \
    int64_t i;                                                                            \
    (void)x1;                                                                             \
    res[1] = m;                                                                           \
    for (i = 0; i < n; ++i) {                                                             \
        if (!(VALID)) { *kind = 1; return i; }                                            \
        SETARG;                                                                           \
        res[0] = d + 2 * i;                                                               \
        KERNEL(arg, res, iw, w, 0);                                                       \
        /* written as !(m >= 0) so that a NaN margin also stops the loop */               \
        if (!(m[0] >= 0.0) || !(m[1] >= 0.0) || !(m[2] >= 0.0)) {                         \
            mbad[0] = m[0]; mbad[1] = m[1]; mbad[2] = m[2];                               \
            *kind = 2;                                                                    \
            return i;                                                                     \
        }                                                                                 \
        if (check_range && !(d[2 * i] >= TVC_STROKE_MIN && d[2 * i] <= TVC_STROKE_MAX      \
                             && d[2 * i + 1] >= TVC_STROKE_MIN && d[2 * i + 1] <= TVC_STROKE_MAX)) { \
            *kind = 3;                                                                    \
            return i;                                                                     \
        }                                                                                 \
    }                                                                                     \
    return -1;                                                                            \
}

/* Strokes d[2i], d[2i+1] of (alpha[i], beta[i]). */
TVC_BATCH(tvc_batch_ik_euler, tvc_cg_ik_euler, (arg[0] = x0 + i, arg[1] = x1 + i),
          isfinite(x0[i]) && fabs(x1[i]) < 1.5707963267948966)
/* Strokes of chart points u[2i], u[2i+1]. */
TVC_BATCH(tvc_batch_ik_chart, tvc_cg_ik_chart, (arg[0] = x0 + 2 * i),
          isfinite(x0[2 * i]) && isfinite(x0[2 * i + 1]) && x0[2 * i] * x0[2 * i] + x0[2 * i + 1] * x0[2 * i + 1] < 1.0)

/* Forward kinematics of n stroke pairs d[2i], d[2i+1]; guess (n x 2) may be 0 (home).
 * Returns the number of points whose code is not TVC_OK. */
int64_t tvc_batch_fk(const double *d, const double *guess, int64_t n, double tol, int max_iter,
                     double *u, double *resid, int *iters, int *codes)
{
    int64_t i, failures = 0;
    tvc_fk_result r;
    for (i = 0; i < n; ++i) {
        codes[i] = tvc_fk(d[2 * i], d[2 * i + 1], guess ? guess + 2 * i : 0, tol, max_iter, &r);
        u[2 * i] = r.u[0];
        u[2 * i + 1] = r.u[1];
        resid[i] = r.residual;
        iters[i] = r.iterations;
        failures += codes[i] != TVC_OK;
    }
    return failures;
}

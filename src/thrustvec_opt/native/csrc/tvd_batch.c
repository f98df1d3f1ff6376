/* Batch loops over the generated inverse dynamics (tvd_dyn.h), for thrustvec_opt.dynamics.kernels
 * (ctypes). SZ_ARG, SZ_RES, SZ_IW and SZ_W are the largest work sizes of the four kernels; they
 * depend on the geometry's generated code, so tvd_batch_sizes.h is written next to this file
 * at build time. */
#include <stdint.h>
#include "tvd_dyn.h"
#include "tvd_batch_sizes.h"

static int64_t run(int (*fn)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int),
                   const double* u, const double* a, const double* b, int64_t n, const double* p,
                   double* f, double* wr, double* J) {
    const casadi_real* arg[SZ_ARG];
    casadi_real* res[SZ_RES];
    casadi_int iw[SZ_IW];
    casadi_real w[SZ_W];
    for (int k = 0; k < SZ_RES; ++k) res[k] = 0;  /* outputs beyond the third are not wanted */
    for (int64_t i = 0; i < n; ++i) {
        arg[0] = u + 2 * i; arg[1] = a + 2 * i; arg[2] = b + 2 * i; arg[3] = p;
        res[0] = f + 2 * i; res[1] = wr + 6 * i; res[2] = J + 4 * i;
        if (fn(arg, res, iw, w, 0)) return i;
    }
    return -1;
}

#define BATCH(K) int64_t tvd_batch_##K(const double* u, const double* a, const double* b, int64_t n, \
                                   const double* p, double* f, double* wr, double* J) { \
    return run(tvd_##K, u, a, b, n, p, f, wr, J); }
BATCH(chart)
BATCH(strokes)
BATCH(chart_w)
BATCH(strokes_w)

/* The RK4 roll of the vehicle model and its thrust samples (tvv_rk4.h: CasADi's code of one
 * step and of the thrust vector), for thrustvec_opt.vehicle.rk4 (ctypes). SZ_ARG, SZ_RES,
 * SZ_IW and SZ_W are the largest work sizes of the two; they depend on the vehicle's generated code, so tvv_roll_sizes.h is written next to
 * this file at build time.
 *
 * x0[13]: the start; W[steps][3][7]: the stage inputs at t, t + h/2, t + h of every step;
 * vc[3]: the current; h: the step. X[steps][13] receives the state after every step.
 * Returns -1, or the index of the step whose evaluation failed. */
#include <stdint.h>
#include "tvv_rk4.h"
#include "tvv_roll_sizes.h"

int64_t tvv_roll(const double* x0, const double* W, const double* vc, double h, int64_t steps, double* X) {
    const casadi_real* arg[SZ_ARG];
    casadi_real* res[SZ_RES];
    casadi_int iw[SZ_IW];
    casadi_real w[SZ_W];
    const double* x = x0;
    for (int k = 0; k < SZ_RES; ++k) res[k] = 0;
    for (int64_t i = 0; i < steps; ++i) {
        arg[0] = x; arg[1] = W + 21 * i; arg[2] = W + 21 * i + 7; arg[3] = W + 21 * i + 14;
        arg[4] = vc; arg[5] = &h;
        res[0] = X + 13 * i;
        if (tvv_rk4_step(arg, res, iw, w, 0)) return i;
        x = X + 13 * i;
    }
    return -1;
}

/* The thrust vector T a [3] of every sample: X[n][13] states, U[n][2] chart points. */
int64_t tvv_thrust(const double* X, const double* U, const double* vc, int64_t n, double* out) {
    const casadi_real* arg[SZ_ARG];
    casadi_real* res[SZ_RES];
    casadi_int iw[SZ_IW];
    casadi_real w[SZ_W];
    for (int k = 0; k < SZ_RES; ++k) res[k] = 0;
    for (int64_t i = 0; i < n; ++i) {
        arg[0] = X + 13 * i; arg[1] = U + 2 * i; arg[2] = vc;
        res[0] = out + 3 * i;
        if (tvv_rk4_thrust(arg, res, iw, w, 0)) return i;
    }
    return -1;
}

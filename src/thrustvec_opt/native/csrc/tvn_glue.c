/* The planner library's loops around the CasADi-generated kernels (tvn_kin.h), called through
 * ctypes: single-point IK and FK (thrustvec_opt.native.points), stroke jets
 * (thrustvec_opt.native.jets), the jerk stage's node rows (thrustvec_opt.native.jerk) and the
 * reachability passes (thrustvec_opt.native.reachability). tvn_config.h is generated from the
 * Python constants (thrustvec_opt.native.kernels), so that both sides use the same numbers. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "tvn_config.h"
#include "tvn_kin.h"

#define TVN_CALL(F, ARGS, RESS) do { \
    const double *arg_[F##_SZ_ARG + 1]; double *res_[F##_SZ_RES + 1]; \
    int iw_[F##_SZ_IW + 1]; double w_[F##_SZ_W + 1]; \
    ARGS; RESS; F(arg_, res_, iw_, w_, 0); } while (0)

/* Strokes and margins of one attitude; returns 0 when every bar closes. */
int tvn_ik_euler(double a, double b, const double *p, double *d, double *m)
{
    TVN_CALL(tvn_ike, (arg_[0] = &a, arg_[1] = &b, arg_[2] = p), (res_[0] = d, res_[1] = m));
    return !(m[0] >= 0.0 && m[1] >= 0.0 && m[2] >= 0.0);
}

static double tvn_eval(const double *u, const double *p, const double *target, double *d)
{
    double m[3];
    if (!(u[0] * u[0] + u[1] * u[1] < 1.0)) return INFINITY;
    TVN_CALL(tvn_ikc, (arg_[0] = u, arg_[1] = p), (res_[0] = d, res_[1] = m));
    if (!(m[0] > 0.0 && m[1] > 0.0 && m[2] > 0.0)) return INFINITY;
    return fmax(fabs(d[0] - target[0]), fabs(d[1] - target[1]));
}

/* Step halvings per Newton iteration (FK_HALVINGS of thrustvec_opt.model.symbolic), for a test
 * that the library was built with Python's number. */
int tvn_fk_halvings(void)
{
    return TVN_FK_HALVINGS;
}

/* Damped Newton in the chart for one stroke pair, the loop of
 * thrustvec_opt.kinematics.forward.newton_chart: the step is halved (at most TVN_FK_HALVINGS
 * times) until the trial point stays reachable and the residual decreases. Writes u (in/out),
 * the residual, the iteration count and det(J) at the solution. Returns 0 converged, 1 stalled,
 * 2 budget exhausted, 3 unreachable start. */
int tvn_fk(const double *target, const double *p, double tol, int max_iter, double *u, double *resid,
           int *iters, double *det_out)
{
    double d[2], td[2], J[4], trial[2], step[2], r, tr, det;
    int it = 0, k;
    r = tvn_eval(u, p, target, d);
    if (!isfinite(r)) return 3;
    while (r > tol && it < max_iter) {
        double lam = 1.0;
        int ok = 0;
        ++it;
        TVN_CALL(tvn_jacc, (arg_[0] = u, arg_[1] = p), (res_[0] = J));
        /* CasADi stores the 2x2 Jacobian column-major */
        det = J[0] * J[3] - J[2] * J[1];
        if (fabs(det) < 1e-300) { *resid = r; *iters = it; return 1; }
        step[0] = ( J[3] * (target[0] - d[0]) - J[2] * (target[1] - d[1])) / det;
        step[1] = (-J[1] * (target[0] - d[0]) + J[0] * (target[1] - d[1])) / det;
        /* trial steps 1, 1/2, ..., 2^-TVN_FK_HALVINGS */
        for (k = 0; k <= TVN_FK_HALVINGS; ++k) {
            trial[0] = u[0] + lam * step[0];
            trial[1] = u[1] + lam * step[1];
            tr = tvn_eval(trial, p, target, td);
            if (tr < r) { ok = 1; break; }
            lam *= 0.5;
        }
        if (!ok) { *resid = r; *iters = it; return 1; }
        u[0] = trial[0]; u[1] = trial[1]; d[0] = td[0]; d[1] = td[1]; r = tr;
    }
    TVN_CALL(tvn_jacc, (arg_[0] = u, arg_[1] = p), (res_[0] = J));
    *det_out = J[0] * J[3] - J[2] * J[1];
    *resid = r; *iters = it;
    return r <= tol ? 0 : 2;
}

/* jets of n points: u, u1, u2, u3 are n x 2 (row-major), p the 5 geometry parameters;
 * out is n x 11: d(2) d1(2) d2(2) d3(2) margins(3). */
void tvn_batch_jets(const double *u, const double *u1, const double *u2, const double *u3,
                    const double *p, int64_t n, double *out)
{
    const double *arg[tvn_jets_SZ_ARG + 1];
    double *res[tvn_jets_SZ_RES + 1];
    int iw[tvn_jets_SZ_IW + 1];
    double w[tvn_jets_SZ_W + 1];
    int64_t i;
    arg[4] = p;
    for (i = 0; i < n; ++i) {
        double *o = out + 11 * i;
        arg[0] = u + 2 * i; arg[1] = u1 + 2 * i; arg[2] = u2 + 2 * i; arg[3] = u3 + 2 * i;
        res[0] = o; res[1] = o + 2; res[2] = o + 4; res[3] = o + 6; res[4] = o + 8;
        tvn_jets(arg, res, iw, w, 0);
    }
}

/* Interval of x allowed by rows a u + b x <= c (nr <= TVN_REACH_MAX_ROWS of them) and the
 * next-state rows lo <= x + 2 h u <= hi, intersected with [0, vmax]. Returns 0 when empty. */
static int tvn_interval(const double *a, const double *b, const double *c, int nr, double h,
                        double lo, double hi, double vmax, double tol, double *xl, double *xu)
{
    /* each side holds its rows and one next-state row */
    double UB[TVN_REACH_MAX_ROWS + 1], UC[TVN_REACH_MAX_ROWS + 1], LB[TVN_REACH_MAX_ROWS + 1], LC[TVN_REACH_MAX_ROWS + 1];
    int nu = 0, nl = 0, r, p, q;
    double l = 0.0, u = vmax;
    for (r = 0; r < nr; ++r) {
        if (a[r] > 0.0) { UB[nu] = b[r] / a[r]; UC[nu] = c[r] / a[r]; ++nu; }
        else if (a[r] < 0.0) { LB[nl] = b[r] / a[r]; LC[nl] = c[r] / a[r]; ++nl; }
        else if (b[r] > 0.0) { double v = c[r] / b[r]; if (v < u) u = v; }
        else if (b[r] < 0.0) { double v = c[r] / b[r]; if (v > l) l = v; }
        else if (c[r] < -tol) return 0;
    }
    UB[nu] = 0.5 / h; UC[nu] = hi * 0.5 / h; ++nu;
    LB[nl] = 0.5 / h; LC[nl] = lo * 0.5 / h; ++nl;
    for (p = 0; p < nl; ++p) {
        for (q = 0; q < nu; ++q) {
            double al = UB[q] - LB[p], be = UC[q] - LC[p];
            if (al > 0.0) { double v = be / al; if (v < u) u = v; }
            else if (al < 0.0) { double v = be / al; if (v > l) l = v; }
            else if (be < -tol) return 0;
        }
    }
    *xl = l; *xu = u;
    return l <= u + tol;
}

/* Largest u at state x allowed by the rows and x + 2 h u <= hi. */
static double tvn_umax(const double *a, const double *b, const double *c, int nr, double h,
                       double x, double hi)
{
    double um = (hi - x) * 0.5 / h;
    int r;
    for (r = 0; r < nr; ++r)
        if (a[r] > 0.0) { double v = (c[r] - b[r] * x) / a[r]; if (v < um) um = v; }
    return um;
}

/* the jerk stage's node rows (thrustvec_opt.planning.structured): z n x 6, q n x 16, y n x NR
 * row-major; g n x NR, J n x 6 NR (NR x 6 column-major per node), H n x 36, NR =
 * TVN_JERK_NODE_ROWS */
void tvn_batch_jnode(const double *z, const double *q, const double *y, int64_t n, double *g, double *J,
                     double *H)
{
    int64_t k;
    for (k = 0; k < n; ++k)
        TVN_CALL(tvn_jnode, (arg_[0] = z + 6 * k, arg_[1] = q + 16 * k, arg_[2] = y + TVN_JERK_NODE_ROWS * k),
                 (res_[0] = g + TVN_JERK_NODE_ROWS * k, res_[1] = J + 6 * TVN_JERK_NODE_ROWS * k,
                  res_[2] = H + 36 * k));
}

void tvn_batch_jnode_g(const double *z, const double *q, int64_t n, double *g)
{
    int64_t k;
    for (k = 0; k < n; ++k)
        TVN_CALL(tvn_jnodeg, (arg_[0] = z + 6 * k, arg_[1] = q + 16 * k), (res_[0] = g + TVN_JERK_NODE_ROWS * k));
}

/* Backward controllable sets [lo, hi] and greedy forward pass of the discretised TOPP.
 * Returns -1 on success, k >= 0 when the controllable set of node k is empty, -2 when the
 * start value is outside the controllable set of node 0. */
int64_t tvn_reach(int64_t n, int nr, const double *a, const double *b, const double *c,
                  const double *vmax, const double *h, double x0, double xn, double tol,
                  double *lo, double *hi, double *x)
{
    int64_t k;
    double xl, xu;
    if (xn > vmax[n] + tol) return n;
    lo[n] = hi[n] = xn;
    for (k = n - 1; k >= 0; --k) {
        if (!tvn_interval(a + k * nr, b + k * nr, c + k * nr, nr, h[k], lo[k + 1], hi[k + 1],
                          vmax[k], tol, &xl, &xu))
            return k;
        if (xl > xu) xl = xu;
        lo[k] = xl; hi[k] = xu;
    }
    if (x0 < lo[0] - tol || x0 > hi[0] + tol) return -2;
    x[0] = x0;
    for (k = 0; k < n; ++k) {
        double xk = x[k], nx;
        if (xk > hi[k]) xk = hi[k];
        if (xk < lo[k]) xk = lo[k];
        nx = xk + 2.0 * h[k] * tvn_umax(a + k * nr, b + k * nr, c + k * nr, nr, h[k], xk, hi[k + 1]);
        if (nx < lo[k + 1]) nx = lo[k + 1];
        if (nx > hi[k + 1]) nx = hi[k + 1];
        x[k + 1] = nx;
    }
    x[n] = xn;
    return -1;
}

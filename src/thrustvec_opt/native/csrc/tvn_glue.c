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

/* The dense re-sampling of a jerk-stage plan (thrustvec_opt.native.dense, called by
 * thrustvec_opt.planning.acceptance.dense_ratios), in two passes per block so that the path's own
 * jet (Python: any ChartPath) is evaluated between them. */

/* Samples i = i0 .. i0 + m - 1 at t_i = i step (the very last sample of the re-sampling, when
 * `last`, exactly at `duration`) of a profile with nn nodes tn (s, sd, sdd at the nodes, sg the
 * path jerk of each of the nn - 1 intervals): the exact cubics of
 * thrustvec_opt.planning.jerk.sample_time_profile, the same operations in the same order (the same
 * numbers: the tests compare them bit for bit). Writes
 * s (clipped to [s_0, s_end]), s_dot, s_ddot, s_dddot and the interval k of each sample
 * (searchsorted(tn, t, side="right") - 1, clipped to [0, nn - 2]); the times must increase. */
void tvn_profile_sample(const double *tn, const double *s, const double *sd, const double *sdd,
                        const double *sg, int64_t nn, int64_t i0, int64_t m, double step, double duration,
                        int last, double *os, double *osd, double *osdd, double *osddd, int64_t *ok)
{
    int64_t i, k = 0;
    const double s_lo = s[0], s_hi = s[nn - 1];
    for (i = 0; i < m; ++i) {
        double t = (double)(i0 + i) * step, tau, g, x;
        if (last && i == m - 1) t = duration;
        if (t < 0.0) t = 0.0;
        if (t > duration) t = duration;
        /* the largest k with tn[k] <= t (the times increase: k only moves forward) */
        while (k + 1 < nn && tn[k + 1] <= t) ++k;
        while (k > 0 && tn[k] > t) --k;
        if (k > nn - 2) k = nn - 2;
        tau = t - tn[k];
        g = sg[k];
        /* tau**3 and s_dot**3 as pow(): numpy's x**3 is libm's pow, so both sides round alike */
        x = s[k] + sd[k] * tau + sdd[k] * (tau * tau) / 2 + g * pow(tau, 3.0) / 6;
        os[i] = x < s_lo ? s_lo : (x > s_hi ? s_hi : x);
        osd[i] = sd[k] + sdd[k] * tau + g * (tau * tau) / 2;
        osdd[i] = sdd[k] + g * tau;
        osddd[i] = g;
        ok[i] = k;
    }
}

/* a running maximum that keeps a NaN once it is seen (fmax would drop it: a non-finite sample
 * must fail the check, never vanish from it) */
#define TVN_MAXNAN(o, r) do { double r_ = (r); if (r_ > (o) || r_ != r_) (o) = r_; } while (0)

/* The stroke jets at m samples of the path (u, u1, u2, u3: m x 2 row-major, p the geometry) with
 * the path speed, acceleration and jerk there, and the largest |v| / v_max, |a| / a_max,
 * |j| / j_max per interval k[i] and axis accumulated into out (n x 6 row-major: v d2, v d3,
 * a d2, a d3, j d2, j d3; lim the same six limits). A sample that opens an interval (its k
 * differs from that of the sample before it, `prev` for the first) is counted in the interval
 * before it too (a sample on a node belongs to both). v = d' s_dot, a = d' s_ddot + d'' s_dot^2,
 * j = d' s_dddot + 3 d'' s_dot s_ddot + d''' s_dot^3. */
void tvn_dense_ratios(const double *u, const double *u1, const double *u2, const double *u3, const double *p,
                      const double *sd, const double *sdd, const double *sddd, const int64_t *k, int64_t m,
                      int64_t prev, const double *lim, double *out)
{
    const double *arg[tvn_jets_SZ_ARG + 1];
    double *res[tvn_jets_SZ_RES + 1];
    int iw[tvn_jets_SZ_IW + 1];
    double w[tvn_jets_SZ_W + 1];
    double o[11];
    int64_t i;
    int ax;
    arg[4] = p;
    res[0] = o; res[1] = o + 2; res[2] = o + 4; res[3] = o + 6; res[4] = o + 8;
    for (i = 0; i < m; ++i) {
        const double v1 = sd[i], v2 = sdd[i], v3 = sddd[i];
        const int64_t ki = k[i];
        const int opens = ki > 0 && ki != (i ? k[i - 1] : prev);
        double r[6];
        arg[0] = u + 2 * i; arg[1] = u1 + 2 * i; arg[2] = u2 + 2 * i; arg[3] = u3 + 2 * i;
        tvn_jets(arg, res, iw, w, 0);
        for (ax = 0; ax < 2; ++ax) {
            const double d1 = o[2 + ax], d2 = o[4 + ax], d3 = o[6 + ax];
            r[ax] = fabs(d1 * v1) / lim[ax];
            r[2 + ax] = fabs(d1 * v2 + d2 * (v1 * v1)) / lim[2 + ax];
            r[4 + ax] = fabs(d1 * v3 + 3 * d2 * (v1 * v2) + d3 * pow(v1, 3.0)) / lim[4 + ax];
        }
        for (ax = 0; ax < 6; ++ax) {
            TVN_MAXNAN(out[6 * ki + ax], r[ax]);
            if (opens) TVN_MAXNAN(out[6 * (ki - 1) + ax], r[ax]);
        }
    }
}

/* a maximum that propagates NaN (as numpy.maximum): a non-finite state is never proven */
static double tvn_nanmax(double x, double y)
{
    if (x != x || y != y) return NAN;
    return x > y ? x : y;
}

/* the rounding bound of fl(x1 - x0): 0 where Sterbenz's lemma makes it exact */
static double tvn_inexact(double x0, double x1, double diff, double u)
{
    int exact = (x0 >= 0.0 && x1 >= 0.5 * x0 && x1 <= 2.0 * x0) || (x0 <= 0.0 && x1 <= 0.5 * x0 && x1 >= 2.0 * x0);
    return exact ? 0.0 : u * fabs(diff);
}

/* The tick witness of thrustvec_opt.planning.enforce.witness_ratios for n tick states (p, v, a:
 * n x 2 row-major): per transition k -> k + 1 the largest |v| / v_max, |a| / a_max, |j| / j_max
 * over both axes of the three-phase profile joining the two states in dt, its rounding bound
 * included, written to ratio[k] (n - 1 of them). W is the 3 x 3 inverse of the phase moments
 * (row-major), lim the six limits (v d2, v d3, a d2, a d3, j d2, j d3). The same operations in
 * the same order as the numpy code (the tests compare them bit for bit). */
void tvn_witness(const double *P, const double *V, const double *A, int64_t n, const double *W,
                 const double *lim, double dt, double *ratio)
{
    const double u = 1.1102230246251565e-16;   /* 2^-53 */
    const double T = dt, h = T / 3.0, h2 = h * h, h3i = 6.0 / (h * h * h), T2h = T * T * 0.5;
    int64_t k;
    int ax, i;
    for (k = 0; k + 1 < n; ++k) {
        double best = -INFINITY;
        for (ax = 0; ax < 2; ++ax) {
            const double p0 = P[2 * k + ax], p1 = P[2 * k + 2 + ax], v0 = V[2 * k + ax], v1 = V[2 * k + 2 + ax];
            const double a0 = A[2 * k + ax], a1 = A[2 * k + 2 + ax];
            /* the limits' reciprocals, raised by 4 units of roundoff (x * (1 / L) never below x / L) */
            const double up = 1.0 + 4.0 * u;
            const double vl = (1.0 / lim[ax]) * up, al = (1.0 / lim[2 + ax]) * up, jl = (1.0 / lim[4 + ax]) * up;
            const double dp = p1 - p0, dv = v1 - v0, ra = a1 - a0;
            const double rv = dv - a0 * T, rp = (dp - v0 * T) - a0 * T2h;
            const double e_ra = u * fabs(ra);
            const double e_rv = tvn_inexact(v0, v1, dv, u) + 2.0 * u * (fabs(dv) + fabs(a0) * T);
            const double e_rp = tvn_inexact(p0, p1, dp, u) + 4.0 * u * (fabs(dp) + fabs(v0) * T + fabs(a0) * T * T);
            double rhs[3], e_rhs[3], ak = a0, vk = v0, e_a = 0.0, e_v = 0.0;
            double worst = tvn_nanmax(fabs(v0) * vl, fabs(a0) * al);
            worst = tvn_nanmax(worst, tvn_nanmax(fabs(v1) * vl, fabs(a1) * al));
            rhs[0] = ra / h; rhs[1] = rv / h2; rhs[2] = rp * h3i;
            e_rhs[0] = e_ra / h + 2.0 * u * fabs(rhs[0]);
            e_rhs[1] = e_rv / h2 + 3.0 * u * fabs(rhs[1]);
            e_rhs[2] = e_rp * h3i + 4.0 * u * fabs(rhs[2]);
            for (i = 0; i < 3; ++i) {
                const double *w = W + 3 * i;
                const double j = w[0] * rhs[0] + w[1] * rhs[1] + w[2] * rhs[2];
                const double size = fabs(w[0]) * fabs(rhs[0]) + fabs(w[1]) * fabs(rhs[1]) + fabs(w[2]) * fabs(rhs[2]);
                const double ej = fabs(w[0]) * e_rhs[0] + fabs(w[1]) * e_rhs[1] + fabs(w[2]) * e_rhs[2] + 6.0 * u * size;
                const double an = ak + j * h, vn = vk + ak * h + j * (h * h * 0.5);
                const double e_an = e_a + h * ej + 3.0 * u * (fabs(an) + fabs(j) * h);
                const double e_vn = e_v + h * e_a + 0.5 * h * h * ej + 4.0 * u * (fabs(vn) + fabs(ak) * h + fabs(j) * h * h);
                const int cross = ak * an < 0.0;
                const double v_ext = cross ? vk - ak * ak / (2.0 * j) : 0.0;
                const double e_ext = tvn_nanmax(e_v, e_vn) + h * (e_a + e_an) + h * h * ej
                                     + 4.0 * u * (fabs(vk) + fabs(v_ext));
                worst = tvn_nanmax(worst, (fabs(j) + ej) * jl);
                if (i < 2) {
                    worst = tvn_nanmax(worst, (fabs(an) + e_an) * al);
                    worst = tvn_nanmax(worst, (fabs(vn) + e_vn) * vl);
                }
                worst = tvn_nanmax(worst, cross ? (fabs(v_ext) + e_ext) * vl : 0.0);
                ak = an; vk = vn; e_a = e_an; e_v = e_vn;
            }
            best = ax == 0 ? worst : tvn_nanmax(best, worst);
        }
        ratio[k] = best;
    }
}

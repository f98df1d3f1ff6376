/* The compiled workspace check's loop around the CasADi-generated margins kernel (tvw_kin.h,
 * the constraints of thrustvec_opt.analysis.constraints with every number an input), called
 * through ctypes by thrustvec_opt.native.margins. Its rows are those of
 * WorkspaceModel.evaluate (thrustvec_opt.planning.workspace), with the same rules for points
 * where the kinematics are undefined, so that both give the same margins to rounding. */
#include <math.h>
#include <stdint.h>
#include "tvw_config.h"
#include "tvw_kin.h"

/* n chart points u (n x 2, row-major), the kernel's parameters q (q[5], q[6]: the stroke
 * range [m]); the row of a point is its 3 closure margins [m^2], its 4 stroke-range margins
 * [m] (d2 - min, max - d2, d3 - min, max - d3) and the kernel's constraints sel[0..nsel-1]
 * (out is n x (7 + nsel)). As in WorkspaceModel.evaluate: a point outside the hemisphere
 * (|u| >= 1, or NaN) has every margin -inf; where a bar cannot close the stroke margins are
 * -inf (the strokes are undefined); a NaN constraint is -inf (violated). */
void tvw_margins(const double *u, int64_t n, const double *q, const int64_t *sel, int64_t nsel, double *out)
{
    const double *arg[tvw_g_SZ_ARG + 1];
    double *res[tvw_g_SZ_RES + 1];
    int iw[tvw_g_SZ_IW + 1];
    double w[tvw_g_SZ_W + 1];
    double m[3], d[2], g[TVW_NG + 1];
    const double smin = q[5], smax = q[6];
    const int64_t k = 7 + nsel;
    int64_t i, j;
    arg[1] = q;
    res[0] = m; res[1] = d; res[2] = g;
    for (i = 0; i < n; ++i) {
        double *row = out + k * i;
        const double x = u[2 * i], y = u[2 * i + 1];
        if (!(x * x + y * y < 1.0)) {
            for (j = 0; j < k; ++j) row[j] = -INFINITY;
            continue;
        }
        arg[0] = u + 2 * i;
        tvw_g(arg, res, iw, w, 0);
        row[0] = m[0]; row[1] = m[1]; row[2] = m[2];
        if (m[0] >= 0.0 && m[1] >= 0.0 && m[2] >= 0.0) {
            row[3] = d[0] - smin; row[4] = smax - d[0]; row[5] = d[1] - smin; row[6] = smax - d[1];
        } else {
            row[3] = row[4] = row[5] = row[6] = -INFINITY;
        }
        for (j = 0; j < nsel; ++j) {
            const double v = g[sel[j]];
            row[7 + j] = isnan(v) ? -INFINITY : v;
        }
    }
}

/* The first pass of WorkspaceModel.scan_points on its n >= 1 points: their margins G (n x k,
 * k = 7 + nsel, as tvw_margins), then what the pass decides from them, as its numpy twin does
 * (NaN counts as -inf): best[0] the smallest margin, col[0] the first column whose minimum it
 * is, row[0] the first row whose minimum it is; close[i] (i < n - 1) whether the stretch between
 * points i and i + 1 is refined: every stretch when n == 1 or some margin is not finite, else
 * those where some margin's smaller end is below twice its largest change between neighbours. */
void tvw_scan(const double *u, int64_t n, const double *q, const int64_t *sel, int64_t nsel, double *G,
              double *best, int64_t *col, int64_t *row, uint8_t *close)
{
    const int64_t k = 7 + nsel;
    int64_t i, j;
    double b = INFINITY, change[TVW_NG + 8];
    int finite = 1;
    tvw_margins(u, n, q, sel, nsel, G);
    for (i = 0; i < n * k; ++i) {
        if (isnan(G[i])) G[i] = -INFINITY;
        if (!isfinite(G[i])) finite = 0;
        if (G[i] < b) b = G[i];
    }
    *best = b;
    *col = 0; *row = 0;
    for (j = 0; j < k; ++j) {
        int hit = 0;
        for (i = 0; i < n; ++i) if (G[k * i + j] == b) { hit = 1; break; }
        if (hit) { *col = j; break; }
    }
    for (i = 0; i < n; ++i) {
        int hit = 0;
        for (j = 0; j < k; ++j) if (G[k * i + j] == b) { hit = 1; break; }
        if (hit) { *row = i; break; }
    }
    if (n < 2) return;
    if (!finite) {
        for (i = 0; i < n - 1; ++i) close[i] = 1;
        return;
    }
    for (j = 0; j < k; ++j) {
        double c = 0.0;
        for (i = 0; i + 1 < n; ++i) {
            const double dlt = fabs(G[k * (i + 1) + j] - G[k * i + j]);
            if (dlt > c) c = dlt;
        }
        change[j] = 2.0 * c;
    }
    for (i = 0; i + 1 < n; ++i) {
        uint8_t c = 0;
        for (j = 0; j < k; ++j) {
            const double lo = G[k * i + j] < G[k * (i + 1) + j] ? G[k * i + j] : G[k * (i + 1) + j];
            if (lo < change[j]) { c = 1; break; }
        }
        close[i] = c;
    }
}

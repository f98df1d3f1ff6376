"""Oracle: the jerk stage's structured interior point in numpy, with LAPACK's banded LU.

The same algorithm as the package's compiled iteration (``csrc/tvn_jerk.c`` behind
:func:`thrustvec_opt.planning.structured.solve_structured`), written independently of it in
numpy: residuals, the banded Newton system with T as a border (LAPACK ``dgbtrf``/``dgbtrs``),
the inertia-free curvature test, fraction to the boundary and the filter line search. The
tests require both to take the same iterations to the same point. It shares with the package
only the NLP's data: the node rows (:func:`thrustvec_opt.native.jerk.jerk_nodes`), the first iterate
(:func:`~thrustvec_opt.planning.structured.start_iterate`) and the algorithm's constants.

Kept out of the package on purpose (issue 23): it needs scipy, which the package does not.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from scipy.linalg.lapack import dgbtrf, dgbtrs

from thrustvec_opt.native.jerk import jerk_nodes
from thrustvec_opt.planning.structured import (
    CURVATURE,
    LS_RETRIES,
    MU_FACTOR,
    MU_POWER,
    STALL,
    StructuredState,
    active_rows,
    node_variables,
    start_iterate,
)
from thrustvec_opt.util.interrupt import checkpoint

__all__ = ["solve_reference"]

#: Band half-width of the Newton system (node-by-node ordering).
BAND = 7
_DEBUG = False


@functools.lru_cache(maxsize=16)
def _layout(n: int):
    """Index maps of the banded Newton system for n intervals (cached per n)."""
    nb = 7 * n + 3
    TT = -1  # marker of the border variable
    vS = 7 * np.arange(n + 1)
    vSD, vSDD = vS + 1, vS + 2
    vSG = 7 * np.arange(n) + 3
    vlam = (7 * np.arange(n))[:, None] + 4 + np.arange(3)[None, :]
    k = np.arange(n + 1)
    sga = vSG[np.minimum(k, n - 1)]
    sgb = vSG[np.maximum(k - 1, 0)]
    zidx = np.stack([vS, vSD, vSDD, sga, sgb, np.full(n + 1, TT)], axis=1)  # [n+1, 6]
    kk = np.arange(n)
    widx = np.stack([vS[kk], vSD[kk], vSDD[kk], vSG, vS[kk + 1], vSD[kk + 1], vSDD[kk + 1],
                     np.full(n, TT)], axis=1)  # [n, 8]
    # rows that exist: node n has no interval after it (no midpoint rows; its "jerk after" row
    # is its "jerk before" row, as in the IPOPT formulation, and is kept once)
    active = active_rows(n)
    # fixed variables: the ends' s, s_dot, s_ddot
    fixed = np.array([vS[0], vSD[0], vSDD[0], vS[n], vSD[n], vSDD[n]])
    is_fixed = np.zeros(nb, dtype=bool)
    is_fixed[fixed] = True
    kl = ku = BAND
    ld = 2 * kl + ku + 1

    def band(rows, cols):
        rows, cols = np.broadcast_arrays(rows, cols)
        off = rows - cols
        assert np.all(np.abs(off) <= BAND)
        return (kl + ku + off) * nb + cols

    # node blocks: 6 x 6, pairs not involving TT go to the band
    a, b = np.meshgrid(np.arange(5), np.arange(5), indexing="ij")
    node_r = zidx[:, :5][:, a]  # [n+1, 5, 5] row indices
    node_c = zidx[:, :5][:, b]
    node_keep = ~is_fixed[node_r]
    node_flat = band(node_r, node_c)
    # interval Hessian blocks: 8 x 8 without TT (7 x 7) -- only the pairs that can be nonzero
    # (s_dot, s_ddot, sigma of the first node with each other are zero; all cross terms are
    # with T) are in the band: none. The T row/column entries go to the border.
    # path-dynamics Jacobian: rows lam[k, r], columns widx[k, :7]
    jr = np.broadcast_to(vlam[:, :, None], (n, 3, 7))
    jc = np.broadcast_to(widx[:, None, :7], (n, 3, 7))
    jac_flat = band(jr, jc)  # J_c
    jacT_flat = band(jc, jr)  # J_c^T
    jacT_keep = ~is_fixed[jc]
    diag_fixed = band(fixed, fixed)
    free_var = np.zeros(nb, dtype=bool)
    free_var[vS] = free_var[vSD] = free_var[vSDD] = True
    free_var[vSG] = True
    free_var &= ~is_fixed
    var_pos = np.concatenate([vS, vSD, vSDD, vSG])  # x order of solve_jerk (without TT)
    return dict(n=n, nb=nb, ld=ld, zidx=zidx, widx=widx, vlam=vlam, active=active, fixed=fixed,
                is_fixed=is_fixed, node_flat=node_flat, node_keep=node_keep, jac_flat=jac_flat,
                jacT_flat=jacT_flat, jacT_keep=jacT_keep, diag_fixed=diag_fixed, free_var=free_var,
                var_pos=var_pos, vS=vS, vSD=vSD, vSDD=vSDD, vSG=vSG)



def _unpack(x, n):
    return x[:n + 1], x[n + 1:2 * n + 2], x[2 * n + 2:3 * n + 3], x[3 * n + 3:4 * n + 3], float(x[-1])


def _dynamics(S, SD, SDD, SG, TT, n):
    """Path-dynamics residuals [n, 3], their Jacobian [n, 3, 8] over (S0, SD0, SDD0, SG, S1,
    SD1, SDD1, TT) and the pieces of their Hessian (all second derivatives involve TT)."""
    h = TT / n
    S0, SD0, SDD0 = S[:-1], SD[:-1], SDD[:-1]
    R = np.stack([S[1:] - (S0 + SD0 * h + SDD0 * h**2 / 2 + SG * h**3 / 6),
                  SD[1:] - (SD0 + SDD0 * h + SG * h**2 / 2),
                  SDD[1:] - (SDD0 + SG * h)], axis=1)
    Jw = np.zeros((n, 3, 8))
    Jw[:, 0, 0] = -1.0
    Jw[:, 0, 1] = -h
    Jw[:, 0, 2] = -h**2 / 2
    Jw[:, 0, 3] = -h**3 / 6
    Jw[:, 0, 4] = 1.0
    Jw[:, 0, 7] = -(SD0 + SDD0 * h + SG * h**2 / 2) / n
    Jw[:, 1, 1] = -1.0
    Jw[:, 1, 2] = -h
    Jw[:, 1, 3] = -h**2 / 2
    Jw[:, 1, 5] = 1.0
    Jw[:, 1, 7] = -(SDD0 + SG * h) / n
    Jw[:, 2, 2] = -1.0
    Jw[:, 2, 3] = -h
    Jw[:, 2, 6] = 1.0
    Jw[:, 2, 7] = -SG / n
    return R, Jw


def _dynamics_hessian(lam, SDD, SG, TT, n):
    """d2(lam.R)/dw dTT for w = (SD0, SDD0, SG) [n, 3] and d2/dTT2 [n] of every interval."""
    h = TT / n
    l1, l2, l3 = lam[:, 0], lam[:, 1], lam[:, 2]
    cross = np.stack([-l1 / n, -l1 * h / n - l2 / n, -l1 * h**2 / (2 * n) - l2 * h / n - l3 / n], axis=1)
    tt = -l1 * (SDD[:-1] + SG * h) / n**2 - l2 * SG / n**2
    return cross, tt


class _Problem:
    """One parametric instance: evaluations of the NLP at an iterate."""

    def __init__(self, n, q):
        self.n = n
        self.q = np.ascontiguousarray(q.T)  # [n+1, 16] node parameters

    def z_of(self, x):
        return node_variables(x, self.n)

    def g(self, x):
        return jerk_nodes(self.z_of(x), self.q)  # [n+1, 14]

    def derivatives(self, x, y):
        return jerk_nodes(self.z_of(x), self.q, y)


def _theta(R, g, s, active):
    return float(np.abs(R).sum() + np.abs((g - s)[active]).sum())


def solve_reference(n: int, q: np.ndarray, x0: np.ndarray, *, warm: StructuredState | None = None,
                    tol: float = 1e-8, max_iter: int = 200, mu_init: float | None = None):
    """``solve_structured`` in numpy: same arguments, same returns (x, state, converged, iterations)."""
    if int(n) < 3:
        raise ValueError(f"the structured jerk solver needs at least 3 intervals, got {n}")
    lay = _layout(n)
    prob = _Problem(n, q)
    nb = lay["nb"]
    active = lay["active"]
    fixed = lay["fixed"]
    x, lam, y, s, zl, zu, mu = start_iterate(n, q, x0, warm=warm, tol=tol, mu_init=mu_init)
    filt: list[tuple[float, float]] = []
    filter_mu = None
    theta_max = math.inf
    delta_w_last = 0.0
    stall_mu, stall_it, stall_err = -1.0, 0, math.inf
    mu_min = tol / 10.0
    it = 0
    converged = False
    status = 1  # the iteration budget, unless the loop ends otherwise
    for it in range(1, max_iter + 1):
        checkpoint()  # a signal a C extension recorded (plain Python raises on its own)
        S, SD, SDD, SG, TT = _unpack(x, n)
        g, Jn, Hn = prob.derivatives(x, np.where(active, y, 0.0))
        R, Jw = _dynamics(S, SD, SDD, SG, TT, n)
        cross, tt2 = _dynamics_hessian(lam, SDD, SG, TT, n)
        gl, gu = s + 1.0, 1.0 - s
        # --- optimality error (IPOPT's, scaled)
        grad = np.zeros(nb + 1)
        grad[-1] = 1.0
        Jy = np.einsum("kri,kr->ki", Jn, np.where(active, y, 0.0))  # [n+1, 6]
        _scatter_vec(grad, lay["zidx"], Jy, nb)
        _scatter_vec(grad, lay["widx"], np.einsum("kri,kr->ki", Jw, lam), nb)
        dual = grad[:-1][lay["free_var"]]
        dual_inf = max(float(np.abs(dual).max()) if dual.size else 0.0, abs(grad[-1]))
        primal_inf = max(float(np.abs(R).max()), float(np.abs((g - s)[active]).max()))
        compl = max(float(np.abs((gl * zl - mu * 0)[active]).max()), float(np.abs((gu * zu)[active]).max()))
        m_tot = int(active.sum())
        s_d = max(100.0, (np.abs(lam).sum() + np.abs(zl).sum() + np.abs(zu).sum()) / (3 * n + 2 * m_tot)) / 100.0
        err0 = max(dual_inf / s_d, primal_inf, compl / s_d)
        if _DEBUG:
            print(f"{it:3d} T={TT:.8f} mu={mu:.1e} dual={dual_inf:.2e} primal={primal_inf:.2e} compl={compl:.2e}"
                  f" dw={delta_w_last:.1e}")
        if not (math.isfinite(err0) and math.isfinite(TT)):
            status = 7
            break
        if err0 <= tol and primal_inf <= tol / 10.0:
            converged = True
            status = 0
            break
        # stalled: no halving of the error in STALL steps at one barrier parameter (a flat
        # optimum: the C iteration's status 6)
        if mu != stall_mu:
            stall_mu, stall_it, stall_err = mu, 0, err0
        stall_it += 1
        if stall_it % STALL == 0:
            if err0 > 0.5 * stall_err:
                status = 6
                break
            stall_err = err0
        # --- barrier parameter: monotone, lowered once the barrier problem is solved well enough
        while True:
            compl_mu = max(float(np.abs((gl * zl - mu)[active]).max()), float(np.abs((gu * zu - mu)[active]).max()))
            err_mu = max(dual_inf / s_d, primal_inf, compl_mu / s_d)
            if err_mu > 10.0 * mu or mu <= mu_min:
                break
            mu = max(mu_min, min(MU_FACTOR * mu, mu**MU_POWER))
        sig_l = np.where(active, zl / gl, 0.0)
        sig_u = np.where(active, zu / gu, 0.0)
        sig = sig_l + sig_u
        # --- Newton system: rhs
        bar = np.where(active, mu / gl - mu / gu - sig * (g - s), 0.0)
        rhs = np.zeros(nb + 1)
        rhs[-1] = -1.0
        _scatter_vec(rhs, lay["widx"], -np.einsum("kri,kr->ki", Jw, lam), nb)
        _scatter_vec(rhs, lay["zidx"], np.einsum("kri,kr->ki", Jn, bar), nb)
        rhs[lay["vlam"].ravel()] = -R.ravel()
        rhs[fixed] = 0.0
        B = Hn + np.einsum("kri,kr,krj->kij", Jn, sig, Jn)
        # a step the line search cannot use (the curvature test passed on a nearly singular
        # matrix) is computed again with a larger regularisation, LS_RETRIES times
        dw_min = 0.0
        for ls_try in range(LS_RETRIES + 1):
            delta_w = dw_min
            found = False
            for _ in range(12):
                ab, e_col, e_row, d = _assemble(lay, B, Jw, cross, tt2, delta_w, n)
                lu, piv, info = dgbtrf(ab, BAND, BAND)
                ok = info == 0
                if ok:
                    dx_band, dTT = _solve(lu, piv, e_col, e_row, d, rhs)
                    ok = np.isfinite(dTT) and np.all(np.isfinite(dx_band))
                if ok:
                    dz = _gather(dx_band, dTT, lay["zidx"])  # [n+1, 6]
                    curv = float(np.einsum("ki,kij,kj->", dz, B, dz))
                    dw = _gather(dx_band, dTT, lay["widx"])
                    curv += float(2 * np.sum(cross * dw[:, 1:4] * dw[:, 7:8]) + np.sum(tt2) * dTT**2)
                    dnorm2 = float(np.sum(dx_band[lay["free_var"]]**2) + dTT**2)
                    curv += delta_w * dnorm2
                if ok and (curv >= CURVATURE * dnorm2 or dnorm2 == 0.0):
                    found = True
                    break
                # IPOPT's rule: start from a third of the last regularisation (1e-4 the first
                # time), then grow by 8 (by 100 while none has been needed before)
                if delta_w == 0.0:
                    delta_w = 1e-4 if delta_w_last == 0.0 else max(1e-20, delta_w_last / 3.0)
                else:
                    delta_w *= 100.0 if delta_w_last == 0.0 else 8.0
            if not found:
                break  # no usable step: not converged
            if delta_w > 0.0:
                delta_w_last = delta_w
            dlam = dx_band[lay["vlam"]]  # [n, 3]
            dxv = np.concatenate([dx_band[lay["var_pos"]], [dTT]])  # solve_jerk's x order
            dxv[[0, n, n + 1, 2 * n + 1, 2 * n + 2, 3 * n + 2]] = 0.0
            Jdz = np.einsum("kri,ki->kr", Jn, dz)
            ds = np.where(active, Jdz + (g - s), 0.0)
            dzl = np.where(active, mu / gl - zl - sig_l * ds, 0.0)
            dzu = np.where(active, mu / gu - zu + sig_u * ds, 0.0)
            dy = np.where(active, sig * ds - (y + mu / gl - mu / gu), 0.0)
            # --- step sizes: fraction to the boundary
            tau = max(0.99, 1.0 - mu)
            a_p = _max_step(np.concatenate([gl[active], gu[active]]), np.concatenate([ds[active], -ds[active]]), tau)
            a_d = _max_step(np.concatenate([zl[active], zu[active]]), np.concatenate([dzl[active], dzu[active]]), tau)
            # --- filter line search (Waechter and Biegler's, as in IPOPT, without second-order
            # corrections): a merit function with a penalty from the multipliers rejected most
            # full steps after a barrier update (measured: 10-15 short steps per barrier level)
            theta0 = _theta(R, g, s, active)
            phi0 = TT - mu * float(np.log(gl[active]).sum() + np.log(gu[active]).sum())
            Db = dTT - mu * float((ds[active] / gl[active]).sum() - (ds[active] / gu[active]).sum())
            if mu != filter_mu:
                filt = []
                filter_mu = mu
                theta_max = 1e4 * max(1.0, theta0)
            alpha = a_p
            accepted = False
            for _ in range(40):
                xt = x + alpha * dxv
                st = s + alpha * ds
                glt, gut = st + 1.0, 1.0 - st
                gt = prob.g(xt)
                St, SDt, SDDt, SGt, TTt = _unpack(xt, n)
                Rt, _ = _dynamics(St, SDt, SDDt, SGt, TTt, n)
                tht = _theta(Rt, gt, st, active)
                with np.errstate(divide="ignore", invalid="ignore"):  # a trial on a bound: rejected below
                    pht = TTt - mu * float(np.log(glt[active]).sum() + np.log(gut[active]).sum())
                if np.isfinite(pht) and tht <= theta_max and all(tht < tj or pht < pj for tj, pj in filt):
                    switching = Db < 0.0 and alpha * (-Db) ** 2.3 > theta0 ** 1.1
                    if switching and theta0 <= 1e-4 * max(1.0, theta_max / 1e4):
                        accepted = pht <= phi0 + 1e-4 * alpha * Db
                        armijo = True
                    else:
                        accepted = tht <= (1.0 - 1e-5) * theta0 or pht <= phi0 - 1e-8 * theta0
                        armijo = False
                    if accepted:
                        if not armijo:
                            filt.append(((1.0 - 1e-5) * theta0, phi0 - 1e-8 * theta0))
                        break
                alpha *= 0.5
                if alpha < 1e-14:
                    break
            if accepted or ls_try == LS_RETRIES:
                break
            dw_min = max(1e-4, 100.0 * max(delta_w, dw_min))
        if not found:
            if _DEBUG:
                print("no usable step")
            status = 2
            break  # no usable step: not converged
        if not accepted:
            if _DEBUG:
                print("line search failed", Db, alpha, a_p)
            status = 3
            break
        if _DEBUG:
            print(f"     alpha={alpha:.2e} a_p={a_p:.2e} a_d={a_d:.2e} Db={Db:.2e} dT={dTT:.2e} th0={theta0:.1e}")
        x = xt
        s = np.where(active, st, 0.0)
        lam = lam + alpha * dlam
        y = np.where(active, y + alpha * dy, 0.0)
        zl = np.where(active, zl + a_d * dzl, 0.0)
        zu = np.where(active, zu + a_d * dzu, 0.0)
        # keep the bound multipliers near the barrier's central path (IPOPT's kappa_sigma)
        gl, gu = s + 1.0, 1.0 - s
        zl = np.where(active, np.clip(zl, mu / (1e10 * gl), 1e10 * mu / gl), 0.0)
        zu = np.where(active, np.clip(zu, mu / (1e10 * gu), 1e10 * mu / gu), 0.0)
    state = StructuredState(x=x, lam=lam, y=y, s=s, zl=zl, zu=zu, status=status)
    return x, state, converged, it



def _scatter_vec(out, idx, vals, nb):
    """out[idx] += vals, the border index (-1) to out[nb] (T)."""
    flat = np.where(idx < 0, nb, idx).ravel()
    out += np.bincount(flat, weights=vals.ravel(), minlength=nb + 1)


def _gather(dx_band, dTT, idx):
    ext = np.concatenate([dx_band, [dTT]])
    return ext[np.where(idx < 0, dx_band.size, idx)]


def _max_step(dist, step, tau):
    neg = step < 0
    if not np.any(neg):
        return 1.0
    return float(min(1.0, np.min(-tau * dist[neg] / step[neg])))


def _assemble(lay, B, Jw, cross, tt2, delta_w, n):
    """Band matrix (LAPACK storage), border column and row, corner of the Newton system."""
    nb, ld = lay["nb"], lay["ld"]
    size = ld * nb
    parts_i, parts_w = [], []
    keep = lay["node_keep"]
    parts_i.append(lay["node_flat"][keep])
    parts_w.append(B[:, :5, :5][keep])
    # J_c and J_c^T (first 7 columns of every interval)
    parts_i.append(lay["jac_flat"].ravel())
    parts_w.append(Jw[:, :, :7].ravel())
    jk = lay["jacT_keep"]
    parts_i.append(lay["jacT_flat"][jk])
    parts_w.append(Jw[:, :, :7][jk])
    ab = np.bincount(np.concatenate(parts_i), weights=np.concatenate(parts_w), minlength=size).reshape(ld, nb)
    diag = 2 * BAND
    free = lay["free_var"]
    ab[diag, free] += delta_w
    ab[diag, lay["fixed"]] = 1.0
    # border: T column (rows of the band) and T row
    zidx, widx = lay["zidx"], lay["widx"]
    e_col = np.zeros(nb)
    e_row = np.zeros(nb)
    zi = zidx[:, :5]
    np.add.at(e_col, zi, B[:, :5, 5])
    np.add.at(e_row, zi, B[:, 5, :5])
    # dynamics: d2/dw dTT into the T row and column; J_c's T column into the lam rows
    wv = widx[:, 1:4]
    np.add.at(e_col, wv, cross)
    np.add.at(e_row, wv, cross)
    vlam = lay["vlam"]
    e_col[vlam.ravel()] += Jw[:, :, 7].ravel()
    e_row[vlam.ravel()] += Jw[:, :, 7].ravel()
    e_col[lay["fixed"]] = 0.0
    d = float(B[:, 5, 5].sum() + tt2.sum() + delta_w)
    return ab, e_col, e_row, d


def _solve(lu, piv, e_col, e_row, d, rhs):
    """Solve [[K, e_col], [e_row^T, d]] [dx; dT] = rhs with K factorised."""
    nb = e_col.size
    rhs2 = np.stack([rhs[:nb], e_col], axis=1)
    sol, info = dgbtrs(lu, BAND, BAND, rhs2, piv)
    y1, y2 = sol[:, 0], sol[:, 1]
    den = d - e_row @ y2
    if info != 0 or den == 0.0 or not math.isfinite(den):
        return y1 * np.nan, math.nan
    dT = (rhs[nb] - e_row @ y1) / den
    return y1 - y2 * dT, float(dT)

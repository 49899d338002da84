"""Implicit Euler's compiled linear system and its Krylov solver (block-Jacobi CG / BiCGSTAB).
"""
from __future__ import annotations

import math

import numpy as np

from . import terms
from .scratch import _scratch
from .springlist import _TINY_LENGTH
from .switch import njit

# ---------------------------------------------------------------------------
# implicit Euler: the linear system in a fixed block pattern, block-Jacobi CG / BiCGSTAB
# ---------------------------------------------------------------------------
#
# The matrix A = M - dt df/dv - dt^2 df/dx has, per spring s, the 3x3 block
# G_s = dt (df_i/dw) + dt^2 (df_i/dd) on (i,i) and (j,j) with +, on (i,j) and (j,i) with -,
# and (m + dt c_drag) I on every diagonal. Its pattern is fixed by the springs: the diagonal
# blocks D (N, 3, 3), assembled, and the off-diagonal blocks -G_s, one per spring, kept in
# the factored form G_s = alpha I + beta u u^T + gamma u pw^T (3 + 3 + 3 numbers, of which
# pw only with spring damping), which halves the memory a product reads compared with a
# 3x3 block CSR. A matrix-vector product is D p plus one pass over the springs; pinned
# nodes' rows and columns are left out (dv = 0 there exactly). G_s is symmetric when no
# spring is damped (CG), not otherwise (BiCGSTAB).

#: relative residual ||b - A dv|| / ||b|| the Krylov solve stops at
IMPLICIT_RTOL = 1e-10
IMPLICIT_MAXITER = 2000


@njit(cache=True)
def _implicit_assemble(x, v, si, sj, L0, k, c, damped, dt, mass, g, wind, drag, extra, pinned, rhs, D, coef,
                       uvec, pw, f, kv):
    """Per spring, G_s = alpha I + beta u u^T + gamma u pw^T (coef = (alpha, beta, gamma),
    uvec = u, pw = P (v_j - v_i)); D = (m + dt c_drag) I + sum of the node's G_s; rhs =
    dt (f + dt df/dx v), 0 on pins. One serial pass over the springs (scattering into D and
    the force), one over the nodes."""
    S = si.shape[0]
    N = mass.shape[0]
    dt2 = dt * dt
    f[:] = 0.0
    kv[:] = 0.0
    D[:] = 0.0
    for s in range(S):
        i = si[s]
        j = sj[s]
        d0 = x[j, 0] - x[i, 0]
        d1 = x[j, 1] - x[i, 1]
        d2 = x[j, 2] - x[i, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if length > _TINY_LENGTH:
            safe = length
            u0 = d0 / safe
            u1 = d1 / safe
            u2 = d2 / safe
        else:
            safe = 1.0
            u0 = 0.0
            u1 = 0.0
            u2 = 0.0
        w0 = v[j, 0] - v[i, 0]
        w1 = v[j, 1] - v[i, 1]
        w2 = v[j, 2] - v[i, 2]
        wu = w0 * u0 + w1 * u1 + w2 * u2
        kk = k[s]
        ratio = L0[s] / safe
        mag = kk * (length - L0[s])
        # df_i/dd = a1 I + b1 u u^T + c1 u pw^T
        a1 = kk * (1.0 - ratio)
        b1 = kk * ratio
        c1 = 0.0
        p0 = 0.0
        p1 = 0.0
        p2 = 0.0
        bv = 0.0
        if damped:
            cs = c[s]
            mag += cs * wu
            cl = cs / safe
            a1 += cl * wu
            b1 -= cl * wu
            c1 = cl
            p0 = w0 - wu * u0
            p1 = w1 - wu * u1
            p2 = w2 - wu * u2
            bv = cs
        alpha = dt2 * a1
        beta = dt * bv + dt2 * b1
        gamma = dt2 * c1
        coef[s, 0] = alpha
        coef[s, 1] = beta
        coef[s, 2] = gamma
        uvec[s, 0] = u0
        uvec[s, 1] = u1
        uvec[s, 2] = u2
        pw[s, 0] = p0
        pw[s, 1] = p1
        pw[s, 2] = p2
        # force and df_i/dd w
        f0 = mag * u0
        f1 = mag * u1
        f2 = mag * u2
        pww = p0 * w0 + p1 * w1 + p2 * w2
        k0 = a1 * w0 + (b1 * wu + c1 * pww) * u0
        k1 = a1 * w1 + (b1 * wu + c1 * pww) * u1
        k2 = a1 * w2 + (b1 * wu + c1 * pww) * u2
        f[i, 0] += f0
        f[i, 1] += f1
        f[i, 2] += f2
        f[j, 0] -= f0
        f[j, 1] -= f1
        f[j, 2] -= f2
        kv[i, 0] += k0
        kv[i, 1] += k1
        kv[i, 2] += k2
        kv[j, 0] -= k0
        kv[j, 1] -= k1
        kv[j, 2] -= k2
        g00 = alpha + beta * u0 * u0 + gamma * u0 * p0
        g01 = beta * u0 * u1 + gamma * u0 * p1
        g02 = beta * u0 * u2 + gamma * u0 * p2
        g10 = beta * u1 * u0 + gamma * u1 * p0
        g11 = alpha + beta * u1 * u1 + gamma * u1 * p1
        g12 = beta * u1 * u2 + gamma * u1 * p2
        g20 = beta * u2 * u0 + gamma * u2 * p0
        g21 = beta * u2 * u1 + gamma * u2 * p1
        g22 = alpha + beta * u2 * u2 + gamma * u2 * p2
        for e in (i, j):
            D[e, 0, 0] += g00
            D[e, 0, 1] += g01
            D[e, 0, 2] += g02
            D[e, 1, 0] += g10
            D[e, 1, 1] += g11
            D[e, 1, 2] += g12
            D[e, 2, 0] += g20
            D[e, 2, 1] += g21
            D[e, 2, 2] += g22
    for n in range(N):
        m = mass[n]
        for a in range(3):
            D[n, a, a] += m + dt * drag
            fa = f[n, a] + m * g[a] - drag * v[n, a] + wind[a]
            if extra.shape[0]:
                fa += extra[n, a]
            rhs[n, a] = 0.0 if pinned[n] else dt * (fa + dt * kv[n, a])


@njit(cache=True)
def _matvec(D, coef, uvec, pw, si, sj, pinned, p, y):
    """y = A p on the free nodes (0 on pins; p is 0 there): y = D p, then per spring
    y_i -= G_s p_j and y_j -= G_s p_i (serial, so the scatter has no race)."""
    N = D.shape[0]
    for n in range(N):
        if pinned[n]:
            y[n, 0] = 0.0
            y[n, 1] = 0.0
            y[n, 2] = 0.0
            continue
        for a in range(3):
            y[n, a] = D[n, a, 0] * p[n, 0] + D[n, a, 1] * p[n, 1] + D[n, a, 2] * p[n, 2]
    for s in range(si.shape[0]):
        i = si[s]
        j = sj[s]
        al = coef[s, 0]
        be = coef[s, 1]
        ga = coef[s, 2]
        u0 = uvec[s, 0]
        u1 = uvec[s, 1]
        u2 = uvec[s, 2]
        # G p_j -> node i
        qj0 = p[j, 0]
        qj1 = p[j, 1]
        qj2 = p[j, 2]
        qi0 = p[i, 0]
        qi1 = p[i, 1]
        qi2 = p[i, 2]
        sj_ = be * (u0 * qj0 + u1 * qj1 + u2 * qj2)
        si_ = be * (u0 * qi0 + u1 * qi1 + u2 * qi2)
        if ga != 0.0:
            sj_ += ga * (pw[s, 0] * qj0 + pw[s, 1] * qj1 + pw[s, 2] * qj2)
            si_ += ga * (pw[s, 0] * qi0 + pw[s, 1] * qi1 + pw[s, 2] * qi2)
        if not pinned[i]:
            y[i, 0] -= al * qj0 + sj_ * u0
            y[i, 1] -= al * qj1 + sj_ * u1
            y[i, 2] -= al * qj2 + sj_ * u2
        if not pinned[j]:
            y[j, 0] -= al * qi0 + si_ * u0
            y[j, 1] -= al * qi1 + si_ * u1
            y[j, 2] -= al * qi2 + si_ * u2


@njit(cache=True)
def _block_inverse(D, pinned, inv):
    N = D.shape[0]
    inv[:] = 0.0
    for n in range(N):
        if pinned[n]:
            continue
        a = D[n]
        c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
        c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
        c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
        det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
        if det == 0.0 or det != det:
            inv[n, 0, 0] = 1.0 / a[0, 0] if a[0, 0] != 0 else 1.0   # Jacobi fallback
            inv[n, 1, 1] = 1.0 / a[1, 1] if a[1, 1] != 0 else 1.0
            inv[n, 2, 2] = 1.0 / a[2, 2] if a[2, 2] != 0 else 1.0
            continue
        r = 1.0 / det
        inv[n, 0, 0] = c00 * r
        inv[n, 1, 0] = c01 * r
        inv[n, 2, 0] = c02 * r
        inv[n, 0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * r
        inv[n, 1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * r
        inv[n, 2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * r
        inv[n, 0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * r
        inv[n, 1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * r
        inv[n, 2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * r


@njit(cache=True)
def _precond(inv, r, z):
    for n in range(inv.shape[0]):
        for a in range(3):
            z[n, a] = inv[n, a, 0] * r[n, 0] + inv[n, a, 1] * r[n, 1] + inv[n, a, 2] * r[n, 2]


@njit(cache=True)
def _dot(a, b):
    acc = 0.0
    for n in range(a.shape[0]):
        acc += a[n, 0] * b[n, 0] + a[n, 1] * b[n, 1] + a[n, 2] * b[n, 2]
    return acc


@njit(cache=True)
def _axpy(alpha, xv, y):
    """y += alpha * x"""
    for n in range(y.shape[0]):
        for a in range(3):
            y[n, a] += alpha * xv[n, a]


@njit(cache=True)
def _xpby(xv, beta, y):
    """y = x + beta * y"""
    for n in range(y.shape[0]):
        for a in range(3):
            y[n, a] = xv[n, a] + beta * y[n, a]


@njit(cache=True)
def _sub(a_, b_, out):
    """out = a - b"""
    for n in range(out.shape[0]):
        for a in range(3):
            out[n, a] = a_[n, a] - b_[n, a]


@njit(cache=True)
def _krylov(D, coef, uvec, pw, si, sj, pinned, b, x, symmetric, rtol, maxiter, work, inv):
    """Solve A x = b (x holds the start, zero on pins) by block-Jacobi preconditioned CG
    (symmetric) or BiCGSTAB. Returns (iterations, relative residual, converged)."""
    N = b.shape[0]
    _block_inverse(D, pinned, inv)
    bnorm = math.sqrt(_dot(b, b))
    if bnorm == 0.0:
        x[:] = 0.0
        return 0, 0.0, True
    target = rtol * bnorm
    r = work[0]
    _matvec(D, coef, uvec, pw, si, sj, pinned, x, r)
    _sub(b, r, r)
    z = work[1]
    ap = work[2]
    it = 0
    ok = False
    if symmetric:
        _precond(inv, r, z)
        p = work[3]
        p[:] = z
        rz = _dot(r, z)
        while it < maxiter:
            if math.sqrt(_dot(r, r)) <= target:
                ok = True
                break
            _matvec(D, coef, uvec, pw, si, sj, pinned, p, ap)
            pap = _dot(p, ap)
            if not pap > 0.0:        # not positive definite along p: give up (LU takes over)
                break
            alpha = rz / pap
            _axpy(alpha, p, x)
            _axpy(-alpha, ap, r)
            _precond(inv, r, z)
            rz_new = _dot(r, z)
            _xpby(z, rz_new / rz, p)
            rz = rz_new
            it += 1
    else:
        rhat = work[3]
        rhat[:] = r
        rho = 1.0
        alpha = 1.0
        omega = 1.0
        vv = work[4]
        vv[:] = 0.0
        p = work[5]
        p[:] = 0.0
        phat = work[6]
        sv = work[7]
        shat = work[8]
        t = z
        while it < maxiter:
            if math.sqrt(_dot(r, r)) <= target:
                ok = True
                break
            rho_new = _dot(rhat, r)
            if rho_new == 0.0 or omega == 0.0:
                break
            beta = (rho_new / rho) * (alpha / omega)
            _axpy(-omega, vv, p)          # p = r + beta (p - omega v)
            _xpby(r, beta, p)
            _precond(inv, p, phat)
            _matvec(D, coef, uvec, pw, si, sj, pinned, phat, vv)
            den = _dot(rhat, vv)
            if den == 0.0:
                break
            alpha = rho_new / den
            sv[:] = r
            _axpy(-alpha, vv, sv)         # s = r - alpha v
            it += 1
            if math.sqrt(_dot(sv, sv)) <= target:
                _axpy(alpha, phat, x)
                r[:] = sv
                ok = True
                break
            _precond(inv, sv, shat)
            _matvec(D, coef, uvec, pw, si, sj, pinned, shat, t)
            tt = _dot(t, t)
            if tt == 0.0:
                break
            omega = _dot(t, sv) / tt
            _axpy(alpha, phat, x)
            _axpy(omega, shat, x)
            r[:] = sv
            _axpy(-omega, t, r)           # r = s - omega t
            rho = rho_new
    # the true residual of what is returned
    _matvec(D, coef, uvec, pw, si, sj, pinned, x, ap)
    _sub(b, ap, ap)
    res = math.sqrt(_dot(ap, ap)) / bnorm
    return it, res, ok and res <= 10.0 * rtol


def implicit_system(model, x, v, t, dt, pinned):
    """(rhs, D, (coef, u, pw)) of the implicit step's linear system (see above); rhs is 0 on pins.
    The arrays are scratch buffers of the model, valid until its next implicit step."""
    ext = terms.external(model, t)
    extra = terms.generic_force(model, ext, x, v, t)
    n, s = model.n_nodes, model.n_springs
    rhs = _scratch(model, "rhs", (n, 3))
    D = _scratch(model, "D", (n, 3, 3))
    coef = _scratch(model, "coef", (s, 3))
    uvec = _scratch(model, "uvec", (s, 3))
    pw = _scratch(model, "pw", (s, 3))
    _implicit_assemble(x, v, model.spring_i, model.spring_j, model.rest_length, model.stiffness,
                       model.spring_damping, model.has_spring_damping, dt, model.mass, ext.g, ext.wind, ext.drag,
                       extra, pinned, rhs, D, coef, uvec, pw, _scratch(model, "f", (n, 3)),
                       _scratch(model, "kv", (n, 3)))
    return rhs, D, (coef, uvec, pw)


def implicit_solve(model, rhs, D, G, pinned, start=None, rtol=IMPLICIT_RTOL, maxiter=IMPLICIT_MAXITER):
    """dv (N, 3), iterations, relative residual, converged."""
    coef, uvec, pw = G
    dv = np.zeros((model.n_nodes, 3)) if start is None else np.array(start, dtype=float)
    dv[pinned] = 0.0
    work = tuple(_scratch(model, f"krylov{q}", (model.n_nodes, 3)) for q in range(9))
    inv = _scratch(model, "blockinv", (model.n_nodes, 3, 3))
    it, res, ok = _krylov(D, coef, uvec, pw, model.spring_i, model.spring_j, pinned, rhs, dv,
                          not model.has_spring_damping, float(rtol), int(maxiter), work, inv)
    return dv, int(it), float(res), bool(ok)


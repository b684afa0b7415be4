"""Mass and stiffness matrices of the Ritz model (numba kernels), the explicit
acceleration ``-M^{-1} res(q, u, 0)`` and the small dense solvers the kernels use (Cholesky,
LU with partial pivoting). Re-exported by :mod:`dynamics.model`."""

from __future__ import annotations

import math

import numba

from .model_layout import _NODE_ROWS
from .model_residual import _cum2, _node_rows, _shape_preamble, residual


@numba.njit(cache=True)
def mass_matrix(q, params, model, work, M):
    r"""Mass matrix ``M(q)`` of the kinetic energy ``T = q_dot^T M q_dot / 2`` [gamma lbar].

    .. math::
        M_{ll} = (l + \hat l) + L\,(|J_l|^2), \quad M_{lj} = L\,(J_l\cdot J_j), \quad
        M_{jk} = L\,(J_j\cdot J_k).

    ``q`` (N + 1,), ``params`` (3,), ``work`` scratch, ``M`` (N + 1, N + 1) output.
    """
    lhat = params[1]
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(q, model, work)
    Rx = nw[5]
    Ry = nw[6]
    hx = nw[9]
    hy = nw[10]
    base = 8 + _NODE_ROWS * G
    C = work[base:base + 2 * N * G].reshape((N, 2, G))
    l = q[0]
    _cum2(S, cth, sth, Rx, Ry)
    for j in range(N):
        for g in range(G):
            hx[g] = -sth[g] * phi[j, g]
            hy[g] = cth[g] * phi[j, g]
        _cum2(S, hx, hy, C[j, 0], C[j, 1])
    mll = 0.0
    for g in range(G):
        one = 1.0 - xi[g]
        jx = Rx[g] + one * cth[g]
        jy = Ry[g] + one * sth[g]
        mll += wq[g] * (jx * jx + jy * jy)
    M[0, 0] = (l + lhat) + L * mll
    L2 = L * L
    L3 = L2 * L
    for j in range(N):
        acc = 0.0
        for g in range(G):
            one = 1.0 - xi[g]
            jx = Rx[g] + one * cth[g]
            jy = Ry[g] + one * sth[g]
            acc += wq[g] * (jx * C[j, 0, g] + jy * C[j, 1, g])
        M[0, 1 + j] = -L2 * acc
        M[1 + j, 0] = -L2 * acc
        for kk in range(j, N):
            acc = 0.0
            for g in range(G):
                acc += wq[g] * (C[j, 0, g] * C[kk, 0, g] + C[j, 1, g] * C[kk, 1, g])
            M[1 + j, 1 + kk] = L3 * acc
            M[1 + kk, 1 + j] = L3 * acc


@numba.njit(cache=True)
def stiffness_matrix(q, P, alpha, params, model, work, K):
    r"""Hessian of the potential ``K = d^2 V / dq^2`` [B/lbar^2 ...], (N + 1, N + 1) output.

    .. math::
        K_{ll} = |a|^2/L^3 + \hat k, \quad K_{lj} = a_j/L^2 - P(\varphi_j\,n\cdot d), \quad
        K_{jk} = \delta_{jk}/L - P L(\varphi_j\varphi_k\,e\cdot d).
    """
    k = params[0]
    wq = model.weights
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(q, model, work)
    ed = nw[3]
    nd = nw[4]
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    a2 = 0.0
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    for g in range(G):
        ed[g] = wq[g] * (cth[g] * ca - sth[g] * sa)
        nd[g] = wq[g] * (-sth[g] * ca - cth[g] * sa)
    K[0, 0] = a2 / (L * L * L) + k
    for j in range(N):
        acc = 0.0
        for g in range(G):
            acc += phi[j, g] * nd[g]
        K[0, 1 + j] = q[1 + j] / (L * L) - P * acc
        K[1 + j, 0] = K[0, 1 + j]
        for kk in range(j, N):
            acc = 0.0
            for g in range(G):
                acc += phi[j, g] * phi[kk, g] * ed[g]
            val = -P * L * acc
            if kk == j:
                val += 1.0 / L
            K[1 + j, 1 + kk] = val
            K[1 + kk, 1 + j] = val


@numba.njit(cache=True, error_model='numpy', fastmath={'contract'})
def mass_and_stiffness(q, P, alpha, params, model, work, M, K):
    """:func:`mass_matrix` and :func:`stiffness_matrix` in one pass (what a Newton matrix
    needs). ``q`` (N + 1,), ``M``, ``K`` (N + 1, N + 1) outputs."""
    k = params[0]
    lhat = params[1]
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    N, G = phi.shape
    nw = _node_rows(work, G)
    base = 8 + _NODE_ROWS * G
    C = work[base:base + 2 * N * G].reshape((2 * N, G))
    l = q[0]
    L = 1.0 - l
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    # rows: 0 cos, 1 sin, 2 J_l x, 3 J_l y, 4 w e.d, 5 w n.d
    for g in range(G):
        t = 0.0
        for j in range(N):
            t += q[1 + j] * phi[j, g]
        ct = math.cos(t)
        st = math.sin(t)
        nw[0, g] = ct
        nw[1, g] = st
        nw[4, g] = wq[g] * (ct * ca - st * sa)
        nw[5, g] = wq[g] * (-st * ca - ct * sa)
    for i in range(G):
        a0 = 0.0
        a1 = 0.0
        for j in range(G):
            a0 += S[i, j] * nw[0, j]
            a1 += S[i, j] * nw[1, j]
        one = 1.0 - xi[i]
        nw[2, i] = -(a0 + one * nw[0, i])
        nw[3, i] = -(a1 + one * nw[1, i])
    # mode columns C_j = int n phi_j (rows 2j, 2j+1)
    for j in range(N):
        for i in range(G):
            a0 = 0.0
            a1 = 0.0
            for m in range(G):
                f = S[i, m] * phi[j, m]
                a0 -= f * nw[1, m]
                a1 += f * nw[0, m]
            C[2 * j, i] = a0
            C[2 * j + 1, i] = a1
    mll = 0.0
    for g in range(G):
        mll += wq[g] * (nw[2, g] * nw[2, g] + nw[3, g] * nw[3, g])
    M[0, 0] = (l + lhat) + L * mll
    L2 = L * L
    L3 = L2 * L
    a2 = 0.0
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    K[0, 0] = a2 / L3 + k
    for j in range(N):
        acc = 0.0
        acc2 = 0.0
        for g in range(G):
            acc += wq[g] * (nw[2, g] * C[2 * j, g] + nw[3, g] * C[2 * j + 1, g])
            acc2 += phi[j, g] * nw[5, g]
        M[0, 1 + j] = L2 * acc
        M[1 + j, 0] = L2 * acc
        K[0, 1 + j] = q[1 + j] / L2 - P * acc2
        K[1 + j, 0] = K[0, 1 + j]
        for kk in range(j, N):
            acc = 0.0
            acc2 = 0.0
            for g in range(G):
                acc += wq[g] * (C[2 * j, g] * C[2 * kk, g] + C[2 * j + 1, g] * C[2 * kk + 1, g])
                acc2 += phi[j, g] * phi[kk, g] * nw[4, g]
            M[1 + j, 1 + kk] = L3 * acc
            M[1 + kk, 1 + j] = L3 * acc
            val = -P * L * acc2
            if kk == j:
                val += 1.0 / L
            K[1 + j, 1 + kk] = val
            K[1 + kk, 1 + j] = val


@numba.njit(cache=True)
def _cholesky_solve_inplace(A, b):
    """Solve ``A x = b`` for symmetric positive definite ``A`` (overwritten), ``b`` -> ``x``.

    Returns False if ``A`` is not positive definite.
    """
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for kk in range(j):
            s -= A[j, kk] * A[j, kk]
        if not (s > 0.0):
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for kk in range(j):
                s -= A[i, kk] * A[j, kk]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for kk in range(i):
            s -= A[i, kk] * b[kk]
        b[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for kk in range(i + 1, n):
            s -= A[kk, i] * b[kk]
        b[i] = s / A[i, i]
    return True


@numba.njit(cache=True)
def acceleration(state, P, alpha, params, model, work, out):
    """Time derivative of the packed state: ``out = [q_dot, q_ddot]`` with
    ``q_ddot = -M^{-1} res(q, q_dot, 0)``. ``state``, ``out`` (2 (N + 1),).

    Returns False if the mass matrix is not positive definite (never for a valid state).
    """
    n = state.shape[0] // 2
    N = n - 1
    G = model.xi.shape[0]
    base = 8 + _NODE_ROWS * G + 2 * N * G
    M = work[base:base + n * n].reshape((n, n))
    zero = work[base + n * n:base + n * n + n]
    r = work[base + n * n + n:base + n * n + 2 * n]
    for i in range(n):
        zero[i] = 0.0
    q = state[:n]
    u = state[n:]
    residual(q, u, zero, P, alpha, params, model, work, r)
    mass_matrix(q, params, model, work, M)
    for i in range(n):
        r[i] = -r[i]
    ok = _cholesky_solve_inplace(M, r)
    for i in range(n):
        out[i] = u[i]
        out[n + i] = r[i]
    return ok


@numba.njit(cache=True)
def _lu_factor(A, piv):
    """LU with partial pivoting in place; ``piv`` (n,) receives the pivot rows (an integer
    or a float64 array). False if singular."""
    n = A.shape[0]
    for kk in range(n):
        p = kk
        big = abs(A[kk, kk])
        for i in range(kk + 1, n):
            if abs(A[i, kk]) > big:
                big = abs(A[i, kk])
                p = i
        piv[kk] = p
        if not (big > 0.0):
            return False
        if p != kk:
            for j in range(n):
                tmp = A[kk, j]
                A[kk, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[kk, kk]
        for i in range(kk + 1, n):
            A[i, kk] *= inv
            f = A[i, kk]
            if f != 0.0:
                for j in range(kk + 1, n):
                    A[i, j] -= f * A[kk, j]
    return True


@numba.njit(cache=True)
def _lu_solve(A, piv, b):
    """Solve with the factors of :func:`_lu_factor`; ``b`` overwritten with the solution."""
    n = A.shape[0]
    for kk in range(n):
        p = int(piv[kk])
        if p != kk:
            tmp = b[kk]
            b[kk] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]

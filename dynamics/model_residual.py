"""The equations of motion of the Ritz model (numba kernels): the per-node helpers every
kernel starts with, the matrix-free residual of Lagrange's equations ``M(q) z + h(q, u) +
c M(q) u + grad V(q)`` and the potential's gradient. Re-exported by :mod:`dynamics.model`."""

from __future__ import annotations

import math

import numba

from .model_layout import _NODE_ROWS


@numba.njit(cache=True)
def _cum2(S, fx, fy, ox, oy):
    """``ox = S @ fx``, ``oy = S @ fy`` (cumulative integrals on the nodes). Shapes (G,)."""
    G = fx.shape[0]
    for i in range(G):
        ax = 0.0
        ay = 0.0
        for j in range(G):
            s = S[i, j]
            ax += s * fx[j]
            ay += s * fy[j]
        ox[i] = ax
        oy[i] = ay


@numba.njit(cache=True)
def _node_rows(work, G):
    """The per-node scratch rows, shape (_NODE_ROWS, G), a view of ``work``."""
    return work[8:8 + _NODE_ROWS * G].reshape((_NODE_ROWS, G))


@numba.njit(cache=True)
def _shape_rows(q, phi, nw):
    """``Theta(xi_g)`` and its cosine and sine into rows 0, 1, 2 of the node rows ``nw``.
    ``q``: coordinates ``(l, a)`` or a packed state (entries ``1 .. N`` are read)."""
    N, G = phi.shape
    for g in range(G):
        t = 0.0
        for j in range(N):
            t += q[1 + j] * phi[j, g]
        nw[0, g] = t
        nw[1, g] = math.cos(t)
        nw[2, g] = math.sin(t)


@numba.njit(cache=True, inline="always")
def _shape_preamble(q, model, work):
    """The kernels' common start: the per-node scratch rows ``nw`` (a view of ``work``),
    ``Theta(xi_g)`` with its cosine and sine in rows 0, 1, 2, and the outside length
    ``L = 1 - l_in``. ``q``: coordinates ``(l, a)`` or a packed state (its first ``N + 1``
    entries are read)."""
    phi = model.phi
    nw = _node_rows(work, phi.shape[1])
    _shape_rows(q, phi, nw)
    return nw, nw[0], nw[1], nw[2], 1.0 - q[0]


@numba.njit(cache=True, error_model='numpy', fastmath={'contract'})
def residual(q, u, z, P, alpha, params, model, work, out):
    r"""Generalized residual ``M(q) z + h(q, u) + c M(q) u + grad V(q)`` (Lagrange's equations).

    Parameters
    ----------
    q, u, z : (N + 1,) float64
        Coordinates ``(l, a)``, velocities and trial accelerations.
    P : float
        Dead load ``P_hat = p k_hat`` [B/lbar^2].
    alpha : float
        Tilt [rad].
    params : (3,) float64
        ``[k_hat, lhat, c]``.
    model : RodModel
    work : (>= work_size,) float64 scratch.
    out : (N + 1,) float64, the residual [B/lbar^2 for the l row, B/lbar for the a rows].

    Notes
    -----
    With ``e, n`` the tangent and normal at the nodes, ``w = Theta_t``, ``psi = sum z_j phi_j``,
    ``v`` the material velocity and ``beta = J z + (d_t J|_xi) u + (c - l_dot/L) v`` the
    projected field, the rows are (``(.)`` = ``int_0^1 . d xi``)

    .. math::
        r_l &= L(J_l\cdot\beta) - L((1-\xi)(v\cdot n) w) + \tfrac12(|v|^2) + \tfrac12\dot l^2
               + (l+\hat l)(\ddot l + c\dot l) + \partial_l V, \\
        r_j &= L(J_j\cdot\beta) + L\dot l((1-\xi)(v\cdot n)\varphi_j) + \partial_{a_j} V,

    with ``J_l = -(R + (1-xi) e)``, ``J_j = L int_0^xi n phi_j``. ``(J_j . beta)`` is evaluated as
    ``L sum_g phi_j n . (S^T (w beta))_g`` so that no mode column is formed.
    """
    phi = model.phi
    _residual_arrays(q, u, z, P, math.cos(alpha), math.sin(alpha), params, model.xi,
                    model.weights, model.integ, phi, _node_rows(work, phi.shape[1]), out)


@numba.njit(cache=True, error_model='numpy', fastmath={'contract'})
def _residual_arrays(q, u, z, P, cos_alpha, sin_alpha, params, xi, wq, S, phi, nw, out):
    """:func:`residual` with the tilt's cosine and sine, the model's arrays (``xi``,
    ``weights``, ``integ``, ``phi`` of :class:`RodModel`) and the node rows ``nw``
    (:func:`_node_rows`) passed in: the integrator's Newton sweeps call it with these made
    once per solve (the loads and tilts of the two stages do not change between sweeps).
    A call of :func:`residual` builds a view of ``work``, takes four fields of the model
    (each an atomic reference count, on counters shared by every rod of a batch) and the
    tilt's sine and cosine: 420 against 366 ns at N = 6, 332 against 231 ns at N = 4 on
    this machine (one core, 2026-12-18). The arithmetic is the same, bit for bit."""
    k = params[0]
    lhat = params[1]
    c = params[2]
    N, G = phi.shape
    l = q[0]
    L = 1.0 - l
    ld = u[0]
    lz = z[0]
    # nodes: 0 cos, 1 sin, 2 w = Theta_t, 3 psi, 4 n w (x), 5 n w (y)
    for g in range(G):
        t = 0.0
        o = 0.0
        s = 0.0
        for j in range(N):
            f = phi[j, g]
            t += q[1 + j] * f
            o += u[1 + j] * f
            s += z[1 + j] * f
        ct = math.cos(t)
        st = math.sin(t)
        nw[0, g] = ct
        nw[1, g] = st
        nw[2, g] = o
        nw[3, g] = s
        nw[4, g] = -st * o
        nw[5, g] = ct * o
    # 6, 7: R = int e ; 8, 9: V = int n w
    for i in range(G):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for j in range(G):
            sij = S[i, j]
            a0 += sij * nw[0, j]
            a1 += sij * nw[1, j]
            a2 += sij * nw[4, j]
            a3 += sij * nw[5, j]
        nw[6, i] = a0
        nw[7, i] = a1
        nw[8, i] = a2
        nw[9, i] = a3
    # 10, 11: h = n (L psi + (c L - 3 ld) w) - L e w^2
    coef = c * L - 3.0 * ld
    for g in range(G):
        ct = nw[0, g]
        st = nw[1, g]
        o = nw[2, g]
        m1 = L * nw[3, g] + coef * o
        m2 = L * o * o
        nw[10, g] = -st * m1 - ct * m2
        nw[11, g] = ct * m1 - st * m2
    # v (12, 13), beta (14, 15) with H = int h; 16, 17 = w_g beta_g
    cb = lz + (c - ld / L) * ld
    for i in range(G):
        a0 = 0.0
        a1 = 0.0
        for j in range(G):
            sij = S[i, j]
            a0 += sij * nw[10, j]
            a1 += sij * nw[11, j]
        one = 1.0 - xi[i]
        ct = nw[0, i]
        st = nw[1, i]
        jx = nw[6, i] + one * ct
        jy = nw[7, i] + one * st
        nw[12, i] = -ld * jx + L * nw[8, i]
        nw[13, i] = -ld * jy + L * nw[9, i]
        lo = ld * one * nw[2, i]
        b1 = -cb * jx + a0 + lo * st
        b2 = -cb * jy + a1 - lo * ct
        nw[14, i] = b1
        nw[15, i] = b2
        nw[16, i] = wq[i] * b1
        nw[17, i] = wq[i] * b2
    ca = cos_alpha
    sa = sin_alpha
    rl = 0.0
    v2 = 0.0
    ed = 0.0
    L2 = L * L
    for g in range(G):
        # tail integrals T = S^T (w beta) at node g
        tx = 0.0
        ty = 0.0
        for i in range(G):
            sig = S[i, g]
            tx += sig * nw[16, i]
            ty += sig * nw[17, i]
        one = 1.0 - xi[g]
        w = wq[g]
        ct = nw[0, g]
        st = nw[1, g]
        vx = nw[12, g]
        vy = nw[13, g]
        jx = nw[6, g] + one * ct
        jy = nw[7, g] + one * st
        vn = -st * vx + ct * vy
        rl -= w * L * (jx * nw[14, g] + jy * nw[15, g] + one * vn * nw[2, g])
        v2 += w * (vx * vx + vy * vy)
        ed += w * (ct * ca - st * sa)
        nT = -st * tx + ct * ty
        nd = -st * ca - ct * sa
        nw[18, g] = L2 * nT + L * ld * w * one * vn + P * L * w * nd
    a2 = 0.0
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    out[0] = (rl + 0.5 * v2 + 0.5 * ld * ld + (l + lhat) * (lz + c * ld)
              + 0.5 * a2 / L2 + k * l - P * ed)
    for j in range(N):
        acc = 0.0
        for g in range(G):
            acc += phi[j, g] * nw[18, g]
        out[1 + j] = acc + q[1 + j] / L


@numba.njit(cache=True)
def potential_gradient(q, P, alpha, params, model, work, out):
    r"""``grad V(q)``: ``dV/dl = |a|^2/(2L^2) + k l - P R(1).d`` (contains the configurational
    force), ``dV/da_j = a_j/L + P L (phi_j n . d)``, ``d = (cos alpha, -sin alpha)``.

    ``q`` (N + 1,), ``out`` (N + 1,).
    """
    k = params[0]
    wq = model.weights
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(q, model, work)
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    ed = 0.0
    a2 = 0.0
    for g in range(G):
        ed += wq[g] * (cth[g] * ca - sth[g] * sa)
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    out[0] = 0.5 * a2 / (L * L) + k * q[0] - P * ed
    for j in range(N):
        acc = 0.0
        for g in range(G):
            acc += wq[g] * phi[j, g] * (-sth[g] * ca - cth[g] * sa)
        out[1 + j] = q[1 + j] / L + P * L * acc

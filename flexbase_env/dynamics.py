"""Closed-form rigid-body dynamics of the planar five-joint chain (compiled with numba).

Coordinates q = [q_b1, q_b2, θ1, θ2, θ3] are relative joint angles; absolute link angles are
φ = T q with T lower-triangular ones. In absolute angles the kinetic energy of a planar chain is

    T_kin = ½ Σ_ab μ_ab cos(φ_a − φ_b) φ̇_a φ̇_b,
    μ_ab = Σ_i m_i r_ia r_ib + I_a δ_ab,

where body i (links 1..5 with centre of mass at c_i from joint i, and the payload, a point mass
at the tip of link 5) has lever r_ia = L_a for a < i, c_i for a = i, 0 for a > i. Lagrange's
equations then give, in absolute angles,

    M_abs = μ ∘ cos(φ_a − φ_b),   h_abs,a = Σ_b μ_ab sin(φ_a − φ_b) φ̇_b²,

and in relative coordinates M = Tᵀ M_abs T, h = Tᵀ h_abs (T is constant). Gravity (zero by
default, in orbit) adds g_abs,a = −(Σ_i m_i r_ia) g·e⊥(φ_a). The base is the thesis' eq. (51)
in the five-link notation of the notes (§2):

    M_pp p̈ + D ṗ + K p = −(M_pθ θ̈ + h_p + g_p),    τ = M_θp p̈ + M_θθ θ̈ + h_θ + g_θ  (52)

These functions are the *implementation*; tests check them against independent derivations
(finite differences of the kinetic energy, energy and power balance), never against themselves.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .params import P_D, P_G, P_GM, P_K, P_LEN, P_MU, P_QNOM, N
from .trig import sincos

_JIT = dict(cache=True, nogil=True, fastmath=False)


@njit(**_JIT)
def _trig_into(q, c, s):
    """cos and sin of the absolute angles φ = T q, into c and s."""
    phi = 0.0
    for a in range(N):
        phi += q[a]
        s[a], c[a] = sincos(phi)


@njit(**_JIT)
def _trig(q):
    """cos and sin of the absolute angles φ = T q."""
    c = np.empty(N)
    s = np.empty(N)
    _trig_into(q, c, s)
    return c, s


@njit(**_JIT)
def chain_scratch():
    """Work arrays of :func:`chain_terms_into` (allocated once per RK4 step, not per stage)."""
    return np.empty((2 * N + 4, N))


@njit(**_JIT)
def _suffix_transform(A, M):
    """M = Tᵀ A T for T lower-triangular ones: M[j, k] = Σ_{a≥j} Σ_{b≥k} A[a, b]."""
    _suffix_transform_into(A, M, np.empty((N, N)))


@njit(**_JIT)
def _suffix_transform_into(A, M, R):
    """:func:`_suffix_transform` with the work array R (N x N)."""
    for a in range(N):
        acc = 0.0
        for b in range(N - 1, -1, -1):
            acc += A[a, b]
            R[a, b] = acc
    for k in range(N):
        acc = 0.0
        for j in range(N - 1, -1, -1):
            acc += R[j, k]
            M[j, k] = acc


@njit(**_JIT)
def mass_matrix_into(prm, q, M):
    """Joint-space mass matrix M(q) (5x5) written into ``M``."""
    c, s = _trig(q)
    A = np.empty((N, N))
    for a in range(N):
        for b in range(N):
            A[a, b] = prm[P_MU + N * a + b] * (c[a] * c[b] + s[a] * s[b])
    _suffix_transform(A, M)


@njit(**_JIT)
def chain_terms(prm, q, qd, M, h, g):
    """M(q), Coriolis/centrifugal h(q, q̇) and gravity g(q), written into M, h, g."""
    chain_terms_into(prm, q, qd, M, h, g, chain_scratch())


@njit(**_JIT)
def chain_terms_into(prm, q, qd, M, h, g, ws):
    """:func:`chain_terms` with the work arrays ``ws`` of :func:`chain_scratch` (no allocation)."""
    A = ws[:N]
    R = ws[N : 2 * N]
    c = ws[2 * N]
    s = ws[2 * N + 1]
    phid = ws[2 * N + 2]
    habs = ws[2 * N + 3]
    _trig_into(q, c, s)
    acc = 0.0
    for a in range(N):
        acc += qd[a]
        phid[a] = acc
    gx = prm[P_G]
    gy = prm[P_G + 1]
    for a in range(N):
        ha = 0.0
        for b in range(N):
            mu = prm[P_MU + N * a + b]
            A[a, b] = mu * (c[a] * c[b] + s[a] * s[b])
            ha += mu * (s[a] * c[b] - c[a] * s[b]) * phid[b] * phid[b]
        habs[a] = ha
    _suffix_transform_into(A, M, R)
    acc_h = 0.0
    acc_g = 0.0
    for j in range(N - 1, -1, -1):
        acc_h += habs[j]
        acc_g += -prm[P_GM + j] * (-gx * s[j] + gy * c[j])
        h[j] = acc_h
        g[j] = acc_g


@njit(**_JIT)
def mass_matrix_derivative(prm, q, k, dM):
    """∂M/∂q_k (5x5), analytic: ∂cos(φ_a−φ_b)/∂q_k = −sin(φ_a−φ_b)([a≥k] − [b≥k])."""
    c, s = _trig(q)
    A = np.empty((N, N))
    for a in range(N):
        for b in range(N):
            w = (1.0 if a >= k else 0.0) - (1.0 if b >= k else 0.0)
            A[a, b] = -prm[P_MU + N * a + b] * (s[a] * c[b] - c[a] * s[b]) * w
    _suffix_transform(A, dM)


@njit(**_JIT)
def inertia_sensitivity(prm, q, pd, G):
    """G (2x3, eq. 75): column j = (∂M_pp/∂θ_j) ṗ, so that ṗᵀ Ṁ_pp ṗ = ṗᵀ G θ̇ for fixed base."""
    dM = np.empty((N, N))
    for j in range(3):
        mass_matrix_derivative(prm, q, 2 + j, dM)
        for r in range(2):
            G[r, j] = dM[r, 0] * pd[0] + dM[r, 1] * pd[1]


@njit(**_JIT)
def base_acceleration(prm, q, qd, thdd, M, h, g, pdd):
    """p̈ from the base equation (51) with the robot acceleration θ̈ prescribed."""
    f0 = -(prm[P_K] * (q[0] - prm[P_QNOM]) + prm[P_D] * qd[0] + prm[P_D + 1] * qd[1])
    f1 = -(prm[P_K + 1] * (q[1] - prm[P_QNOM + 1]) + prm[P_D + 2] * qd[0] + prm[P_D + 3] * qd[1])
    f0 -= h[0] + g[0]
    f1 -= h[1] + g[1]
    for j in range(3):
        f0 -= M[0, 2 + j] * thdd[j]
        f1 -= M[1, 2 + j] * thdd[j]
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    if not det > 0.0:  # M_pp is positive definite; a lost one is reported as non-finite
        pdd[0] = np.nan
        pdd[1] = np.nan
        return
    pdd[0] = (M[1, 1] * f0 - M[0, 1] * f1) / det
    pdd[1] = (M[0, 0] * f1 - M[1, 0] * f0) / det


@njit(**_JIT)
def robot_torque(M, h, g, pdd, thdd, tau):
    """Robot joint torques, eq. (52): τ = M_θp p̈ + M_θθ θ̈ + h_θ + g_θ."""
    for i in range(3):
        r = 2 + i
        acc = h[r] + g[r] + M[r, 0] * pdd[0] + M[r, 1] * pdd[1]
        for j in range(3):
            acc += M[r, 2 + j] * thdd[j]
        tau[i] = acc


@njit(**_JIT)
def _rhs(prm, x, thdd, dx, M, h, g, pdd, ws):
    q = x[:N]
    qd = x[N:]
    chain_terms_into(prm, q, qd, M, h, g, ws)
    base_acceleration(prm, q, qd, thdd, M, h, g, pdd)
    for i in range(N):
        dx[i] = qd[i]
    dx[N] = pdd[0]
    dx[N + 1] = pdd[1]
    dx[N + 2] = thdd[0]
    dx[N + 3] = thdd[1]
    dx[N + 4] = thdd[2]


@njit(**_JIT)
def integrate(prm, x, thdd, dt, nsub):
    """Advance x = [q, q̇] in place over dt with θ̈ held constant: classical RK4, nsub sub-steps."""
    n = 2 * N
    M = np.empty((N, N))
    h = np.empty(N)
    g = np.empty(N)
    pdd = np.empty(2)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    xt = np.empty(n)
    ws = chain_scratch()
    hs = dt / nsub
    for _ in range(nsub):
        _rhs(prm, x, thdd, k1, M, h, g, pdd, ws)
        for i in range(n):
            xt[i] = x[i] + 0.5 * hs * k1[i]
        _rhs(prm, xt, thdd, k2, M, h, g, pdd, ws)
        for i in range(n):
            xt[i] = x[i] + 0.5 * hs * k2[i]
        _rhs(prm, xt, thdd, k3, M, h, g, pdd, ws)
        for i in range(n):
            xt[i] = x[i] + hs * k3[i]
        _rhs(prm, xt, thdd, k4, M, h, g, pdd, ws)
        for i in range(n):
            x[i] += hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(**_JIT)
def base_energy(prm, q, qd, M):
    """E_f = ½ ṗᵀ M_pp ṗ + ½ pᵀ K p (eq. 70), with M = M(q) already computed."""
    p0 = q[0] - prm[P_QNOM]
    p1 = q[1] - prm[P_QNOM + 1]
    kin = 0.5 * (M[0, 0] * qd[0] * qd[0] + 2.0 * M[0, 1] * qd[0] * qd[1] + M[1, 1] * qd[1] * qd[1])
    return kin + 0.5 * (prm[P_K] * p0 * p0 + prm[P_K + 1] * p1 * p1)


@njit(**_JIT)
def total_energy(prm, q, qd, M):
    """E_tot = ½ q̇ᵀ M q̇ + ½ pᵀ K p + V_gravity (eq. 68), with M = M(q) already computed."""
    kin = 0.0
    for a in range(N):
        for b in range(N):
            kin += M[a, b] * qd[a] * qd[b]
    p0 = q[0] - prm[P_QNOM]
    p1 = q[1] - prm[P_QNOM + 1]
    c, s = _trig(q)
    pot = 0.0
    for a in range(N):
        pot += -prm[P_GM + a] * (prm[P_G] * c[a] + prm[P_G + 1] * s[a])
    return 0.5 * kin + 0.5 * (prm[P_K] * p0 * p0 + prm[P_K + 1] * p1 * p1) + pot


@njit(**_JIT)
def joint_positions(prm, q):
    """Inertial positions of the 5 joints and the tip (6x2); joint 1 at the origin."""
    c, s = _trig(q)
    P = np.zeros((N + 1, 2))
    for a in range(N):
        L = prm[P_LEN + a]
        P[a + 1, 0] = P[a, 0] + L * c[a]
        P[a + 1, 1] = P[a, 1] + L * s[a]
    return P

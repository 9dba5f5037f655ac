"""The env step for a batch of envs in structure-of-arrays form: SIMD across envs.

:func:`advance_soa` does for every active env i what :func:`flexbase_env.simulator.advance`
does for one (n control periods of law + held-acceleration RK4, the measurements, the status,
the restore of a non-finite step, the observation), with the env index as the innermost loop:
every quantity is a row of length n_envs, and each loop ``for i in range(n)`` is straight-line
arithmetic that LLVM turns into vector instructions (4 doubles per AVX2 instruction). The only
transcendental functions are sine and cosine (:func:`flexbase_env.trig.sincos`, branch-free,
shared with the scalar kernel) and square roots. Every quantity is computed by the same
sequence of floating-point operations as in the scalar kernel, so the two agree bit for bit
(tests/test_batch_kernel.py: every law, weighting and B⁺ metric, v0 and v1 settings, whole
episodes). Envs stopped inside a step (a non-OK control period) or inactive are masked: their
rows are computed but not committed.

The scalar kernel (:mod:`flexbase_env.simulator`, :mod:`~flexbase_env.dynamics`,
:mod:`~flexbase_env.kinematics`, :mod:`~flexbase_env.laws`) stays the reference that the physics
tests check against independent derivations; this module is its batched twin for throughput.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import observation as O
from .kinematics import null_space_terms, pinv_2x3_terms
from .laws import wrench_metric_dual_terms
from .params import (
    D_BNORM,
    D_EF,
    D_ERR,
    D_ERR_REL,
    D_ETOT,
    D_GAMMA,
    D_PDD,
    D_SIGMA,
    D_TAU,
    D_TAUSQ,
    D_THD_PEAK,
    D_THDD,
    D_U,
    D_XDD,
    N_DIAG,
    P_B_RTOL,
    P_D,
    P_DM,
    P_DT,
    P_G,
    P_GM,
    P_K,
    P_LAW,
    P_LEN,
    P_MU,
    P_NCTRL,
    P_NSUB,
    P_PHI0NOM,
    P_PINV_RTOL,
    P_QNOM,
    P_SF,
    P_THDMAX,
    P_TM,
    P_W2,
    P_W3_RMAX,
    P_WGT,
    P_WM,
    P_WMETRIC,
    P_X0NOM,
    P_XREL0,
    N,
)
from .simulator import command_terms, desired_relative_terms
from .trig import sincos

_JIT = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
_INL = dict(cache=True, nogil=True, fastmath=False, error_model="numpy", inline="always")

OK, SPEED_LIMIT, NON_FINITE, SINGULAR = 0, 1, 2, 3  # as simulator.OK, ...
BASELINE, GPM, MM1, RPA_DE, RW_DE = 0, 1, 2, 3, 4  # as laws.BASELINE, ...
W1, W2, W3 = 0, 1, 2
N_X = 2 * N
N_LAW_DIAG = D_TAUSQ  # diagnostics 0 .. D_PDD+1 are rewritten by every control period

_OBS_CLIP = O.OBS_CLIP


@njit(**_JIT)
def chain_soa(prm, X, M, h, g, c, s):
    """M(q), h(q, q̇), g(q) (rows of M: 25, h, g: 5) and cos, sin of the absolute angles
    (:func:`flexbase_env.dynamics.chain_terms_into`, the same operations) for every column of
    X (10 x n). Each loop over the columns stores few rows, so that LLVM vectorises it; h's rows
    hold the absolute angles φ and g's the absolute rates φ̇ until they are computed."""
    n = X.shape[1]
    phi = h
    phid = g
    for i in range(n):
        phi[0, i] = 0.0 + X[0, i]
        phid[0, i] = 0.0 + X[N, i]
    for a in range(1, N):
        for i in range(n):
            phi[a, i] = phi[a - 1, i] + X[a, i]
            phid[a, i] = phid[a - 1, i] + X[N + a, i]
    for a in range(N):
        for i in range(n):
            si, ci = sincos(phi[a, i])
            s[a, i] = si
            c[a, i] = ci
    # h_abs,a = Σ_b μ_ab sin(φ_a − φ_b) φ̇_b²
    for a in range(N):
        for i in range(n):
            ca = c[a, i]
            sa = s[a, i]
            ha = 0.0
            for b in range(N):
                ha += (
                    prm[P_MU + N * a + b, i]
                    * (sa * c[b, i] - ca * s[b, i])
                    * phid[b, i]
                    * phid[b, i]
                )
            h[a, i] = ha
    # A[a, b] = μ_ab cos(φ_a − φ_b) summed from b = N-1 down: the row suffix sums R of
    # _suffix_transform_into, written into M
    for a in range(N):
        r = N * a + N - 1
        for i in range(n):
            M[r, i] = 0.0 + prm[P_MU + r, i] * (c[a, i] * c[N - 1, i] + s[a, i] * s[N - 1, i])
        for b in range(N - 2, -1, -1):
            r = N * a + b
            for i in range(n):
                M[r, i] = M[r + 1, i] + prm[P_MU + r, i] * (c[a, i] * c[b, i] + s[a, i] * s[b, i])
    # column suffix sums M[j, k] = Σ_{a ≥ j} R[a, k]; h[j] = Σ_{a ≥ j} h_abs,a; gravity
    for k in range(N):
        for j in range(N - 2, -1, -1):
            r = N * j + k
            for i in range(n):
                M[r, i] = M[r + N, i] + M[r, i]
    for i in range(n):
        g[N - 1, i] = 0.0 + -prm[P_GM + N - 1, i] * (
            -prm[P_G, i] * s[N - 1, i] + prm[P_G + 1, i] * c[N - 1, i]
        )
    for j in range(N - 2, -1, -1):
        for i in range(n):
            h[j, i] = h[j + 1, i] + h[j, i]
            g[j, i] = g[j + 1, i] + -prm[P_GM + j, i] * (
                -prm[P_G, i] * s[j, i] + prm[P_G + 1, i] * c[j, i]
            )


@njit(**_JIT)
def base_acceleration_soa(prm, X, thdd, M, h, g, pdd):
    """p̈ (2 x n) from the base equation (51) with θ̈ (3 x n) prescribed
    (:func:`flexbase_env.dynamics.base_acceleration`); NaN where M_pp is not positive definite."""
    for i in range(X.shape[1]):
        q0 = X[0, i]
        q1 = X[1, i]
        qd0 = X[N, i]
        qd1 = X[N + 1, i]
        f0 = -(prm[P_K, i] * (q0 - prm[P_QNOM, i]) + prm[P_D, i] * qd0 + prm[P_D + 1, i] * qd1)
        f1 = -(
            prm[P_K + 1, i] * (q1 - prm[P_QNOM + 1, i])
            + prm[P_D + 2, i] * qd0
            + prm[P_D + 3, i] * qd1
        )
        f0 -= h[0, i] + g[0, i]
        f1 -= h[1, i] + g[1, i]
        f0 -= M[2, i] * thdd[0, i]
        f1 -= M[N + 2, i] * thdd[0, i]
        f0 -= M[3, i] * thdd[1, i]
        f1 -= M[N + 3, i] * thdd[1, i]
        f0 -= M[4, i] * thdd[2, i]
        f1 -= M[N + 4, i] * thdd[2, i]
        m00 = M[0, i]
        m01 = M[1, i]
        m10 = M[N, i]
        m11 = M[N + 1, i]
        det = m00 * m11 - m01 * m10
        ok = det > 0.0
        den = det if ok else 1.0
        p0 = (m11 * f0 - m01 * f1) / den
        p1 = (m00 * f1 - m10 * f0) / den
        pdd[0, i] = p0 if ok else np.nan
        pdd[1, i] = p1 if ok else np.nan


@njit(**_INL)
def _links(prm, X, i):
    """a_k cos ψ_k, a_k sin ψ_k and ψ̇_k of the robot links (kinematics._links) of column i."""
    s1, c1 = sincos(X[2, i])
    s2, c2 = sincos(X[2, i] + X[3, i])
    s3, c3 = sincos(X[2, i] + X[3, i] + X[4, i])
    a1 = prm[P_LEN + 2, i]
    a2 = prm[P_LEN + 3, i]
    a3 = prm[P_LEN + 4, i]
    w1 = X[N + 2, i]
    w2 = w1 + X[N + 3, i]
    w3 = w2 + X[N + 4, i]
    return a1 * c1, a2 * c2, a3 * c3, a1 * s1, a2 * s2, a3 * s3, w1, w2, w3


@njit(**_INL)
def _jacobian(ca1, ca2, ca3, sa1, sa2, sa3):
    """J (2x3) of the relative end-effector position, row-major (kinematics.jacobian_terms)."""
    j02 = -sa3
    j12 = ca3
    j01 = -sa2 - sa3
    j11 = ca2 + ca3
    j00 = -sa1 - sa2 - sa3
    j10 = ca1 + ca2 + ca3
    return j00, j01, j02, j10, j11, j12


@njit(**_INL)
def _dual(prm, i, b0, b1):
    """laws.wrench_metric_dual of column i."""
    return wrench_metric_dual_terms(
        prm[P_WMETRIC, i],
        prm[P_WM, i],
        prm[P_WM + 1, i],
        prm[P_WM + 2, i],
        prm[P_WM + 3, i],
        b0,
        b1,
    )


@njit(**_INL)
def _command(prm, i, t):
    """simulator.command of column i at time t."""
    return command_terms(prm[P_TM, i], prm[P_DM, i], prm[P_DM + 1, i], t)


@njit(**_INL)
def _dM_base(prm, c, s, i, k, pd0, pd1):
    """((∂M_pp/∂q_k) ṗ) (2) of column i: dynamics.mass_matrix_derivative, base block only."""
    # R[a, col] = Σ_{b ≥ col} A'[a, b] for col = 0, 1; then M[row, col] = Σ_{a ≥ row} R[a, col]
    m00 = 0.0
    m01 = 0.0
    m10 = 0.0
    m11 = 0.0
    for a in range(N - 1, -1, -1):
        acc = 0.0
        r1 = 0.0
        for b in range(N - 1, -1, -1):
            w = (1.0 if a >= k else 0.0) - (1.0 if b >= k else 0.0)
            acc += -prm[P_MU + N * a + b, i] * (s[a, i] * c[b, i] - c[a, i] * s[b, i]) * w
            if b == 1:
                r1 = acc
        m00 += acc
        m01 += r1
        if a >= 1:
            m10 = m00
            m11 = m01
    # m10/m11 hold the sums over a ≥ 1 (taken before a = 0 was added)
    return m00 * pd0 + m01 * pd1, m10 * pd0 + m11 * pd1


@njit(**_JIT)
def inertia_sensitivity_soa(prm, X, c, s, G):
    """G (eq. 75; dynamics.inertia_sensitivity) of every column into the rows of G (6 x n):
    G[3 r + j] = ((∂M_pp/∂θ_j) ṗ)_r."""
    for i in range(X.shape[1]):
        pd0 = X[N, i]
        pd1 = X[N + 1, i]
        for j in range(3):
            g0, g1 = _dM_base(prm, c, s, i, 2 + j, pd0, pd1)
            G[j, i] = g0
            G[3 + j, i] = g1


@njit(**_JIT)
def law_soa(prm, X, t, gamma, M, h, G, wk, lo, mm1):
    """Redundancy law (laws.redundancy_law) for every column: u and θ̈ into the rows D_U,
    D_THDD.. of lo. Two loops with few stored rows each (so that LLVM vectorises them): the
    kinematic part (S and θ̈_p into the work rows wk, 6 x n), then u. ``mm1``: whether any
    column runs MM1; then G holds :func:`inertia_sensitivity_soa` of X."""
    n = X.shape[1]
    for i in range(n):
        ca1, ca2, ca3, sa1, sa2, sa3, w1, w2, w3 = _links(prm, X, i)
        j00, j01, j02, j10, j11, j12 = _jacobian(ca1, ca2, ca3, sa1, sa2, sa3)
        jd0 = 0.0 - ca1 * w1 * w1
        jd0 = jd0 - ca2 * w2 * w2
        jd0 = jd0 - ca3 * w3 * w3
        jd1 = 0.0 - sa1 * w1 * w1
        jd1 = jd1 - sa2 * w2 * w2
        jd1 = jd1 - sa3 * w3 * w3
        p00, p01, p10, p11, p20, p21, _, _ = pinv_2x3_terms(
            j00, j01, j02, j10, j11, j12, prm[P_PINV_RTOL, i]
        )
        S0, S1, S2, _ = null_space_terms(j00, j01, j02, j10, j11, j12)
        xdd0, xdd1 = _command(prm, i, t[i])
        r0 = xdd0 - jd0
        r1 = xdd1 - jd1
        tp0 = p00 * r0 + p01 * r1
        tp1 = p10 * r0 + p11 * r1
        tp2 = p20 * r0 + p21 * r1
        wk[0, i] = S0
        wk[1, i] = S1
        wk[2, i] = S2
        wk[3, i] = tp0
        wk[4, i] = tp1
        wk[5, i] = tp2
    for i in range(n):
        law = prm[P_LAW, i]
        wid = prm[P_WGT, i]
        S0 = wk[0, i]
        S1 = wk[1, i]
        S2 = wk[2, i]
        tp0 = wk[3, i]
        tp1 = wk[4, i]
        tp2 = wk[5, i]
        B0 = 0.0 + M[2, i] * S0
        B1 = 0.0 + M[N + 2, i] * S0
        F0 = 0.0 + M[2, i] * tp0
        F1 = 0.0 + M[N + 2, i] * tp0
        mpt2 = 0.0 + (M[2, i] ** 2 + M[N + 2, i] ** 2)
        B0 += M[3, i] * S1
        B1 += M[N + 3, i] * S1
        F0 += M[3, i] * tp1
        F1 += M[N + 3, i] * tp1
        mpt2 += M[3, i] ** 2 + M[N + 3, i] ** 2
        B0 += M[4, i] * S2
        B1 += M[N + 4, i] * S2
        F0 += M[4, i] * tp2
        F1 += M[N + 4, i] * tp2
        mpt2 += M[4, i] ** 2 + M[N + 4, i] ** 2
        C0, C1 = _dual(prm, i, B0, B1)
        bb = B0 * C0 + B1 * C1
        beuc = np.sqrt(B0 * B0 + B1 * B1)
        th0 = X[N + 2, i]
        th1 = X[N + 3, i]
        th2 = X[N + 4, i]
        # W of eq. (121): W1 = M_θθ(θ), W2 = M_θθ(θ0), W3 diagonal
        rmax = prm[P_W3_RMAX, i]
        thdmax = prm[P_THDMAX, i]
        sf = prm[P_SF, i]
        rr0 = min(abs(th0) / thdmax, rmax)
        rr1 = min(abs(th1) / thdmax, rmax)
        rr2 = min(abs(th2) / thdmax, rmax)
        is1 = wid == W1
        is2 = wid == W2
        sws = 0.0
        swthd = 0.0
        swthddp = 0.0
        for col in range(3):
            swi = 0.0
            for row in range(3):
                wv1 = M[N * (2 + row) + 2 + col, i]
                wv2 = prm[P_W2 + 3 * row + col, i]
                if row == col:
                    rr = rr0 if row == 0 else (rr1 if row == 1 else rr2)
                    wv3 = sf / ((1.0 - rr) * (1.0 - rr))
                else:
                    wv3 = 0.0
                wv = wv1 if is1 else (wv2 if is2 else wv3)
                sr = S0 if row == 0 else (S1 if row == 1 else S2)
                swi += sr * wv
            sc = S0 if col == 0 else (S1 if col == 1 else S2)
            tc = th0 if col == 0 else (th1 if col == 1 else th2)
            pc = tp0 if col == 0 else (tp1 if col == 1 else tp2)
            sws += swi * sc
            swthd += swi * tc
            swthddp += swi * pc
        g_i = gamma[i]
        btpd = B0 * X[N, i] + B1 * X[N + 1, i]
        sws_pos = sws > 0.0
        sden = sws if sws_pos else 1.0
        u_gpm = g_i / prm[P_DT, i] * (btpd - swthd) / sden - g_i * swthddp / sden
        u_gpm = u_gpm if sws_pos else 0.0
        with_h = law == MM1 or law == RW_DE
        F0 = F0 + h[0, i] if with_h else F0
        F1 = F1 + h[1, i] if with_h else F1
        if mm1:
            g00 = G[0, i]
            g01 = G[1, i]
            g02 = G[2, i]
            g10 = G[3, i]
            g11 = G[4, i]
            g12 = G[5, i]
            G0 = F0 - 0.5 * g00 * th0
            G0 = G0 - 0.5 * g01 * th1
            G0 = G0 - 0.5 * g02 * th2
            G1 = F1 - 0.5 * g10 * th0
            G1 = G1 - 0.5 * g11 * th1
            G1 = G1 - 0.5 * g12 * th2
            F0 = G0 if law == MM1 else F0
            F1 = G1 if law == MM1 else F1
        cancel = beuc > prm[P_B_RTOL, i] * np.sqrt(mpt2) and bb > 0.0
        bden = bb if cancel else 1.0
        u_red = u_gpm - (1.0 - g_i) * (C0 * F0 + C1 * F1) / bden
        u = u_red if (cancel and law != GPM) else u_gpm
        lo[D_U, i] = 0.0 if law == BASELINE else u
    for i in range(n):
        u = lo[D_U, i]
        lo[D_THDD, i] = wk[3, i] + wk[0, i] * u
        lo[D_THDD + 1, i] = wk[4, i] + wk[1, i] * u
        lo[D_THDD + 2, i] = wk[5, i] + wk[2, i] * u


@njit(**_JIT)
def measure_soa(prm, X, t, M, c, s, lo):
    """Diagnostics of the new state (simulator._measure) with M, c, s the chain of X: rows D_EF,
    D_ETOT, D_ERR_REL, D_ERR, D_BNORM, D_SIGMA, D_XDD.. of lo (three loops, few stored rows
    each, so that LLVM vectorises them)."""
    n = X.shape[1]
    for i in range(n):
        qd0 = X[N, i]
        qd1 = X[N + 1, i]
        p0 = X[0, i] - prm[P_QNOM, i]
        p1 = X[1, i] - prm[P_QNOM + 1, i]
        kin = 0.5 * (M[0, i] * qd0 * qd0 + 2.0 * M[1, i] * qd0 * qd1 + M[N + 1, i] * qd1 * qd1)
        spring = 0.5 * (prm[P_K, i] * p0 * p0 + prm[P_K + 1, i] * p1 * p1)
        lo[D_EF, i] = kin + spring
        kt = 0.0
        pot = 0.0
        for a in range(N):
            for b in range(N):
                kt += M[N * a + b, i] * X[N + a, i] * X[N + b, i]
            pot += -prm[P_GM + a, i] * (prm[P_G, i] * c[a, i] + prm[P_G + 1, i] * s[a, i])
        lo[D_ETOT, i] = 0.5 * kt + spring + pot
    # tracking errors (eq. 123) and the command at t
    for i in range(n):
        tipx = 0.0
        tipy = 0.0
        for a in range(N):
            tipx = tipx + prm[P_LEN + a, i] * c[a, i]
            tipy = tipy + prm[P_LEN + a, i] * s[a, i]
        xd0, xd1 = desired_relative_terms(
            prm[P_TM, i], prm[P_XREL0, i], prm[P_XREL0 + 1, i], prm[P_DM, i], prm[P_DM + 1, i], t[i]
        )
        ca1, ca2, ca3, sa1, sa2, sa3, _, _, _ = _links(prm, X, i)
        xr0 = ca1 + ca2 + ca3
        xr1 = sa1 + sa2 + sa3
        lo[D_ERR_REL, i] = np.sqrt((xr0 - xd0) ** 2 + (xr1 - xd1) ** 2)
        s0, c0 = sincos(prm[P_PHI0NOM, i])
        xdes0 = prm[P_X0NOM, i] + c0 * xd0 - s0 * xd1
        xdes1 = prm[P_X0NOM + 1, i] + s0 * xd0 + c0 * xd1
        lo[D_ERR, i] = np.sqrt((tipx - xdes0) ** 2 + (tipy - xdes1) ** 2)
        xdd0, xdd1 = _command(prm, i, t[i])
        lo[D_XDD, i] = xdd0
        lo[D_XDD + 1, i] = xdd1
    # controllability and conditioning of the new state
    for i in range(n):
        ca1, ca2, ca3, sa1, sa2, sa3, _, _, _ = _links(prm, X, i)
        j00, j01, j02, j10, j11, j12 = _jacobian(ca1, ca2, ca3, sa1, sa2, sa3)
        S0, S1, S2, _ = null_space_terms(j00, j01, j02, j10, j11, j12)
        b0 = M[2, i] * S0 + M[3, i] * S1 + M[4, i] * S2
        b1 = M[N + 2, i] * S0 + M[N + 3, i] * S1 + M[N + 4, i] * S2
        e0, e1 = _dual(prm, i, b0, b1)
        lo[D_BNORM, i] = np.sqrt(b0 * e0 + b1 * e1)
        _, _, _, _, _, _, _, smin = pinv_2x3_terms(
            j00, j01, j02, j10, j11, j12, prm[P_PINV_RTOL, i]
        )
        lo[D_SIGMA, i] = smin


@njit(**_JIT)
def _torque(M, h, g, pdd, thdd, gamma, lo):
    """Robot joint torques, eq. (52) (dynamics.robot_torque), p̈ and γ into rows of lo."""
    for r in range(3):
        row = 2 + r
        for i in range(M.shape[1]):
            acc = h[row, i] + g[row, i] + M[N * row, i] * pdd[0, i] + M[N * row + 1, i] * pdd[1, i]
            acc += M[N * row + 2, i] * thdd[0, i]
            acc += M[N * row + 3, i] * thdd[1, i]
            acc += M[N * row + 4, i] * thdd[2, i]
            lo[D_TAU + r, i] = acc
    for i in range(M.shape[1]):
        lo[D_PDD, i] = pdd[0, i]
        lo[D_PDD + 1, i] = pdd[1, i]
        lo[D_GAMMA, i] = gamma[i]


@njit(**_JIT)
def _derivative(X, pdd, thdd, K):
    """K = ẋ = [q̇, p̈, θ̈] (the RK4 stage, dynamics._rhs)."""
    for r in range(N):
        for i in range(X.shape[1]):
            K[r, i] = X[N + r, i]
    for i in range(X.shape[1]):
        K[N, i] = pdd[0, i]
        K[N + 1, i] = pdd[1, i]
        K[N + 2, i] = thdd[0, i]
        K[N + 3, i] = thdd[1, i]
        K[N + 4, i] = thdd[2, i]


@njit(**_JIT)
def _axpy(X, a, K, out):
    """out = X + a K (a per column)."""
    for r in range(N_X):
        for i in range(X.shape[1]):
            out[r, i] = X[r, i] + a[i] * K[r, i]


@njit(**_JIT)
def _step_block(prm, X, D, k, gamma, hard_limit, sigma_tol, alive, status):
    """simulator.step for the columns of X (10 x n), D (N_DIAG x n) with ``alive`` set (in
    place; cleared where a control period ends non-OK); status per column (OK where not
    alive). Columns may differ in every parameter, the number of control periods per step
    and of RK4 sub-steps included (the loops run to the largest; the rest is masked)."""
    n = X.shape[1]
    nctrl = np.empty(n, np.int64)  # control periods per env step and RK4 sub-steps, per column
    nsub = np.empty(n, np.int64)
    mm1 = False
    for i in range(n):
        nctrl[i] = int(prm[P_NCTRL, i])
        nsub[i] = int(prm[P_NSUB, i])
        if prm[P_LAW, i] == MM1:
            mm1 = True
    max_ctrl = nctrl.max()
    max_sub = nsub.max()
    run = np.empty(n, np.bool_)
    M0 = np.empty((N * N, n))
    h0 = np.empty((N, n))
    g0 = np.empty((N, n))
    c0 = np.empty((N, n))
    s0 = np.empty((N, n))
    M = np.empty((N * N, n))
    h = np.empty((N, n))
    g = np.empty((N, n))
    c = np.empty((N, n))
    s = np.empty((N, n))
    G = np.empty((6, n))
    wk = np.empty((6, n))
    pdd = np.empty((2, n))
    pdd_s = np.empty((2, n))
    Xw = np.empty((N_X, n))
    xt = np.empty((N_X, n))
    k1 = np.empty((N_X, n))
    k2 = np.empty((N_X, n))
    k3 = np.empty((N_X, n))
    k4 = np.empty((N_X, n))
    lo = np.empty((N_DIAG, n))
    thdd = lo[D_THDD : D_THDD + 3]  # the law's θ̈, held over the control period
    t = np.empty(n)
    t1 = np.empty(n)
    hs = np.empty(n)
    hh = np.empty(n)
    tausq = np.zeros(n)
    peak = np.zeros(n)
    count = np.zeros(n)
    for i in range(n):
        status[i] = OK
        hs[i] = prm[P_DT, i] / nsub[i]
        hh[i] = 0.5 * hs[i]
    chain_soa(prm, X, M0, h0, g0, c0, s0)
    for j in range(max_ctrl):
        for i in range(n):
            run[i] = alive[i] and j < nctrl[i]  # columns whose control period j is computed
            kk = k[i] * nctrl[i] + j
            t[i] = kk * prm[P_DT, i]
            t1[i] = (kk + 1) * prm[P_DT, i]
        if mm1:
            inertia_sensitivity_soa(prm, X, c0, s0, G)
        law_soa(prm, X, t, gamma, M0, h0, G, wk, lo, mm1)
        base_acceleration_soa(prm, X, thdd, M0, h0, g0, pdd)
        _torque(M0, h0, g0, pdd, thdd, gamma, lo)
        for r in range(N_X):
            for i in range(n):
                Xw[r, i] = X[r, i]
        for sub in range(max_sub):
            if sub == 0:
                _derivative(Xw, pdd, thdd, k1)
            else:
                chain_soa(prm, Xw, M, h, g, c, s)
                base_acceleration_soa(prm, Xw, thdd, M, h, g, pdd_s)
                _derivative(Xw, pdd_s, thdd, k1)
            _axpy(Xw, hh, k1, xt)
            chain_soa(prm, xt, M, h, g, c, s)
            base_acceleration_soa(prm, xt, thdd, M, h, g, pdd_s)
            _derivative(xt, pdd_s, thdd, k2)
            _axpy(Xw, hh, k2, xt)
            chain_soa(prm, xt, M, h, g, c, s)
            base_acceleration_soa(prm, xt, thdd, M, h, g, pdd_s)
            _derivative(xt, pdd_s, thdd, k3)
            _axpy(Xw, hs, k3, xt)
            chain_soa(prm, xt, M, h, g, c, s)
            base_acceleration_soa(prm, xt, thdd, M, h, g, pdd_s)
            _derivative(xt, pdd_s, thdd, k4)
            for r in range(N_X):
                for i in range(n):
                    inc = hs[i] / 6.0 * (k1[r, i] + 2.0 * k2[r, i] + 2.0 * k3[r, i] + k4[r, i])
                    Xw[r, i] = Xw[r, i] + inc if sub < nsub[i] else Xw[r, i]
        # the chain of the new state: its measurements and the next control period's law
        chain_soa(prm, Xw, M0, h0, g0, c0, s0)
        measure_soa(prm, Xw, t1, M0, c0, s0, lo)
        for i in range(n):
            if run[i]:
                finite = True
                for r in range(N_X):
                    X[r, i] = Xw[r, i]
                    finite = finite and np.isfinite(Xw[r, i])
                for r in range(N_LAW_DIAG):
                    D[r, i] = lo[r, i]
                for r in range(N_DIAG):
                    finite = finite and np.isfinite(D[r, i])
                fast = False
                pk = peak[i]
                for r in range(3):
                    v = abs(X[N + 2 + r, i])
                    fast = fast or v > hard_limit[i]
                    pk = v if v > pk else pk
                peak[i] = pk
                tausq[i] += D[D_TAU, i] ** 2 + D[D_TAU + 1, i] ** 2 + D[D_TAU + 2, i] ** 2
                count[i] += 1.0
                st = OK
                if not finite:
                    st = NON_FINITE
                elif fast:
                    st = SPEED_LIMIT
                elif D[D_SIGMA, i] <= sigma_tol[i]:
                    st = SINGULAR
                status[i] = st
                if st != OK:
                    alive[i] = False
    for i in range(n):
        D[D_TAUSQ, i] = tausq[i] / max(count[i], 1.0)
        D[D_THD_PEAK, i] = peak[i]


@njit(**_INL)
def _clip(v):
    return 0.0 if not np.isfinite(v) else min(max(v, -_OBS_CLIP), _OBS_CLIP)


_OBS_SPEED = O.SPEED_RATIO.start
_OBS_THD = O.THETAD.start
_OBS_P = O.P.start
_OBS_PD = O.PD.start
_OBS_EF = O.BASE_ENERGY
_OBS_XDD = O.XDD_CMD.start
_OBS_B = O.B_NORM
_OBS_SIG = O.SIGMA_MIN_J
_OBS_TH = O.THETA.start
_OBS_GAM = O.GAMMA_PREV


@njit(**_JIT)
def _advance_block(P, X, D, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status):
    """simulator.advance_batch for one block: P (N_PARAMS x m), X (N_X x m), D (N_DIAG x m) its
    structure-of-arrays parameters, state and diagnostics (X, D in place), the other arrays its
    rows. A fully active block is stepped in place; otherwise its active columns are gathered."""
    n = X.shape[1]
    idx = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        if active[i]:
            idx[m] = i
            m += 1
        else:
            status[i] = OK
    if m == 0:
        return
    full = m == n
    if full:
        Pc, Xc, Dc, kk, gm, hl, tol = P, X, D, k, gamma, hard_limit, sigma_tol
    else:
        Pc = np.empty((P.shape[0], m))
        Xc = np.empty((N_X, m))
        Dc = np.empty((N_DIAG, m))
        kk = np.empty(m, np.int64)
        gm = np.empty(m)
        hl = np.empty(m)
        tol = np.empty(m)
        for r in range(P.shape[0]):
            for jj in range(m):
                Pc[r, jj] = P[r, idx[jj]]
        for r in range(N_X):
            for jj in range(m):
                Xc[r, jj] = X[r, idx[jj]]
        for r in range(N_DIAG):
            for jj in range(m):
                Dc[r, jj] = D[r, idx[jj]]
        for jj in range(m):
            i = idx[jj]
            kk[jj] = k[i]
            gm[jj] = gamma[i]
            hl[jj] = hard_limit[i]
            tol[jj] = sigma_tol[i]
    Xp = Xc.copy()  # the last finite state and readings, restored after a non-finite step
    Dp = Dc.copy()
    alive = np.ones(m, np.bool_)
    st = np.empty(m, np.int64)
    _step_block(Pc, Xc, Dc, kk, gm, hl, tol, alive, st)
    for jj in range(m):
        if st[jj] == NON_FINITE:
            for r in range(N_X):
                Xc[r, jj] = Xp[r, jj]
            for r in range(D_EF, D_GAMMA):
                Dc[r, jj] = Dp[r, jj]
            for r in range(N_DIAG):
                if not np.isfinite(Dc[r, jj]):
                    Dc[r, jj] = Dp[r, jj]
            Dc[D_GAMMA, jj] = gm[jj]
    if not full:
        for r in range(N_X):
            for jj in range(m):
                X[r, idx[jj]] = Xc[r, jj]
        for r in range(N_DIAG):
            for jj in range(m):
                D[r, idx[jj]] = Dc[r, jj]
    for jj in range(m):
        i = idx[jj]
        status[i] = st[jj]
        thdmax = Pc[P_THDMAX, jj]
        o = obs[i]
        for r in range(3):
            o[_OBS_SPEED + r] = _clip(Xc[N + 2 + r, jj] / thdmax)
            o[_OBS_THD + r] = _clip(Xc[N + 2 + r, jj])
            o[_OBS_TH + r] = _clip(Xc[2 + r, jj])
        for r in range(2):
            o[_OBS_P + r] = _clip(Xc[r, jj] - Pc[P_QNOM + r, jj])
            o[_OBS_PD + r] = _clip(Xc[N + r, jj])
            o[_OBS_XDD + r] = _clip(Dc[D_XDD + r, jj])
        o[_OBS_EF] = _clip(Dc[D_EF, jj] / ef_ref[i])
        o[_OBS_B] = _clip(Dc[D_BNORM, jj])
        o[_OBS_SIG] = _clip(Dc[D_SIGMA, jj])
        o[_OBS_GAM] = _clip(Dc[D_GAMMA, jj])
        k[i] += 1


BLOCK = 128  # envs per block: the work arrays of a block stay in the L2 cache


# --- the blocked structure-of-arrays layout ---------------------------------------------------
# A batch quantity of ``rows`` entries per env (parameters, state, diagnostics) is one flat
# vector: block b (envs lo .. hi-1, lo = b·BLOCK) occupies entries rows·lo .. rows·hi − 1 as a
# C-ordered (rows, hi − lo) matrix, so each block is a contiguous structure of arrays.


@njit(**_INL)
def soa_block(flat, n, lo, hi):
    """The (rows, hi − lo) matrix of the block of envs lo .. hi − 1 (a view)."""
    rows = flat.shape[0] // n
    return flat[rows * lo : rows * hi].reshape((rows, hi - lo))


def to_soa(a: np.ndarray) -> np.ndarray:
    """An (n, rows) array, one row per env, in the blocked structure-of-arrays layout."""
    n, rows = a.shape
    out = np.empty(n * rows)
    for lo in range(0, n, BLOCK):
        hi = min(lo + BLOCK, n)
        out[rows * lo : rows * hi] = a[lo:hi].T.ravel()
    return out


def from_soa(flat: np.ndarray, n: int) -> np.ndarray:
    """The inverse of :func:`to_soa`: an (n, rows) copy."""
    rows = flat.shape[0] // n
    out = np.empty((n, rows))
    for lo in range(0, n, BLOCK):
        hi = min(lo + BLOCK, n)
        out[lo:hi] = flat[rows * lo : rows * hi].reshape(rows, hi - lo).T
    return out


def soa_column(flat: np.ndarray, n: int, i: int) -> np.ndarray:
    """The entries of env ``i`` (a writable strided view)."""
    rows = flat.shape[0] // n
    lo = (i // BLOCK) * BLOCK
    width = min(lo + BLOCK, n) - lo
    start = rows * lo + i - lo
    return flat[start : start + rows * width : width]


@njit(**_INL)
def _advance_nth_block(b, P, X, D, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status):
    """:func:`_advance_block` for block ``b`` of the batch (envs b·BLOCK ..)."""
    n = k.shape[0]
    lo = b * BLOCK
    hi = min(lo + BLOCK, n)
    _advance_block(
        soa_block(P, n, lo, hi),
        soa_block(X, n, lo, hi),
        soa_block(D, n, lo, hi),
        k[lo:hi],
        gamma[lo:hi],
        hard_limit[lo:hi],
        sigma_tol[lo:hi],
        ef_ref[lo:hi],
        obs[lo:hi],
        active[lo:hi],
        status[lo:hi],
    )


@njit(**_JIT)
def advance_soa(P, X, D, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status):
    """:func:`flexbase_env.simulator.advance_batch` (same results bit for bit) by the
    structure-of-arrays kernel, in blocks of :data:`BLOCK` envs. P, X, D: the parameters, state
    and diagnostics in the blocked layout (:func:`to_soa`); X, D, k, obs, status in place."""
    for b in range((k.shape[0] + BLOCK - 1) // BLOCK):
        _advance_nth_block(b, P, X, D, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status)


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy", parallel=True)
def advance_soa_parallel(P, X, D, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status):
    """:func:`advance_soa` with the blocks spread over numba's threads (``prange``)."""
    for b in prange((k.shape[0] + BLOCK - 1) // BLOCK):
        _advance_nth_block(b, P, X, D, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status)


@njit(**_JIT)
def _schedule_block(prm, x0, gammas, hard_limit, sigma_tol, ef_integral, peak, status, steps):
    """schedule.run_schedule for every row of ``gammas`` (m x n_steps), all from x0 with the
    parameter vector prm (one episode each; figures into the output rows)."""
    m, n_steps = gammas.shape
    npar = prm.shape[0]
    P = np.empty((npar, m))
    X = np.empty((N_X, m))
    D = np.zeros((N_DIAG, m))
    for jj in range(m):
        for r in range(npar):
            P[r, jj] = prm[r]
        for r in range(N_X):
            X[r, jj] = x0[r]
    kk = np.zeros(m, np.int64)
    gm = np.empty(m)
    hl = np.full(m, hard_limit)
    tol = np.full(m, sigma_tol)
    running = np.ones(m, np.bool_)
    alive = np.empty(m, np.bool_)
    st = np.empty(m, np.int64)
    ef = np.zeros(m)
    pk = np.zeros(m)
    for jj in range(m):
        status[jj] = OK
        steps[jj] = n_steps
    for k in range(n_steps):
        for jj in range(m):
            gm[jj] = gammas[jj, k]
            alive[jj] = running[jj]
        _step_block(P, X, D, kk, gm, hl, tol, alive, st)
        for jj in range(m):
            if running[jj]:
                ef[jj] += D[D_EF, jj]
                v = D[D_THD_PEAK, jj]
                pk[jj] = v if v > pk[jj] else pk[jj]
                kk[jj] += 1
                if st[jj] != OK:
                    running[jj] = False
                    status[jj] = st[jj]
                    steps[jj] = k + 1
    dt = prm[P_DT] * prm[P_NCTRL]
    for jj in range(m):
        ef_integral[jj] = ef[jj] * dt
        peak[jj] = pk[jj]


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy", parallel=True)
def run_schedules_soa(prm, x0, gammas, hard_limit, sigma_tol, ef_integral, peak, status, steps):
    """:func:`flexbase_env.schedule.run_schedules` (same arguments and results, bit for bit) by
    the structure-of-arrays kernel, blocks of :data:`BLOCK` rows over numba's threads."""
    n = gammas.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    for b in prange(nb):
        lo = b * BLOCK
        hi = min(lo + BLOCK, n)
        _schedule_block(
            prm,
            x0,
            gammas[lo:hi],
            hard_limit,
            sigma_tol,
            ef_integral[lo:hi],
            peak[lo:hi],
            status[lo:hi],
            steps[lo:hi],
        )

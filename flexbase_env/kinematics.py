"""Robot kinematics in the robot-base frame {X0} (thesis App. A, a = (1.0, 0.5, 0.5) m).

{X0} sits at the tip of base link 2 and turns with it, so the relative end-effector position
x_e = Σ_i a_i e(ψ_i), ψ_i = θ1 + … + θi, depends on θ only. J = ∂x_e/∂θ (2x3),
J̇θ̇ = −Σ_i a_i e(ψ_i) ψ̇_i², and the unit null-space vector S ∝ J_row1 × J_row2.
Pseudo-inverses are built from the SVD of J, obtained in closed form from the 2x2
eigen-decomposition of J Jᵀ. Sines and cosines come from :func:`flexbase_env.trig.sincos`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .params import P_LEN
from .trig import sincos

_JIT = dict(cache=True, nogil=True)


@njit(**_JIT)
def ee_relative(prm, theta):
    """End-effector position in {X0} (2)."""
    x = np.zeros(2)
    psi = 0.0
    for i in range(3):
        psi += theta[i]
        a = prm[P_LEN + 2 + i]
        sn, cs = sincos(psi)
        x[0] += a * cs
        x[1] += a * sn
    return x


@njit(**_JIT)
def _links(prm, theta, thetad):
    """a_i cos ψ_i, a_i sin ψ_i and ψ̇_i of the three robot links (ψ_i = θ1 + … + θi)."""
    ca = np.empty(3)
    sa = np.empty(3)
    w = np.empty(3)
    psi = 0.0
    psid = 0.0
    for i in range(3):
        psi += theta[i]
        psid += thetad[i]
        a = prm[P_LEN + 2 + i]
        sn, cs = sincos(psi)
        ca[i] = a * cs
        sa[i] = a * sn
        w[i] = psid
    return ca, sa, w


@njit(**_JIT)
def jacobian_terms(prm, theta, thetad, J, Jdqd):
    """J (2x3) and the drift J̇θ̇ (2) of the relative end-effector position."""
    ca, sa, w = _links(prm, theta, thetad)
    Jdqd[0] = 0.0
    Jdqd[1] = 0.0
    for i in range(3):
        Jdqd[0] -= ca[i] * w[i] * w[i]
        Jdqd[1] -= sa[i] * w[i] * w[i]
    for j in range(3):
        jx = 0.0
        jy = 0.0
        for i in range(j, 3):
            jx -= sa[i]
            jy += ca[i]
        J[0, j] = jx
        J[1, j] = jy


@njit(**_JIT)
def jacobian_rate(prm, theta, thetad, Jd):
    """J̇ (2x3)."""
    ca, sa, w = _links(prm, theta, thetad)
    for j in range(3):
        jx = 0.0
        jy = 0.0
        for i in range(j, 3):
            jx -= ca[i] * w[i]
            jy -= sa[i] * w[i]
        Jd[0, j] = jx
        Jd[1, j] = jy


@njit(cache=True, nogil=True, inline="always")
def null_space_terms(j00, j01, j02, j10, j11, j12):
    """(S0, S1, S2, n): the unit null-space vector of J = [[j00, j01, j02], [j10, j11, j12]] (the
    cross product of its rows, zero where J is singular) and the norm before normalisation;
    scalars only (the batch kernel vectorises it)."""
    s0 = j01 * j12 - j02 * j11
    s1 = j02 * j10 - j00 * j12
    s2 = j00 * j11 - j01 * j10
    n = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    d = n if n > 0.0 else 1.0
    return s0 / d, s1 / d, s2 / d, n


@njit(**_JIT)
def null_space(J, S):
    """Unit null-space vector of the 2x3 Jacobian (cross product of its rows). Returns its norm
    before normalisation (zero only where the rows are parallel, i.e. J is singular)."""
    S[0], S[1], S[2], n = null_space_terms(J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2])
    return n


@njit(cache=True, nogil=True, inline="always")
def pinv_2x3_terms(j00, j01, j02, j10, j11, j12, rtol):
    """J⁺ of J = [[j00, j01, j02], [j10, j11, j12]] as 6 scalars (row-major 3x2) and
    (σ_max, σ_min), by the SVD J⁺ = V Σ⁺ Uᵀ (see :func:`pinv_2x3`); scalars only, so that the
    batch kernel vectorises it."""
    a = j00 * j00 + j01 * j01 + j02 * j02
    b = j00 * j10 + j01 * j11 + j02 * j12
    d = j10 * j10 + j11 * j11 + j12 * j12
    half_tr = 0.5 * (a + d)
    disc = np.sqrt(0.25 * (a - d) * (a - d) + b * b)
    l1 = half_tr + disc
    l2 = max(half_tr - disc, 0.0)
    # eigenvector of the largest eigenvalue: (l1 - d, b) and (b, l1 - a) both are; take the
    # better conditioned one (the e1 axis where J Jᵀ is a multiple of the identity)
    first = a >= d
    vx = (l1 - d) if first else b
    vy = b if first else (l1 - a)
    vn = np.sqrt(vx * vx + vy * vy)
    has = vn > 0.0
    u1x = vx / vn if has else 1.0
    u1y = vy / vn if has else 0.0
    u2x, u2y = -u1y, u1x
    s1 = np.sqrt(l1)
    s2 = np.sqrt(l2)
    keep1 = s1 > 0.0
    keep2 = keep1 and s2 > rtol * s1
    inv1 = 1.0 / (l1 if keep1 else 1.0) if keep1 else 0.0
    inv2 = 1.0 / (l2 if keep2 else 1.0) if keep2 else 0.0
    # J⁺ = Jᵀ U Λ⁺ Uᵀ
    m00 = inv1 * u1x * u1x + inv2 * u2x * u2x
    m01 = inv1 * u1x * u1y + inv2 * u2x * u2y
    m11 = inv1 * u1y * u1y + inv2 * u2y * u2y
    return (
        j00 * m00 + j10 * m01,
        j00 * m01 + j10 * m11,
        j01 * m00 + j11 * m01,
        j01 * m01 + j11 * m11,
        j02 * m00 + j12 * m01,
        j02 * m01 + j12 * m11,
        s1,
        s2,
    )


@njit(**_JIT)
def pinv_2x3(J, rtol, Jp):
    """Moore–Penrose pseudo-inverse of a 2x3 matrix by its SVD, J⁺ = V Σ⁺ Uᵀ.

    U and σ² come from the closed-form eigen-decomposition of J Jᵀ; singular values below
    ``rtol · σ_max`` are treated as zero. Returns (σ_max, σ_min).
    """
    p00, p01, p10, p11, p20, p21, s1, s2 = pinv_2x3_terms(
        J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2], rtol
    )
    Jp[0, 0] = p00
    Jp[0, 1] = p01
    Jp[1, 0] = p10
    Jp[1, 1] = p11
    Jp[2, 0] = p20
    Jp[2, 1] = p21
    return s1, s2

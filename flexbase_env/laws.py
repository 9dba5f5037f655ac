"""Redundancy laws of Table III (eqs. 104, 117–120) in the five-link notation
q = [q_b1, q_b2, θ1, θ2, θ3]: M_pp, M_pθ and h_p, the base blocks of the chain's M(q) and
h(q, q̇), stand for the thesis' modal Φ_bᵀH_ppΦ_b + I, Φ_bᵀH_pθ and Φ_bᵀN_p (eqs. 51–52).

With ARB end-effector commands (eq. 54) the particular solution is θ̈_p = J⁺(ẍ_e − J̇θ̇) and the
commanded robot acceleration is θ̈ = θ̈_p + S u, u a scalar (one degree of redundancy):

    u_GPM    = (γ/Δt)(SᵀWS)⁻¹(Bᵀṗ − SᵀWθ̇) − γ(SᵀWS)⁻¹SᵀWθ̈_p             (117)
    u_MM1    = u_GPM − (1−γ) B⁺(M_pθθ̈_p + h_p − Gθ̇/2)                      (118)
    u_RPA-DE = u_GPM − (1−γ) B⁺ M_pθθ̈_p                                     (119)
    u_RW-DE  = u_GPM − (1−γ) B⁺(M_pθθ̈_p + h_p)                              (120)
    baseline: u = 0 (minimum-norm solution)

B = M_pθ S (2x1). B⁺ solves the least squares of eq. (82) in the metric ``wrench_metric``:
joint, B⁺ = Bᵀ/(BᵀB) (Euclidean in the base joint torques); modal, B⁺ = BᵀM⁻¹/(BᵀM⁻¹B), the
Euclidean least squares in mass-normalised modal coordinates (Φᵀ(Bu + v), M⁻¹ = ΦΦᵀ for
ΦᵀMΦ = I, eq. 51) with M the mass matrix that defines the modes. B⁺ is zero when the Euclidean
‖B‖ ≤ b_rtol·‖M_pθ‖_F. The feedback term Bᵀṗ of u_GPM is the same in both coordinates
(BᵀΦ Φ⁻¹ṗ = Bᵀṗ) and is not affected by the metric. W (eq. 121) is
W1 = M_θθ(θ), W2 = M_θθ(θ0), or W3 = diag(sf (1 − |θ̇_i|/θ̇_max)⁻²), sf = trace(M_θθ(θ0))/3,
with |θ̇_i|/θ̇_max capped at ``w3_ratio_max`` so that W3 stays finite (and does not fall again
past the limit, as the printed formula would).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .config import LAWS, REDUNDANCY_LAWS, WEIGHTINGS  # noqa: F401  (defined once, there)
from .dynamics import inertia_sensitivity
from .kinematics import jacobian_terms, null_space, pinv_2x3
from .params import (
    P_B_RTOL,
    P_DT,
    P_PINV_RTOL,
    P_SF,
    P_THDMAX,
    P_W2,
    P_W3_RMAX,
    P_WM,
    P_WMETRIC,
)

LAW_IDS: dict[str, int] = {name: i for i, name in enumerate(LAWS)}
WEIGHTING_IDS: dict[str, int] = {name: i for i, name in enumerate(WEIGHTINGS)}

BASELINE, GPM, MM1, RPA_DE, RW_DE = 0, 1, 2, 3, 4
W1, W2, W3 = 0, 1, 2
assert LAW_IDS == {"baseline": BASELINE, "gpm": GPM, "mm1": MM1, "rpa_de": RPA_DE, "rw_de": RW_DE}
assert WEIGHTING_IDS == {"W1": W1, "W2": W2, "W3": W3}

# layout of the `out` vector of redundancy_law
L_U = 0  # u
L_THDD_P = 1  # θ̈_p (3)
L_THDD = 4  # θ̈ = θ̈_p + S u (3)
L_S = 7  # S (3)
L_B = 10  # B (2)
L_BNORM = 12  # ‖B‖ in the metric of B⁺ (see wrench_metric_dual)
L_SIGMA_MIN = 13  # σ_min(J)
L_SIGMA_MAX = 14  # σ_max(J)
L_U_GPM = 15  # u_GPM, the γ-weighted part shared by every law
N_LAW_OUT = 16


WRENCH_METRIC_IDS: dict[str, int] = {"joint": 0, "modal": 1}


@njit(cache=True, nogil=True, inline="always")
def wrench_metric_dual_terms(metric, m00, m01, m10, m11, B0, B1):
    """:func:`wrench_metric_dual` on scalars: ``metric`` (0 joint, else modal) and M⁻¹ =
    [[m00, m01], [m10, m11]] (the batch kernel vectorises it)."""
    modal = metric != 0.0
    c0 = m00 * B0 + m01 * B1
    c1 = m10 * B0 + m11 * B1
    return (c0 if modal else B0), (c1 if modal else B1)


@njit(cache=True, nogil=True)
def wrench_metric_dual(prm, B0, B1):
    """M⁻¹B for the modal metric, B itself for the joint metric; then B⁺ = (M⁻¹B)ᵀ/(BᵀM⁻¹B)
    and the metric's ‖B‖ = sqrt(BᵀM⁻¹B) (= ‖ΦᵀB‖, the modal control influence)."""
    return wrench_metric_dual_terms(
        prm[P_WMETRIC], prm[P_WM], prm[P_WM + 1], prm[P_WM + 2], prm[P_WM + 3], B0, B1
    )


@njit(cache=True, nogil=True)
def weighting_matrix(prm, w_id, M, thetad, W):
    """W1, W2 or W3 of eq. (121) into W (3x3)."""
    if w_id == W1:
        for i in range(3):
            for j in range(3):
                W[i, j] = M[2 + i, 2 + j]
    elif w_id == W2:
        for i in range(3):
            for j in range(3):
                W[i, j] = prm[P_W2 + 3 * i + j]
    else:
        rmax = prm[P_W3_RMAX]
        for i in range(3):
            for j in range(3):
                W[i, j] = 0.0
            r = min(abs(thetad[i]) / prm[P_THDMAX], rmax)
            W[i, i] = prm[P_SF] / ((1.0 - r) * (1.0 - r))


@njit(cache=True, nogil=True)
def redundancy_law(prm, q, qd, M, h, xdd, gamma, law_id, w_id, out):
    """Evaluate the law at state (q, q̇) with M = M(q), h = h(q, q̇); results into ``out``."""
    theta = q[2:]
    thetad = qd[2:]
    J = np.empty((2, 3))
    Jdqd = np.empty(2)
    jacobian_terms(prm, theta, thetad, J, Jdqd)
    Jp = np.empty((3, 2))
    smax, smin = pinv_2x3(J, prm[P_PINV_RTOL], Jp)
    S = np.empty(3)
    null_space(J, S)
    r0 = xdd[0] - Jdqd[0]
    r1 = xdd[1] - Jdqd[1]
    thdd_p = np.empty(3)
    for i in range(3):
        thdd_p[i] = Jp[i, 0] * r0 + Jp[i, 1] * r1
    # B = M_pθ S and the particular-acceleration load M_pθ θ̈_p
    B0 = 0.0
    B1 = 0.0
    F0 = 0.0
    F1 = 0.0
    mpt2 = 0.0
    for j in range(3):
        B0 += M[0, 2 + j] * S[j]
        B1 += M[1, 2 + j] * S[j]
        F0 += M[0, 2 + j] * thdd_p[j]
        F1 += M[1, 2 + j] * thdd_p[j]
        mpt2 += M[0, 2 + j] ** 2 + M[1, 2 + j] ** 2
    C0, C1 = wrench_metric_dual(prm, B0, B1)
    bb = B0 * C0 + B1 * C1  # BᵀB (joint) or BᵀM⁻¹B (modal)
    beuc = np.sqrt(B0 * B0 + B1 * B1)
    u = 0.0
    u_gpm = 0.0
    if law_id != BASELINE:
        W = np.empty((3, 3))
        weighting_matrix(prm, w_id, M, thetad, W)
        sws = 0.0
        swthd = 0.0
        swthddp = 0.0
        for i in range(3):
            swi = 0.0  # (Sᵀ W)_i
            for k in range(3):
                swi += S[k] * W[k, i]
            sws += swi * S[i]
            swthd += swi * thetad[i]
            swthddp += swi * thdd_p[i]
        btpd = B0 * qd[0] + B1 * qd[1]
        if sws > 0.0:  # S = 0 only where J is singular; there S u = 0 for any u
            u_gpm = gamma / prm[P_DT] * (btpd - swthd) / sws - gamma * swthddp / sws
        u = u_gpm
        if law_id != GPM:
            if law_id == MM1 or law_id == RW_DE:
                F0 += h[0]
                F1 += h[1]
            if law_id == MM1:
                G = np.empty((2, 3))
                inertia_sensitivity(prm, q, qd[:2], G)
                for j in range(3):
                    F0 -= 0.5 * G[0, j] * thetad[j]
                    F1 -= 0.5 * G[1, j] * thetad[j]
            if beuc > prm[P_B_RTOL] * np.sqrt(mpt2) and bb > 0.0:  # bb > 0 guards the division
                u -= (1.0 - gamma) * (C0 * F0 + C1 * F1) / bb
    out[L_U] = u
    for i in range(3):
        out[L_THDD_P + i] = thdd_p[i]
        out[L_THDD + i] = thdd_p[i] + S[i] * u
        out[L_S + i] = S[i]
    out[L_B] = B0
    out[L_B + 1] = B1
    out[L_BNORM] = np.sqrt(bb)
    out[L_SIGMA_MIN] = smin
    out[L_SIGMA_MAX] = smax
    out[L_U_GPM] = u_gpm


def law_id(name: str) -> int:
    """Integer id of a law name, with a clear error for unknown names."""
    try:
        return LAW_IDS[name]
    except KeyError:
        raise ValueError(f"law must be one of {list(LAW_IDS)}, got {name!r}") from None


def wrench_metric_id(name: str) -> int:
    """Integer id of a B⁺ metric name (``joint`` or ``modal``), with a clear error."""
    try:
        return WRENCH_METRIC_IDS[name]
    except KeyError:
        raise ValueError(
            f"wrench_metric must be one of {list(WRENCH_METRIC_IDS)}, got {name!r}"
        ) from None


def weighting_id(name: str) -> int:
    """Integer id of a weighting name, with a clear error for unknown names."""
    try:
        return WEIGHTING_IDS[name]
    except KeyError:
        raise ValueError(f"weighting must be one of {list(WEIGHTING_IDS)}, got {name!r}") from None

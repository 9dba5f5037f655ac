"""The compiled hot path: one env step = n control periods of law + held-acceleration RK4.

A control period at sample k (t_k = k Δt, Δt = ``control_dt``, the sampling time of the
redundancy controller in eqs. 103, 111, 117) evaluates the commanded end-effector acceleration
(eq. 126), the redundancy law (Table III) at the sampled state, holds the resulting θ̈ over Δt
(zero-order hold, §4.1 perfect torque control) and integrates the base (eq. 51) with
``substeps`` RK4 sub-steps. An env step (the supervisor's decision period ``dt = n·control_dt``)
runs n control periods under the same γ (like MuJoCo's frame_skip), then writes the diagnostics
of :mod:`flexbase_env.params` and the observation. :func:`run_episode` loops the same step
inside numba for fixed γ (baseline normalisation, the fixed-weight study), so both paths share
one implementation of the physics.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import observation as O
from .dynamics import (
    base_acceleration,
    base_energy,
    chain_terms,
    integrate,
    joint_positions,
    robot_torque,
    total_energy,
)
from .kinematics import ee_relative, jacobian_terms, null_space, pinv_2x3
from .laws import L_THDD, L_U, N_LAW_OUT, redundancy_law, wrench_metric_dual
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
    P_DM,
    P_DT,
    P_LAW,
    P_NCTRL,
    P_NSUB,
    P_PHI0NOM,
    P_PINV_RTOL,
    P_QNOM,
    P_THDMAX,
    P_TM,
    P_WGT,
    P_X0NOM,
    P_XREL0,
    N,
)
from .trig import sincos

# status codes returned by step / run_episode
OK, SPEED_LIMIT, NON_FINITE, SINGULAR = 0, 1, 2, 3
STATUS_NAMES = {
    OK: "",
    SPEED_LIMIT: "joint_speed_limit",
    NON_FINITE: "non_finite",
    SINGULAR: "singular_jacobian",
}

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
_OBS_CLIP = O.OBS_CLIP


@njit(cache=True, nogil=True, inline="always")
def command_terms(Tm, dm0, dm1, t):
    """:func:`command` on scalars (T_m, d_m, t): (ẍ_cmd,0, ẍ_cmd,1); the batch kernel
    vectorises it."""
    sn = sincos(2.0 * np.pi * t / Tm)[0]
    a = 2.0 * np.pi / (Tm * Tm) * sn if t < Tm else 0.0
    return a * dm0, a * dm1


@njit(cache=True, nogil=True)
def command(prm, t, xdd):
    """Commanded end-effector acceleration in {X0}, eq. (126); zero after T_m."""
    xdd[0], xdd[1] = command_terms(prm[P_TM], prm[P_DM], prm[P_DM + 1], t)


@njit(cache=True, nogil=True, inline="always")
def desired_relative_terms(Tm, x0, x1, dm0, dm1, t):
    """:func:`desired_relative` on scalars (T_m, x_rel(0), d_m, t)."""
    s = min(t / Tm, 1.0)
    f = s - sincos(2.0 * np.pi * s)[0] / (2.0 * np.pi)
    return x0 + f * dm0, x1 + f * dm1


@njit(cache=True, nogil=True)
def desired_relative(prm, t, xd):
    """Desired end-effector position in {X0}: the double integral of eq. (126)."""
    xd[0], xd[1] = desired_relative_terms(
        prm[P_TM], prm[P_XREL0], prm[P_XREL0 + 1], prm[P_DM], prm[P_DM + 1], t
    )


@njit(cache=True, nogil=True)
def _chain(prm, q, qd):
    """M(q), h(q, q̇), g(q) as new arrays."""
    M = np.empty((N, N))
    h = np.empty(N)
    g = np.empty(N)
    chain_terms(prm, q, qd, M, h, g)
    return M, h, g


@njit(cache=True, nogil=True)
def _measure(prm, x, t, diag):
    """Diagnostics of the state x at time t (end of a step): E_f, E_tot, errors, ‖B‖, σ_min."""
    q = x[:N]
    qd = x[N:]
    M, h, g = _chain(prm, q, qd)
    diag[D_EF] = base_energy(prm, q, qd, M)
    diag[D_ETOT] = total_energy(prm, q, qd, M)
    # tracking errors (eq. 123): desired = nominal base + commanded relative path
    xd = np.empty(2)
    desired_relative(prm, t, xd)
    xr = ee_relative(prm, q[2:])
    diag[D_ERR_REL] = np.sqrt((xr[0] - xd[0]) ** 2 + (xr[1] - xd[1]) ** 2)
    s0, c0 = sincos(prm[P_PHI0NOM])
    xdes0 = prm[P_X0NOM] + c0 * xd[0] - s0 * xd[1]
    xdes1 = prm[P_X0NOM + 1] + s0 * xd[0] + c0 * xd[1]
    P = joint_positions(prm, q)
    diag[D_ERR] = np.sqrt((P[N, 0] - xdes0) ** 2 + (P[N, 1] - xdes1) ** 2)
    # controllability and conditioning of the new state
    J = np.empty((2, 3))
    Jdqd = np.empty(2)
    jacobian_terms(prm, q[2:], qd[2:], J, Jdqd)
    S = np.empty(3)
    null_space(J, S)  # zero vector where J is singular, so ‖B‖ = 0 there
    b0 = M[0, 2] * S[0] + M[0, 3] * S[1] + M[0, 4] * S[2]
    b1 = M[1, 2] * S[0] + M[1, 3] * S[1] + M[1, 4] * S[2]
    c0, c1 = wrench_metric_dual(prm, b0, b1)  # ‖B‖ in the metric of B⁺
    diag[D_BNORM] = np.sqrt(b0 * c0 + b1 * c1)
    Jp = np.empty((3, 2))
    _, smin = pinv_2x3(J, prm[P_PINV_RTOL], Jp)
    diag[D_SIGMA] = smin
    xdd = np.empty(2)
    command(prm, t, xdd)
    diag[D_XDD] = xdd[0]
    diag[D_XDD + 1] = xdd[1]


@njit(cache=True, nogil=True)
def _clip(v):
    if not np.isfinite(v):
        return 0.0
    return min(max(v, -_OBS_CLIP), _OBS_CLIP)


@njit(cache=True, nogil=True)
def fill_observation(prm, x, diag, ef_ref, obs):
    """Observation vector (layout in :mod:`flexbase_env.observation`), finite by construction."""
    thdmax = prm[P_THDMAX]
    for i in range(3):
        obs[_OBS_SPEED + i] = _clip(x[N + 2 + i] / thdmax)
        obs[_OBS_THD + i] = _clip(x[N + 2 + i])
        obs[_OBS_TH + i] = _clip(x[2 + i])
    for i in range(2):
        obs[_OBS_P + i] = _clip(x[i] - prm[P_QNOM + i])
        obs[_OBS_PD + i] = _clip(x[N + i])
        obs[_OBS_XDD + i] = _clip(diag[D_XDD + i])
    obs[_OBS_EF] = _clip(diag[D_EF] / ef_ref)
    obs[_OBS_B] = _clip(diag[D_BNORM])
    obs[_OBS_SIG] = _clip(diag[D_SIGMA])
    obs[_OBS_GAM] = _clip(diag[D_GAMMA])


@njit(cache=True, nogil=True)
def reset_diagnostics(prm, x, diag):
    """Diagnostics of the initial state (t = 0)."""
    for i in range(N_DIAG):
        diag[i] = 0.0
    _measure(prm, x, 0.0, diag)


@njit(cache=True, nogil=True)
def _status(x, diag, hard_limit, sigma_tol):
    for i in range(2 * N):
        if not np.isfinite(x[i]):
            return NON_FINITE
    for i in range(N_DIAG):
        if not np.isfinite(diag[i]):
            return NON_FINITE
    for i in range(3):
        if abs(x[N + 2 + i]) > hard_limit:
            return SPEED_LIMIT
    if diag[D_SIGMA] <= sigma_tol:  # "<=": with sigma_tol = 0 an exactly singular J ends too
        return SINGULAR
    return OK


@njit(cache=True, nogil=True)
def control_step(prm, x, k, gamma, hard_limit, sigma_tol, diag):
    """Advance x in place by one control period, from control sample k to k+1, with weight γ;
    fill diag; return a status code."""
    dt = prm[P_DT]
    t = k * dt
    q = x[:N]
    qd = x[N:]
    M, h, g = _chain(prm, q, qd)
    xdd = np.empty(2)
    command(prm, t, xdd)
    lo = np.empty(N_LAW_OUT)
    redundancy_law(prm, q, qd, M, h, xdd, gamma, int(prm[P_LAW]), int(prm[P_WGT]), lo)
    thdd = lo[L_THDD : L_THDD + 3].copy()
    pdd = np.empty(2)
    base_acceleration(prm, q, qd, thdd, M, h, g, pdd)
    tau = np.empty(3)
    robot_torque(M, h, g, pdd, thdd, tau)
    diag[D_U] = lo[L_U]
    diag[D_GAMMA] = gamma
    for i in range(3):
        diag[D_THDD + i] = thdd[i]
        diag[D_TAU + i] = tau[i]
    diag[D_PDD] = pdd[0]
    diag[D_PDD + 1] = pdd[1]
    integrate(prm, x, thdd, dt, int(prm[P_NSUB]))
    _measure(prm, x, (k + 1) * dt, diag)
    return _status(x, diag, hard_limit, sigma_tol)


@njit(cache=True, nogil=True)
def step(prm, x, k, gamma, hard_limit, sigma_tol, diag):
    """Advance x in place from env sample k to k+1 (n = P_NCTRL control periods under the same
    γ); fill diag (the law's outputs of the last control period, the measurements at the end,
    D_TAUSQ and D_THD_PEAK over the n periods); return a status code (stops at the first
    non-OK period)."""
    n = int(prm[P_NCTRL])
    tausq = 0.0
    peak = 0.0
    st = OK
    j = 0
    while j < n:
        st = control_step(prm, x, k * n + j, gamma, hard_limit, sigma_tol, diag)
        j += 1
        tausq += diag[D_TAU] ** 2 + diag[D_TAU + 1] ** 2 + diag[D_TAU + 2] ** 2
        for i in range(3):
            v = abs(x[N + 2 + i])
            peak = v if v > peak else peak
        if st != OK:
            break
    diag[D_TAUSQ] = tausq / max(j, 1)
    diag[D_THD_PEAK] = peak
    return st


@njit(cache=True, nogil=True)
def advance(prm, x, x_prev, diag, diag_prev, k, gamma, hard_limit, sigma_tol, ef_ref, obs):
    """One ``FlexBase-v1`` step: :func:`step` from sample k, then, on a non-finite state, restore
    the last finite state and its readings (keeping what is finite of this step), then the
    observation. x_prev, diag_prev receive the state and diagnostics before the step. Returns
    the status. The single env calls this; :func:`advance_batch` loops it over rows."""
    for i in range(2 * N):
        x_prev[i] = x[i]
    for i in range(N_DIAG):
        diag_prev[i] = diag[i]
    status = step(prm, x, k, gamma, hard_limit, sigma_tol, diag)
    if status == NON_FINITE:
        for i in range(2 * N):
            x[i] = x_prev[i]
        for i in range(D_EF, D_GAMMA):
            diag[i] = diag_prev[i]
        for i in range(N_DIAG):
            if not np.isfinite(diag[i]):
                diag[i] = diag_prev[i]
        diag[D_GAMMA] = gamma
    fill_observation(prm, x, diag, ef_ref, obs)
    return status


@njit(cache=True, nogil=True)
def _advance_row(
    i, prm, x, x_prev, diag, diag_prev, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status
):
    status[i] = OK
    if active[i]:
        status[i] = advance(
            prm[i],
            x[i],
            x_prev[i],
            diag[i],
            diag_prev[i],
            k[i],
            gamma[i],
            hard_limit[i],
            sigma_tol[i],
            ef_ref[i],
            obs[i],
        )
        k[i] += 1


@njit(cache=True, nogil=True)
def advance_batch(
    prm, x, x_prev, diag, diag_prev, k, gamma, hard_limit, sigma_tol, ef_ref, obs, active, status
):
    """:func:`advance` for every env i with ``active[i]`` (rows of the arrays; k[i] += 1);
    status[i] = its status (OK for inactive envs). The scalar reference of the vector env's
    kernel :func:`flexbase_env.batch_kernel.advance_soa` (bit-identical results)."""
    for i in range(x.shape[0]):
        _advance_row(
            i,
            prm,
            x,
            x_prev,
            diag,
            diag_prev,
            k,
            gamma,
            hard_limit,
            sigma_tol,
            ef_ref,
            obs,
            active,
            status,
        )


@njit(cache=True, nogil=True)
def run_episode(prm, x, n_steps, gamma, hard_limit, sigma_tol, hist):
    """Run up to n_steps env steps at fixed γ from x (in place); hist[k] = diagnostics after
    step k.

    Returns (steps run, status of the last step). Stops at the first non-OK status.
    """
    for k in range(n_steps):
        st = step(prm, x, k, gamma, hard_limit, sigma_tol, hist[k])
        if st != OK:
            return k + 1, st
    return n_steps, OK


def episode_params(model, maneuver, env_cfg) -> np.ndarray:
    """The kernel parameter vector of one episode: the model's physical parameters plus the
    maneuver (eq. 126), law, weighting, B⁺ metric, sampling and tolerances of ``env_cfg``."""
    from .laws import law_id, weighting_id, wrench_metric_id
    from .params import P_B_RTOL, P_W3_RMAX, P_WM, P_WMETRIC

    prm = model.prm.copy()
    prm[P_THDMAX] = np.deg2rad(env_cfg.joint_speed_limit_deg_s)
    prm[P_DT] = env_cfg.control_period
    prm[P_NCTRL] = env_cfg.control_periods_per_step
    prm[P_WMETRIC] = wrench_metric_id(env_cfg.wrench_metric)
    if env_cfg.wrench_metric == "modal":
        prm[P_WM : P_WM + 4] = np.linalg.inv(model.modal_mass_matrix(env_cfg.modal_mass)).ravel()
    else:
        prm[P_WM : P_WM + 4] = np.eye(2).ravel()
    prm[P_NSUB] = env_cfg.substeps
    prm[P_LAW] = law_id(env_cfg.law)
    prm[P_WGT] = weighting_id(env_cfg.weighting)
    prm[P_PINV_RTOL] = env_cfg.pinv_rtol
    prm[P_B_RTOL] = env_cfg.b_rtol
    prm[P_W3_RMAX] = env_cfg.w3_ratio_max
    prm[P_DM : P_DM + 2] = maneuver.d_m
    prm[P_TM] = maneuver.T_m
    q0 = model.reference_configuration
    prm[P_XREL0 : P_XREL0 + 2] = model.ee_position_relative(q0[2:])
    origin, phi = model.robot_base_frame(q0)
    prm[P_X0NOM : P_X0NOM + 2] = origin
    prm[P_PHI0NOM] = phi
    return prm

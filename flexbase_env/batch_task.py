"""The task of the batched env, compiled: episode end, reward terms and the ``info`` arrays of
every env in one call per step (:class:`flexbase_env.vector.FlexBaseVectorEnv`).

:func:`step_outputs` performs, row by row, the operations of :meth:`FlexBaseEnv.step` after the
physics (truncation at ``n_steps``, the baseline-subtracted E_f, :class:`flexbase_env.task.Reward`
in the same order), so each row equals the single env's values exactly. Rows outside ``active``
get zeros and no episode end, as ``VectorEnv`` masks the infos of envs that did not step.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .batch_kernel import BLOCK, N_X
from .params import (
    D_BNORM,
    D_EF,
    D_ERR,
    D_SIGMA,
    D_TAU,
    D_TAUSQ,
    D_THD_PEAK,
    D_THDD,
    D_U,
    N_DIAG,
    N,
)
from .task import SPEED_EXCESS_NONFINITE

_JIT = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")

#: the scalar info entries, rows of the ``scalars`` output of :func:`step_outputs`
SCALAR_KEYS: tuple[str, ...] = (
    "t",
    "gamma",
    "u",
    "tau_sq",
    "thetad_peak",
    "base_energy",
    "tracking_error",
    "B_norm",
    "sigma_min_J",
    "reward_energy",
    "reward_speed",
    "reward_termination",
)
#: the 3-vector entries (``vec3[j]`` of shape (n, 3)) and the 5-vector entries (``vec5[j]``)
VEC3_KEYS: tuple[str, ...] = ("theta_dd_cmd", "tau")
VEC5_KEYS: tuple[str, ...] = ("q", "qd")
#: the keys of the step ``info`` (those of the single env), in the order the batch builds them
INFO_KEYS: tuple[str, ...] = (*SCALAR_KEYS, *VEC3_KEYS, *VEC5_KEYS, "termination_reason")
_T, _GAMMA, _U, _TAUSQ, _PEAK, _EF, _ERR, _BNORM, _SIGMA, _RE, _RS, _RT = range(len(SCALAR_KEYS))


@njit(**_JIT)
def step_inputs(actions, done, chosen, next_step, gamma, active, resetting):
    """The envs a batched step advances and their γ: ``resetting`` = ended at the last step and
    ``chosen`` under NextStep autoreset (they reset, ignoring the action), ``active`` = chosen
    and not resetting, γ = the action clipped to [0, 1] (0 where inactive), as the single env
    clips it. Returns the first active env with a non-finite action, else −1."""
    for i in range(actions.shape[0]):
        r = next_step and done[i] and chosen[i]
        resetting[i] = r
        act = chosen[i] and not r
        active[i] = act
        g = actions[i]
        if act and not np.isfinite(g):
            return i
        gamma[i] = min(max(g, 0.0), 1.0) if act else 0.0
    return -1


@njit(**_JIT)
def step_outputs(
    X,
    D,
    k,
    n_steps,
    status,
    active,
    gamma,
    dt,
    thd_limit,
    weights,
    ef_ref,
    subtract,
    ef_base,
    rewards,
    terminated,
    truncated,
    scalars,
    vec3,
    vec5,
):
    """Fill the outputs of one batched step. X, D: state and diagnostics in the blocked
    structure-of-arrays layout (:func:`flexbase_env.batch_kernel.to_soa`); ``weights`` (3 x n:
    w_E, w_θ, w_term), ``scalars`` (len(SCALAR_KEYS) x n), ``vec3`` / ``vec5`` (2 x n x 3 / 5);
    the other arrays have one entry (row) per env. ``k`` is the step count after the step,
    ``status`` the kernel's code, ``ef_base`` the baseline E_f(t) rows used where ``subtract``."""
    n = k.shape[0]
    last = ef_base.shape[1] - 1
    for i in range(n):
        lo = (i // BLOCK) * BLOCK  # env i is column c of the block's (rows, w) matrices
        w = min(lo + BLOCK, n) - lo
        c = i - lo
        x0 = N_X * lo + c  # X[r] of env i is X[x0 + r·w], D[r] is D[d0 + r·w]
        d0 = N_DIAG * lo + c
        if not active[i]:
            rewards[i] = 0.0
            terminated[i] = False
            truncated[i] = False
            for r in range(scalars.shape[0]):
                scalars[r, i] = 0.0
            for j in range(3):
                vec3[0, i, j] = 0.0
                vec3[1, i, j] = 0.0
            for j in range(N):
                vec5[0, i, j] = 0.0
                vec5[1, i, j] = 0.0
            continue
        term = status[i] != 0
        terminated[i] = term
        truncated[i] = (not term) and k[i] >= n_steps[i]
        ef = D[d0 + D_EF * w]
        if subtract[i]:
            ef = ef - ef_base[i, min(max(k[i] - 1, 0), last)]
        ef_norm = ef / ef_ref[i]
        excess = 0.0  # Σ max(0, |θ̇_i|/θ̇_max − 1)², as task.Reward
        for j in range(3):
            r = abs(X[x0 + (N + 2 + j) * w]) / thd_limit[i] - 1.0
            if r > 0.0:
                excess += r * r
        r_e = -weights[0, i] * ef_norm if np.isfinite(ef_norm) else 0.0
        w_s = weights[1, i]
        r_s = -w_s * excess if np.isfinite(excess) else -w_s * SPEED_EXCESS_NONFINITE
        r_t = -weights[2, i] * float(n_steps[i] - k[i] if term else 0)
        rewards[i] = r_e + r_s + r_t
        scalars[_T, i] = k[i] * dt[i]
        scalars[_GAMMA, i] = gamma[i]
        scalars[_U, i] = D[d0 + D_U * w]
        scalars[_TAUSQ, i] = D[d0 + D_TAUSQ * w]
        scalars[_PEAK, i] = D[d0 + D_THD_PEAK * w]
        scalars[_EF, i] = D[d0 + D_EF * w]
        scalars[_ERR, i] = D[d0 + D_ERR * w]
        scalars[_BNORM, i] = D[d0 + D_BNORM * w]
        scalars[_SIGMA, i] = D[d0 + D_SIGMA * w]
        scalars[_RE, i] = r_e
        scalars[_RS, i] = r_s
        scalars[_RT, i] = r_t
        for j in range(3):
            vec3[0, i, j] = D[d0 + (D_THDD + j) * w]
            vec3[1, i, j] = D[d0 + (D_TAU + j) * w]
        for j in range(N):
            vec5[0, i, j] = X[x0 + j * w]
            vec5[1, i, j] = X[x0 + (N + j) * w]

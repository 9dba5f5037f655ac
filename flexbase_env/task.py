"""The task on top of the physics: the default reward (termination lives in the step kernel's
status codes, see :data:`flexbase_env.simulator.STATUS_NAMES`)."""

from __future__ import annotations

import math

import numpy as np

from .config import RewardConfig


class Reward:
    """r = −w_E e_f − w_θ Σ_i max(0, |θ̇_i|/θ̇_max − 1)² − w_term · n_remaining.

    e_f is the base energy E_f normalised by the baseline's time-mean; n_remaining the steps the
    episode would still have run when it ends by instability (0 otherwise).
    """

    def __init__(self, cfg: RewardConfig) -> None:
        self.w_e = cfg.energy_weight
        self.w_s = cfg.speed_weight
        self.w_t = cfg.termination_weight

    def __call__(
        self, ef_norm: float, thetad, limit: float, n_remaining: int
    ) -> tuple[float, float, float]:
        excess = 0.0
        for w in thetad:
            r = abs(w) / limit - 1.0
            if r > 0.0:
                excess += r * r
        r_e = -self.w_e * ef_norm if math.isfinite(ef_norm) else 0.0
        r_s = -self.w_s * excess if math.isfinite(excess) else -self.w_s * 1e6
        r_t = -self.w_t * float(n_remaining)
        return float(r_e), float(r_s), r_t


def reward_terms(
    ef_norm: np.ndarray,
    thetad: np.ndarray,
    limit: np.ndarray,
    n_remaining: np.ndarray,
    w_e: np.ndarray,
    w_s: np.ndarray,
    w_t: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:class:`Reward` for a batch (one row per env; weights and limit per env): the same
    operations in the same order, so each row equals the single env's terms exactly."""
    with np.errstate(invalid="ignore", over="ignore"):
        r = np.abs(thetad) / limit[:, None] - 1.0
        sq = np.where(r > 0.0, r * r, 0.0)
        excess = sq[:, 0] + sq[:, 1] + sq[:, 2]
        r_e = np.where(np.isfinite(ef_norm), -w_e * ef_norm, 0.0)
        r_s = np.where(np.isfinite(excess), -w_s * excess, -w_s * 1e6)
    r_t = -w_t * n_remaining.astype(np.float64)
    return r_e, r_s, r_t

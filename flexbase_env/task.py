"""The task on top of the physics: the default reward (termination lives in the step kernel's
status codes, see :data:`flexbase_env.simulator.STATUS_NAMES`)."""

from __future__ import annotations

import math

from .config import RewardConfig

#: the speed excess a non-finite joint speed counts as
SPEED_EXCESS_NONFINITE = 1e6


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
        r_s = -self.w_s * excess if math.isfinite(excess) else -self.w_s * SPEED_EXCESS_NONFINITE
        r_t = -self.w_t * float(n_remaining)
        return float(r_e), float(r_s), r_t

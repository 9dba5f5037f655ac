"""Fuzzy logic supervisor of the thesis, §7.2–7.3 (eqs. 144–150, Table V).

Membership function (eq. 144 in a corrected form: as printed it does not give μ(0) = 0, which
the text requires; this form meets every property the text states), r = x / x*::

    μ(r) = (exp(b²/(1−r)²) − exp(b²)) / (exp(b²/(1−d)²) − exp(b²))

so μ(0) = 0, μ(d) = 1 and μ → ∞ as r → 1. Rules (§7.3):

* R1 "a joint speed is near its limit → reduce joint speeds": μ(R1) = max_i μ(|θ̇_i| / θ̇_max)
  (fuzzy OR, eq. 146);
* R2 "the base is vibrating → damp it": μ(R2) = 1 if ṗᵀṗ ≠ 0 else 0 (eq. 150).

Centre-of-gravity defuzzification (eqs. 147–149) with u_1 = u_SRM, u_2 = u_CBM gives
γ = μ(R1) / (μ(R1) + μ(R2)).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flexbase_env.observation import PD, THETAD

from .base import Supervisor, as_batch

#: Table V of the thesis: (rate factor b, truth factor d).
CASES: dict[str, tuple[float, float]] = {
    "case1": (0.15, 0.75),
    "case2": (0.15, 0.80),
    "case3": (0.15, 0.85),
    "case4": (0.20, 0.85),
}
#: Joint-speed limits studied in the thesis (°/s); 135 is the one of its representative plots.
SPEED_LIMITS_DEG_S: tuple[float, ...] = (145.0, 135.0, 90.0, 45.0)
DEFAULT_SPEED_LIMIT_DEG_S = 135.0

#: Saturation value of μ: returned at and beyond the limit (r ≥ 1) and wherever the exact
#: value would exceed it. Finite, so μ(R1) + μ(R2) never overflows and γ → 1 (exactly 1.0
#: in float64 since MU_MAX + 1 == MU_MAX).
MU_MAX = 1e300
_LOG_MU_MAX = math.log(MU_MAX)


def _check_bd(b: float, d: float) -> tuple[float, float]:
    b, d = float(b), float(d)
    if not (math.isfinite(b) and b > 0.0):
        raise ValueError(f"b (rate factor) must be finite and > 0; got {b!r}")
    if not (math.isfinite(d) and 0.0 < d < 1.0):
        raise ValueError(f"d (truth factor) must be finite and in (0, 1); got {d!r}")
    return b, d


def _log_expm1(x: np.ndarray) -> np.ndarray:
    """log(exp(x) − 1) for x ≥ 0 without overflow: −inf at 0, x itself for x ≥ 50
    (the neglected log1p(−e^−x) < 2e-22 is below float64 resolution there)."""
    x = np.asarray(x, dtype=np.float64)
    out = x.copy()
    mid = (x > 0.0) & (x < 50.0)
    out[mid] = np.log(np.expm1(x[mid]))
    out[x <= 0.0] = -np.inf
    return out


def log_membership(r: np.ndarray | float, b: float, d: float) -> np.ndarray:
    """log μ(r) of eq. 144 (corrected); −inf at r = 0, +inf for r ≥ 1 and NaN r.

    Uses μ = expm1(b²·(1/(1−r)² − 1)) / expm1(b²·(1/(1−d)² − 1)) (the common factor exp(b²)
    cancels), with 1/(1−r)² − 1 = r(2−r)/(1−r)² for accuracy at small r.
    """
    b, d = _check_bd(b, d)
    r = np.asarray(r, dtype=np.float64)
    if np.any(r < 0):
        raise ValueError("r = x/x* must be >= 0 (use |x|)")
    inside = r < 1.0  # False for r >= 1 and NaN
    ri = np.where(inside, r, 0.0)
    with np.errstate(under="ignore"):
        arg = b * b * ri * (2.0 - ri) / (1.0 - ri) ** 2
    arg_d = b * b * d * (2.0 - d) / (1.0 - d) ** 2
    return np.where(inside, _log_expm1(arg) - math.log(math.expm1(arg_d)), np.inf)


def membership(r: np.ndarray | float, b: float, d: float) -> np.ndarray:
    """μ(r) of eq. 144 (corrected form), vectorised; finite for every r ≥ 0.

    μ(0) = 0, μ(d) = 1, strictly increasing on [0, 1) until it reaches :data:`MU_MAX`
    (for b = 0.15 at r ≈ 0.994). For r ≥ 1 (speed at/over the limit) and NaN r it returns
    ``MU_MAX``: the formula itself would decrease again past the pole at r = 1, which would
    wrongly make an over-limit speed less important.
    """
    log_mu = log_membership(r, b, d)
    with np.errstate(under="ignore"):  # μ below ~1e-308 is 0 for every purpose here
        mu = np.exp(np.minimum(log_mu, _LOG_MU_MAX))
    return np.where(log_mu >= _LOG_MU_MAX, MU_MAX, mu)


class FuzzySupervisor(Supervisor):
    """Two-rule fuzzy supervisor of §7.3: γ = μ(R1) / (μ(R1) + μ(R2)) (eqs. 147–150).

    Args:
        b: rate factor (> 0). d: truth factor in (0, 1).
        speed_limit_deg_s: joint-speed limit x* = θ̇_max in °/s (> 0); θ̇ in the observation
            is in rad/s and is compared with ``radians(speed_limit_deg_s)``.
        idle_gamma: γ when both rules have zero strength (all joint speeds 0 and ṗ = 0).
            Eq. 147 is 0/0 there; at rest there is nothing to damp, so the choice does not
            change the motion of that step. Default 1 (robot stabilisation: the stable side).
    """

    def __init__(
        self,
        b: float,
        d: float,
        speed_limit_deg_s: float = DEFAULT_SPEED_LIMIT_DEG_S,
        idle_gamma: float = 1.0,
    ) -> None:
        self.b, self.d = _check_bd(b, d)
        lim = float(speed_limit_deg_s)
        if not (math.isfinite(lim) and lim > 0.0):
            raise ValueError(f"speed_limit_deg_s must be finite and > 0; got {speed_limit_deg_s!r}")
        idle = float(idle_gamma)
        if not (math.isfinite(idle) and 0.0 <= idle <= 1.0):
            raise ValueError(f"idle_gamma must be finite and in [0, 1]; got {idle_gamma!r}")
        self.speed_limit_deg_s = lim
        self.speed_limit_rad_s = math.radians(lim)
        self.idle_gamma = idle
        self.case: str | None = None
        self.last_rule_strengths: dict[str, np.ndarray] | None = None

    @classmethod
    def from_case(
        cls,
        case: str,
        speed_limit_deg_s: float = DEFAULT_SPEED_LIMIT_DEG_S,
        idle_gamma: float = 1.0,
    ) -> FuzzySupervisor:
        """Supervisor with (b, d) of Table V, ``case`` in ``{"case1", ..., "case4"}``."""
        if case not in CASES:
            raise ValueError(f"case must be one of {sorted(CASES)}; got {case!r}")
        sup = cls(*CASES[case], speed_limit_deg_s=speed_limit_deg_s, idle_gamma=idle_gamma)
        sup.case = case
        return sup

    def rule_strengths(self, observation: np.ndarray) -> dict[str, np.ndarray]:
        """μ(R1) (eq. 146) and μ(R2) (eq. 150) per env, each of shape ``(n_envs,)``."""
        obs, _ = as_batch(observation)
        r = np.abs(obs[:, THETAD]) / self.speed_limit_rad_s
        r1 = membership(r, self.b, self.d).max(axis=1)
        pd = obs[:, PD]
        with np.errstate(over="ignore", invalid="ignore"):
            moving = np.einsum("ij,ij->i", pd, pd)
        r2 = np.where(moving != 0.0, 1.0, 0.0)  # NaN ṗ counts as moving
        return {"R1": r1, "R2": r2}

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        s = self.rule_strengths(obs)
        self.last_rule_strengths = s
        total = s["R1"] + s["R2"]
        with np.errstate(invalid="ignore", divide="ignore"):
            g = s["R1"] / total
        return np.where(total > 0.0, g, self.idle_gamma)

    def __repr__(self) -> str:
        return (
            f"FuzzySupervisor(b={self.b}, d={self.d}, speed_limit_deg_s={self.speed_limit_deg_s}, "
            f"idle_gamma={self.idle_gamma})"
        )

    def describe(self) -> dict[str, Any]:
        """Parameters as a plain dict (for logs / results tables)."""
        return {
            "type": "fuzzy",
            "case": self.case,
            "b": self.b,
            "d": self.d,
            "speed_limit_deg_s": self.speed_limit_deg_s,
            "idle_gamma": self.idle_gamma,
        }

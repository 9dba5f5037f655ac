"""Log-scale map between a policy action a ∈ [−1, 1] and the weight γ ∈ [γ_min, 1].

γ = γ_min ** ((1 − a) / 2): a = 1 → γ = 1, a = −1 → γ = γ_min, a = 0 → γ = sqrt(γ_min).
The thesis' fixed weights span 1e-5 … 1 (§6), so a log scale gives each decade of γ the same
share of the action range. Used by training (``train``) and by ``PPOSupervisor``.
"""

from __future__ import annotations

import math

import numpy as np

GAMMA_MIN = 1e-5
#: names of the action → γ maps of PPOSupervisor (``gamma_mapping``)
GAMMA_MAPPINGS = ("log", "linear", "identity")


def _check_gamma_min(gamma_min: float) -> float:
    g = float(gamma_min)
    if not (math.isfinite(g) and 0.0 < g < 1.0):
        raise ValueError(f"gamma_min must be finite and in (0, 1); got {gamma_min!r}")
    return g


def action_to_gamma(a: np.ndarray | float, gamma_min: float = GAMMA_MIN) -> np.ndarray:
    """γ = γ_min ** ((1 − a)/2) with a clipped to [−1, 1] first (NaN a → γ = 1)."""
    gmin = _check_gamma_min(gamma_min)
    a = np.asarray(a, dtype=np.float64)
    a = np.clip(np.where(np.isnan(a), 1.0, a), -1.0, 1.0)
    return np.exp(0.5 * (1.0 - a) * math.log(gmin))


def gamma_to_action(g: np.ndarray | float, gamma_min: float = GAMMA_MIN) -> np.ndarray:
    """Inverse of :func:`action_to_gamma`: a = 1 − 2 ln γ / ln γ_min, γ clipped to [γ_min, 1]."""
    gmin = _check_gamma_min(gamma_min)
    g = np.clip(np.asarray(g, dtype=np.float64), gmin, 1.0)
    return 1.0 - 2.0 * np.log(g) / math.log(gmin)

"""Log-scale map between a policy action a ∈ [−1, 1] and the weight γ ∈ [γ_min, 1].

γ = γ_min ** ((1 − a) / 2): a = 1 → γ = 1, a = −1 → γ = γ_min, a = 0 → γ = sqrt(γ_min).
The thesis' fixed weights span 1e-5 … 1 (§6), so a log scale gives each decade of γ the same
share of the action range. Used by training (``train``) and by ``PPOSupervisor``.

With a centre γ_c the map is log-linear on each half instead, through (−1, γ_min), (0, γ_c) and
(1, 1): ln γ = ln γ_c − a (ln γ_min − ln γ_c) for a ≤ 0, (1 − a) ln γ_c for a ≥ 0. A Gaussian
policy starts with mean a = 0, so γ_c is the γ an untrained policy plays: a stable one (e.g.
0.5) keeps early episodes alive (README "Train your own agent"). γ_c = sqrt(γ_min) is the
plain map.
"""

from __future__ import annotations

import math

import numpy as np

GAMMA_MIN = 1e-5
#: recommended centre for training from scratch: stable for every law on T and Y (README table)
SAFE_GAMMA_CENTER = 0.5
#: names of the action → γ maps of PPOSupervisor (``gamma_mapping``)
GAMMA_MAPPINGS = ("log", "linear", "identity")


def _check_gamma_min(gamma_min: float) -> float:
    g = float(gamma_min)
    if not (math.isfinite(g) and 0.0 < g < 1.0):
        raise ValueError(f"gamma_min must be finite and in (0, 1); got {gamma_min!r}")
    return g


def _check_center(gamma_center: float | None, gmin: float) -> float | None:
    if gamma_center is None:
        return None
    c = float(gamma_center)
    if not (math.isfinite(c) and gmin < c < 1.0):
        raise ValueError(
            f"gamma_center must be finite and in (gamma_min, 1) = ({gmin}, 1); got {gamma_center!r}"
        )
    return c


def action_to_gamma(
    a: np.ndarray | float, gamma_min: float = GAMMA_MIN, gamma_center: float | None = None
) -> np.ndarray:
    """γ = γ_min ** ((1 − a)/2) (or the centred map, module docstring) with a clipped to
    [−1, 1] first (NaN a → γ = 1)."""
    gmin = _check_gamma_min(gamma_min)
    c = _check_center(gamma_center, gmin)
    a = np.asarray(a, dtype=np.float64)
    a = np.clip(np.where(np.isnan(a), 1.0, a), -1.0, 1.0)
    if c is None:
        return np.exp(0.5 * (1.0 - a) * math.log(gmin))
    lc, lm = math.log(c), math.log(gmin)
    return np.exp(np.where(a <= 0.0, lc - a * (lm - lc), (1.0 - a) * lc))


def gamma_to_action(
    g: np.ndarray | float, gamma_min: float = GAMMA_MIN, gamma_center: float | None = None
) -> np.ndarray:
    """Inverse of :func:`action_to_gamma`: a = 1 − 2 ln γ / ln γ_min (or the centred map's
    inverse), γ clipped to [γ_min, 1]."""
    gmin = _check_gamma_min(gamma_min)
    c = _check_center(gamma_center, gmin)
    g = np.clip(np.asarray(g, dtype=np.float64), gmin, 1.0)
    if c is None:
        return 1.0 - 2.0 * np.log(g) / math.log(gmin)
    lg, lc, lm = np.log(g), math.log(c), math.log(gmin)
    return np.where(g <= c, (lc - lg) / (lm - lc), 1.0 - lg / lc)

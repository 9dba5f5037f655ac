"""Fixed-weight supervisor: the constant γ of the thesis' Chapter 6 study."""

from __future__ import annotations

import math

import numpy as np

from .base import Supervisor


class FixedGamma(Supervisor):
    """Always return the same γ ∈ [0, 1] (eq. 149 with a constant weight)."""

    def __init__(self, gamma: float) -> None:
        try:
            if isinstance(gamma, bool):
                raise TypeError
            g = float(gamma)  # numeric strings accepted (YAML 1.1 reads "1e-5" as a string)
        except (TypeError, ValueError):
            raise ValueError(f"gamma must be a finite number in [0, 1]; got {gamma!r}") from None
        if not math.isfinite(g) or not 0.0 <= g <= 1.0:
            raise ValueError(f"gamma must be a finite number in [0, 1]; got {gamma!r}")
        self.gamma = g

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        return np.full(obs.shape[0], self.gamma)

    def __repr__(self) -> str:
        return f"FixedGamma(gamma={self.gamma!r})"

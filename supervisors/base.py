"""Abstract supervisor: maps an observation of ``FlexBase-v0`` to the weight γ ∈ [0, 1].

γ weights the two redundancy controls of the composite law (thesis eq. 149):
``u = γ u_SRM + (1 − γ) u_CBM``. Supervisors expose the stable-baselines3 policy interface
(``predict``) so that ``stable_baselines3.common.evaluation.evaluate_policy`` accepts them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from flexbase_env.observation import OBS_DIM

#: γ used in place of a non-finite value (NaN): full robot stabilisation is the safe choice.
SAFE_GAMMA = 1.0


def as_batch(observation: np.ndarray) -> tuple[np.ndarray, bool]:
    """Validate an observation and return it as a float64 batch ``(n_envs, OBS_DIM)``
    plus whether it was a single observation."""
    obs = np.asarray(observation, dtype=np.float64)
    single = obs.ndim == 1
    if not ((single and obs.shape == (OBS_DIM,)) or (obs.ndim == 2 and obs.shape[1] == OBS_DIM)):
        raise ValueError(
            f"observation must have shape ({OBS_DIM},) or (n_envs, {OBS_DIM}); got {obs.shape}"
        )
    return (obs.reshape(1, OBS_DIM) if single else obs), single


class Supervisor(ABC):
    """Base class of all γ supervisors (SB3 ``PolicyPredictor`` protocol).

    Subclasses implement :meth:`_gamma` on a batch ``(n_envs, OBS_DIM)`` of float64
    observations. Stateful subclasses override :meth:`_reset_envs`, which ``predict`` calls
    with the indices of the envs whose ``episode_start`` is True.
    """

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return ``(gamma, state)``: shape ``(1,)`` for one observation of shape
        ``(OBS_DIM,)``, ``(n_envs, 1)`` for a batch ``(n_envs, OBS_DIM)``; float32 in [0, 1].

        ``deterministic`` is accepted for SB3 compatibility; all supervisors here are
        deterministic. ``state`` is passed through unchanged.
        """
        batch, single = as_batch(observation)
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.size == 1 and batch.shape[0] > 1:
                starts = np.repeat(starts, batch.shape[0])
            if starts.shape != (batch.shape[0],):
                raise ValueError(
                    f"episode_start must have shape ({batch.shape[0]},); got {np.shape(episode_start)}"
                )
            if starts.any():
                self._reset_envs(np.flatnonzero(starts))
        gamma = np.asarray(self._gamma(batch), dtype=np.float64).reshape(batch.shape[0])
        gamma = np.clip(np.where(np.isnan(gamma), SAFE_GAMMA, gamma), 0.0, 1.0)
        with np.errstate(under="ignore"):  # γ < 1e-45 becomes 0 in float32
            out = gamma.astype(np.float32).reshape(-1, 1)
        return (out[0] if single else out), state

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """Shorthand for ``predict(observation)[0]``."""
        return self.predict(observation)[0]

    def reset(self) -> None:  # noqa: B027 (an optional hook: a no-op unless a supervisor has state)
        """Forget all per-env state (no-op for stateless supervisors)."""

    def _reset_envs(self, indices: np.ndarray) -> None:  # noqa: B027 (optional hook, as reset)
        """Reset the state of the envs ``indices`` (no-op for stateless supervisors)."""

    @abstractmethod
    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        """γ for a batch ``obs`` of shape ``(n_envs, OBS_DIM)`` → shape ``(n_envs,)``."""

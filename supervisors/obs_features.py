"""Extra observation features of a learned supervisor, computed from the env's observation
(the same code in training, :class:`flexbase.train.wrappers.ObsFeatures`, and at run time,
:class:`flexbase.supervisors.ppo.PPOSupervisor`), appended after the :data:`OBS_DIM` entries.

``intensity`` (6 entries): how hard the maneuver drives the robot, on a log scale so that
maneuvers whose base energy differs by orders of magnitude stay apart after the observation's
normalisation — log10 of ‖ẍ_cmd‖ (m/s², eq. 126), ‖θ̇‖ (rad/s) and ‖ṗ‖ (rad/s) now, and the
running maximum of each since the episode start. Only measured, past quantities: nothing about
the future of the maneuver (the operator assumption, §4.2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from flexbase_env.config import ConfigError
from flexbase_env.observation import OBS_DIM, PD, THETAD, XDD_CMD

#: the feature sets (name → number of entries)
OBS_FEATURES: dict[str, int] = {"intensity": 6}
#: floors of the logs (m/s², rad/s, rad/s): below any value that matters for γ
INTENSITY_FLOORS = np.array([1e-4, 1e-4, 1e-7])


def check_obs_features(path: str, v: object) -> list[str]:
    """A list of distinct names of :data:`OBS_FEATURES` (ConfigError naming ``path``)."""
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence):
        raise ConfigError(f"{path}: expected a list of names in {list(OBS_FEATURES)}, got {v!r}")
    out = []
    for i, name in enumerate(v):
        if name not in OBS_FEATURES:
            raise ConfigError(
                f"{path}[{i}]: unknown feature {name!r}; allowed: {list(OBS_FEATURES)}"
            )
        if name in out:
            raise ConfigError(f"{path}[{i}]: feature {name!r} given twice")
        out.append(str(name))
    return out


def feature_dim(features: Sequence[str]) -> int:
    """The observation length with ``features`` appended."""
    return OBS_DIM + sum(OBS_FEATURES[f] for f in features)


class ObsFeatureState:
    """The features of a batch of ``n`` envs; :meth:`reset` at each env's episode start (the
    running maxima start from the first observation of the episode)."""

    def __init__(self, features: Sequence[str], n: int = 1) -> None:
        self.features = check_obs_features("obs_features", features)
        self._max = np.full((n, 3), -np.inf)

    def reset(self, indices: np.ndarray | None = None, n: int | None = None) -> None:
        """Forget the maxima of ``indices`` (all envs if None; ``n`` resizes the batch)."""
        if n is not None and n != self._max.shape[0]:
            self._max = np.full((n, 3), -np.inf)
        elif indices is None:
            self._max[:] = -np.inf
        else:
            self._max[np.asarray(indices, dtype=int)] = -np.inf

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` (n, OBS_DIM) → (n, feature_dim) float64, updating the running maxima."""
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] != OBS_DIM:
            raise ValueError(f"observation batch must have shape (n, {OBS_DIM}); got {obs.shape}")
        if obs.shape[0] != self._max.shape[0]:
            self.reset(n=obs.shape[0])
        parts = [obs]
        if "intensity" in self.features:
            now = np.stack(
                [
                    np.linalg.norm(obs[:, XDD_CMD], axis=1),
                    np.linalg.norm(obs[:, THETAD], axis=1),
                    np.linalg.norm(obs[:, PD], axis=1),
                ],
                axis=1,
            )
            logs = np.log10(now + INTENSITY_FLOORS)
            self._max = np.maximum(self._max, logs)
            parts += [logs, self._max.copy()]
        return np.concatenate(parts, axis=1)

"""Wrappers used for training: the log-scale action → γ map and the maneuver mix / cycle."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from flexbase.supervisors.gamma_map import GAMMA_MIN, action_to_gamma
from flexbase.supervisors.obs_features import ObsFeatureState, feature_dim
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnvWrapper

from flexbase_env.config import ConfigError, number

#: second entropy word of the mix rng, so it is never the env's own ``default_rng(seed)``
MIX_SEED_TAG = 0x4D4958  # "MIX"
MANEUVER_NAMES = ("T", "Y", "random")


def check_maneuver_mix(path: str, mix: Any) -> dict[str, float]:
    """A maneuver mix: a non-empty mapping of :data:`MANEUVER_NAMES` to probabilities >= 0,
    not all zero (ConfigError naming ``path`` otherwise). Used by the training config and by
    :class:`ManeuverMix`."""
    if not isinstance(mix, Mapping) or not mix:
        raise ConfigError(
            f"{path}: expected a non-empty mapping of {list(MANEUVER_NAMES)} to "
            f"probabilities, got {mix!r}"
        )
    out = {}
    for k, p in mix.items():
        if k not in MANEUVER_NAMES:
            raise ConfigError(
                f"{path}: unknown maneuver {k!r}; allowed keys are {list(MANEUVER_NAMES)}"
            )
        out[k] = number(f"{path}.{k}", p, 0.0)
    if sum(out.values()) <= 0:
        raise ConfigError(f"{path}: probabilities must not all be zero, got {dict(mix)!r}")
    return out


class LogGammaAction(gym.ActionWrapper):
    """The policy acts in a ∈ [−1, 1]; the env receives γ = γ_min ** ((1 − a)/2)
    (:func:`flexbase.supervisors.gamma_map.action_to_gamma`; a = −1 → γ_min, a = 1 → 1). With
    ``gamma_center`` the map is log-linear through (−1, γ_min), (0, γ_c), (1, 1): an untrained
    Gaussian policy (mean a = 0) then plays γ_c. ``gamma_center=SAFE_GAMMA_CENTER`` is the
    recommended setting for training from scratch (README "Train your own agent")."""

    def __init__(
        self, env: gym.Env, gamma_min: float = GAMMA_MIN, gamma_center: float | None = None
    ) -> None:
        super().__init__(env)
        action_to_gamma(0.0, gamma_min, gamma_center)  # validates gamma_min and gamma_center
        self.gamma_min = float(gamma_min)
        self.gamma_center = None if gamma_center is None else float(gamma_center)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def action(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        return action_to_gamma(a, self.gamma_min, self.gamma_center).astype(np.float32)


class LogGammaVecAction(VecEnvWrapper):
    """:class:`LogGammaAction` for an SB3 ``VecEnv`` (the batched env): the policy acts in
    a ∈ [−1, 1] per env, the envs receive γ = γ_min ** ((1 − a)/2)."""

    def __init__(self, venv, gamma_min: float = GAMMA_MIN) -> None:
        action_to_gamma(0.0, gamma_min)  # validates gamma_min
        self.gamma_min = float(gamma_min)
        super().__init__(venv, action_space=spaces.Box(-1.0, 1.0, (1,), np.float32))

    def step_async(self, actions) -> None:
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        self.venv.step_async(action_to_gamma(a, self.gamma_min).reshape(-1, 1))

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        return self.venv.step_wait()


def mix_allocation(mix: Mapping[str, float], n_envs: int) -> list[str]:
    """The maneuver of each of ``n_envs`` batched envs for a maneuver mix: counts proportional
    to the probabilities (largest remainders), every maneuver with p > 0 at least once when
    n_envs allows. The batched env keeps an env's maneuver spec over its episodes."""
    checked = check_maneuver_mix("maneuver_mix", mix)
    names = [k for k, p in checked.items() if p > 0]
    probs = np.array([checked[k] for k in names]) / sum(checked[k] for k in names)
    raw = probs * n_envs
    counts = np.floor(raw).astype(int)
    if n_envs >= len(names):
        counts = np.maximum(counts, 1)
    while counts.sum() > n_envs:
        counts[int(np.argmax(counts))] -= 1
    while counts.sum() < n_envs:
        counts[int(np.argmax(raw - counts))] += 1
    return [n for n, c in zip(names, counts, strict=True) for _ in range(c)]


class ManeuverMix(gym.Wrapper):
    """At every reset, pick the episode's maneuver from ``mix`` (name → probability, names in
    ``"T"``, ``"Y"``, ``"random"``) with the wrapper's own rng and pass it to the env as
    ``reset(options={"maneuver": name})``. ``"random"`` maneuvers are drawn by the env's
    ``np_random`` (seeded at the first ``reset(seed=...)``).

    The rng is ``default_rng([seed, MIX_SEED_TAG])`` from the constructor's ``seed``, and is
    re-seeded the same way whenever ``reset`` gets a seed. An explicit
    ``options={"maneuver": ...}`` passed to ``reset`` wins over the mix. The last choice is in
    ``info["maneuver_choice"]``.
    """

    def __init__(self, env: gym.Env, mix: Mapping[str, float], seed: int | None = None) -> None:
        super().__init__(env)
        checked = check_maneuver_mix("mix", mix)
        names, probs = list(checked), list(checked.values())
        total = sum(probs)
        self.names = tuple(names)
        self.probs = np.asarray(probs) / total
        self._rng = self._make_rng(seed)
        self.last_choice: str | None = None

    @staticmethod
    def _make_rng(seed: int | None) -> np.random.Generator:
        return np.random.default_rng(None if seed is None else [int(seed), MIX_SEED_TAG])

    def choose(self) -> str:
        return self.names[int(self._rng.choice(len(self.names), p=self.probs))]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = self._make_rng(seed)
        opts = dict(options or {})
        if "maneuver" not in opts:
            opts["maneuver"] = self.choose()
        self.last_choice = opts["maneuver"] if isinstance(opts["maneuver"], str) else "custom"
        obs, info = self.env.reset(seed=seed, options=opts)
        info["maneuver_choice"] = self.last_choice
        return obs, info


class ManeuverCycle(gym.Wrapper):
    """Cycle through a fixed list of maneuvers (names, mappings or ``ManeuverConfig``), one per
    reset: the validation set of EvalCallback. Over any ``len(maneuvers)`` consecutive episodes
    every maneuver is run exactly once, whatever the starting point."""

    def __init__(self, env: gym.Env, maneuvers: Sequence[Any]) -> None:
        super().__init__(env)
        if not maneuvers:
            raise ValueError("maneuvers: expected a non-empty list")
        self.maneuvers = list(maneuvers)
        self._i = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        opts = dict(options or {})
        if "maneuver" not in opts:
            opts["maneuver"] = self.maneuvers[self._i % len(self.maneuvers)]
            self._i += 1
        return self.env.reset(seed=seed, options=opts)


class ObsFeatures(gym.Wrapper):
    """Append the observation features ``features`` (:mod:`flexbase.supervisors.obs_features`)
    to every observation, as :class:`~flexbase.supervisors.ppo.PPOSupervisor` does at run time
    (the running maxima restart at every reset)."""

    def __init__(self, env: gym.Env, features: Sequence[str]) -> None:
        super().__init__(env)
        self._state = ObsFeatureState(features, 1)
        n = feature_dim(self._state.features)
        low = np.full(n, -np.inf, np.float32)
        high = np.full(n, np.inf, np.float32)
        base = env.observation_space
        low[: base.shape[0]], high[: base.shape[0]] = base.low, base.high
        self.observation_space = spaces.Box(low, high, (n,), np.float32)

    def _augment(self, obs) -> np.ndarray:
        return self._state(np.asarray(obs)[None, :])[0].astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._state.reset()
        return self._augment(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._augment(obs), reward, terminated, truncated, info

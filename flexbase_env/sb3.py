"""Stable-Baselines3 ``VecEnv`` over the batched :class:`~flexbase_env.vector.FlexBaseVectorEnv`,
so that SB3 algorithms (and ``VecNormalize``, ``VecMonitor``) train on one kernel call per step::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from flexbase_env.sb3 import FlexBaseSB3VecEnv

    venv = VecNormalize(VecMonitor(FlexBaseSB3VecEnv(64, maneuver="random")))
    PPO("MlpPolicy", venv).learn(100_000)

SB3's conventions: an env that ends is reset in the same step (the returned observation is the
new episode's), its last observation is ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` tells a truncation from a termination.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from .vector import FlexBaseVectorEnv


class FlexBaseSB3VecEnv(VecEnv):
    """``num_envs`` FlexBase envs as an SB3 ``VecEnv``; keyword arguments as for
    :class:`~flexbase_env.vector.FlexBaseVectorEnv` (lists give one value per env)."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        if "autoreset_mode" in kwargs:
            raise ValueError(
                "autoreset_mode: FlexBaseSB3VecEnv always resets in the same step "
                "(SB3's convention)"
            )
        self.venv = FlexBaseVectorEnv(num_envs, autoreset_mode="SameStep", **kwargs)
        super().__init__(
            num_envs, self.venv.single_observation_space, self.venv.single_action_space
        )
        self.render_mode = self.venv.render_mode
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options if any(self._options) else None
        if options is not None:  # per-env options -> lists of the batched env
            keys = {k for o in options for k in o}
            options = {k: [o.get(k) for o in options] for k in keys}
        obs, _ = self.venv.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs, 1)

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """The frame of env 0 only (the batched env renders env 0)."""
        return [self.venv.render()] + [None] * (self.num_envs - 1)

    # the sub-envs' attributes (episode set-up objects of the batched env)
    def _targets(self, indices: VecEnvIndices) -> list:
        return [self.venv.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        if method_name in ("step", "reset"):
            raise ValueError(
                f"env_method: {method_name!r} would bypass the batched state; "
                "call the VecEnv's own step/reset"
            )
        return [
            getattr(env, method_name)(*method_args, **method_kwargs)
            for env in self._targets(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._targets(indices)]

"""Run one episode of a supervisor (anything with ``predict``) on a FlexBase env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .metrics import EpisodeRecord


def rollout(env: gym.Env, supervisor: Any, *, seed: int | None = None,
            options: dict | None = None, deterministic: bool = True) -> EpisodeRecord:
    """Run ``supervisor`` for one full episode on ``env`` and return the per-step record.

    ``supervisor`` follows the SB3 policy interface
    ``predict(obs, state, episode_start, deterministic) -> (action, state)``.
    """
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(supervisor, "reset"):
        supervisor.reset()
    if hasattr(supervisor, "check_env"):  # e.g. a policy warns on a law it was not trained on
        supervisor.check_env(env)
    record = EpisodeRecord(dt=env.unwrapped.config.dt, T_m=env.unwrapped.maneuver.T_m)
    state = None
    start = np.ones((1,), dtype=bool)
    while True:
        action, state = supervisor.predict(obs, state=state, episode_start=start,
                                           deterministic=deterministic)
        start = np.zeros((1,), dtype=bool)
        obs, _r, terminated, truncated, info = env.step(np.asarray(action, np.float32).reshape(1))
        record.append(info)
        if terminated or truncated:
            return record

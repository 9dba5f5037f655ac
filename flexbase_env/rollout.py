"""Run one episode of a supervisor (anything with ``predict``) on a FlexBase env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .metrics import EpisodeRecord


def rollout(
    env: gym.Env,
    supervisor: Any,
    *,
    seed: int | None = None,
    options: dict | None = None,
    deterministic: bool = True,
) -> EpisodeRecord:
    """Run ``supervisor`` for one full episode on ``env`` and return the per-step record.

    ``supervisor`` follows the SB3 policy interface
    ``predict(obs, state, episode_start, deterministic) -> (action, state)``. A supervisor with
    a ``begin_episode(env)`` method (the non-causal oracle, which reads the maneuver) gets the
    unwrapped env after ``reset``.
    """
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(supervisor, "reset"):
        supervisor.reset()
    if hasattr(supervisor, "check_env"):  # e.g. a policy warns on a law it was not trained on
        supervisor.check_env(env)
    if hasattr(supervisor, "begin_episode"):
        supervisor.begin_episode(env.unwrapped)
    record = EpisodeRecord(dt=env.unwrapped.config.dt, T_m=env.unwrapped.maneuver.T_m)
    state = None
    start = np.ones((1,), dtype=bool)
    while True:
        action, state = supervisor.predict(
            obs, state=state, episode_start=start, deterministic=deterministic
        )
        start = np.zeros((1,), dtype=bool)
        obs, _r, terminated, truncated, info = env.step(np.asarray(action, np.float32).reshape(1))
        record.append(info)
        if terminated or truncated:
            return record


def rollout_batch(
    supervisor: Any,
    num_envs: int,
    *,
    seed: int | None = None,
    deterministic: bool = True,
    **env_kwargs: Any,
) -> list[EpisodeRecord]:
    """One full episode in each of ``num_envs`` envs stepped together by the batched kernel
    (:class:`~flexbase_env.vector.FlexBaseVectorEnv`); the same records as :func:`rollout` of
    each env alone.

    ``env_kwargs`` are those of the vector env: a list of ``num_envs`` values gives one per env
    (``maneuver``, ``law``, ``weighting``, ``config``, ``model``, any ``EnvConfig`` key), e.g.
    a robustness scan over poses and maneuvers::

        recs = rollout_batch(FixedGamma(0.1), 3, maneuver=["T", "Y", {...}], law="rw_de")

    ``supervisor``: one supervisor acting on the batch of observations (its ``predict`` takes
    ``(num_envs, OBS_DIM)``; :class:`~flexbase.supervisors.base.Supervisor` subclasses do), or a list of
    ``num_envs`` supervisors (each called on the rows of the envs it drives, so that e.g. one
    batch holds several fixed γ). ``seed``: env i is reset with ``seed + i`` (random
    maneuvers). An env whose episode ended is no longer stepped; the batch runs until the
    longest episode ends.
    """
    from .vector import FlexBaseVectorEnv

    if isinstance(supervisor, (list, tuple)):
        if len(supervisor) != num_envs:
            raise ValueError(
                f"supervisor: a list needs num_envs = {num_envs} entries, got {len(supervisor)}"
            )
        groups: dict[int, tuple[Any, np.ndarray]] = {}
        for i, s in enumerate(supervisor):
            groups.setdefault(id(s), (s, []))[1].append(i)
        groups = {k: (s, np.asarray(rows)) for k, (s, rows) in groups.items()}
    else:
        groups = {id(supervisor): (supervisor, np.arange(num_envs))}
    envs = FlexBaseVectorEnv(num_envs, autoreset_mode="Disabled", **env_kwargs)
    try:
        obs, _ = envs.reset(seed=seed)
        for s, rows in groups.values():
            if hasattr(s, "reset"):
                s.reset()
            if hasattr(s, "check_env"):  # as rollout: a policy warns on a law it was not trained on
                for i in rows:
                    s.check_env(envs.envs[i])
        meta = [(e.config.dt, e.maneuver.T_m) for e in envs.envs]  # before any autoreset
        cols: dict[str, list] = {k: [] for k in _RECORD_KEYS}
        running = np.ones(num_envs, bool)
        length = np.zeros(num_envs, np.int64)
        reasons = [""] * num_envs
        start = True
        actions = np.zeros((num_envs, 1), np.float32)
        state: dict[int, Any] = {}
        while running.any():
            for key, (s, rows) in groups.items():
                a, state[key] = s.predict(
                    obs[rows],
                    state=state.get(key),
                    episode_start=np.full(len(rows), start),
                    deterministic=deterministic,
                )
                actions[rows] = np.asarray(a, np.float32).reshape(len(rows), 1)
            start = False
            obs, _r, term, trunc, info = envs._step(actions, running)  # ended envs stay
            for k in _RECORD_KEYS:
                cols[k].append(info[k])
            length += running
            for i in np.flatnonzero(running & term):
                reasons[i] = info["termination_reason"][i]
            running &= ~(term | trunc)
    finally:
        envs.close()
    arr = {k: np.asarray(v) for k, v in cols.items()}
    records = []
    for i, (dt, T_m) in enumerate(meta):
        rec = EpisodeRecord(dt=dt, T_m=T_m)
        n = int(length[i])
        for k in _RECORD_KEYS:
            if k != "qd":
                setattr(rec, k, list(arr[k][:n, i]))
        rec.thetad = list(arr["qd"][:n, i, 2:])
        rec.termination_reason = reasons[i]
        records.append(rec)
    return records


#: the info entries an EpisodeRecord keeps (see EpisodeRecord.append)
_RECORD_KEYS = (
    "t",
    "base_energy",
    "tracking_error",
    "tau",
    "tau_sq",
    "qd",
    "thetad_peak",
    "gamma",
    "B_norm",
    "sigma_min_J",
)

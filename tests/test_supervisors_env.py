"""Supervisors driving the real ``FlexBase-v0`` env (rw_de / W1, maneuver T).

Skipped *only* while ``FlexBase-v0`` is not registered yet (``gymnasium.error.NameNotFound``);
any other error while building or running the env fails the tests.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from flexbase.supervisors import FuzzySupervisor, Supervisor, available_supervisors, make_supervisor

import flexbase_env  # noqa: F401  (registers FlexBase-v0, -v1)
from flexbase_env.observation import GAMMA_PREV, OBS_DIM

ENV_KWARGS = {"maneuver": "T", "law": "rw_de", "weighting": "W1"}


def make_env() -> gym.Env:
    try:
        return gym.make("FlexBase-v1", **ENV_KWARGS)
    except gym.error.NameNotFound as exc:
        pytest.skip(f"FlexBase-v0 is not registered yet ({exc})")


class _ToyEnv(gym.Env):
    observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self.np_random.normal(size=OBS_DIM).astype(np.float32), {}

    def step(self, action):
        self.t += 1
        return self.np_random.normal(size=OBS_DIM).astype(np.float32), 0.0, False, self.t >= 16, {}


@pytest.fixture(scope="module")
def tiny_ppo_dir(tmp_path_factory) -> Path:
    """A barely trained PPO with the FlexBase-v0 spaces (trained on a toy env, not the real one)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    d = tmp_path_factory.mktemp("ppo_env_run")
    venv = VecNormalize(DummyVecEnv([_ToyEnv]))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    model.save(d / "model.zip")
    venv.save(str(d / "vecnormalize.pkl"))
    return d


SUPERVISOR_NAMES = available_supervisors()


def _build(name: str, ppo_dir: Path) -> Supervisor:
    if name == "ppo":  # the shipped policy may not exist yet: use the tiny one
        return make_supervisor({"type": "ppo", "path": str(ppo_dir)})
    if name == "oracle":  # a small search, cached beside the tiny policy
        return make_supervisor(
            "oracle", segments=3, budget=24, popsize=8, cache_dir=str(ppo_dir / "oracle")
        )
    return make_supervisor(name)


@pytest.mark.parametrize("name", SUPERVISOR_NAMES)
def test_full_episode(name, tiny_ppo_dir):
    env = make_env()
    sup = _build(name, tiny_ppo_dir)
    obs, _ = env.reset(seed=0)
    if hasattr(sup, "begin_episode"):  # the non-causal oracle reads the maneuver
        sup.begin_episode(env.unwrapped)
    assert obs.shape == (OBS_DIM,)
    gammas, done, steps = [], False, 0
    episode_start = np.array([True])
    while not done:
        action, _ = sup.predict(obs, episode_start=episode_start, deterministic=True)
        episode_start = np.array([False])
        assert action.shape == (1,) and env.action_space.contains(action)
        obs, reward, terminated, truncated, _ = env.step(action)
        assert np.isfinite(reward)
        assert obs[GAMMA_PREV] == pytest.approx(float(action[0]), rel=1e-5, abs=1e-7)
        gammas.append(float(action[0]))
        done = terminated or truncated
        steps += 1
    env.close()
    assert steps > 1
    g = np.array(gammas)
    assert np.all(np.isfinite(g)) and np.all((g >= 0) & (g <= 1))


def test_fuzzy_gamma_adapts_during_maneuver():
    env = make_env()
    sup = FuzzySupervisor.from_case("case1", speed_limit_deg_s=135)
    obs, _ = env.reset(seed=0)
    gammas, done = [], False
    while not done:
        action, _ = sup.predict(obs)
        gammas.append(float(action[0]))
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    env.close()
    assert len(set(np.round(gammas, 6))) > 2, "fuzzy γ should vary over the T maneuver"


@pytest.mark.parametrize("name", SUPERVISOR_NAMES)
def test_evaluate_policy_accepts_supervisor(name, tiny_ppo_dir):
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    if name == "oracle":
        pytest.skip(
            "the oracle is not causal: it needs the maneuver (begin_episode), which "
            "evaluate_policy does not give"
        )
    env = Monitor(make_env())
    sup = _build(name, tiny_ppo_dir)
    rewards, lengths = evaluate_policy(sup, env, n_eval_episodes=1, return_episode_rewards=True)
    env.close()
    # the same episode stepped by hand (T is deterministic): evaluate_policy ran the supervisor
    # (a stateful supervisor, e.g. the residual's running maxima, starts a new episode)
    env = make_env()
    obs, _ = env.reset(seed=0)
    total, n, done = 0.0, 0, False
    while not done:
        action, _ = sup.predict(obs, episode_start=np.array([n == 0]), deterministic=True)
        obs, r, terminated, truncated, _ = env.step(action)
        total, n, done = total + r, n + 1, terminated or truncated
    env.close()
    assert lengths == [n] and n > 1
    assert rewards[0] == pytest.approx(total, rel=1e-9, abs=1e-6)  # Monitor rounds to 1e-6


def test_evaluate_policy_vectorised_fuzzy():
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    make_env().close()  # skip early if not registered
    venv = DummyVecEnv([lambda: Monitor(gym.make("FlexBase-v1", **ENV_KWARGS)) for _ in range(2)])
    rewards, lengths = evaluate_policy(
        make_supervisor("fuzzy_case4"), venv, n_eval_episodes=2, return_episode_rewards=True
    )
    venv.close()
    assert len(rewards) == 2 and np.all(np.isfinite(rewards)) and min(lengths) > 1

"""The SB3 VecEnv adapter over the batched env: equal to SB3's DummyVecEnv of single envs, and
PPO with VecNormalize trains on it."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import flexbase_env  # noqa: F401
from flexbase_env.sb3 import FlexBaseSB3VecEnv

SHORT = {"name": "short", "payload_mass": 800.0, "d_m": [-0.5, 0.1], "T_m": 0.5}


def test_adapter_equals_dummy_vec_env_of_single_envs():
    laws = ["rw_de", "gpm", "rpa_de", "mm1"]
    ref = DummyVecEnv(
        [functools.partial(gym.make, "FlexBase-v1", law=law, maneuver=SHORT) for law in laws]
    )
    vec = FlexBaseSB3VecEnv(4, law=laws, maneuver=SHORT)
    ref.seed(3)
    vec.seed(3)
    np.testing.assert_array_equal(vec.reset(), ref.reset())
    rng = np.random.default_rng(0)
    ends = {"terminated": 0, "truncated": 0}
    for t in range(230):
        a = (10.0 ** rng.uniform(-5, 0, (4, 1))).astype(np.float32)
        vec.step_async(a)
        ref.step_async(a)
        o1, r1, d1, i1 = vec.step_wait()
        o2, r2, d2, i2 = ref.step_wait()
        np.testing.assert_array_equal(o1, o2, err_msg=f"step {t}")
        np.testing.assert_allclose(r1, r2, rtol=1e-6, atol=0)  # float32 rewards in both
        assert r1.dtype == r2.dtype == np.float32
        np.testing.assert_array_equal(d1, d2)
        for i in np.flatnonzero(d2):
            np.testing.assert_array_equal(
                i1[i]["terminal_observation"], i2[i]["terminal_observation"]
            )
            assert i1[i]["TimeLimit.truncated"] == i2[i]["TimeLimit.truncated"]
            ends["truncated" if i2[i]["TimeLimit.truncated"] else "terminated"] += 1
    assert ends["terminated"] >= 1 and ends["truncated"] >= 1, ends
    vec.close()
    ref.close()


def test_ppo_learns_on_adapter_with_vec_normalize():
    venv = VecNormalize(FlexBaseSB3VecEnv(8, maneuver=SHORT))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=2, seed=0, device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(512)
    assert model.num_timesteps >= 512
    assert venv.obs_rms.count > 512  # VecNormalize saw the batched observations
    after = list(model.policy.parameters())
    assert all(np.isfinite(p.detach().numpy()).all() for p in after)
    assert any(
        not np.array_equal(b.numpy(), a.detach().numpy())
        for b, a in zip(before, after, strict=True)
    )
    venv.close()


def test_adapter_refuses_autoreset_override():
    with pytest.raises(ValueError, match="autoreset_mode"):
        FlexBaseSB3VecEnv(2, autoreset_mode="NextStep")

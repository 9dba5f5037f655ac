"""Env versions: ``FlexBase-v1`` (the thesis reading as the defaults) and ``FlexBase-v0`` (the
0.1.0 settings, registered explicitly), for the single and the vector entry points."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import flexbase_env  # noqa: F401  (registers FlexBase-v0, -v1)
from flexbase_env.config import ConfigError, EnvConfig, load_env_config
from flexbase_env.env import FlexBaseEnv
from flexbase_env.vector import FlexBaseVectorEnv

#: the 0.1.0 values of the settings v1 changed, written out (not read from V0_ENV_SETTINGS)
OLD = {"wrench_metric": "joint", "control_dt": None, "substeps": 4}


def _make(env_id: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: "v0 is out of date"
        return gym.make(env_id, **kw)


def _episode(env, gammas, seed=0):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for g in gammas:
        obs, r, term, trunc, info = env.step([g])
        out.append((obs, r, info))
        if term or trunc:
            break
    return out


def _identical(a, b):
    assert len(a) == len(b)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b, strict=True):
        assert np.array_equal(oa, ob) and ra == rb
        assert np.array_equal(ia["q"], ib["q"]) and np.array_equal(ia["qd"], ib["qd"])


def test_v0_is_the_old_settings_bit_identical_over_an_episode():
    """gym.make("FlexBase-v0") = FlexBaseEnv with the old settings given explicitly, over a whole
    episode of T (600 steps) with a varying γ; and it differs from FlexBase-v1."""
    cfg = _make("FlexBase-v0").unwrapped.config
    assert (cfg.wrench_metric, cfg.control_dt, cfg.substeps, cfg.dt) == ("joint", None, 4, 0.01)
    assert cfg == EnvConfig(**OLD)
    gammas = np.random.default_rng(3).uniform(0.1, 1.0, 600)
    v0 = _episode(_make("FlexBase-v0", maneuver="T", law="rw_de", weighting="W1"), gammas)
    explicit = _episode(FlexBaseEnv(maneuver="T", law="rw_de", weighting="W1", **OLD), gammas)
    _identical(v0, explicit)
    assert len(v0) == 601  # the whole episode
    v1 = _episode(_make("FlexBase-v1", maneuver="T", law="rw_de", weighting="W1"), gammas[:20])
    assert not np.allclose(v1[20][2]["q"], v0[20][2]["q"], rtol=0, atol=1e-9)


def test_v1_defaults_are_the_thesis_profile():
    from flexbase.evaluate.reproduce import load_profile

    thesis = load_profile("thesis")
    assert load_env_config() == load_env_config(None, **thesis.env) == EnvConfig()
    assert _make("FlexBase-v1").unwrapped.config == EnvConfig()
    assert load_env_config(None, **load_profile("defaults").env) == EnvConfig()
    assert load_env_config(None, **load_profile("v0").env) == EnvConfig(**OLD)
    cfg = EnvConfig()
    assert (cfg.wrench_metric, cfg.modal_mass, cfg.control_dt, cfg.substeps, cfg.dt) == (
        "modal",
        "structure",
        0.001,
        1,
        0.01,
    )
    assert cfg.control_periods_per_step == 10


def test_v0_keeps_what_the_caller_gives():
    """v0's settings fill only the keys neither ``config`` nor a keyword gives."""
    assert _make("FlexBase-v0", control_dt=0.002).unwrapped.config.control_dt == 0.002
    full = EnvConfig(substeps=2)  # a whole config: the v1 defaults with 2 sub-steps
    assert _make("FlexBase-v0", config=full).unwrapped.config == full
    part = _make("FlexBase-v0", config={"substeps": 2}).unwrapped.config
    assert part == EnvConfig(**{**OLD, "substeps": 2})


@pytest.mark.parametrize("env_id", ["FlexBase-v0", "FlexBase-v1"])
def test_make_vec_of_each_version_equals_its_single_env(env_id):
    envs = _make_vec(env_id)
    assert isinstance(envs, FlexBaseVectorEnv)
    single = _make(env_id, maneuver="Y", law="gpm").unwrapped
    assert all(e.config == single.config for e in envs.envs)
    obs, _ = envs.reset(seed=0)
    ref = _episode(single, [0.3] * 30)
    assert np.array_equal(obs[1], ref[0][0])
    for k in range(1, 31):  # the batched kernel may round differently (as in test_vector.py)
        obs, rew, _term, _trunc, info = envs.step(np.full((2, 1), 0.3, np.float32))
        np.testing.assert_allclose(info["q"][1], ref[k][2]["q"], rtol=0, atol=1e-10)
        np.testing.assert_allclose(obs[1], ref[k][0], rtol=1e-6, atol=1e-8)
        assert rew[1] == pytest.approx(ref[k][1], rel=1e-8, abs=1e-12)


def _make_vec(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return gym.make_vec(
            env_id, num_envs=2, vectorization_mode="vector_entry_point", maneuver="Y", law="gpm"
        )


@pytest.mark.parametrize("dt", [0.0015, 0.0005, 0.0125])
def test_dt_not_a_multiple_of_control_dt_is_a_clear_error(dt):
    with pytest.raises(ConfigError, match=r"control_dt.*integer multiple") as e:
        _make("FlexBase-v1", dt=dt)
    assert str(dt) in str(e.value) and "0.001" in str(e.value)
    # the same dt is fine when the law is sampled at dt (v0) or at a divisor of it
    assert _make("FlexBase-v0", dt=dt).unwrapped.config.control_period == dt
    assert load_env_config(dt=dt, control_dt=dt / 5).control_periods_per_step == 5

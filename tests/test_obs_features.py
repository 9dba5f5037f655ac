"""Observation features of the learned supervisor (supervisors/obs_features.py), their training
option (env.obs_features) and the v1 training recipes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from flexbase.supervisors.gamma_map import action_to_gamma  # noqa: E402
from flexbase.supervisors.obs_features import (  # noqa: E402
    ObsFeatureState,
    check_obs_features,
    feature_dim,
)
from flexbase.train.config import load_config, validate_config  # noqa: E402
from flexbase.train.wrappers import ObsFeatures  # noqa: E402
from test_train import tiny_config  # noqa: E402

from flexbase_env.config import V0_ENV_SETTINGS, ConfigError  # noqa: E402
from flexbase_env.env import FlexBaseEnv  # noqa: E402
from flexbase_env.observation import OBS_DIM, PD, THETAD, XDD_CMD  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


def _obs(xdd=(0.0, 0.0), thd=(0.0, 0.0, 0.0), pd=(0.0, 0.0)) -> np.ndarray:
    o = np.zeros(OBS_DIM)
    o[XDD_CMD], o[THETAD], o[PD] = xdd, thd, pd
    return o


def _tiny(**over) -> dict:
    """test_train's tiny config on Y with the intensity features (one env, two updates)."""
    base = {
        "env": {"maneuver_mix": {"Y": 1.0}, "obs_features": ["intensity"]},
        "n_envs": 1,
        "n_timesteps": 128,
        "policy_kwargs": {"net_arch": [8]},
        "eval": {"freq": 64, "n_random": 1, "seed": 99},
        "checkpoint_freq": 0,
        "tensorboard": False,
    }
    return tiny_config(**{**base, **over})


def test_intensity_features_by_hand():
    st = ObsFeatureState(["intensity"], 2)
    batch = np.stack([_obs((3.0, 4.0), (1.0, 2.0, 2.0), (0.0, 0.0)), _obs()])
    out = st(batch)
    assert out.shape == (2, OBS_DIM + 6) == (2, feature_dim(["intensity"]))
    np.testing.assert_array_equal(out[:, :OBS_DIM], batch)  # the observation is unchanged
    # |xdd| = 5, |thd| = 3, |pd| = 0 (the floor 1e-7)
    now0 = [np.log10(5 + 1e-4), np.log10(3 + 1e-4), -7.0]
    np.testing.assert_allclose(out[0, OBS_DIM : OBS_DIM + 3], now0, rtol=1e-12)
    np.testing.assert_allclose(out[0, OBS_DIM + 3 :], now0, rtol=1e-12)  # first step: max = now
    np.testing.assert_allclose(out[1, OBS_DIM : OBS_DIM + 3], [-4.0, -4.0, -7.0], rtol=1e-12)
    # a gentler second step: "now" falls, the running maximum keeps the first step
    out2 = st(np.stack([_obs((0.6, 0.8)), _obs((0.0, 1.0))]))
    np.testing.assert_allclose(out2[0, OBS_DIM], np.log10(1 + 1e-4), rtol=1e-12)
    np.testing.assert_allclose(out2[0, OBS_DIM + 3 :], now0, rtol=1e-12)
    np.testing.assert_allclose(out2[1, OBS_DIM + 3], np.log10(1 + 1e-4), rtol=1e-12)
    # resetting env 0 only: its maxima restart from the next observation
    st.reset([0])
    out3 = st(np.stack([_obs((0.6, 0.8)), _obs()]))
    np.testing.assert_allclose(out3[0, OBS_DIM + 3], np.log10(1 + 1e-4), rtol=1e-12)
    np.testing.assert_allclose(out3[1, OBS_DIM + 3], np.log10(1 + 1e-4), rtol=1e-12)
    with pytest.raises(ValueError, match=r"shape \(n, 19\)"):
        st(np.zeros((2, 5)))


@pytest.mark.parametrize(
    "value, match",
    [
        ("intensity", r"env.obs_features: expected a list of names in \['intensity'\]"),
        (["speed"], r"env.obs_features\[0\]: unknown feature 'speed'"),
        (["intensity", "intensity"], r"env.obs_features\[1\]: feature 'intensity' given twice"),
    ],
)
def test_obs_features_config_errors(value, match):
    with pytest.raises(ConfigError, match=match):
        check_obs_features("env.obs_features", value)
    with pytest.raises(ConfigError, match=match):
        validate_config({"env": {"obs_features": value}})


def test_obs_features_refused_on_the_batched_env():
    with pytest.raises(ConfigError, match="env.obs_features: not supported with vec_env: batched"):
        validate_config({"env": {"obs_features": ["intensity"]}, "vec_env": "batched"})


def test_obs_features_wrapper_space_and_reset():
    env = ObsFeatures(FlexBaseEnv(maneuver="Y"), ["intensity"])
    assert env.observation_space.shape == (OBS_DIM + 6,)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (OBS_DIM + 6,) and np.all(np.isfinite(obs))
    for _ in range(30):
        obs, *_ = env.step(np.array([0.3], np.float32))
    assert np.all(obs[OBS_DIM + 3 :] >= obs[OBS_DIM : OBS_DIM + 3])  # max >= now
    first, _ = env.reset(seed=0)
    np.testing.assert_array_equal(first[OBS_DIM : OBS_DIM + 3], first[OBS_DIM + 3 :])


@pytest.mark.parametrize(
    "name", sorted(p.name for p in (REPO / "configs" / "train").glob("*.yaml"))
)
def test_train_recipes_validate(name):
    cfg = load_config(REPO / "configs" / "train" / name)
    assert cfg["n_timesteps"] > 0
    if "_v1" in name:
        # the v1 recipes train on the env defaults (FlexBase-v1): no v0 setting overridden
        over = cfg["env"]["overrides"]
        assert not set(over) & set(V0_ENV_SETTINGS), over
        from flexbase.train.ppo import env_kwargs

        c = FlexBaseEnv(**env_kwargs(cfg)).config
        assert (c.wrench_metric, c.control_dt, c.substeps) == ("modal", 0.001, 1)


def test_training_with_obs_features_and_supervisor(tmp_path):
    """A tiny run with env.obs_features; the run directory loads as a supervisor that computes
    the features itself and acts like the saved model on features computed here by hand."""
    from flexbase.supervisors import make_supervisor
    from flexbase.train.ppo import train

    gmin = 1e-4
    cfg = _tiny(seed=3, eval={"freq": 64, "n_random": 0, "seed": 99})
    cfg["env"]["gamma_min"] = gmin
    res = train(cfg, tmp_path / "run", progress=False)
    assert res["status"] == "completed"
    model = res["model"]
    assert model.observation_space.shape == (OBS_DIM + 6,)
    vn = model.get_vec_normalize_env()
    sup = make_supervisor({"type": "ppo", "path": str(tmp_path / "run")})
    assert sup.obs_features == ["intensity"]

    env = FlexBaseEnv(maneuver="Y")
    obs, _ = env.reset()
    sup.reset()
    run_max = np.full(3, -np.inf)
    for k in range(40):
        now = np.log10(
            np.array(
                [
                    np.linalg.norm(obs[XDD_CMD]),
                    np.linalg.norm(obs[THETAD]),
                    np.linalg.norm(obs[PD]),
                ]
            )
            + np.array([1e-4, 1e-4, 1e-7])
        )
        run_max = np.maximum(run_max, now)
        full = np.concatenate([obs, now, run_max]).astype(np.float32)
        a, _ = model.predict(vn.normalize_obs(full), deterministic=True)
        g, _ = sup.predict(obs, episode_start=np.array([k == 0]))
        assert g[0] == pytest.approx(action_to_gamma(float(a[0]), gmin), rel=1e-5)
        obs, *_ = env.step(g)


def test_validation_returns_match_the_eval_callback(tmp_path):
    """train.ppo.validation_returns of the best model equals EvalCallback's best mean validation
    return (SB3's own evaluation loop), here with the observation features."""
    from flexbase.supervisors.ppo import PPOSupervisor
    from flexbase.train.ppo import train, validation_returns

    cfg = validate_config(_tiny(init_action=0.4, seed=5))
    train(cfg, tmp_path / "run", progress=False)
    ev = np.load(tmp_path / "run" / "eval" / "evaluations.npz")
    best = float(np.max(ev["results"].mean(axis=1)))
    sup = PPOSupervisor.from_dir(tmp_path / "run", prefer_best=True)
    rets = validation_returns(sup, cfg)
    assert len(rets) == 3  # T, Y and one random maneuver
    assert np.mean(rets) == pytest.approx(best, rel=1e-5, abs=1e-6)

"""train: wrappers, config validation, a tiny PPO run that saves/loads/predicts, resume, CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from flexbase.supervisors.gamma_map import action_to_gamma  # noqa: E402
from flexbase.train.config import DEFAULTS, load_config, validate_config  # noqa: E402
from flexbase.train.wrappers import LogGammaAction, ManeuverCycle, ManeuverMix  # noqa: E402

from flexbase_env.config import ConfigError  # noqa: E402
from flexbase_env.env import FlexBaseEnv  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
GMIN = 1e-4  # not the default 1e-5, so the test sees that config.yaml's gamma_min is used


def tiny_config(**over) -> dict:
    cfg = {
        "env": {"maneuver_mix": {"T": 0.3, "Y": 0.3, "random": 0.4}, "gamma_min": GMIN},
        "n_envs": 2,
        "n_timesteps": 256,
        "n_steps": 64,
        "batch_size": 32,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [16, 16]},
        "seed": 3,
        "eval": {"freq": 128, "n_random": 1, "seed": 99},
        "checkpoint_freq": 128,
        "tensorboard": True,
    }
    cfg.update(over)
    return cfg


# ------------------------------------------------------------------------ wrappers
def test_log_gamma_action_endpoints_and_env_gamma():
    env = LogGammaAction(FlexBaseEnv(maneuver="T"), gamma_min=GMIN)
    assert env.action_space.shape == (1,)
    assert env.action_space.low[0] == -1 and env.action_space.high[0] == 1
    np.testing.assert_allclose(env.action(np.array([-1.0])), [GMIN], rtol=1e-6)
    np.testing.assert_allclose(env.action(np.array([1.0])), [1.0], rtol=1e-6)
    np.testing.assert_allclose(env.action(np.array([0.0])), [np.sqrt(GMIN)], rtol=1e-6)
    np.testing.assert_allclose(env.action(np.array([5.0])), [1.0], rtol=1e-6)  # clipped
    env.reset()
    _, _, _, _, info = env.step(np.array([-1.0], np.float32))
    assert info["gamma"] == pytest.approx(GMIN, rel=1e-5)
    _, _, _, _, info = env.step(np.array([0.5], np.float32))
    assert info["gamma"] == pytest.approx(GMIN**0.25, rel=1e-5)


def test_maneuver_mix_respects_probabilities():
    env = ManeuverMix(FlexBaseEnv(maneuver="T"), {"T": 0.7, "Y": 0.3, "random": 0.0}, seed=1)
    picks = [env.choose() for _ in range(4000)]
    frac_t = picks.count("T") / len(picks)
    assert abs(frac_t - 0.7) < 0.03
    assert "random" not in picks
    for _ in range(5):  # the choice reaches the env
        _, info = env.reset()
        assert info["maneuver"] == info["maneuver_choice"] == env.unwrapped.maneuver.name
    _, info = env.reset(options={"maneuver": "Y"})  # explicit option wins
    assert info["maneuver"] == "Y"
    with pytest.raises(ValueError, match="unknown maneuver"):
        ManeuverMix(FlexBaseEnv(), {"Z": 1.0})
    with pytest.raises(ValueError, match="all be zero"):
        ManeuverMix(FlexBaseEnv(), {"T": 0.0})


def _sequence(seed, n=8):
    env = ManeuverMix(FlexBaseEnv(maneuver="T"), {"T": 0.2, "Y": 0.2, "random": 0.6})
    out = []
    for i in range(n):
        env.reset(seed=seed if i == 0 else None)
        m = env.unwrapped.maneuver
        out.append((m.name, m.payload_mass, m.d_m, m.T_m))
    return out


def test_maneuver_mix_seeded_determinism():
    a, b, c = _sequence(5), _sequence(5), _sequence(6)
    assert a == b
    assert a != c
    assert any(name == "random" for name, *_ in a)


def test_maneuver_cycle_runs_each_once():
    env = ManeuverCycle(FlexBaseEnv(), ["T", "Y"])
    names = [env.reset()[1]["maneuver"] for _ in range(5)]
    assert names == ["T", "Y", "T", "Y", "T"]


def test_validation_set_disjoint_from_training_draws():
    """With the shipped config's seeds, no validation maneuver is one the training envs draw
    (env i draws from default_rng(seed + i), see test_env); and the check can fail: a
    validation seed inside [seed, seed + n_envs) — refused by the config — would repeat the
    draws of training env 1."""
    from flexbase.train.ppo import validation_maneuvers

    from flexbase_env.maneuver import random_maneuvers

    cfg = load_config(REPO / "configs" / "train" / "ppo.yaml")
    n_draws = 200  # more random episodes than any training env plays in the checks below
    train_draws = {
        m.d_m for i in range(cfg["n_envs"]) for m in random_maneuvers(n_draws, cfg["seed"] + i)
    }
    val = [m for m in validation_maneuvers(cfg) if not isinstance(m, str)]
    assert len(val) == cfg["eval"]["n_random"] > 0
    assert not ({m.d_m for m in val} & train_draws)
    clash = dict(cfg, eval=dict(cfg["eval"], seed=cfg["seed"] + 1))
    assert {m.d_m for m in validation_maneuvers(clash) if not isinstance(m, str)} <= train_draws
    with pytest.raises(ConfigError, match="eval.seed: must lie outside"):
        validate_config(clash)


# ------------------------------------------------------------------------ config
def test_shipped_config_is_valid():
    cfg = load_config(REPO / "configs" / "train" / "ppo.yaml")
    assert cfg["env"]["law"] == "rw_de" and cfg["env"]["weighting"] == "W1"
    assert set(cfg) == set(DEFAULTS)


@pytest.mark.parametrize(
    "data, match",
    [
        ({"n_step": 64}, r"unknown key\(s\) \['n_step'\]; allowed keys are .*'n_steps'"),
        ({"n_steps": "64"}, r"n_steps: expected an integer in \[2, inf\)"),
        ({"gamma": 1.5}, r"gamma: must be a finite number in \[0.0, 1.0\]"),
        ({"learning_rate": -1.0}, r"learning_rate: must be a finite number in \(0.0, inf"),
        (
            {"learning_rate": "exp_3"},
            r"learning_rate: expected a positive number or 'lin_<number>'",
        ),
        (
            {"env": {"lawz": "rw_de"}},
            r"env: unknown key\(s\) \['lawz'\]; allowed keys are \[.*'law'",
        ),
        ({"env": {"law": "pid"}}, r"env.law: must be one of \['baseline'"),
        ({"env": {"maneuver_mix": {"Q": 1}}}, r"env.maneuver_mix: unknown maneuver 'Q'"),
        ({"env": {"gamma_min": 0}}, r"env.gamma_min: must be a finite number in \(0.0, 1.0\)"),
        ({"env": {"overrides": {"dtt": 0.1}}}, r"env.overrides: env: unknown key\(s\) \['dtt'\]"),
        (
            {"env": {"overrides": {"reward": {"speed_weight": -1}}}},
            r"env.overrides: env.reward.speed_weight",
        ),
        ({"normalize": {"norm_obs": "yes"}}, r"normalize.norm_obs: expected true or false"),
        (
            {"policy_kwargs": {"activation_fn": "gelu"}},
            r"policy_kwargs.activation_fn: must be one of",
        ),
        ({"policy_kwargs": {"net_arch": [64, 0]}}, r"policy_kwargs.net_arch\[1\]"),
        ({"eval": {"seed": 1}, "seed": 0, "n_envs": 4}, r"eval.seed: must lie outside"),
        (
            {"batch_size": 4096, "n_steps": 64, "n_envs": 2},
            r"batch_size: must be <= n_steps \* n_envs",
        ),
        ({"n_envs": True}, r"n_envs: expected an integer"),
    ],
)
def test_config_validation_errors(data, match):
    with pytest.raises(ConfigError, match=match):
        validate_config(data)


def test_config_defaults_and_meta_ignored():
    cfg = validate_config({"n_steps": 128, "meta": {"anything": 1}})
    assert cfg["n_steps"] == 128 and cfg["batch_size"] == DEFAULTS["batch_size"]
    assert cfg["env"]["maneuver_mix"] == DEFAULTS["env"]["maneuver_mix"]
    assert "meta" not in cfg


# ------------------------------------------------------------------------ training
@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from flexbase.train.ppo import train

    out = tmp_path_factory.mktemp("ppo_run")
    res = train(tiny_config(), out, progress=False, command="pytest tiny run")
    return out, res


def test_training_saves_artefacts(trained):
    out, res = trained
    assert res["status"] == "completed" and res["num_timesteps"] >= 256
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "config.yaml",
        "best_model.zip",
        "best_vecnormalize.pkl",
        "checkpoints/ppo_128_steps.zip",
        "checkpoints/ppo_vecnormalize_128_steps.pkl",
        "eval/evaluations.npz",
    ):
        assert (out / name).is_file(), name
    assert any((out / "tb").rglob("events.out.tfevents.*"))
    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["seed"] == 3 and saved["env"]["gamma_min"] == GMIN
    assert saved["meta"]["command"] == "pytest tiny run"
    assert saved["meta"]["result"]["num_timesteps"] == res["num_timesteps"]
    # the saved config is itself a valid training config
    assert validate_config(saved)["n_steps"] == 64
    ev = np.load(out / "eval" / "evaluations.npz")
    assert ev["results"].shape[1] == 3  # T, Y and one random maneuver


def test_ppo_supervisor_predicts_like_the_trained_model(trained):
    from flexbase.supervisors.ppo import PPOSupervisor

    out, res = trained
    model = res["model"]
    vn = model.get_vec_normalize_env()
    assert vn.obs_rms.count > 100
    env = FlexBaseEnv(maneuver="Y")
    obs, _ = env.reset()
    observations = [obs]
    rng = np.random.default_rng(0)
    for _ in range(60):
        obs, *_ = env.step(rng.uniform(0.05, 1.0, 1).astype(np.float32))
        observations.append(obs)
    observations = np.asarray(observations)
    sup = PPOSupervisor.from_dir(out)
    assert sup.gamma_min == GMIN
    expected = [
        action_to_gamma(model.predict(vn.normalize_obs(o), deterministic=True)[0], GMIN)[0]
        for o in observations
    ]
    got = [sup.predict(o, deterministic=True)[0][0] for o in observations]
    np.testing.assert_allclose(got, expected, rtol=1e-5)
    assert np.all((np.asarray(got) >= GMIN * (1 - 1e-6)) & (np.asarray(got) <= 1.0))


def test_resume_continues_step_count(trained, tmp_path):
    from flexbase.train.ppo import matching_vecnormalize, train
    from stable_baselines3.common.vec_env import VecNormalize

    out, _ = trained
    ckpt = out / "checkpoints" / "ppo_128_steps.zip"
    vn_path = matching_vecnormalize(ckpt)
    assert vn_path.name == "ppo_vecnormalize_128_steps.pkl"
    count0 = VecNormalize.load(str(vn_path), _dummy_venv()).obs_rms.count
    res = train(
        tiny_config(
            n_timesteps=384,
            eval={"freq": 0, "n_random": 0, "seed": 99},
            checkpoint_freq=0,
            tensorboard=False,
        ),
        tmp_path,
        resume=ckpt,
        progress=False,
    )
    assert res["start_timesteps"] == 128
    assert res["model"].num_timesteps > 128 and res["num_timesteps"] >= 384
    assert res["model"].get_vec_normalize_env().obs_rms.count > count0  # statistics continued
    with pytest.raises(FileNotFoundError, match="VecNormalize"):
        bad = tmp_path / "lonely" / "ppo_64_steps.zip"
        bad.parent.mkdir()
        bad.write_bytes(ckpt.read_bytes())
        train(tiny_config(), tmp_path / "x", resume=bad, progress=False)


def _dummy_venv():
    from flexbase.train.wrappers import LogGammaAction
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: LogGammaAction(FlexBaseEnv())])


def test_interrupt_saves_model(tmp_path, monkeypatch):
    from flexbase.train.ppo import train
    from stable_baselines3 import PPO

    def boom(self, *a, **k):
        self.num_timesteps = 7
        raise KeyboardInterrupt

    monkeypatch.setattr(PPO, "learn", boom)
    res = train(
        tiny_config(eval={"freq": 0, "n_random": 0, "seed": 99}, tensorboard=False),
        tmp_path,
        progress=False,
    )
    assert res["status"] == "interrupted"
    assert (tmp_path / "model.zip").is_file() and (tmp_path / "vecnormalize.pkl").is_file()
    assert (
        yaml.safe_load((tmp_path / "config.yaml").read_text())["meta"]["result"]["status"]
        == "interrupted"
    )


def test_cli(tmp_path):
    from flexbase.train.cli import main

    cfg_path = tmp_path / "tiny.yaml"
    cfg_path.write_text(
        yaml.safe_dump(
            tiny_config(
                eval={"freq": 0, "n_random": 0, "seed": 99}, checkpoint_freq=0, tensorboard=False
            )
        )
    )
    out = tmp_path / "run"
    rc = main(
        [
            "--config",
            str(cfg_path),
            "--out",
            str(out),
            "--seed",
            "11",
            "--total-timesteps",
            "128",
            "--n-envs",
            "1",
            "--no-progress",
        ]
    )
    assert rc == 0
    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["seed"] == 11 and saved["n_envs"] == 1 and saved["n_timesteps"] == 128
    assert "--seed 11" in saved["meta"]["command"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("n_stepz: 3\n")
    assert main(["--config", str(bad), "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    proc = subprocess.run(
        [sys.executable, "-m", "flexbase.train", "--help"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert proc.returncode == 0 and "--resume" in proc.stdout


# ------------------------------------------------------------------------ batched training, SAC
def test_mix_allocation_shares():
    from flexbase.train.wrappers import mix_allocation

    a = mix_allocation({"T": 0.125, "Y": 0.125, "random": 0.75}, 16)
    assert (a.count("T"), a.count("Y"), a.count("random")) == (2, 2, 12)
    b = mix_allocation({"T": 0.05, "Y": 0.0, "random": 0.95}, 4)  # T kept, Y (p = 0) never
    assert b.count("T") == 1 and "Y" not in b and len(b) == 4
    assert mix_allocation({"T": 1.0, "Y": 1.0}, 1) in (["T"], ["Y"])


def test_log_gamma_vec_action_reaches_the_batched_env():
    from flexbase.train.wrappers import LogGammaVecAction

    from flexbase_env.batch_kernel import soa_column
    from flexbase_env.params import D_GAMMA
    from flexbase_env.sb3 import FlexBaseSB3VecEnv

    venv = LogGammaVecAction(FlexBaseSB3VecEnv(2, maneuver=["T", "Y"]), GMIN)
    assert venv.action_space.low[0] == -1 and venv.action_space.high[0] == 1
    venv.reset()
    venv.step(np.array([[-1.0], [0.5]], np.float32))
    batch = venv.venv.venv  # the FlexBaseVectorEnv; D_GAMMA: the γ the kernel applied
    g = [soa_column(batch._D, 2, i)[D_GAMMA] for i in range(2)]
    np.testing.assert_allclose(g, [GMIN, GMIN**0.25], rtol=1e-6)


def test_speed_margin_moves_the_penalty_below_the_limit():
    env0 = FlexBaseEnv(maneuver="T")
    env1 = FlexBaseEnv(maneuver="T", reward={"speed_margin": 0.1})
    assert env1._thd_limit == pytest.approx(0.9 * env0._thd_limit)
    lim = env0._thd_limit
    w = np.array([0.95 * lim, 0.0, 0.0])  # under the limit, above 90 % of it
    assert env0.reward_fn(0.0, w, env0._thd_limit, 0)[1] == 0.0
    assert env1.reward_fn(0.0, w, env1._thd_limit, 0)[1] == pytest.approx(
        -10.0 * (0.95 / 0.9 - 1.0) ** 2
    )
    with pytest.raises(ConfigError, match="speed_margin"):
        FlexBaseEnv(reward={"speed_margin": 1.0})


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_batched_training_and_supervisor(algo, tmp_path):
    """PPO and SAC train on the batched env through the same trainer; the run directory loads
    as a supervisor of the right algorithm that acts like the saved model."""
    from flexbase.supervisors import make_supervisor
    from flexbase.train.ppo import train

    cfg = tiny_config(
        algo=algo,
        vec_env="batched",
        n_envs=4,
        n_timesteps=256,
        eval={"freq": 128, "n_random": 1, "seed": 99},
        checkpoint_freq=0,
        tensorboard=False,
        sac={"learning_starts": 64, "buffer_size": 1000},
        init_action=0.8,
    )
    res = train(cfg, tmp_path / algo, progress=False)
    assert res["status"] == "completed" and res["num_timesteps"] >= 256
    # the validation runs (EvalCallback syncs the normalisation through the same wrappers)
    assert (tmp_path / algo / "eval" / "evaluations.npz").is_file()
    sup = make_supervisor({"type": "ppo", "path": str(tmp_path / algo)})
    assert sup.algo == algo and type(sup.model).__name__ == algo.upper()
    obs = FlexBaseEnv(maneuver="Y").reset()[0]
    a, _ = sup.model.predict(sup.normalize(obs), deterministic=True)
    assert sup.predict(obs)[0][0] == pytest.approx(action_to_gamma(float(a[0]), GMIN), rel=1e-5)

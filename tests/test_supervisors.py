"""Supervisor interface, FixedGamma, registry, gamma map and PPOSupervisor (no FlexBase-v0)."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from flexbase.supervisors import (
    FixedGamma,
    FuzzySupervisor,
    Supervisor,
    action_to_gamma,
    available_supervisors,
    gamma_to_action,
    load_supervisor_config,
    make_supervisor,
)
from flexbase.supervisors.registry import SUPERVISOR_CONFIG_DIR, resolve_policy_path

from flexbase_env.config import ConfigError
from flexbase_env.observation import OBS_DIM

THESIS_FIXED = (1e-5, 1e-3, 1e-2, 5e-2, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)


class CountingSupervisor(Supervisor):
    """Stateful test double: γ = steps since episode start / 10."""

    def __init__(self) -> None:
        self.counts = np.zeros(0)

    def reset(self) -> None:
        self.counts = np.zeros(0)

    def _reset_envs(self, indices: np.ndarray) -> None:
        if self.counts.size:
            self.counts[indices] = 0

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        if self.counts.size != obs.shape[0]:
            self.counts = np.zeros(obs.shape[0])
        g = self.counts / 10.0
        self.counts += 1
        return g


# ---------------------------------------------------------------- interface
@pytest.mark.parametrize("sup", [FixedGamma(0.3), FuzzySupervisor.from_case("case1")], ids=repr)
def test_single_and_batched_shapes(sup):
    rng = np.random.default_rng(0)
    g1, state = sup.predict(rng.normal(size=OBS_DIM).astype(np.float32))
    assert g1.shape == (1,) and g1.dtype == np.float32 and state is None
    gb, _ = sup.predict(
        rng.normal(size=(4, OBS_DIM)), episode_start=np.array([True, False, False, True])
    )
    assert gb.shape == (4, 1) and gb.dtype == np.float32
    assert np.all((gb >= 0) & (gb <= 1))
    assert sup(rng.normal(size=OBS_DIM)).shape == (1,)


def test_state_is_passed_through():
    token = object()
    assert FixedGamma(0.5).predict(np.zeros(OBS_DIM), state=token)[1] is token


@pytest.mark.parametrize("shape", [(OBS_DIM - 1,), (OBS_DIM + 1,), (2, OBS_DIM, 1), (3, 5), ()])
def test_bad_observation_shape(shape):
    with pytest.raises(ValueError, match=rf"\({OBS_DIM},\)"):
        FixedGamma(0.5).predict(np.zeros(shape))


def test_bad_episode_start_shape():
    with pytest.raises(ValueError, match="episode_start"):
        FixedGamma(0.5).predict(np.zeros((3, OBS_DIM)), episode_start=np.array([True, False]))


def test_episode_start_resets_only_flagged_envs():
    sup = CountingSupervisor()
    obs = np.zeros((3, OBS_DIM))
    first = np.ones(3, dtype=bool)
    np.testing.assert_allclose(sup.predict(obs, episode_start=first)[0][:, 0], [0, 0, 0])
    none = np.zeros(3, dtype=bool)
    np.testing.assert_allclose(sup.predict(obs, episode_start=none)[0][:, 0], [0.1, 0.1, 0.1])
    np.testing.assert_allclose(
        sup.predict(obs, episode_start=np.array([False, True, False]))[0][:, 0], [0.2, 0.0, 0.2]
    )
    np.testing.assert_allclose(
        sup.predict(obs, episode_start=None)[0][:, 0], [0.3, 0.1, 0.3], rtol=1e-6
    )
    sup.reset()
    np.testing.assert_allclose(sup.predict(obs)[0][:, 0], [0, 0, 0])


def test_output_sanitised_by_base_class():
    class Wild(Supervisor):
        def _gamma(self, obs):
            return np.array([np.nan, -3.0, 7.0, 0.25, np.inf, -np.inf])

    g, _ = Wild().predict(np.zeros((6, OBS_DIM)))
    np.testing.assert_array_equal(g[:, 0], np.float32([1.0, 0.0, 1.0, 0.25, 1.0, 0.0]))


# ---------------------------------------------------------------- FixedGamma
@pytest.mark.parametrize("gamma", THESIS_FIXED)
def test_fixed_gamma_returns_constant(gamma):
    g, _ = FixedGamma(gamma).predict(np.random.default_rng(1).normal(size=(3, OBS_DIM)))
    np.testing.assert_array_equal(g, np.full((3, 1), gamma, dtype=np.float32))


@pytest.mark.parametrize(
    "bad", [-1e-9, 1.0000001, math.nan, math.inf, -math.inf, "abc", None, True]
)
def test_fixed_gamma_validation(bad):
    with pytest.raises(ValueError, match=r"gamma.*\[0, 1\]"):
        FixedGamma(bad)


# ---------------------------------------------------------------- registry
@pytest.mark.parametrize("gamma", THESIS_FIXED)
def test_registry_fixed_thesis_set_files(gamma):
    names = [n for n in available_supervisors() if n.startswith("fixed_")]
    matches = [n for n in names if float(n[len("fixed_") :]) == gamma]
    assert len(matches) == 1, f"expected one config file for gamma={gamma}, have {names}"
    cfg = load_supervisor_config(matches[0])
    assert cfg["type"] == "fixed" and isinstance(cfg["gamma"], float) and cfg["gamma"] == gamma
    sup = make_supervisor(matches[0])
    assert isinstance(sup, FixedGamma) and sup.gamma == gamma


def test_registry_fixed_by_name_rule():
    sup = make_supervisor("fixed_0.3")
    assert isinstance(sup, FixedGamma) and sup.gamma == 0.3
    with pytest.raises(ValueError, match="fixed_<"):
        make_supervisor("fixed_abc")
    with pytest.raises(ValueError, match="gamma"):
        make_supervisor("fixed_2")


@pytest.mark.parametrize(
    "case,bd",
    [
        ("case1", (0.15, 0.75)),
        ("case2", (0.15, 0.80)),
        ("case3", (0.15, 0.85)),
        ("case4", (0.20, 0.85)),
    ],
)
def test_registry_fuzzy_cases(case, bd):
    sup = make_supervisor(f"fuzzy_{case}")
    assert isinstance(sup, FuzzySupervisor)
    assert (sup.b, sup.d, sup.speed_limit_deg_s, sup.case) == (*bd, 135.0, case)
    sup45 = make_supervisor(f"fuzzy_{case}", speed_limit_deg_s=45)
    assert sup45.speed_limit_rad_s == pytest.approx(math.radians(45))


def test_registry_dicts_and_passthrough():
    sup = make_supervisor(
        {"type": "fuzzy", "b": 0.3, "d": 0.6, "speed_limit_deg_s": 90, "idle_gamma": 0.0}
    )
    assert (sup.b, sup.d, sup.speed_limit_deg_s, sup.idle_gamma) == (0.3, 0.6, 90.0, 0.0)
    fixed = FixedGamma(0.2)
    assert make_supervisor(fixed) is fixed


@pytest.mark.parametrize(
    "cfg,pattern",
    [
        ({"type": "fixed", "gamma": 0.1, "gama": 1}, r"gama.*allowed.*gamma"),
        ({"type": "fuzzy", "case": "case1", "limit": 90}, r"limit.*allowed"),
        ({"type": "neural", "gamma": 0.1}, r"type.*fixed.*fuzzy.*ppo"),
        ({"gamma": 0.1}, r"type.*fixed.*fuzzy.*ppo"),
        ({"type": "fixed"}, r"gamma"),
        ({"type": "fuzzy", "case": "case9"}, r"case.*case1"),
        ({"type": "fuzzy", "case": "case1", "b": 0.2}, r"either 'case'"),
        ({"type": "fuzzy", "b": 0.2}, r"'b' and 'd'"),
        ({"type": "fuzzy", "case": "case1", "speed_limit_deg_s": -5}, r"speed_limit_deg_s"),
        ({"type": "ppo"}, r"path"),
    ],
)
def test_registry_bad_configs(cfg, pattern):
    with pytest.raises(ValueError, match=pattern):
        make_supervisor(cfg)


def test_registry_unknown_name_and_baseline():
    with pytest.raises(ValueError, match=r"unknown supervisor.*fuzzy_case1"):
        make_supervisor("does_not_exist")
    with pytest.raises(ValueError, match="law"):
        make_supervisor("baseline")
    with pytest.raises(ValueError, match="no such YAML file or run directory"):
        load_supervisor_config("../train/x")
    with pytest.raises(TypeError):
        make_supervisor(3.0)


def test_all_config_files_build():
    names = available_supervisors()
    assert {"fuzzy_case1", "fuzzy_case2", "fuzzy_case3", "fuzzy_case4", "ppo"} <= set(names)
    for name in names:
        cfg = yaml.safe_load((SUPERVISOR_CONFIG_DIR / f"{name}.yaml").read_text())
        if cfg["type"] == "ppo":
            continue  # policy artefact may not exist yet; see test_registry_ppo_config
        assert isinstance(make_supervisor(name), Supervisor)


def test_registry_ppo_config():
    cfg = load_supervisor_config("ppo")
    assert cfg["type"] == "ppo"
    target = resolve_policy_path(cfg["path"])
    assert (
        target
        == Path(__import__("flexbase.supervisors", fromlist=["_"]).__file__).resolve().parent
        / cfg["path"]
    )
    if not (target.exists() or target.with_name(target.name + ".zip").exists()):
        with pytest.raises(FileNotFoundError, match="ppo_v1_rw_de_W1"):
            make_supervisor("ppo")
    else:
        from flexbase.supervisors import PPOSupervisor

        assert isinstance(make_supervisor("ppo"), PPOSupervisor)


# ---------------------------------------------------------------- gamma map
def test_gamma_map_end_points_and_round_trip():
    assert action_to_gamma(1.0) == pytest.approx(1.0)
    assert action_to_gamma(-1.0) == pytest.approx(1e-5)
    assert action_to_gamma(0.0) == pytest.approx(math.sqrt(1e-5))
    assert action_to_gamma(-1.0, gamma_min=1e-3) == pytest.approx(1e-3)
    np.testing.assert_allclose(action_to_gamma([-5.0, 5.0, np.nan]), [1e-5, 1.0, 1.0])
    a = np.linspace(-1, 1, 101)
    np.testing.assert_allclose(gamma_to_action(action_to_gamma(a)), a, atol=1e-12)
    g = np.geomspace(1e-5, 1, 50)
    np.testing.assert_allclose(action_to_gamma(gamma_to_action(g)), g, rtol=1e-12)
    np.testing.assert_allclose(gamma_to_action([0.0, 1e-9, 2.0]), [-1.0, -1.0, 1.0])
    # hand value: a = 0.5 → γ = 1e-5 ** 0.25
    assert action_to_gamma(0.5) == pytest.approx(10 ** (-5 * 0.25))
    for bad in (0.0, 1.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="gamma_min"):
            action_to_gamma(0.0, gamma_min=bad)


# ---------------------------------------------------------------- PPO
class ToyEnv(gym.Env):
    """Random observations with the FlexBase-v0 spaces (not the real env)."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def _obs(self):
        return (3.0 + 5.0 * self.np_random.normal(size=OBS_DIM)).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        self.t += 1
        return self._obs(), -(float(action[0]) ** 2), False, self.t >= 16, {}


def train_tiny_ppo(out_dir: Path, gamma_min: float | None = None) -> tuple[object, object]:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([ToyEnv]), norm_obs=True, norm_reward=True, clip_obs=10.0)
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    out_dir.mkdir(parents=True, exist_ok=True)
    model.save(out_dir / "model.zip")
    venv.save(str(out_dir / "vecnormalize.pkl"))
    if gamma_min is not None:
        (out_dir / "config.yaml").write_text(yaml.safe_dump({"env": {"gamma_min": gamma_min}}))
    return model, venv


@pytest.fixture(scope="module")
def tiny_ppo(tmp_path_factory):
    d = tmp_path_factory.mktemp("ppo_run")
    model, venv = train_tiny_ppo(d)
    return d, model, venv


def _obs_batch(n=7, seed=3):
    return (3.0 + 5.0 * np.random.default_rng(seed).normal(size=(n, OBS_DIM))).astype(np.float32)


def test_ppo_supervisor_matches_model(tiny_ppo):
    from flexbase.supervisors import PPOSupervisor

    d, model, venv = tiny_ppo
    assert not np.allclose(venv.obs_rms.mean, 0.0)  # normalisation is not a no-op
    sup = PPOSupervisor(d / "model.zip", d / "vecnormalize.pkl")
    obs = _obs_batch()
    a, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    expected = action_to_gamma(a[:, 0]).astype(np.float32)
    g, _ = sup.predict(obs, episode_start=np.ones(len(obs), dtype=bool))
    assert g.shape == (len(obs), 1)
    np.testing.assert_allclose(g[:, 0], expected, rtol=1e-5)
    np.testing.assert_allclose(sup.normalize(obs), venv.normalize_obs(obs), rtol=1e-6)
    g1, _ = sup.predict(obs[0])
    assert g1.shape == (1,) and g1[0] == pytest.approx(expected[0], rel=1e-5)
    # without the statistics the answer differs (the test would catch a missing normalisation)
    raw = PPOSupervisor(d / "model.zip").predict(obs)[0]
    assert not np.allclose(raw, g, rtol=1e-6, atol=0)


def test_ppo_from_dir_and_config_gamma_min(tmp_path, tiny_ppo):
    from flexbase.supervisors import PPOSupervisor

    d, model, venv = tiny_ppo
    run = tmp_path / "run"
    run.mkdir()
    (run / "best_model.zip").write_bytes((d / "model.zip").read_bytes())
    (run / "vecnormalize.pkl").write_bytes((d / "vecnormalize.pkl").read_bytes())
    (run / "config.yaml").write_text(yaml.safe_dump({"env": {"gamma_min": 1e-3}}))
    sup = PPOSupervisor.from_dir(run)
    assert sup.gamma_min == 1e-3 and sup.model_path.name == "best_model.zip"
    obs = _obs_batch()
    a, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(sup.predict(obs)[0][:, 0], action_to_gamma(a[:, 0], 1e-3), rtol=1e-5)
    # registry with a run directory and with a model file
    via_reg = make_supervisor({"type": "ppo", "path": str(run)})
    np.testing.assert_allclose(via_reg.predict(obs)[0], sup.predict(obs)[0])
    via_zip = make_supervisor(
        {
            "type": "ppo",
            "path": str(d / "model.zip"),
            "vecnormalize_path": str(d / "vecnormalize.pkl"),
        }
    )
    np.testing.assert_allclose(via_zip.predict(obs)[0][:, 0], action_to_gamma(a[:, 0]), rtol=1e-5)
    lin = PPOSupervisor.from_dir(run, gamma_mapping="linear")
    np.testing.assert_allclose(
        lin.predict(obs)[0][:, 0], (np.clip(a[:, 0], -1, 1) + 1) / 2, rtol=1e-5
    )


def test_ppo_from_dir_pairs_best_model_with_its_statistics(tmp_path, tiny_ppo):
    from flexbase.supervisors import PPOSupervisor

    d, _, _ = tiny_ppo
    run = tmp_path / "run"
    run.mkdir()
    for name in ("model.zip", "best_model.zip"):
        (run / name).write_bytes((d / "model.zip").read_bytes())
    for name in ("vecnormalize.pkl", "best_vecnormalize.pkl"):
        (run / name).write_bytes((d / "vecnormalize.pkl").read_bytes())
    assert PPOSupervisor.from_dir(run).vecnormalize_path.name == "vecnormalize.pkl"
    best = PPOSupervisor.from_dir(run, prefer_best=True)
    assert best.model_path.name == "best_model.zip"
    assert best.vecnormalize_path.name == "best_vecnormalize.pkl"
    (run / "best_vecnormalize.pkl").unlink()  # older runs: fall back to the final statistics
    assert (
        PPOSupervisor.from_dir(run, prefer_best=True).vecnormalize_path.name == "vecnormalize.pkl"
    )


def test_ppo_errors(tmp_path, tiny_ppo):
    from flexbase.supervisors import PPOSupervisor

    d, _, _ = tiny_ppo
    with pytest.raises(FileNotFoundError, match="model"):
        PPOSupervisor(tmp_path / "nope.zip")
    with pytest.raises(FileNotFoundError, match="model.zip or best_model.zip"):
        PPOSupervisor.from_dir(tmp_path)
    with pytest.raises(FileNotFoundError, match="VecNormalize"):
        PPOSupervisor(d / "model.zip", tmp_path / "missing.pkl")
    with pytest.raises(ValueError, match="gamma_mapping"):
        PPOSupervisor(d / "model.zip", gamma_mapping="cubic")
    with pytest.raises(FileNotFoundError, match="PPO policy not found"):
        make_supervisor({"type": "ppo", "path": str(tmp_path / "nothing_here")})
    with pytest.raises(ValueError, match=r"shape \(19,\)"):
        PPOSupervisor(d / "model.zip").predict(np.zeros(5))


# ---------------------------------------------------------------- PolicyDir and the run key
_OPENED: list[str] | None = None


def _audit(event, args):
    if event == "open" and _OPENED is not None and isinstance(args[0], (str, bytes, Path)):
        _OPENED.append(os.fsdecode(args[0]))


sys.addaudithook(_audit)


def _files_opened_by(fn, under: Path) -> set[str]:
    """The files under ``under`` that ``fn()`` opens (any open: Python, zipfile, pickle)."""
    global _OPENED
    from flexbase_env.config import _read_yaml

    _read_yaml.cache_clear()  # a cached YAML would not be opened again
    _OPENED = []
    try:
        fn()
        opened = _OPENED
    finally:
        _OPENED = None
    root = str(under.resolve())
    return {str(Path(p).resolve()) for p in opened if str(Path(p).resolve()).startswith(root)}


def _full_run(run: Path, d: Path) -> Path:
    run.mkdir()
    for name in ("model.zip", "best_model.zip"):
        (run / name).write_bytes((d / "model.zip").read_bytes())
    for name in ("vecnormalize.pkl", "best_vecnormalize.pkl"):
        (run / name).write_bytes((d / "vecnormalize.pkl").read_bytes())
    (run / "config.yaml").write_text(yaml.safe_dump({"env": {"gamma_min": 1e-3}}))
    (run / "checkpoints").mkdir()
    (run / "checkpoints" / "ppo_64_steps.zip").write_bytes(b"not loaded")
    return run


@pytest.mark.parametrize("prefer_best", [False, True])
def test_run_key_covers_exactly_the_files_loaded(tmp_path, tiny_ppo, prefer_best):
    from flexbase.evaluate.spec import resolve_spec
    from flexbase.evaluate.supervisor_spec import resolve_supervisor

    run = _full_run(tmp_path / "my_ppo", tiny_ppo[0])
    spec = tmp_path / "sup.yaml"
    spec.write_text(yaml.safe_dump({"type": "ppo", "path": str(run), "prefer_best": prefer_best}))
    loaded = _files_opened_by(lambda: make_supervisor(str(spec)), run)
    assert len(loaded) == 3  # model, its statistics, config.yaml
    keyed = {str(Path(p).resolve()) for p in resolve_supervisor(str(spec)).files}
    assert keyed == loaded
    # a changed statistics file that is loaded changes the key; one that is not does not
    stats = run / ("best_vecnormalize.pkl" if prefer_best else "vecnormalize.pkl")
    other = run / ("vecnormalize.pkl" if prefer_best else "best_vecnormalize.pkl")
    k0 = resolve_spec(str(spec), "T").key
    other.write_bytes(other.read_bytes() + b"x")
    assert resolve_spec(str(spec), "T").key == k0
    stats.write_bytes(stats.read_bytes() + b"x")
    assert resolve_spec(str(spec), "T").key != k0


def test_harness_takes_a_run_directory_and_a_yaml_file(tmp_path, tiny_ppo):
    from flexbase.evaluate.grid import build_grid
    from flexbase.evaluate.pool import run_grid

    run = _full_run(tmp_path / "my_ppo", tiny_ppo[0])
    fixed = tmp_path / "my_fixed.yaml"
    fixed.write_text("type: fixed\ngamma: 5e-1\n")  # YAML 1.2 float
    env = {"duration_factor": 1.0, "dt": 0.02}
    specs, skipped = build_grid([str(run), str(fixed), "fixed_0.5"], ["T"], env=env)
    assert skipped == {}
    assert [s.supervisor for s in specs] == ["baseline", "my_ppo", "my_fixed", "fixed_0.5"]
    assert specs[1].supervisor_config["path"] == str(run.resolve())
    assert (
        specs[2].supervisor_config == specs[3].supervisor_config == {"type": "fixed", "gamma": 0.5}
    )
    g = run_grid(specs, tmp_path / "out", jobs=1, progress=False)
    assert not g.failures
    ppo, a, b = (r["metrics"] for r in g.ok[1:])
    assert a == b  # the YAML file and the name are the same supervisor
    assert a["n_steps"] == 150
    # the run directory's row is the episode of PPOSupervisor.from_dir(run), run directly
    from flexbase.supervisors import PPOSupervisor

    from flexbase_env.metrics import episode_metrics
    from flexbase_env.rollout import rollout

    direct = episode_metrics(
        rollout(gym.make("FlexBase-v1", maneuver="T", **env), PPOSupervisor.from_dir(run))
    )
    assert ppo["n_steps"] == direct.n_steps
    assert ppo["Ef_integral"] == pytest.approx(direct.Ef_integral, rel=1e-12)
    with pytest.raises(ConfigError, match="both named 'my_ppo'"):
        other = tmp_path / "elsewhere" / "my_ppo"
        other.parent.mkdir()
        _full_run(other, tiny_ppo[0])
        build_grid([str(run), str(other)], ["T"], env=env)


def test_registry_names_win_over_directories_of_the_same_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ppo").mkdir()
    (tmp_path / "ppo" / "model.zip").write_bytes(b"")
    (tmp_path / "my_run").mkdir()
    (tmp_path / "my_run" / "model.zip").write_bytes(b"")
    (tmp_path / "empty_dir").mkdir()
    assert load_supervisor_config("ppo")["path"] == "policies/ppo_v1_rw_de_W1"
    assert load_supervisor_config("my_run") == {"type": "ppo", "path": str(tmp_path / "my_run")}
    assert load_supervisor_config("./ppo")["path"] == str(tmp_path / "ppo")
    with pytest.raises(ConfigError, match="holds no trained run"):
        load_supervisor_config("empty_dir")

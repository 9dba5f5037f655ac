"""Policy directories that would load silently and misbehave: a config saying
``norm_obs: true`` without the VecNormalize file, a corrupt pickle, and running a policy on a
law/weighting it was not trained on."""

from __future__ import annotations

import warnings

import pytest
import yaml
from flexbase.supervisors import PPOSupervisor, make_supervisor
from test_supervisors import train_tiny_ppo

from flexbase_env.config import V0_ENV_SETTINGS
from flexbase_env.env import FlexBaseEnv
from flexbase_env.rollout import rollout


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("ppo_run")
    train_tiny_ppo(d)
    return d


def _copy(src, dst, config: dict, files=("model.zip", "vecnormalize.pkl")):
    dst.mkdir()
    for f in files:
        (dst / f).write_bytes((src / f).read_bytes())
    (dst / "config.yaml").write_text(yaml.safe_dump(config))
    return dst


CFG = {
    "env": {"law": "rw_de", "weighting": "W1", "gamma_min": 1e-5},
    "normalize": {"norm_obs": True, "norm_reward": True},
}


def test_norm_obs_without_vecnormalize_file_is_an_error(tmp_path, run):
    d = _copy(run, tmp_path / "r", CFG, files=("model.zip",))
    with pytest.raises(FileNotFoundError, match=r"vecnormalize\.pkl") as e:
        PPOSupervisor.from_dir(d)
    assert "norm_obs" in str(e.value) and str(d) in str(e.value)
    with pytest.raises(FileNotFoundError, match=r"vecnormalize\.pkl"):
        make_supervisor({"type": "ppo", "path": str(d)})
    # without norm_obs the same directory is fine
    d2 = _copy(
        run, tmp_path / "r2", {**CFG, "normalize": {"norm_obs": False}}, files=("model.zip",)
    )
    assert PPOSupervisor.from_dir(d2).vecnormalize_path is None


@pytest.mark.parametrize("content", [b"", b"not a pickle at all", b"\x80\x04\x95garbage"])
def test_corrupt_vecnormalize_pickle_names_the_file(tmp_path, run, content):
    d = _copy(run, tmp_path / "r", CFG)
    (d / "vecnormalize.pkl").write_bytes(content)
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl") as e:
        PPOSupervisor.from_dir(d)
    assert str(d / "vecnormalize.pkl") in str(e.value)


def test_corrupt_model_zip_names_the_file(tmp_path, run):
    d = _copy(run, tmp_path / "r", CFG)
    (d / "model.zip").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ValueError, match=r"model\.zip"):
        PPOSupervisor.from_dir(d)


@pytest.mark.parametrize("law,weighting", [("gpm", "W1"), ("rw_de", "W3"), ("mm1", "W2")])
def test_law_or_weighting_mismatch_warns_naming_both(tmp_path, run, law, weighting):
    sup = PPOSupervisor.from_dir(_copy(run, tmp_path / "r", CFG))
    env = FlexBaseEnv(maneuver="T", law=law, weighting=weighting, duration_factor=1.0)
    with pytest.warns(UserWarning, match=r"rw_de/W1") as rec:
        rollout(env, sup)
    msg = str(rec[0].message)
    assert f"{law}/{weighting}" in msg


def test_matching_law_and_weighting_does_not_warn(tmp_path, run):
    sup = PPOSupervisor.from_dir(_copy(run, tmp_path / "r", CFG))
    env = FlexBaseEnv(maneuver="T", law="rw_de", weighting="W1", duration_factor=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rollout(env, sup)


def _with_meta(env_config: dict) -> dict:
    return {
        **CFG,
        "meta": {"env_config": {"law": "rw_de", "weighting": "W1", "dt": 0.01, **env_config}},
    }


@pytest.mark.parametrize(
    "meta,env_kw,expect",
    [
        (
            {},
            {},
            ["wrench_metric joint", "0.01 s"],
        ),  # before the options: v0's joint, control_dt = dt
        (
            {"wrench_metric": "modal", "control_dt": 0.001},
            {"wrench_metric": "joint"},
            ["wrench_metric modal"],
        ),
        ({"wrench_metric": "modal", "control_dt": 0.001}, {"control_dt": 0.002}, ["0.001 s"]),
    ],
)
def test_sampling_or_metric_mismatch_warns(tmp_path, run, meta, env_kw, expect):
    sup = PPOSupervisor.from_dir(_copy(run, tmp_path / "r", _with_meta(meta)))
    env = FlexBaseEnv(maneuver="T", duration_factor=1.0, **env_kw)
    with pytest.warns(UserWarning) as rec:
        rollout(env, sup)
    msgs = " | ".join(str(r.message) for r in rec)
    assert all(e in msgs for e in expect), msgs
    assert len(rec) == len(expect)


def test_matching_sampling_and_metric_do_not_warn(tmp_path, run):
    sup = PPOSupervisor.from_dir(_copy(run, tmp_path / "r", _with_meta({})))  # trained on v0
    env = FlexBaseEnv(maneuver="T", duration_factor=1.0, defaults=V0_ENV_SETTINGS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rollout(env, sup)


def test_shipped_policies_know_their_training_settings():
    # ppo: trained on the v1 defaults (modal B+, law every 1 ms); ppo_v0: on FlexBase-v0
    sup = make_supervisor("ppo")
    assert sup.trained_sampling == {"wrench_metric": "modal", "control_period": 0.001}
    assert sup.obs_features == ["intensity"]  # it computes its extra inputs from the env's
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rollout(FlexBaseEnv(maneuver="T", duration_factor=1.0), sup)  # v1: no warning
    old = make_supervisor("ppo_v0")
    assert old.trained_sampling == {"wrench_metric": "joint", "control_period": 0.01}
    with pytest.warns(UserWarning, match="wrench_metric joint but runs with modal"):
        rollout(FlexBaseEnv(maneuver="T", duration_factor=1.0), old)

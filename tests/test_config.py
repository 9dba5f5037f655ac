"""Validated configuration: every rejected input raises ConfigError naming the key
(as a dotted path) and what is allowed; the shipped YAML files load and hold the thesis' numbers."""

from __future__ import annotations

import copy
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from flexbase.configs import CONFIG_DIR

import flexbase_env  # noqa: F401
from flexbase_env.config import (
    GENERATED_DEFAULTS,
    ConfigError,
    EnvConfig,
    ManeuverConfig,
    ModelConfig,
    RandomManeuverConfig,
    from_dict,
    generated_defaults,
    load_env_config,
    load_model_config,
    parse_yaml,
    read_yaml,
    to_dict,
)
from flexbase_env.env import FlexBaseEnv
from flexbase_env.maneuver import load_random_config, named_maneuver, resolve_maneuver
from flexbase_env.model import FlexBaseModel


def table2() -> dict:
    return copy.deepcopy(read_yaml("model/table2.yaml"))


def with_link(i: int, **kw) -> dict:
    d = table2()
    d["links"][i].update(kw)
    return d


def expect(fn, key: str, allowed: str | None = None):
    """fn() raises ConfigError whose message names ``key`` and shows ``allowed``."""
    with pytest.raises(ConfigError) as exc:
        fn()
    msg = str(exc.value)
    assert key in msg, f"key {key!r} not named in {msg!r}"
    if allowed is not None:
        assert allowed in msg, f"allowed range {allowed!r} not shown in {msg!r}"
    return msg


# ---------------------------------------------------------------------------- unknown keys
def test_unknown_key_model():
    msg = expect(lambda: load_model_config({**table2(), "colour": "red"}), "colour", "allowed keys")
    assert msg.startswith("model:")
    assert "stiffness" in msg  # the allowed keys are listed


def test_unknown_key_model_link():
    expect(lambda: load_model_config(with_link(3, colour="red")), "model.links[3]", "colour")


def test_unknown_key_env():
    msg = expect(lambda: load_env_config(foo=1), "foo", "allowed keys")
    assert msg.startswith("env:") and "dt" in msg


def test_unknown_key_reward():
    msg = expect(
        lambda: load_env_config(reward={"energy_weight": 1.0, "bonus": 3}), "env.reward", "bonus"
    )
    assert "termination_weight" in msg


def test_unknown_key_maneuver():
    msg = expect(
        lambda: resolve_maneuver({"payload_mass": 10.0, "duration": 3}), "maneuver", "duration"
    )
    assert "T_m" in msg


def test_unknown_key_random_maneuver():
    expect(
        lambda: load_random_config({"T_m": [2.0, 3.0], "speed": [1, 2]}), "random_maneuver", "speed"
    )


def test_not_a_mapping():
    expect(lambda: load_env_config(reward=[1, 2, 3]), "env.reward", "mapping")
    expect(
        lambda: load_model_config({**table2(), "links": [1, 2, 3, 4, 5]}),
        "model.links[0]",
        "mapping",
    )


def test_missing_file():
    expect(lambda: load_model_config("model/nope.yaml"), "nope.yaml", "not found")


# ---------------------------------------------------------------------------- wrong types
@pytest.mark.parametrize("value", ["0.01", True, None, [0.01]])
def test_wrong_type_for_number(value):
    expect(lambda: load_env_config(dt=value), "env.dt", "[0.0001, 0.05]")


def test_bool_for_number_in_model():
    expect(
        lambda: load_model_config({**table2(), "damping_ratio": False}),
        "model.damping_ratio",
        "[0.0, 1.0)",
    )
    expect(lambda: load_model_config(with_link(0, mass=True)), "model.links[0].mass", "(0.0, inf)")


def test_wrong_type_for_integer():
    expect(lambda: load_env_config(substeps=2.5), "env.substeps", "integer")
    expect(lambda: load_env_config(substeps="4"), "env.substeps", "integer")
    expect(lambda: load_env_config(substeps=0), "env.substeps", "[1, 1000]")


def test_wrong_type_for_string_and_list():
    expect(lambda: load_env_config(law=3), "env.law", "string")
    expect(lambda: load_model_config({**table2(), "stiffness": "1e6"}), "model.stiffness", "list")
    expect(
        lambda: load_model_config({**table2(), "stiffness": ["a", 1.0]}),
        "model.stiffness[0]",
        "number",
    )


@pytest.mark.parametrize(
    "key,value,n",
    [
        ("stiffness", [1e6, 2e6, 3e6], "2"),
        ("base_nominal_deg", [60.0], "2"),
        ("robot_initial_deg", [0.0, 75.0], "3"),
        ("gravity", [], "2"),
    ],
)
def test_wrong_list_length(key, value, n):
    expect(
        lambda: load_model_config({**table2(), key: value}), f"model.{key}", f"list of {n} values"
    )


def test_wrong_number_of_links():
    d = table2()
    d["links"] = d["links"][:4]
    expect(lambda: load_model_config(d), "model.links", "5")


def test_maneuver_list_length():
    expect(
        lambda: resolve_maneuver({"payload_mass": 0.0, "d_m": [0.1, 0.2, 0.3], "T_m": 3.0}),
        "maneuver.d_m",
        "list of 2 values",
    )


# ---------------------------------------------------------------------------- non-physical
@pytest.mark.parametrize("i", [0, 2, 4])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_mass_not_positive(i, value):
    expect(
        lambda: load_model_config(with_link(i, mass=value)), f"model.links[{i}].mass", "(0.0, inf)"
    )


@pytest.mark.parametrize("value", [0.0, -0.5])
def test_length_not_positive(value):
    expect(
        lambda: load_model_config(with_link(1, length=value)), "model.links[1].length", "(0.0, inf)"
    )


def test_inertia_and_com_fraction():
    expect(
        lambda: load_model_config(with_link(2, inertia=-1.0)),
        "model.links[2].inertia",
        "[0.0, inf)",
    )
    expect(
        lambda: load_model_config(with_link(2, com_fraction=1.5)),
        "model.links[2].com_fraction",
        "[0.0, 1.0]",
    )


@pytest.mark.parametrize("value", [0.0, -1.0, -1e-9, 2.0, float("nan")])
def test_dt_not_in_range(value):
    expect(lambda: load_env_config(dt=value), "env.dt", "[0.0001, 0.05]")


@pytest.mark.parametrize("idx", [0, 1])
def test_negative_stiffness(idx):
    d = table2()
    d["stiffness"][idx] = -1.0
    expect(lambda: load_model_config(d), f"model.stiffness[{idx}]", "[0.0, inf)")


def test_zero_stiffness_allowed():
    d = table2()
    d["stiffness"] = [0.0, 0.0]
    assert load_model_config(d).stiffness == (0.0, 0.0)


@pytest.mark.parametrize("value", [1.0, -0.1, 1.5])
def test_damping_ratio_outside_unit_interval(value):
    expect(
        lambda: load_model_config({**table2(), "damping_ratio": value}),
        "model.damping_ratio",
        "[0.0, 1.0)",
    )


@pytest.mark.parametrize("value", [0.0, 0.999])
def test_damping_ratio_edges_allowed(value):
    assert load_model_config({**table2(), "damping_ratio": value}).damping_ratio == value


def test_unknown_law():
    msg = expect(lambda: load_env_config(law="pid"), "env.law", "must be one of")
    for name in ("baseline", "gpm", "mm1", "rpa_de", "rw_de"):
        assert name in msg
    assert "pid" in msg


def test_unknown_weighting():
    msg = expect(lambda: load_env_config(weighting="W4"), "env.weighting", "must be one of")
    assert all(w in msg for w in ("W1", "W2", "W3"))


def test_hard_limit_below_joint_speed_limit():
    msg = expect(
        lambda: load_env_config(hard_speed_limit_deg_s=100.0),
        "env.hard_speed_limit_deg_s",
        "joint_speed_limit_deg_s",
    )
    assert ">=" in msg and "135" in msg
    # equal is allowed
    assert load_env_config(hard_speed_limit_deg_s=135.0).hard_speed_limit_deg_s == 135.0


@pytest.mark.parametrize("key", ["joint_speed_limit_deg_s", "hard_speed_limit_deg_s"])
def test_speed_limits_positive(key):
    expect(lambda: load_env_config(**{key: 0.0}), f"env.{key}", "(0.0,")


@pytest.mark.parametrize("key", ["energy_weight", "speed_weight", "termination_weight"])
def test_negative_reward_weight(key):
    expect(lambda: load_env_config(reward={key: -1.0}), f"env.reward.{key}", "[0.0, inf)")


def test_negative_payload():
    expect(
        lambda: resolve_maneuver({"payload_mass": -1.0, "d_m": [0.1, 0.0], "T_m": 3.0}),
        "maneuver.payload_mass",
        "[0.0, 30000.0]",
    )
    expect(lambda: FlexBaseModel(payload_mass=-5.0), "payload_mass", "[0, inf)")
    expect(lambda: FlexBaseModel(payload_mass=float("nan")), "payload_mass", "[0, inf)")


@pytest.mark.parametrize("value", [0.0, -3.0, 1e4])
def test_maneuver_duration(value):
    expect(
        lambda: resolve_maneuver({"payload_mass": 0.0, "d_m": [0.1, 0.0], "T_m": value}),
        "maneuver.T_m",
        "[0.1, 600.0]",
    )


def test_unknown_named_maneuver():
    msg = expect(lambda: resolve_maneuver("Z"), "maneuver", "'T'")
    assert "random" in msg and "'Y'" in msg


def test_random_ranges_low_above_high():
    expect(lambda: load_random_config({"T_m": [4.0, 3.0]}), "random_maneuver.T_m", "low <= high")
    expect(
        lambda: load_random_config({"payload_mass": [-1.0, 10.0]}),
        "random_maneuver.payload_mass[0]",
        "[0.0, 30000.0]",
    )


def test_config_error_is_value_error():
    assert issubclass(ConfigError, ValueError)


# ---------------------------------------------------------------------------- through the env
def test_gym_make_negative_dt():
    msg = expect(lambda: gym.make("FlexBase-v1", dt=-1), "env.dt", "[0.0001, 0.05]")
    assert "-1" in msg


def test_gym_make_unknown_keyword():
    expect(lambda: gym.make("FlexBase-v1", foo=1), "foo", "allowed keys")


def test_gym_make_bad_law_weighting_maneuver():
    expect(lambda: gym.make("FlexBase-v1", law="nope"), "env.law", "must be one of")
    expect(lambda: gym.make("FlexBase-v1", weighting="W0"), "env.weighting", "must be one of")
    expect(lambda: gym.make("FlexBase-v1", maneuver="X"), "maneuver", "'T'")
    expect(
        lambda: gym.make(
            "FlexBase-v1", maneuver={"payload_mass": -2.0, "d_m": [0.1, 0.0], "T_m": 3.0}
        ),
        "maneuver.payload_mass",
        "[0.0, 30000.0]",
    )
    expect(
        lambda: gym.make("FlexBase-v1", model={**table2(), "damping_ratio": 1.0}),
        "model.damping_ratio",
        "[0.0, 1.0)",
    )
    expect(
        lambda: gym.make("FlexBase-v1", config={"reward": {"energy_weight": "x"}}),
        "env.reward.energy_weight",
        "number",
    )


def test_reset_option_bad_maneuver():
    env = FlexBaseEnv()
    expect(
        lambda: env.reset(
            options={"maneuver": {"payload_mass": 0.0, "d_m": [0.1, 0.0], "T_m": -1.0}}
        ),
        "maneuver.T_m",
        "[0.1, 600.0]",
    )


def test_env_overrides_reach_the_config():
    env = FlexBaseEnv(
        maneuver="Y", law="gpm", weighting="W3", dt=0.005, reward={"energy_weight": 2.0}
    )
    assert env.config.law == "gpm" and env.config.weighting == "W3" and env.config.dt == 0.005
    assert env.config.reward.energy_weight == 2.0 and env.config.reward.speed_weight == 10.0


# ---------------------------------------------------------------------------- shipped YAML
def test_table2_yaml_matches_thesis():
    cfg = load_model_config("model/table2.yaml")
    assert cfg == load_model_config()  # the default
    lengths = [lk.length for lk in cfg.links]
    masses = [lk.mass for lk in cfg.links]
    inertias = [lk.inertia for lk in cfg.links]
    assert lengths == [6.4, 7.1, 1.0, 0.5, 0.5]
    assert masses == [138.6, 87.6, 56.8, 34.1, 22.7]
    assert inertias == [471.8, 363.4, 56.8, 34.1, 22.7]
    assert all(lk.com_fraction == 0.5 for lk in cfg.links)
    assert cfg.stiffness == (1.02e6, 2.6e6)
    assert cfg.damping_ratio == 0.02
    assert cfg.gravity == (0.0, 0.0)
    # base inertias ≈ m L²/12 within 2 % (uniform rods about their centre, Table II)
    for lk in cfg.links[:2]:
        assert lk.inertia == pytest.approx(lk.mass * lk.length**2 / 12, rel=0.02)


def test_env_defaults():
    cfg = load_env_config()
    assert cfg == EnvConfig() == load_env_config({})
    assert cfg.dt == 0.01 and cfg.joint_speed_limit_deg_s == 135.0  # θ̇_max of App. G
    assert cfg.duration_factor == 2.0


@pytest.mark.parametrize(
    "name,payload,d_m,T_m",
    [
        ("T", 1133.98, (-0.78, 0.15), 3.0),
        ("Y", 453.59, (-1.12, 0.06), 3.5),
    ],
)
def test_maneuver_yaml_matches_thesis(name, payload, d_m, T_m):
    m = named_maneuver(name)
    assert m == resolve_maneuver(name)
    assert m.name == name
    assert m.payload_mass == payload
    assert m.d_m == d_m
    assert m.T_m == T_m
    assert m.robot_initial_deg is None
    lb = {"T": 2500, "Y": 1000}[name]
    assert payload == pytest.approx(lb * 0.45359237, abs=0.01)


def test_random_yaml_loads():
    cfg = load_random_config()
    assert isinstance(cfg, RandomManeuverConfig)
    for key in ("payload_mass", "distance", "direction_deg", "T_m"):
        lo, hi = getattr(cfg, key)
        assert lo <= hi
    assert cfg == from_dict(RandomManeuverConfig, read_yaml("maneuvers/random.yaml"))


@pytest.mark.parametrize(
    "path",
    sorted(
        p.relative_to(CONFIG_DIR).as_posix()
        for p in (Path(CONFIG_DIR) / "maneuvers").glob("*.yaml")
    ),
)
def test_every_maneuver_yaml_loads(path):
    data = read_yaml(path)
    cls = RandomManeuverConfig if path.endswith("random.yaml") else ManeuverConfig
    obj = from_dict(cls, data, path)
    assert from_dict(cls, to_dict(obj)) == obj  # round trip


def test_to_dict_round_trip():
    for cls, obj in ((ModelConfig, load_model_config()), (EnvConfig, load_env_config())):
        assert from_dict(cls, to_dict(obj)) == obj
    m = FlexBaseModel(payload_mass=0.0)
    assert np.all(np.isfinite(m.omega))


@pytest.mark.parametrize("rel", sorted(generated_defaults()))
def test_generated_default_files_are_current(rel):
    """configs/ files that list defaults are generated from the dataclasses (one copy of each
    default): the file on disk is the generated text, and it loads back to the defaults."""
    text = generated_defaults()[rel]
    assert (Path(CONFIG_DIR) / rel).read_text() == text, (
        f"run `python -m flexbase.configs` to regenerate {rel}"
    )
    target = GENERATED_DEFAULTS[rel][0]
    mod, name = target.split(":")
    cls = getattr(__import__(mod, fromlist=[name]), name)
    assert from_dict(cls, parse_yaml(text)) == cls()


def test_yaml_numbers_as_people_write_them():
    data = parse_yaml(
        "a: 5e-3\nb: 1.0e9\nc: 3e-4\nd: -2E+2\ne: 1\nf: .5\ng: 1_000\nh: '5e-3'\ni: .inf"
    )
    assert data == {
        "a": 5e-3,
        "b": 1.0e9,
        "c": 3e-4,
        "d": -200.0,
        "e": 1,
        "f": 0.5,
        "g": 1000,
        "h": "5e-3",
        "i": float("inf"),
    }
    assert type(data["e"]) is int and type(data["a"]) is float
    assert load_env_config(parse_yaml("dt: 5e-3\nsigma_min_tol: 1e-4")).dt == 5e-3


def test_yaml_file_with_exponent_numbers(tmp_path):
    p = tmp_path / "env.yaml"
    p.write_text("dt: 5e-3\npinv_rtol: 1e-7\nreward: {energy_weight: 2e0}\n")
    cfg = load_env_config(str(p))
    assert (cfg.dt, cfg.pinv_rtol, cfg.reward.energy_weight) == (5e-3, 1e-7, 2.0)


def test_numpy_scalars_accepted():
    cfg = load_env_config(
        dt=np.float64(0.005),
        substeps=np.int64(4),
        law=np.str_("gpm"),
        reward={"baseline_subtract": np.bool_(True)},
    )
    assert (cfg.dt, cfg.substeps, cfg.law, cfg.reward.baseline_subtract) == (0.005, 4, "gpm", True)
    assert type(cfg.substeps) is int and type(cfg.dt) is float
    assert load_env_config(dt=np.float32(0.01), control_dt=None).dt == pytest.approx(0.01, rel=1e-7)
    env = gym.make("FlexBase-v0", dt=np.float32(0.01), substeps=np.int64(4))
    assert env.unwrapped.config.substeps == 4
    expect(lambda: load_env_config(substeps=np.float64(4.0)), "env.substeps", "integer")
    expect(lambda: load_env_config(dt=np.bool_(True)), "env.dt", "number")
    expect(lambda: load_env_config(dt=np.float64("nan")), "env.dt", "[0.0001, 0.05]")


def test_laws_and_weightings_defined_once():
    from flexbase_env import laws

    assert (
        laws.LAWS is flexbase_env.config.LAWS and laws.WEIGHTINGS is flexbase_env.config.WEIGHTINGS
    )
    assert [laws.LAW_IDS[n] for n in flexbase_env.config.LAWS] == list(range(5))

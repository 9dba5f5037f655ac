"""The training YAML (rl-zoo style PPO hyperparameters plus the env section), validated.

Every key is checked: an unknown key, a wrong type or a value out of range raises
:class:`TrainConfigError` naming the key (dotted path) and the allowed set or range. Missing
keys take the defaults of :data:`DEFAULTS`. Example (``configs/train/ppo.yaml``)::

    env:
      law: rw_de
      weighting: W1
      maneuver_mix: {T: 0.25, Y: 0.25, random: 0.5}
      gamma_min: 1.0e-5
      overrides: {reward: {speed_weight: 10.0}}   # any EnvConfig key (configs/env/default.yaml)
      random_maneuver: null                      # ranges of the generator (default: configs/maneuvers/random.yaml)
    n_envs: 4
    n_timesteps: 300000
    policy: MlpPolicy
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: 0.0}
    init_action: 0.8               # initial mean action (bias of the action layer), null: 0
    learning_rate: 3.0e-4          # or "lin_3.0e-4" (linear decay to 0, rl-zoo style)
    n_steps: 1024
    ...
    normalize: {norm_obs: true, norm_reward: true}
    seed: 0
    eval: {freq: 20000, n_random: 8, seed: 1000}
    checkpoint_freq: 50000

Seeds. Training env ``i`` (of ``n_envs``) is seeded with ``seed + i``: its random maneuvers are
drawn by the env's ``np_random`` = ``default_rng(seed + i)``, and its maneuver mix by
``default_rng([seed + i, MIX_SEED_TAG])``. The validation set of EvalCallback (T, Y and
``eval.n_random`` random maneuvers) is drawn ONCE from ``default_rng(eval.seed)``; the config
check requires ``eval.seed`` outside ``[seed, seed + n_envs)`` so that the validation stream is
never one of the training streams (random maneuvers are continuous draws, so distinct streams
give distinct maneuvers).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from flexbase_env.config import ConfigError, load_env_config
from flexbase_env.maneuver import load_random_config

MANEUVER_NAMES = ("T", "Y", "random")
POLICIES = ("MlpPolicy",)
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")
VEC_ENV_CLASSES = ("dummy", "subproc")


class TrainConfigError(ConfigError):
    """The training config has an unknown key, a wrong type or a value out of range."""


# ------------------------------------------------------------------------ defaults
DEFAULTS: dict[str, Any] = {
    "env": {
        "law": "rw_de",
        "weighting": "W1",
        "maneuver_mix": {"T": 0.25, "Y": 0.25, "random": 0.5},
        "gamma_min": 1.0e-5,
        "overrides": {},
        "random_maneuver": None,
    },
    "n_envs": 4,
    "vec_env": "dummy",
    "n_timesteps": 300_000,
    "policy": "MlpPolicy",
    "policy_kwargs": {"net_arch": [64, 64], "activation_fn": "tanh", "log_std_init": 0.0,
                      "ortho_init": True},
    "init_action": None,
    "learning_rate": 3.0e-4,
    "n_steps": 1024,
    "batch_size": 256,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "ent_coef": 0.0,
    "vf_coef": 0.5,
    "max_grad_norm": 0.5,
    "clip_range": 0.2,
    "n_epochs": 10,
    "normalize": {"norm_obs": True, "norm_reward": True, "clip_obs": 10.0, "clip_reward": 10.0},
    "seed": 0,
    "eval": {"freq": 20_000, "n_random": 8, "seed": 1000, "deterministic": True},
    "checkpoint_freq": 50_000,
    "tensorboard": True,
    "torch_threads": 1,
    "device": "cpu",
}


# ------------------------------------------------------------------------ checkers
def _err(path: str, what: str, v: Any) -> TrainConfigError:
    return TrainConfigError(f"{path}: {what}, got {v!r}")


def _int(lo: int | None = None, hi: int | None = None):
    def check(path: str, v: Any) -> int:
        rng = f"in [{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
        if isinstance(v, bool) or not isinstance(v, int):
            raise _err(path, f"expected an integer {rng}", v)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise _err(path, f"must be an integer {rng}", v)
        return int(v)
    return check


def _float(lo: float | None = None, hi: float | None = None, lo_open=False, hi_open=False):
    def check(path: str, v: Any) -> float:
        rng = (f"in {'(' if lo_open or lo is None else '['}{lo if lo is not None else '-inf'}, "
               f"{hi if hi is not None else 'inf'}{')' if hi_open or hi is None else ']'}")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise _err(path, f"expected a number {rng}", v)
        v = float(v)
        bad = (not math.isfinite(v) or (lo is not None and (v < lo or (lo_open and v == lo)))
               or (hi is not None and (v > hi or (hi_open and v == hi))))
        if bad:
            raise _err(path, f"must be a finite number {rng}", v)
        return v
    return check


def _bool(path: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise _err(path, "expected true or false", v)
    return v


def _choice(choices: tuple):
    def check(path: str, v: Any) -> str:
        if v not in choices:
            raise _err(path, f"must be one of {list(choices)}", v)
        return v
    return check


def _schedule(path: str, v: Any):
    """A positive number, or ``"lin_<x>"`` (linear decay from x to 0)."""
    if isinstance(v, str):
        if v.startswith("lin_"):
            _float(0.0, lo_open=True)(path, _parse_float(path, v[4:]))
            return v
        raise _err(path, "expected a positive number or 'lin_<number>'", v)
    return _float(0.0, lo_open=True)(path, v)


def _parse_float(path: str, s: str) -> float:
    try:
        return float(s)
    except ValueError:
        raise _err(path, "expected a positive number or 'lin_<number>'", s) from None


def _net_arch(path: str, v: Any):
    def layers(p, x):
        if isinstance(x, (str, bytes)) or not isinstance(x, (list, tuple)) or not x:
            raise _err(p, "expected a non-empty list of layer sizes (integers >= 1)", x)
        return [_int(1, 4096)(f"{p}[{i}]", n) for i, n in enumerate(x)]
    if isinstance(v, Mapping):
        unknown = sorted(set(v) - {"pi", "vf"})
        if unknown:
            raise TrainConfigError(f"{path}: unknown key(s) {unknown}; allowed keys are ['pi', 'vf']")
        return {k: layers(f"{path}.{k}", v[k]) for k in ("pi", "vf") if k in v}
    return layers(path, v)


def _maneuver_mix(path: str, v: Any) -> dict[str, float]:
    if not isinstance(v, Mapping) or not v:
        raise _err(path, f"expected a non-empty mapping of {list(MANEUVER_NAMES)} to probabilities", v)
    out = {}
    for k, p in v.items():
        if k not in MANEUVER_NAMES:
            raise TrainConfigError(f"{path}: unknown maneuver {k!r}; allowed keys are {list(MANEUVER_NAMES)}")
        out[k] = _float(0.0)(f"{path}.{k}", p)
    if sum(out.values()) <= 0:
        raise _err(path, "probabilities must not all be zero", v)
    return out


def _env_overrides(path: str, v: Any) -> dict:
    if v is None:
        return {}
    if not isinstance(v, Mapping):
        raise _err(path, "expected a mapping of env config keys (see configs/env/default.yaml)", v)
    if "law" in v or "weighting" in v:
        raise TrainConfigError(f"{path}: set law/weighting in env.law / env.weighting, not in overrides")
    try:
        load_env_config(None, **dict(v))
    except ConfigError as exc:
        raise TrainConfigError(f"{path}: {exc}") from None
    return copy.deepcopy(dict(v))


def _random_maneuver(path: str, v: Any):
    if v is None:
        return None
    try:
        load_random_config(v)
    except ConfigError as exc:
        raise TrainConfigError(f"{path}: {exc}") from None
    return copy.deepcopy(dict(v))


def _section(schema: dict):
    def check(path: str, v: Any) -> dict:
        if v is None:
            v = {}
        if not isinstance(v, Mapping):
            raise _err(path, f"expected a mapping with keys {sorted(schema)}", v)
        return _validate(v, schema, path)
    return check


def _policy_kwargs_activation(path: str, v: Any) -> str:
    return _choice(ACTIVATIONS)(path, v)


SCHEMA: dict[str, Any] = {
    "env": _section({
        "law": _choice(("baseline", "gpm", "mm1", "rpa_de", "rw_de")),
        "weighting": _choice(("W1", "W2", "W3")),
        "maneuver_mix": _maneuver_mix,
        "gamma_min": _float(0.0, 1.0, lo_open=True, hi_open=True),
        "overrides": _env_overrides,
        "random_maneuver": _random_maneuver,
    }),
    "n_envs": _int(1, 64),
    "vec_env": _choice(VEC_ENV_CLASSES),
    "n_timesteps": _int(1),
    "policy": _choice(POLICIES),
    "policy_kwargs": _section({
        "net_arch": _net_arch,
        "activation_fn": _policy_kwargs_activation,
        "log_std_init": _float(-20.0, 5.0),
        "ortho_init": _bool,
    }),
    "init_action": lambda p, v: None if v is None else _float(-1.0, 1.0)(p, v),
    "learning_rate": _schedule,
    "n_steps": _int(2),
    "batch_size": _int(2),
    "gamma": _float(0.0, 1.0),
    "gae_lambda": _float(0.0, 1.0),
    "ent_coef": _float(0.0),
    "vf_coef": _float(0.0),
    "max_grad_norm": _float(0.0, lo_open=True),
    "clip_range": _schedule,
    "n_epochs": _int(1, 1000),
    "normalize": _section({
        "norm_obs": _bool,
        "norm_reward": _bool,
        "clip_obs": _float(0.0, lo_open=True),
        "clip_reward": _float(0.0, lo_open=True),
    }),
    "seed": _int(0, 2**31 - 1),
    "eval": _section({
        "freq": _int(0),
        "n_random": _int(0, 1000),
        "seed": _int(0, 2**31 - 1),
        "deterministic": _bool,
    }),
    "checkpoint_freq": _int(0),
    "tensorboard": _bool,
    "torch_threads": _int(0, 256),
    "device": _choice(("cpu", "cuda", "auto")),
}


def _validate(data: Mapping, schema: dict, path: str = "") -> dict:
    unknown = sorted(str(k) for k in set(data) - set(schema))
    if unknown:
        where = f"{path}: " if path else ""
        raise TrainConfigError(f"{where}unknown key(s) {unknown}; allowed keys are {sorted(schema)}")
    return {k: schema[k](f"{path}.{k}" if path else k, v) for k, v in data.items()}


def _merge(base: dict, over: Mapping) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict) and k not in ("maneuver_mix", "overrides"):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def validate_config(data: Mapping | None) -> dict:
    """Check ``data`` against :data:`SCHEMA` and fill in :data:`DEFAULTS` (returns a new dict)."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise TrainConfigError(f"training config: expected a mapping, got {type(data).__name__}")
    data = {k: v for k, v in data.items() if k != "meta"}  # written by the trainer, ignored
    checked = _validate(data, SCHEMA)
    cfg = _merge(DEFAULTS, checked)
    # cross-key checks
    if cfg["batch_size"] > cfg["n_steps"] * cfg["n_envs"]:
        raise TrainConfigError(
            f"batch_size: must be <= n_steps * n_envs ({cfg['n_steps'] * cfg['n_envs']}), "
            f"got {cfg['batch_size']}")
    seed, n_envs, eval_seed = cfg["seed"], cfg["n_envs"], cfg["eval"]["seed"]
    if seed <= eval_seed < seed + n_envs:
        raise TrainConfigError(
            f"eval.seed: must lie outside the training env seeds [seed, seed + n_envs) = "
            f"[{seed}, {seed + n_envs}) so that the validation maneuvers are not training draws, "
            f"got {eval_seed}")
    return cfg


def load_config(path: str | Path | None = None, **overrides: Any) -> dict:
    """Read and validate a training YAML; ``overrides`` replace top-level keys (CLI flags)."""
    data: dict = {}
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise TrainConfigError(f"training config file not found: {path}")
        with open(p) as fh:
            data = yaml.safe_load(fh) or {}
        if not isinstance(data, dict):
            raise TrainConfigError(f"{p}: expected a YAML mapping at top level")
    data = dict(data)
    for k, v in overrides.items():
        if v is not None:
            data[k] = v
    return validate_config(data)

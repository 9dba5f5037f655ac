"""The training YAML (rl-zoo style PPO hyperparameters plus the env section), validated.

Every key is checked: an unknown key, a wrong type or a value out of range raises
:class:`~flexbase_env.config.ConfigError` naming the key (dotted path) and the allowed set or
range. The config is the dataclass :class:`TrainConfig` of the one config engine
(:mod:`flexbase_env.config`); missing keys take its defaults. Example (``configs/train/ppo.yaml``)::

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

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexbase.supervisors.gamma_map import GAMMA_MIN
from flexbase.supervisors.obs_features import check_obs_features
from flexbase.supervisors.ppo import ALGOS
from flexbase.supervisors.residual import (
    BASES,
    FEATURE_SETS,
    GATE_FEATURES,
    MAX_HIDDEN,
    check_speed_guard,
)

from flexbase_env.config import (
    LAWS,
    WEIGHTINGS,
    ConfigError,
    check_env_overrides,
    from_dict,
    number,
    read_yaml,
    setting,
    to_dict,
)
from flexbase_env.maneuver import load_random_config

from .wrappers import check_maneuver_mix

POLICIES = ("MlpPolicy",)
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")
VEC_ENV_CLASSES = ("dummy", "subproc", "batched")


# ------------------------------------------------------------------------ custom checks
def _schedule(path: str, v: Any) -> float | str:
    """A positive number, or ``"lin_<x>"`` (linear decay from x to 0)."""
    if isinstance(v, str):
        if not v.startswith("lin_"):
            raise ConfigError(f"{path}: expected a positive number or 'lin_<number>', got {v!r}")
        try:
            x = float(v[4:])
        except ValueError:
            raise ConfigError(
                f"{path}: expected a positive number or 'lin_<number>', got {v!r}"
            ) from None
        number(path, x, 0.0, lo_open=True)
        return v
    return number(path, v, 0.0, lo_open=True)


def _layers(path: str, x: Any) -> list[int]:
    if isinstance(x, (str, bytes)) or not isinstance(x, (list, tuple)) or not x:
        raise ConfigError(
            f"{path}: expected a non-empty list of layer sizes (integers >= 1), got {x!r}"
        )
    out = []
    for i, n in enumerate(x):
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 4096:
            raise ConfigError(f"{path}[{i}]: expected an integer in [1, 4096], got {n!r}")
        out.append(int(n))
    return out


def _net_arch(path: str, v: Any) -> list[int] | dict[str, list[int]]:
    """A list of layer sizes, or ``{pi: [...], vf: [...]}``."""
    if isinstance(v, Mapping):
        unknown = sorted(set(v) - {"pi", "vf"})
        if unknown:
            raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed keys are ['pi', 'vf']")
        return {k: _layers(f"{path}.{k}", v[k]) for k in ("pi", "vf") if k in v}
    return _layers(path, v)


def _overrides(path: str, v: Any) -> dict:
    return check_env_overrides(path, v, hint="set law/weighting in env.law / env.weighting")


def _random_maneuver(path: str, v: Any) -> dict | None:
    if v is None:
        return None
    try:
        load_random_config(v)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return to_dict(dict(v))


# ------------------------------------------------------------------------ the config
@dataclass(frozen=True)
class TrainEnvConfig:
    law: str = setting("rw_de", choices=LAWS)
    weighting: str = setting("W1", choices=WEIGHTINGS)
    maneuver_mix: Any = setting(
        default_factory=lambda: {"T": 0.25, "Y": 0.25, "random": 0.5}, check=check_maneuver_mix
    )
    gamma_min: float = setting(GAMMA_MIN, 0.0, 1.0, lo_open=True, hi_open=True)
    overrides: Any = setting(default_factory=dict, check=_overrides)
    random_maneuver: Any = setting(None, check=_random_maneuver)
    #: extra observation features (flexbase.supervisors.obs_features), e.g. [intensity]
    obs_features: Any = setting(default_factory=list, check=check_obs_features)


@dataclass(frozen=True)
class PolicyKwargsConfig:
    net_arch: Any = setting(default_factory=lambda: [64, 64], check=_net_arch)
    activation_fn: str = setting("tanh", choices=ACTIVATIONS)
    log_std_init: float = setting(0.0, -20.0, 5.0)
    ortho_init: bool = True


@dataclass(frozen=True)
class NormalizeConfig:
    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = setting(10.0, 0.0, lo_open=True)
    clip_reward: float = setting(10.0, 0.0, lo_open=True)


@dataclass(frozen=True)
class EvalConfig:
    freq: int = setting(20_000, 0)
    n_random: int = setting(8, 0, 1000)
    seed: int = setting(1000, 0, 2**31 - 1)
    deterministic: bool = True


@dataclass(frozen=True)
class SACConfig:
    """The SAC-only hyperparameters (``algo: sac``; learning_rate, batch_size, gamma,
    policy_kwargs are the shared keys)."""

    buffer_size: int = setting(300_000, 1)
    learning_starts: int = setting(10_000, 0)
    train_freq: int = setting(1, 1)
    gradient_steps: int = setting(4, 1)
    tau: float = setting(0.005, 0.0, 1.0, lo_open=True)
    ent_coef: Any = setting("auto")
    target_entropy: Any = setting("auto")


def _speed_guard(path: str, value: Any) -> Any:
    try:
        return check_speed_guard(value)
    except ValueError as exc:
        raise ConfigError(f"{path}: {exc}") from None


@dataclass(frozen=True)
class ResidualESConfig:
    """CMA-ES training of the residual-fuzzy supervisor (``algo: residual_es``;
    :mod:`flexbase.train.residual_es`). Of the shared keys it uses ``env`` (law, weighting,
    overrides, random_maneuver; not the maneuver mix), ``seed`` (CMA-ES) and ``eval``
    (validation set)."""

    base_case: str = setting("auto", choices=("auto", "case1", "case2", "case3", "case4"))
    feature_set: str = setting("current", choices=tuple(FEATURE_SETS))
    hidden: int = setting(0, 0, MAX_HIDDEN)
    base: str = setting("case", choices=BASES)
    gate_features: str = setting("all", choices=GATE_FEATURES)
    scale: float = setting(1.0, 0.0, 10.0, lo_open=True)
    gamma_min: float = setting(1e-5, 0.0, 1.0, lo_open=True, hi_open=True)
    speed_guard: tuple[float, ...] | None = setting(
        None, 0.0, 2.0, length=2, check=_speed_guard, doc="null or [on, full] speed ratios"
    )
    guard_in_training: bool = setting(
        True, doc="false: the guard is written into the saved policies only (deploy-time)"
    )
    n_random: int = setting(96, 0, 10_000)
    train_seed: int = setting(3000, 0, 2**31 - 1)
    popsize: int = setting(24, 2, 10_000)
    generations: int = setting(60, 1, 100_000)
    sigma0: float = setting(0.3, 0.0, 10.0, lo_open=True)
    gate_sigma: float = setting(
        1.0, 0.0, 100.0, lo_open=True, doc="sigma0 multiplier on the mixture gate's parameters"
    )
    hinge: float = setting(2.0, 0.0)
    margin: float = setting(0.02, 0.0, 1.0)
    win_weight: float = setting(
        0.0, 0.0, doc="weight of the smoothed loss indicator in the score (0: the hinge alone)"
    )
    win_width: float = setting(0.02, 0.0, 1.0, lo_open=True, doc="its width in log ratio")
    speed_margin: float = setting(0.97, 0.5, 1.0)
    eval_every: int = setting(5, 1)


@dataclass(frozen=True)
class TrainConfig:
    """PPO on FlexBase-v1 (rl-zoo style hyperparameters plus the env section)."""

    _IGNORED_KEYS = ("meta",)  # written by the trainer into the run's config.yaml

    algo: str = setting("ppo", choices=(*ALGOS, "residual_es"))
    env: TrainEnvConfig = setting(default_factory=TrainEnvConfig)
    n_envs: int = setting(4, 1, 256)
    vec_env: str = setting("dummy", choices=VEC_ENV_CLASSES)
    n_timesteps: int = setting(300_000, 1)
    policy: str = setting("MlpPolicy", choices=POLICIES)
    policy_kwargs: PolicyKwargsConfig = setting(default_factory=PolicyKwargsConfig)
    init_action: float | None = setting(None, -1.0, 1.0)
    learning_rate: Any = setting(3.0e-4, check=_schedule)
    n_steps: int = setting(1024, 2)
    batch_size: int = setting(256, 2)
    gamma: float = setting(0.99, 0.0, 1.0)
    gae_lambda: float = setting(0.95, 0.0, 1.0)
    ent_coef: float = setting(0.0, 0.0)
    vf_coef: float = setting(0.5, 0.0)
    max_grad_norm: float = setting(0.5, 0.0, lo_open=True)
    clip_range: Any = setting(0.2, check=_schedule)
    n_epochs: int = setting(10, 1, 1000)
    normalize: NormalizeConfig = setting(default_factory=NormalizeConfig)
    seed: int = setting(0, 0, 2**31 - 1)
    eval: EvalConfig = setting(default_factory=EvalConfig)
    sac: SACConfig = setting(default_factory=SACConfig)
    residual_es: ResidualESConfig = setting(default_factory=ResidualESConfig)
    checkpoint_freq: int = setting(50_000, 0)
    tensorboard: bool = True
    torch_threads: int = setting(1, 0, 256)
    device: str = setting("cpu", choices=("cpu", "cuda", "auto"))

    def _check(self, path: str) -> None:
        if self.batch_size > self.n_steps * self.n_envs:
            raise ConfigError(
                f"batch_size: must be <= n_steps * n_envs ({self.n_steps * self.n_envs}), "
                f"got {self.batch_size}"
            )
        if self.env.obs_features and self.vec_env == "batched":
            raise ConfigError(
                "env.obs_features: not supported with vec_env: batched (use dummy or subproc), "
                f"got {self.env.obs_features}"
            )
        seed, n_envs, eval_seed = self.seed, self.n_envs, self.eval.seed
        if seed <= eval_seed < seed + n_envs:
            raise ConfigError(
                f"eval.seed: must lie outside the training env seeds [seed, seed + n_envs) = "
                f"[{seed}, {seed + n_envs}) so that the validation maneuvers are not training "
                f"draws, got {eval_seed}"
            )


#: the defaults as a plain dict (derived from :class:`TrainConfig`, not a second copy)
DEFAULTS: dict[str, Any] = to_dict(TrainConfig())


def validate_config(data: Mapping | None) -> dict:
    """Check ``data`` (a mapping; missing keys take the defaults, a ``meta`` key is ignored)
    and return the complete config as a plain dict (a new one)."""
    if data is not None and not isinstance(data, Mapping):
        raise ConfigError(f"training config: expected a mapping, got {type(data).__name__}")
    cfg = to_dict(from_dict(TrainConfig, data))
    return cfg


def load_config(path: str | Path | None = None, **overrides: Any) -> dict:
    """Read and validate a training YAML; ``overrides`` replace top-level keys (CLI flags)."""
    data = dict(read_yaml(path, "training config")) if path is not None else {}
    for k, v in overrides.items():
        if v is not None:
            data[k] = v
    return validate_config(data)

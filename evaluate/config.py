"""The evaluation config: :class:`EvaluateConfig` on the one config engine
(:mod:`flexbase_env.config`). Its defaults are the dataclass defaults;
``configs/evaluate/default.yaml`` is generated from them. A user file (``--config``) overrides
any key; unknown keys, wrong types and values outside the allowed set raise
:class:`~flexbase_env.config.ConfigError` naming the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexbase_env.config import (
    LAWS,
    WEIGHTINGS,
    ConfigError,
    check_env_overrides,
    from_dict,
    read_yaml,
    setting,
)
from flexbase_env.maneuver import EVALUATION_SEED, resolve_maneuvers


def _supervisor_specs(path: str, specs: tuple) -> tuple:
    from flexbase.supervisors.registry import load_supervisor_config, parse_supervisor_config

    for i, s in enumerate(specs):
        if not isinstance(s, str) or not s:
            raise ConfigError(
                f"{path}[{i}]: expected a supervisor name, YAML file or run "
                f"directory (string), got {s!r}"
            )
        if s == "baseline":
            continue  # always run anyway
        try:
            parse_supervisor_config(load_supervisor_config(s), s)
        except ConfigError as exc:
            raise ConfigError(f"{path}[{i}]: {exc}") from None
    return specs


def _maneuver_specs(path: str, specs: tuple) -> tuple:
    for i, m in enumerate(specs):
        if not isinstance(m, (str, Mapping)):
            raise ConfigError(
                f"{path}[{i}]: expected 'T', 'Y', 'random:N' or a maneuver mapping, got {m!r}"
            )
    return specs


def _env(path: str, v: Any) -> dict:
    return check_env_overrides(
        path, v, hint="they are grid axes, set them with 'laws'/'weightings'"
    )


@dataclass(frozen=True)
class EvaluateConfig:
    supervisors: tuple[Any, ...] = setting(
        (
            "fixed_1e-5",
            "fixed_1e-2",
            "fixed_5e-2",
            "fuzzy_case1",
            "fuzzy_case2",
            "fuzzy_case3",
            "fuzzy_case4",
            "ppo",
        ),
        nonempty=True,
        check=_supervisor_specs,
        doc="names of configs/supervisors/*.yaml, fixed_<gamma>, YAML files or trained run "
        "directories (a missing PPO policy is skipped with a warning)",
    )
    maneuvers: tuple[Any, ...] = setting(
        ("T", "Y"),
        nonempty=True,
        check=_maneuver_specs,
        doc="T, Y, random:N (N seeded random maneuvers) or a maneuver mapping",
    )
    laws: tuple[str, ...] = setting(
        ("rw_de",),
        nonempty=True,
        choices=LAWS,
        doc=" | ".join(LAWS[1:]) + " (the baseline is always run)",
    )
    weightings: tuple[str, ...] = setting(
        ("W1",), nonempty=True, choices=WEIGHTINGS, doc=" | ".join(WEIGHTINGS)
    )
    env: Any = setting(
        default_factory=dict,
        check=_env,
        doc="FlexBase-v1 overrides (any env config key but law/weighting)",
    )
    random_seed: int = setting(
        EVALUATION_SEED,
        0,
        doc="seed of random:N (reserved for evaluation: training uses other seeds)",
    )
    jobs: int | None = setting(
        None, 1, doc="worker processes; null = os.cpu_count(), 1 = in-process"
    )
    out: str = setting(
        "results/evaluate", doc="output directory (relative to the current directory)"
    )
    plots: bool = setting(True, doc="write plots/*.png")
    progress: bool = setting(True, doc="progress bar")

    def _check(self, path: str) -> None:
        # maneuver entries: resolve once to fail early with a clear message (cheap)
        resolve_maneuvers(self.maneuvers, self.random_seed)


def validate(data: Mapping[str, Any], source: str = "evaluate") -> EvaluateConfig:
    """An :class:`EvaluateConfig` from a mapping (missing keys: the defaults)."""
    return from_dict(EvaluateConfig, data, source)


def load_evaluate_config(path: str | Path | None = None, **overrides: Any) -> EvaluateConfig:
    """The defaults, updated by the file ``path`` (if given), then by ``overrides``
    (``None`` values are ignored); validated as a whole. Errors name the file."""
    data = dict(read_yaml(path, "evaluate config")) if path is not None else {}
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return validate(data)
    except ConfigError as exc:
        if path is None:
            raise
        raise ConfigError(f"{path}: {exc}") from None

"""The evaluation config (``configs/evaluate/default.yaml``), validated.

Keys (all optional in a user file; missing keys take the default file's values):

| key | type | meaning |
|---|---|---|
| ``supervisors`` | list of names | ``configs/supervisors/<name>.yaml`` or ``fixed_<γ>`` |
| ``maneuvers`` | list | ``T``, ``Y``, ``random:N`` or a maneuver mapping |
| ``laws`` | list | among ``gpm``, ``mm1``, ``rpa_de``, ``rw_de`` (the baseline is always run) |
| ``weightings`` | list | among ``W1``, ``W2``, ``W3`` |
| ``env`` | mapping | FlexBase-v0 overrides (any env config key but ``law``/``weighting``) |
| ``random_seed`` | int ≥ 0 | seed of ``random:N`` (default 2026, reserved for evaluation) |
| ``jobs`` | int ≥ 1 or null | worker processes (null: ``os.cpu_count()``) |
| ``out`` | str | output directory |
| ``plots`` | bool | write the PNG plots |
| ``progress`` | bool | show the progress bar |
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from configs import CONFIG_DIR
from flexbase_env.config import ConfigError

from .grid import BASELINE, DEFAULT_RANDOM_SEED, check_env_overrides

DEFAULT_CONFIG = CONFIG_DIR / "evaluate" / "default.yaml"
STUDY_LAW_CHOICES = ("gpm", "mm1", "rpa_de", "rw_de")


@dataclass(frozen=True)
class EvaluateConfig:
    supervisors: tuple[str, ...] = ()
    maneuvers: tuple[Any, ...] = ("T", "Y")
    laws: tuple[str, ...] = ("rw_de",)
    weightings: tuple[str, ...] = ("W1",)
    env: Mapping[str, Any] = field(default_factory=dict)
    random_seed: int = DEFAULT_RANDOM_SEED
    jobs: int | None = None
    out: str = "results/evaluate"
    plots: bool = True
    progress: bool = True


ALLOWED_KEYS = tuple(f.name for f in dataclasses.fields(EvaluateConfig))


def _list(key: str, v: Any, item_check) -> tuple:
    if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple)):
        raise ConfigError(f"evaluate.{key}: expected a list, got {v!r}")
    if not v:
        raise ConfigError(f"evaluate.{key}: must not be empty")
    for i, x in enumerate(v):
        item_check(f"evaluate.{key}[{i}]", x)
    return tuple(v)


def _choice(choices):
    def check(path, x):
        if x not in choices:
            raise ConfigError(f"{path}: must be one of {list(choices)}, got {x!r}")
    return check


def _name(path, x):
    if not isinstance(x, str) or not x:
        raise ConfigError(f"{path}: expected a supervisor name (string), got {x!r}")


def _maneuver(path, x):
    if not isinstance(x, (str, Mapping)):
        raise ConfigError(f"{path}: expected 'T', 'Y', 'random:N' or a maneuver mapping, got {x!r}")


def validate(data: Mapping[str, Any], source: str = "evaluate config") -> EvaluateConfig:
    """An :class:`EvaluateConfig` from a mapping; unknown keys, wrong types and values outside
    the allowed set raise :class:`flexbase_env.config.ConfigError` naming the key."""
    from flexbase_env.laws import WEIGHTINGS
    from supervisors.registry import load_supervisor_config

    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - set(ALLOWED_KEYS))
    if unknown:
        raise ConfigError(f"{source}: unknown key(s) {unknown}; allowed keys are {sorted(ALLOWED_KEYS)}")
    kw: dict[str, Any] = {}
    if "supervisors" in data:
        kw["supervisors"] = _list("supervisors", data["supervisors"], _name)
        for i, s in enumerate(kw["supervisors"]):
            if s == BASELINE:
                continue
            try:
                load_supervisor_config(s)
            except ValueError as exc:
                raise ConfigError(f"evaluate.supervisors[{i}]: {exc}") from None
    if "maneuvers" in data:
        kw["maneuvers"] = _list("maneuvers", data["maneuvers"], _maneuver)
    if "laws" in data:
        kw["laws"] = _list("laws", data["laws"], _choice(STUDY_LAW_CHOICES + (BASELINE,)))
    if "weightings" in data:
        kw["weightings"] = _list("weightings", data["weightings"], _choice(tuple(WEIGHTINGS)))
    if "env" in data:
        env = data["env"] if data["env"] is not None else {}
        if not isinstance(env, Mapping):
            raise ConfigError(f"evaluate.env: expected a mapping of env overrides, got {env!r}")
        kw["env"] = check_env_overrides(env)
    if "random_seed" in data:
        v = data["random_seed"]
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ConfigError(f"evaluate.random_seed: expected an integer >= 0, got {v!r}")
        kw["random_seed"] = v
    if "jobs" in data:
        v = data["jobs"]
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise ConfigError(f"evaluate.jobs: expected an integer >= 1 or null, got {v!r}")
        kw["jobs"] = v
    if "out" in data:
        if not isinstance(data["out"], (str, Path)) or not str(data["out"]):
            raise ConfigError(f"evaluate.out: expected a directory path, got {data['out']!r}")
        kw["out"] = str(data["out"])
    for key in ("plots", "progress"):
        if key in data:
            if not isinstance(data[key], bool):
                raise ConfigError(f"evaluate.{key}: expected true or false, got {data[key]!r}")
            kw[key] = data[key]
    # maneuver entries: resolve once to fail early with a clear message (cheap)
    if "maneuvers" in kw:
        from .grid import resolve_maneuvers

        resolve_maneuvers(kw["maneuvers"], kw.get("random_seed", DEFAULT_RANDOM_SEED))
    return EvaluateConfig(**kw)


def read_yaml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"evaluate config file not found: {path}")
    with open(p) as fh:
        data = yaml.safe_load(fh)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a YAML mapping at top level")
    return data


def load_evaluate_config(path: str | Path | None = None, **overrides: Any) -> EvaluateConfig:
    """The default config, updated by the file ``path`` (if given), then by ``overrides``
    (``None`` values are ignored); validated as a whole."""
    data = read_yaml(DEFAULT_CONFIG)
    if path is not None:
        user = read_yaml(path)
        validate(user, str(path))  # name the user's file in errors about its keys
        data.update(user)
    data.update({k: v for k, v in overrides.items() if v is not None})
    return validate(data, str(path) if path is not None else str(DEFAULT_CONFIG))

"""Validated, typed configuration (model, maneuvers, environment), loaded from YAML.

Each config is a frozen dataclass whose fields declare their type and allowed range in the
field metadata; :func:`from_dict` checks unknown keys, types and ranges and raises
:class:`ConfigError` naming the key (as a dotted path) and what is allowed. Nothing unchecked is
copied into an object.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, TypeVar

import yaml

from configs import CONFIG_DIR

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


def _rng(lo: float | None = None, hi: float | None = None, *, lo_open=False, hi_open=False,
         length: int | None = None, choices: tuple | None = None) -> dict:
    return {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "length": length,
            "choices": choices}


def _num(default, lo=None, hi=None, **kw):
    return field(default=default, metadata=_rng(lo, hi, **kw))


def _range_text(m: Mapping) -> str:
    lo, hi = m["lo"], m["hi"]
    left = "(" if m["lo_open"] or lo is None else "["
    right = ")" if m["hi_open"] or hi is None else "]"
    return f"in {left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"


def _check_number(path: str, v: Any, m: Mapping) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"{path}: expected a number {_range_text(m)}, got {v!r}")
    v = float(v)
    lo, hi = m["lo"], m["hi"]
    bad = (not math.isfinite(v)
           or (lo is not None and (v < lo or (m["lo_open"] and v == lo)))
           or (hi is not None and (v > hi or (m["hi_open"] and v == hi))))
    if bad:
        raise ConfigError(f"{path}: must be a finite number {_range_text(m)}, got {v!r}")
    return v


def _convert(path: str, tp: Any, v: Any, m: Mapping) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if isinstance(v, tp):
            return v
        return from_dict(tp, v, path)
    if origin is typing.Union:  # Optional[X]
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return None if v is None else _convert(path, args[0], v, m)
    if origin is tuple:
        (inner, _ell) = typing.get_args(tp)
        if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {v!r}")
        if m.get("length") is not None and len(v) != m["length"]:
            raise ConfigError(f"{path}: expected a list of {m['length']} values, got {len(v)}")
        return tuple(_convert(f"{path}[{i}]", inner, x, m) for i, x in enumerate(v))
    if tp is float:
        return _check_number(path, v, m)
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(f"{path}: expected an integer {_range_text(m)}, got {v!r}")
        _check_number(path, v, m)
        return int(v)
    if tp is str:
        if not isinstance(v, str):
            raise ConfigError(f"{path}: expected a string, got {v!r}")
        if m.get("choices") and v not in m["choices"]:
            raise ConfigError(f"{path}: must be one of {list(m['choices'])}, got {v!r}")
        return v
    if tp is bool:
        if not isinstance(v, bool):
            raise ConfigError(f"{path}: expected true or false, got {v!r}")
        return v
    raise TypeError(f"unsupported config field type {tp!r} at {path}")  # programming error


def from_dict(cls: type[T], data: Mapping[str, Any] | None, path: str = "") -> T:
    """Build a config dataclass from a mapping, validating every key (see module docstring)."""
    name = path or cls.__name__
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{name}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{name}: unknown key(s) {unknown}; allowed keys are {sorted(fields)}")
    kwargs = {}
    for key, f in fields.items():
        sub = f"{path}.{key}" if path else key
        if key in data:
            kwargs[key] = _convert(sub, hints[key], data[key], f.metadata)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{sub}: required key is missing")
    obj = cls(**kwargs)
    check = getattr(obj, "_check", None)
    if check is not None:
        check(path)
    return obj


def to_dict(obj: Any) -> Any:
    """Plain (YAML-ready) dict of a config dataclass."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_dict(x) for x in obj]
    return obj


def load_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; a path without a directory is looked up under ``configs/``."""
    p = Path(path)
    if not p.exists() and not p.is_absolute():
        p = CONFIG_DIR / p
    if not p.exists():
        raise ConfigError(f"config file not found: {path}")
    return copy.deepcopy(_read_yaml(str(p.resolve()), p.stat().st_mtime_ns))


@functools.lru_cache(maxsize=128)
def _read_yaml(path: str, _mtime_ns: int) -> dict:
    """Parsed YAML, cached per (path, modification time): gym.make re-reads the defaults."""
    with open(path) as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a YAML mapping at top level")
    return data


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkConfig:
    """One link of the chain (Table II). Centre of mass at ``com_fraction`` of the length from
    the joint; ``inertia`` is about the centre of mass."""

    length: float = _num(1.0, 0.0, lo_open=True)
    mass: float = _num(1.0, 0.0, lo_open=True)
    inertia: float = _num(0.0, 0.0)
    com_fraction: float = _num(0.5, 0.0, 1.0)


@dataclass(frozen=True)
class ModelConfig:
    """The five-link test model (§5, Table II) and the chosen reference configuration."""

    links: tuple[LinkConfig, ...] = field(default=(), metadata=_rng(length=5))
    stiffness: tuple[float, ...] = field(default=(1.02e6, 2.6e6), metadata=_rng(0.0, length=2))
    damping_ratio: float = _num(0.02, 0.0, 1.0, hi_open=True)
    gravity: tuple[float, ...] = field(default=(0.0, 0.0), metadata=_rng(-100.0, 100.0, length=2))
    base_nominal_deg: tuple[float, ...] = field(default=(60.0, -100.0),
                                                metadata=_rng(-360.0, 360.0, length=2))
    robot_initial_deg: tuple[float, ...] = field(default=(0.0, 75.0, 75.0),
                                                 metadata=_rng(-360.0, 360.0, length=3))

    def _check(self, path: str) -> None:
        if len(self.links) != 5:
            raise ConfigError(f"{path + '.' if path else ''}links: expected 5 links, got {len(self.links)}")


@dataclass(frozen=True)
class ManeuverConfig:
    """A point-to-point maneuver (eq. 126): move the end-effector by ``d_m`` (in {X0}) in
    ``T_m`` seconds carrying ``payload_mass`` (centre of mass at the end-effector) of rotational
    inertia ``payload_inertia`` about the end-effector (App. B's I_z4; 0 = the concentrated
    mass of §5); optional start configuration of the robot."""

    name: str = "custom"
    payload_mass: float = _num(0.0, 0.0)
    payload_inertia: float = _num(0.0, 0.0)
    d_m: tuple[float, ...] = field(default=(0.0, 0.0), metadata=_rng(-4.0, 4.0, length=2))
    T_m: float = _num(3.0, 0.0, 600.0, lo_open=True)
    robot_initial_deg: typing.Optional[tuple[float, ...]] = field(
        default=None, metadata=_rng(-360.0, 360.0, length=3))


@dataclass(frozen=True)
class RandomManeuverConfig:
    """Ranges of the seeded random-maneuver generator (uniform in each range)."""

    payload_mass: tuple[float, ...] = field(default=(0.0, 1200.0), metadata=_rng(0.0, length=2))
    distance: tuple[float, ...] = field(default=(0.2, 1.15), metadata=_rng(0.0, 4.0, length=2))
    direction_deg: tuple[float, ...] = field(default=(135.0, 225.0),
                                             metadata=_rng(-360.0, 360.0, length=2))
    T_m: tuple[float, ...] = field(default=(2.5, 4.5), metadata=_rng(0.1, 600.0, length=2))

    def _check(self, path: str) -> None:
        pre = path + "." if path else ""
        for key in ("payload_mass", "distance", "direction_deg", "T_m"):
            lo, hi = getattr(self, key)
            if lo > hi:
                raise ConfigError(f"{pre}{key}: expected [low, high] with low <= high, got {[lo, hi]}")


@dataclass(frozen=True)
class RewardConfig:
    """Default reward: r = −w_E E_f/Ē_f,baseline − w_θ Σ_i max(0, |θ̇_i|/θ̇_max − 1)²,
    and on an instability termination −w_term · (remaining steps). ``baseline_subtract``
    replaces E_f by E_f − E_f,baseline(t) (same optimum, return independent of the maneuver)."""

    energy_weight: float = _num(1.0, 0.0)
    speed_weight: float = _num(10.0, 0.0)
    termination_weight: float = _num(5.0, 0.0)
    baseline_subtract: bool = False


@dataclass(frozen=True)
class EnvConfig:
    """Simulation, law and task settings of ``FlexBase-v0``."""

    law: str = field(default="rw_de", metadata=_rng(choices=("baseline", "gpm", "mm1", "rpa_de", "rw_de")))
    weighting: str = field(default="W1", metadata=_rng(choices=("W1", "W2", "W3")))
    dt: float = _num(0.01, 0.0, 1.0, lo_open=True)
    control_dt: typing.Optional[float] = field(default=None, metadata=_rng(0.0, 1.0, lo_open=True))
    substeps: int = _num(4, 1, 1000)
    duration_factor: float = _num(2.0, 1.0, 100.0)
    joint_speed_limit_deg_s: float = _num(135.0, 0.0, 10000.0, lo_open=True)
    hard_speed_limit_deg_s: float = _num(360.0, 0.0, 100000.0, lo_open=True)
    sigma_min_tol: float = _num(1e-3, 0.0)
    pinv_rtol: float = _num(1e-8, 0.0, 1.0)
    b_rtol: float = _num(1e-9, 0.0, 1.0)
    w3_ratio_max: float = _num(0.999, 0.0, 1.0, lo_open=True, hi_open=True)
    wrench_metric: str = field(default="joint", metadata=_rng(choices=("joint", "modal")))
    modal_mass: str = field(default="structure", metadata=_rng(choices=("structure", "coupled")))
    reward: RewardConfig = field(default_factory=RewardConfig)

    @property
    def control_period(self) -> float:
        """Δt of the redundancy law (s): ``control_dt``, or ``dt`` when it is not set."""
        return self.dt if self.control_dt is None else self.control_dt

    @property
    def control_periods_per_step(self) -> int:
        """n with dt = n·control_dt (control periods per env step, γ held over them)."""
        return max(1, int(round(self.dt / self.control_period)))

    def _check(self, path: str) -> None:
        pre = path + "." if path else ""
        if self.control_dt is not None:
            n = self.dt / self.control_dt
            if self.control_dt > self.dt or abs(n - round(n)) > 1e-9 * n:
                raise ConfigError(
                    f"{pre}control_dt: must divide dt ({self.dt}) into an integer number of "
                    f"control periods (dt = n*control_dt, n >= 1), got {self.control_dt}")
        if self.hard_speed_limit_deg_s < self.joint_speed_limit_deg_s:
            raise ConfigError(
                f"{pre}hard_speed_limit_deg_s: must be >= joint_speed_limit_deg_s "
                f"({self.joint_speed_limit_deg_s}), got {self.hard_speed_limit_deg_s}")


def load_model_config(source: str | Path | Mapping | ModelConfig | None = None) -> ModelConfig:
    """Model config from a YAML path, a mapping, or the default ``configs/model/table2.yaml``."""
    if isinstance(source, ModelConfig):
        return source
    if source is None:
        source = "model/table2.yaml"
    data = source if isinstance(source, Mapping) else load_yaml(source)
    return from_dict(ModelConfig, data, "model")


def load_env_config(source: str | Path | Mapping | EnvConfig | None = None,
                    **overrides: Any) -> EnvConfig:
    """Env config from YAML/mapping (default ``configs/env/default.yaml``) plus keyword overrides."""
    if isinstance(source, EnvConfig):
        data = to_dict(source)
    elif source is None:
        data = load_yaml("env/default.yaml")
    elif isinstance(source, Mapping):
        data = dict(source)
    else:
        data = load_yaml(source)
    data.update(overrides)
    return from_dict(EnvConfig, data, "env")

"""Validated, typed configuration: the one config engine of flexbase (model, maneuvers, env here;
supervisors, training and evaluation build their dataclasses on the same engine).

Each config is a frozen dataclass whose fields declare their type and allowed range in the
field metadata (:func:`setting`); :func:`from_dict` checks unknown keys, types and ranges and
raises :class:`ConfigError` naming the key (as a dotted path) and what is allowed. Nothing
unchecked is copied into an object. Supported field types: ``float``, ``int`` (numpy scalars
accepted), ``bool``, ``str`` (optional ``choices``), ``Literal[...]``, ``tuple[X, ...]``,
``dict[str, X]``, ``Optional[X]``, nested config dataclasses, a union of config dataclasses
tagged by their ``type`` field, and ``Any`` with a custom ``check``.

Why this engine and not pydantic: it was already the env's validator (``gym.make`` builds an
``EnvConfig`` on every call), it adds no dependency to ``import flexbase_env``, its configs are
plain frozen dataclasses (hashable, picklable into worker processes, usable as dict keys), and
every error has one format: the dotted key, the allowed range or set, the value given. What
pydantic would add here (coercion, JSON schema) is not wanted: ``"0.01"`` for a number is an
error, not a conversion.

Defaults live in the dataclasses only. The YAML files that list defaults
(``configs/env/default.yaml``, ``configs/maneuvers/random.yaml``, ``configs/evaluate/default.yaml``)
are generated from them by :func:`default_yaml` (``python -m flexbase.configs`` rewrites them;
a test checks they are current). YAML is read by :func:`read_yaml` only, with YAML 1.2 floats
(``5e-3`` and ``1.0e9`` are numbers, not strings as in PyYAML's YAML 1.1 resolver).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import numbers
import os
import re
import tempfile
import textwrap
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml
from flexbase.configs import CONFIG_DIR

T = TypeVar("T")

#: the redundancy laws of Table III (kernel ids are their positions, see flexbase_env.laws)
LAWS: tuple[str, ...] = ("baseline", "gpm", "mm1", "rpa_de", "rw_de")
#: the laws with a null-space term (every law but the baseline u = 0)
REDUNDANCY_LAWS: tuple[str, ...] = LAWS[1:]
#: the weightings W of eq. (121)
WEIGHTINGS: tuple[str, ...] = ("W1", "W2", "W3")


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


# -------------------------------------------------------------------------------------- YAML
class _Loader(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 float rule: ``5e-3``, ``1e9``, ``1.0e-5`` are floats."""


_Loader.yaml_implicit_resolvers = {
    k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """Parse YAML text with :class:`_Loader` (YAML 1.2 floats)."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {exc}") from None


def read_yaml(path: str | Path, what: str = "config") -> dict:
    """The one YAML reader: a mapping from ``path`` (an empty file is ``{}``). A relative path
    that does not exist from the current directory is looked up under ``configs/``. Parsed
    files are cached per (path, modification time); a deep copy is returned."""
    p = Path(path).expanduser()
    if not p.exists() and not p.is_absolute():
        p = CONFIG_DIR / p
    if not p.is_file():
        raise ConfigError(f"{what} file not found: {path}")
    return copy.deepcopy(_read_yaml(str(p.resolve()), p.stat().st_mtime_ns))


def write_yaml(
    path: str | Path, data: Mapping[str, Any], header: str = "", flow: bool | None = False
) -> Path:
    """Write a mapping as YAML (keys in order; ``header`` lines as comments) atomically: a
    temporary file beside ``path``, then a rename. Read back by :func:`read_yaml`."""
    text = "".join(f"# {h}\n" for h in header.splitlines())
    text += yaml.safe_dump(dict(data), sort_keys=False, default_flow_style=flow)
    return write_atomic(path, text)


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` atomically: a temporary file in the
    same folder (made if missing), then ``os.replace``. On any error the temporary file is
    removed and ``path`` is left as it was. No fsync: this guards against an interrupted or
    failing writer (what resuming a run needs), not against a power loss."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


@functools.lru_cache(maxsize=128)
def _read_yaml(path: str, _mtime_ns: int) -> dict:
    with open(path) as fh:
        data = parse_yaml(fh.read(), path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a YAML mapping at top level")
    return data


# ------------------------------------------------------------------------------ field specs
def _rng(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open=False,
    hi_open=False,
    length: int | None = None,
    choices: tuple | None = None,
    nonempty: bool = False,
    check: Callable[[str, Any], Any] | None = None,
    doc: str = "",
    required: bool = False,
) -> dict:
    return {
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
        "length": length,
        "choices": choices,
        "nonempty": nonempty,
        "check": check,
        "doc": doc,
        "required": required,
    }


def setting(
    default: Any = dataclasses.MISSING,
    lo: float | None = None,
    hi: float | None = None,
    *,
    default_factory: Any = dataclasses.MISSING,
    **kw: Any,
) -> Any:
    """A config field: its default (or ``default_factory``; none = required), the allowed
    range ``[lo, hi]`` (``lo_open``/``hi_open`` exclude an end), ``length`` of a list,
    ``choices`` of a string, ``nonempty`` for a list, a ``check(path, value) -> value`` run after
    the type check, ``doc`` (the comment of the generated YAML), and ``required`` (a mapping
    must give the key although the Python constructor has a default)."""
    return field(default=default, default_factory=default_factory, metadata=_rng(lo, hi, **kw))


def _num(default, lo=None, hi=None, **kw):
    return setting(default, lo, hi, **kw)


def _range_text(m: Mapping) -> str:
    lo, hi = m["lo"], m["hi"]
    left = "(" if m["lo_open"] or lo is None else "["
    right = ")" if m["hi_open"] or hi is None else "]"
    return f"in {left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"


def _is_real(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, _np_bool()))


@functools.lru_cache(maxsize=1)
def _np_bool() -> type:
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        return bool
    return np.bool_


def _check_number(path: str, v: Any, m: Mapping) -> float:
    if not _is_real(v):
        raise ConfigError(f"{path}: expected a number {_range_text(m)}, got {v!r}")
    v = float(v)
    lo, hi = m["lo"], m["hi"]
    bad = (
        not math.isfinite(v)
        or (lo is not None and (v < lo or (m["lo_open"] and v == lo)))
        or (hi is not None and (v > hi or (m["hi_open"] and v == hi)))
    )
    if bad:
        raise ConfigError(f"{path}: must be a finite number {_range_text(m)}, got {v!r}")
    return v


def number(
    path: str,
    v: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """``v`` as a finite float in the range, else a ConfigError naming ``path`` and the range
    (for the ``check`` functions of fields whose type is not a plain number)."""
    return _check_number(path, v, _rng(lo, hi, lo_open=lo_open, hi_open=hi_open))


def _type_tag(cls: type) -> Any:
    """The ``type`` tag of a config dataclass in a tagged union (its ``type`` field default)."""
    f = {f.name: f for f in dataclasses.fields(cls)}.get("type")
    if f is None or f.default is dataclasses.MISSING:
        raise TypeError(f"{cls.__name__} in a tagged union needs a 'type' field with a default")
    return f.default


def _convert_union(path: str, args: tuple, v: Any, m: Mapping) -> Any:
    if all(dataclasses.is_dataclass(a) for a in args):  # tagged union on "type"
        for a in args:
            if isinstance(v, a):
                return v
        tags = {_type_tag(a): a for a in args}
        if not isinstance(v, Mapping):
            raise ConfigError(f"{path}: expected a mapping with 'type' in {list(tags)}, got {v!r}")
        kind = v.get("type")
        if kind not in tags:
            raise ConfigError(f"{path}.type: must be one of {list(tags)}, got {kind!r}")
        return from_dict(tags[kind], v, path)
    if len(args) == 1:
        return _convert(path, args[0], v, m)
    raise TypeError(f"unsupported union {args!r} at {path}: use Any with a check")


def from_tagged(classes: tuple[type, ...], data: Any, path: str = "") -> Any:
    """One of ``classes`` (config dataclasses with a ``type`` field), chosen by
    ``data["type"]``: a tagged union."""
    return _convert_union(path or "config", tuple(classes), data, _rng())


def _convert(path: str, tp: Any, v: Any, m: Mapping) -> Any:
    v = _convert_type(path, tp, v, m)
    if m.get("check") is not None:
        v = m["check"](path, v)
    return v


def _convert_type(path: str, tp: Any, v: Any, m: Mapping) -> Any:
    origin = typing.get_origin(tp)
    if tp is Any:
        return v
    if dataclasses.is_dataclass(tp):
        if isinstance(v, tp):
            return v
        return from_dict(tp, v, path)
    if origin is typing.Union or origin is types.UnionType:
        args = tuple(a for a in typing.get_args(tp) if a is not type(None))
        if v is None and len(args) < len(typing.get_args(tp)):
            return None
        return _convert_union(path, args, v, m)
    if origin is Literal:
        allowed = typing.get_args(tp)
        if v not in allowed or isinstance(v, bool) != isinstance(allowed[0], bool):
            raise ConfigError(f"{path}: must be one of {list(allowed)}, got {v!r}")
        return v
    if origin is tuple:
        (inner, _ell) = typing.get_args(tp)
        if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {v!r}")
        if m.get("length") is not None and len(v) != m["length"]:
            raise ConfigError(f"{path}: expected a list of {m['length']} values, got {len(v)}")
        if m.get("nonempty") and not v:
            raise ConfigError(f"{path}: must not be empty")
        item = {**m, "check": None, "nonempty": False}
        return tuple(_convert(f"{path}[{i}]", inner, x, item) for i, x in enumerate(v))
    if origin in (dict, Mapping) or tp in (dict, Mapping):
        inner = typing.get_args(tp)[1] if typing.get_args(tp) else Any
        if not isinstance(v, Mapping):
            raise ConfigError(f"{path}: expected a mapping, got {v!r}")
        item = {**m, "check": None, "choices": None}
        out = {}
        for k, x in v.items():
            if not isinstance(k, str):
                raise ConfigError(f"{path}: keys must be strings, got {k!r}")
            if m.get("choices") and k not in m["choices"]:
                raise ConfigError(
                    f"{path}: unknown key {k!r}; allowed keys are {list(m['choices'])}"
                )
            out[k] = _convert(f"{path}.{k}", inner, x, item)
        if m.get("nonempty") and not out:
            raise ConfigError(f"{path}: must not be empty")
        return out
    if tp is float:
        return _check_number(path, v, m)
    if tp is int:
        if not isinstance(v, numbers.Integral) or isinstance(v, (bool, _np_bool())):
            raise ConfigError(f"{path}: expected an integer {_range_text(m)}, got {v!r}")
        _check_number(path, v, m)
        return int(v)
    if tp is str:
        if not isinstance(v, str):
            raise ConfigError(f"{path}: expected a string, got {v!r}")
        if m.get("choices") and v not in m["choices"]:
            raise ConfigError(f"{path}: must be one of {list(m['choices'])}, got {v!r}")
        return str(v)
    if tp is bool:
        if not isinstance(v, (bool, _np_bool())):
            raise ConfigError(f"{path}: expected true or false, got {v!r}")
        return bool(v)
    raise TypeError(f"unsupported config field type {tp!r} at {path}")  # programming error


@functools.cache
def _hints(cls: type) -> dict:
    return typing.get_type_hints(cls)


def from_dict(cls: type[T], data: Mapping[str, Any] | None, path: str = "") -> T:
    """Build a config dataclass from a mapping, validating every key (see module docstring).
    Missing keys take the dataclass defaults; a dataclass method ``_check(path)`` runs the
    cross-key checks."""
    name = path or cls.__name__
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{name}: expected a mapping, got {type(data).__name__}")
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    ignored = getattr(cls, "_IGNORED_KEYS", ())
    unknown = sorted(str(k) for k in set(data) - set(fields) - set(ignored))
    if unknown:
        raise ConfigError(f"{name}: unknown key(s) {unknown}; allowed keys are {sorted(fields)}")
    kwargs = {}
    for key, f in fields.items():
        sub = f"{path}.{key}" if path else key
        if key in data:
            kwargs[key] = _convert(sub, hints[key], data[key], f.metadata or _rng())
        elif (f.metadata or {}).get("required") or (
            f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        ):
            raise ConfigError(f"{sub}: required key is missing")
    obj = cls(**kwargs)
    check = getattr(obj, "_check", None)
    if check is not None:
        check(path)
    return obj


def to_dict(obj: Any) -> Any:
    """Plain (YAML-ready) dict of a config dataclass."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [to_dict(x) for x in obj]
    if isinstance(obj, Mapping):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


# ---------------------------------------------------------------------- generated YAML files
def _yaml_scalar(v: Any) -> str:
    if isinstance(v, float):
        r = repr(v)
        if "e" in r and "." not in r.split("e")[0]:  # 1e-05 -> 1.0e-05 (readable by YAML 1.1 too)
            r = r.replace("e", ".0e", 1)
        return r
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_yaml_scalar(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k}: {_yaml_scalar(x)}" for k, x in v.items()) + "}"
    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()


def default_yaml(cls: type, header: str = "") -> str:
    """The YAML text of ``cls()``'s defaults, one key per line with its ``doc`` as a comment
    (nested config dataclasses as indented blocks)."""
    lines = [f"# {h}".rstrip() for h in header.splitlines()]
    _yaml_lines(cls(), 0, lines)
    return "\n".join(lines) + "\n"


def _yaml_lines(obj: Any, indent: int, lines: list[str], width: int = 100) -> None:
    """Append ``key: value  # doc`` lines; a doc that does not fit in ``width`` columns goes on
    its own comment line above the key."""
    pad = " " * indent
    items = []
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        doc = (f.metadata or {}).get("doc", "")
        sub = v if dataclasses.is_dataclass(v) else None
        text = (
            f"{pad}{f.name}:" if sub is not None else f"{pad}{f.name}: {_yaml_scalar(to_dict(v))}"
        )
        items.append((text, doc, sub))
    col = max([len(t) for t, d, _ in items if len(t) + len(d) + 4 <= width] or [0]) + 2
    for text, doc, sub in items:
        if doc and max(col, len(text) + 2) + len(doc) + 2 <= width:
            lines.append(f"{text.ljust(col)}# {doc}")
        else:
            lines += [f"{pad}# {ln}" for ln in textwrap.wrap(doc, width - indent - 2)]
            lines.append(text)
        if sub is not None:
            _yaml_lines(sub, indent + 2, lines, width)


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkConfig:
    """One link of the chain (Table II). Centre of mass at ``com_fraction`` of the length from
    the joint; ``inertia`` is about the centre of mass."""

    length: float = setting(lo=0.0, lo_open=True)
    mass: float = setting(lo=0.0, lo_open=True)
    inertia: float = setting(lo=0.0)
    com_fraction: float = setting(0.5, 0.0, 1.0)


@dataclass(frozen=True)
class ModelConfig:
    """The five-link test model (§5, Table II) and the chosen reference configuration. Every
    key is required: the numbers are data, in ``configs/model/table2.yaml``."""

    links: tuple[LinkConfig, ...] = setting(length=5)
    stiffness: tuple[float, ...] = setting(lo=0.0, length=2)
    damping_ratio: float = setting(lo=0.0, hi=1.0, hi_open=True)
    gravity: tuple[float, ...] = setting(lo=-100.0, hi=100.0, length=2)
    base_nominal_deg: tuple[float, ...] = setting(lo=-360.0, hi=360.0, length=2)
    robot_initial_deg: tuple[float, ...] = setting(lo=-360.0, hi=360.0, length=3)


#: Largest payload (kg): about the SRMS's rated in-orbit payload (65,000 lb ≈ 29,500 kg). Beyond
#: it the base mass matrix is dominated by the rank-one payload term and loses precision.
PAYLOAD_MAX = 30000.0
#: Largest payload rotational inertia about the end-effector (kg·m²): a PAYLOAD_MAX rod as long
#: as the Shuttle's payload bay (18 m) about its end, m L²/3 ≈ 3.2e6.
PAYLOAD_INERTIA_MAX = 5e6
#: Shortest maneuver (s): the command (eq. 126) is one sine period over T_m.
T_M_MIN = 0.1


@dataclass(frozen=True)
class ManeuverConfig:
    """A point-to-point maneuver (eq. 126): move the end-effector by ``d_m`` (in {X0}) in
    ``T_m`` seconds carrying ``payload_mass`` (centre of mass at the end-effector) of rotational
    inertia ``payload_inertia`` about the end-effector (App. B's I_z4; 0 = the concentrated
    mass of §5); optional start configuration of the robot.

    In a mapping, ``payload_mass``, ``d_m`` and ``T_m`` are required (a missing one is an error,
    not a null maneuver); the defaults below serve the Python constructor only. Whether the path
    stays inside the robot's reach depends on the model and is checked by the env
    (:func:`flexbase_env.maneuver.check_reach`)."""

    name: str = "custom"
    payload_mass: float = setting(0.0, 0.0, PAYLOAD_MAX, required=True, doc="kg")
    payload_inertia: float = setting(0.0, 0.0, PAYLOAD_INERTIA_MAX, doc="kg m^2")
    d_m: tuple[float, ...] = setting(
        (0.0, 0.0), -4.0, 4.0, length=2, required=True, doc="m, in {X0}"
    )
    T_m: float = setting(3.0, T_M_MIN, 600.0, required=True, doc="s")
    robot_initial_deg: tuple[float, ...] | None = field(
        default=None, metadata=_rng(-360.0, 360.0, length=3)
    )


@dataclass(frozen=True)
class RandomManeuverConfig:
    """Ranges of the seeded random-maneuver generator (uniform in each range). Paths that leave
    the workspace band (0.35 m .. 1.85 m from the robot base) are redrawn."""

    payload_mass: tuple[float, ...] = setting((0.0, 1200.0), 0.0, PAYLOAD_MAX, length=2, doc="kg")
    distance: tuple[float, ...] = setting((0.2, 1.15), 0.0, 4.0, length=2, doc="m, |d_m|")
    direction_deg: tuple[float, ...] = setting(
        (135.0, 225.0), -360.0, 360.0, length=2, doc="direction of d_m in {X0}"
    )
    T_m: tuple[float, ...] = setting((2.5, 4.5), T_M_MIN, 600.0, length=2, doc="s")

    def _check(self, path: str) -> None:
        pre = path + "." if path else ""
        for key in ("payload_mass", "distance", "direction_deg", "T_m"):
            lo, hi = getattr(self, key)
            if lo > hi:
                raise ConfigError(
                    f"{pre}{key}: expected [low, high] with low <= high, got {[lo, hi]}"
                )


@dataclass(frozen=True)
class RewardConfig:
    """Default reward: r = −w_E E_f/Ē_f,baseline − w_θ Σ_i max(0, |θ̇_i|/θ̇_r − 1)²,
    and on an instability termination −w_term · (remaining steps). ``baseline_subtract``
    replaces E_f by E_f − E_f,baseline(t) (same optimum, return independent of the maneuver).
    θ̇_r = (1 − ``speed_margin``)·θ̇_max: the speed penalty starts below the limit (a margin)."""

    energy_weight: float = setting(1.0, 0.0, doc="w_E")
    speed_weight: float = setting(10.0, 0.0, doc="w_theta")
    termination_weight: float = setting(5.0, 0.0, doc="w_term, per remaining step")
    baseline_subtract: bool = setting(
        False, doc="energy term E_f - E_f,baseline(t) instead of E_f (same optimum)"
    )
    speed_margin: float = setting(
        0.0,
        0.0,
        1.0,
        hi_open=True,
        doc="speed penalty from (1 - speed_margin) * theta_dot_max on (0: at the limit)",
    )


#: the settings of ``FlexBase-v0`` that differ from the :class:`EnvConfig` defaults (those of
#: ``FlexBase-v1``, the thesis reading, docs/REPRODUCTION.md): B⁺ Euclidean in the joint
#: torques, the law sampled at the env step, RK4 with 4 sub-steps. ``FlexBase-v0`` is
#: registered with them, so it gives the episodes of 0.1.0.
V0_ENV_SETTINGS: dict[str, Any] = {
    "wrench_metric": "joint",
    "modal_mass": "structure",
    "control_dt": None,
    "substeps": 4,
}


@dataclass(frozen=True)
class EnvConfig:
    """Simulation, law and task settings; the defaults are ``FlexBase-v1``'s (the thesis reading:
    B⁺ in the modal coordinates of the base without the robot, the law sampled every 1 ms,
    γ chosen every 10 ms). ``FlexBase-v0`` overrides :data:`V0_ENV_SETTINGS`."""

    law: str = setting("rw_de", choices=LAWS, doc=" | ".join(LAWS) + "   (Table III)")
    weighting: str = setting(
        "W1", choices=WEIGHTINGS, doc="W1 = M_tt(theta) | W2 = M_tt(theta0) | W3 (eq. 121)"
    )
    dt: float = setting(
        0.01,
        1e-4,
        0.05,
        doc="s, env step: the supervisor's decision period (gamma held over it); "
        "in [1e-4, 0.05]: at most 0.05 so that a decision resolves the fastest "
        "base mode (23.3 rad/s unloaded, period 0.27 s); episodes are capped "
        "at 1e6 steps",
    )
    control_dt: float | None = setting(
        0.001,
        0.0,
        1.0,
        lo_open=True,
        doc="s, sampling time Dt of the redundancy law (eqs. 103, 111, 117; gain gamma/Dt; "
        "theta_dd held over it); dt must be an integer multiple n*control_dt; null = dt "
        "(FlexBase-v0)",
    )
    substeps: int = setting(1, 1, 1000, doc="RK4 sub-steps per sampling period (FlexBase-v0: 4)")
    duration_factor: float = setting(
        2.0, 1.0, 100.0, doc="episode length = duration_factor * T_m (maneuver + settling)"
    )
    joint_speed_limit_deg_s: float = setting(
        135.0,
        0.0,
        10000.0,
        lo_open=True,
        doc="theta_dot_max (W3, observation scaling, reward penalty)",
    )
    hard_speed_limit_deg_s: float = setting(
        360.0,
        0.0,
        100000.0,
        lo_open=True,
        doc='"unstable": a joint speed beyond this ends the episode',
    )
    sigma_min_tol: float = setting(
        1e-3, 0.0, doc="m; smallest singular value of J below this ends the episode"
    )
    pinv_rtol: float = setting(
        1e-8, 0.0, 1.0, doc="J+ by SVD: singular values below pinv_rtol * sigma_max dropped"
    )
    b_rtol: float = setting(1e-9, 0.0, 1.0, doc="B+ = 0 when ||B|| <= b_rtol * ||M_ptheta||_F")
    w3_ratio_max: float = setting(
        0.999,
        0.0,
        1.0,
        lo_open=True,
        hi_open=True,
        doc="|theta_dot_i| / theta_dot_max is capped here inside W3",
    )
    wrench_metric: str = setting(
        "modal",
        choices=("joint", "modal"),
        doc="metric of the least squares B+ solves (eqs. 82, 118-120): joint B+ = B^T/(B^T B) "
        "(FlexBase-v0) | modal B+ = B^T M^-1/(B^T M^-1 B)",
    )
    modal_mass: str = setting(
        "structure",
        choices=("structure", "coupled"),
        doc="modal metric only: M that defines the base modes, structure = the base links "
        "without the robot (App. B) | coupled = M_pp(q0) with robot and payload (the modes "
        "of today's damping)",
    )
    reward: RewardConfig = setting(default_factory=RewardConfig)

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
                    f"{pre}control_dt: dt ({self.dt}) must be an integer multiple of control_dt "
                    f"(dt = n*control_dt, n >= 1), got control_dt = {self.control_dt} (n = {n:.6g});"
                    f" give a dt that is a multiple of it, or control_dt too (null = dt)"
                )
        if self.hard_speed_limit_deg_s < self.joint_speed_limit_deg_s:
            raise ConfigError(
                f"{pre}hard_speed_limit_deg_s: must be >= joint_speed_limit_deg_s "
                f"({self.joint_speed_limit_deg_s}), got {self.hard_speed_limit_deg_s}"
            )


def load_model_config(source: str | Path | Mapping | ModelConfig | None = None) -> ModelConfig:
    """Model config from a YAML path, a mapping, or the default ``configs/model/table2.yaml``."""
    if isinstance(source, ModelConfig):
        return source
    if source is None:
        source = "model/table2.yaml"
    data = source if isinstance(source, Mapping) else read_yaml(source, "model config")
    return from_dict(ModelConfig, data, "model")


def load_env_config(
    source: str | Path | Mapping | EnvConfig | None = None,
    defaults: Mapping[str, Any] | None = None,
    **overrides: Any,
) -> EnvConfig:
    """Env config from a YAML file or a mapping plus keyword overrides; keys that neither
    gives take ``defaults`` (a registered env version's settings, e.g. :data:`V0_ENV_SETTINGS`),
    then the :class:`EnvConfig` defaults. A full :class:`EnvConfig` ``source`` ignores
    ``defaults``."""
    if isinstance(source, EnvConfig):
        if not overrides:
            return source
        data = to_dict(source)
    elif source is None:
        data = {}
    elif isinstance(source, Mapping):
        data = dict(source)
    else:
        data = read_yaml(source, "env config")
    if defaults and not isinstance(source, EnvConfig):
        data = {**copy.deepcopy(dict(defaults)), **data}
    data.update(overrides)
    return from_dict(EnvConfig, data, "env")


def check_env_overrides(
    path: str,
    v: Any,
    reserved: tuple[str, ...] = ("law", "weighting"),
    hint: str = "they are set elsewhere",
) -> dict:
    """A mapping of :class:`EnvConfig` overrides (``None`` is ``{}``), validated as a whole by
    :func:`load_env_config`; ``reserved`` keys are refused with ``hint``. Returns a copy of the
    mapping as given (the caller's overrides, not the completed config)."""
    if v is None:
        return {}
    if not isinstance(v, Mapping):
        raise ConfigError(
            f"{path}: expected a mapping of env config keys "
            f"(see configs/env/default.yaml), got {v!r}"
        )
    bad = sorted(set(v) & set(reserved))
    if bad:
        raise ConfigError(f"{path}: {bad}: {hint}, not as env overrides")
    try:
        load_env_config(None, **dict(v))
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return copy.deepcopy(dict(v))


#: the YAML files generated from the dataclass defaults: path under configs/ -> (class, header)
GENERATED_DEFAULTS: dict[str, tuple[str, str]] = {
    "env/default.yaml": (
        "flexbase_env.config:EnvConfig",
        "Defaults of FlexBase-v1 (flexbase_env.config.EnvConfig), generated by\n"
        "`python -m flexbase.configs`: edit the dataclass, not this file.\n"
        "Any key can be given to gym.make / FlexBaseEnv as a keyword.\n"
        "FlexBase-v0 differs in wrench_metric: joint, control_dt: null,\n"
        "substeps: 4 (flexbase_env.config.V0_ENV_SETTINGS).",
    ),
    "maneuvers/random.yaml": (
        "flexbase_env.config:RandomManeuverConfig",
        "Ranges of the seeded random-maneuver generator (uniform draws;\n"
        "flexbase_env.config.RandomManeuverConfig), generated by\n"
        "`python -m flexbase.configs`. Paths that leave the workspace\n"
        "band (0.35 m .. 1.85 m from the robot base) are redrawn.",
    ),
    "evaluate/default.yaml": (
        "flexbase.evaluate.config:EvaluateConfig",
        "Defaults of `flexbase evaluate` (flexbase.evaluate.config.EvaluateConfig),\n"
        "generated by `python -m flexbase.configs`. A user file given with\n"
        "--config overrides any of these keys. The baseline law (u = 0) of\n"
        "every maneuver is always run: every row is normalised by it.",
    ),
}


def generated_defaults() -> dict[str, str]:
    """``{path under configs/: text}`` of the YAML files generated from the defaults."""
    import importlib

    out = {}
    for rel, (target, header) in GENERATED_DEFAULTS.items():
        mod, name = target.split(":")
        out[rel] = default_yaml(getattr(importlib.import_module(mod), name), header)
    return out


def write_generated_defaults() -> list[Path]:
    """Rewrite the generated YAML files (``python -m flexbase.configs``)."""
    out = []
    for rel, text in generated_defaults().items():
        (CONFIG_DIR / rel).write_text(text)
        out.append(CONFIG_DIR / rel)
    return out

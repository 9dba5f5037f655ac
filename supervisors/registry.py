"""Build supervisors from YAML configs in ``configs/supervisors/`` (or from dicts).

Config files (``<name>.yaml``) hold one mapping with a ``type`` key:

* ``{type: fixed, gamma: 0.01}`` → :class:`FixedGamma`;
* ``{type: fuzzy, case: case1, speed_limit_deg_s: 135}`` or ``{type: fuzzy, b: .., d: ..}``
  → :class:`FuzzySupervisor` (optional ``idle_gamma``);
* ``{type: ppo, path: policies/ppo_rw_de_W1}`` → :class:`PPOSupervisor` (optional
  ``vecnormalize_path``, ``gamma_mapping``, ``gamma_min``, ``prefer_best``).

An optional ``description`` key is ignored. Fixed weights of the thesis set (§6) have files
``fixed_<value>.yaml``; any other ``fixed_<value>`` name (e.g. ``fixed_0.3``) is parsed
without a file. "baseline" is not a supervisor: it is the ``law="baseline"`` env option.

PPO ``path`` resolution (relative paths): ``policies/...`` → the ``supervisors`` package
directory (so it works for installed packages); otherwise the current directory, then the
repository root (parent of the package). A directory is loaded with
:meth:`PPOSupervisor.from_dir`, a ``.zip`` (or a stem whose ``.zip`` exists) as the model file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from configs import CONFIG_DIR

from .base import Supervisor
from .fixed import FixedGamma
from .fuzzy import CASES, FuzzySupervisor

SUPERVISOR_CONFIG_DIR = CONFIG_DIR / "supervisors"
PACKAGE_DIR = Path(__file__).resolve().parent

#: Allowed keys per supervisor type (besides ``type`` and ``description``).
ALLOWED_KEYS: dict[str, frozenset[str]] = {
    "fixed": frozenset({"gamma"}),
    "fuzzy": frozenset({"case", "b", "d", "speed_limit_deg_s", "idle_gamma"}),
    "ppo": frozenset({"path", "vecnormalize_path", "gamma_mapping", "gamma_min", "prefer_best"}),
}
_COMMON_KEYS = frozenset({"type", "description"})


def available_supervisors() -> list[str]:
    """Names of the config files in ``configs/supervisors/``."""
    return sorted(p.stem for p in SUPERVISOR_CONFIG_DIR.glob("*.yaml"))


def load_supervisor_config(name: str) -> dict[str, Any]:
    """The config dict of supervisor ``name`` (file ``configs/supervisors/<name>.yaml``,
    or the ``fixed_<value>`` rule)."""
    if not isinstance(name, str) or not name or "/" in name or "\\" in name:
        raise ValueError(f"supervisor name must be a plain name (no path); got {name!r}")
    if name == "baseline":
        raise ValueError("'baseline' is not a supervisor: it is a redundancy law, "
                         "use the env option law='baseline'")
    path = SUPERVISOR_CONFIG_DIR / f"{name}.yaml"
    if path.is_file():
        with open(path) as fh:
            cfg = yaml.safe_load(fh)
        if not isinstance(cfg, dict):
            raise ValueError(f"{path} must contain a mapping, got {type(cfg).__name__}")
        return cfg
    if name.startswith("fixed_"):
        try:
            gamma = float(name[len("fixed_"):])
        except ValueError:
            raise ValueError(f"cannot parse gamma from supervisor name {name!r} "
                             "(expected fixed_<number>, e.g. fixed_0.3)") from None
        return {"type": "fixed", "gamma": gamma}
    raise ValueError(f"unknown supervisor {name!r}; available: {available_supervisors()} "
                     "or fixed_<gamma>")


def make_supervisor(spec: str | Mapping[str, Any] | Supervisor, **overrides: Any) -> Supervisor:
    """Build a supervisor from a config name, a config dict or pass an instance through.

    ``overrides`` update the config, e.g. ``make_supervisor("fuzzy_case1", speed_limit_deg_s=45)``.
    """
    if isinstance(spec, Supervisor):
        if overrides:
            raise ValueError("overrides cannot be applied to a Supervisor instance")
        return spec
    if isinstance(spec, str):
        cfg = load_supervisor_config(spec)
    elif isinstance(spec, Mapping):
        cfg = dict(spec)
    else:
        raise TypeError(f"supervisor spec must be a name, a mapping or a Supervisor; got {type(spec).__name__}")
    cfg.update(overrides)
    kind = cfg.get("type")
    if kind not in ALLOWED_KEYS:
        raise ValueError(f"supervisor 'type' must be one of {sorted(ALLOWED_KEYS)}; got {kind!r}")
    allowed = ALLOWED_KEYS[kind] | _COMMON_KEYS
    unknown = sorted(set(cfg) - allowed)
    if unknown:
        raise ValueError(f"unknown key(s) {unknown} for supervisor type {kind!r}; allowed: {sorted(allowed)}")
    params = {k: v for k, v in cfg.items() if k not in _COMMON_KEYS}
    return _BUILDERS[kind](params)


def _build_fixed(p: dict[str, Any]) -> Supervisor:
    if "gamma" not in p:
        raise ValueError("fixed supervisor needs key 'gamma' (a number in [0, 1])")
    return FixedGamma(p["gamma"])


def _build_fuzzy(p: dict[str, Any]) -> Supervisor:
    extra = {k: p[k] for k in ("speed_limit_deg_s", "idle_gamma") if k in p}
    if "case" in p:
        if "b" in p or "d" in p:
            raise ValueError("fuzzy supervisor: give either 'case' or 'b' and 'd', not both")
        if p["case"] not in CASES:
            raise ValueError(f"fuzzy 'case' must be one of {sorted(CASES)}; got {p['case']!r}")
        return FuzzySupervisor.from_case(p["case"], **extra)
    if "b" not in p or "d" not in p:
        raise ValueError(f"fuzzy supervisor needs 'case' (one of {sorted(CASES)}) or both 'b' and 'd'")
    return FuzzySupervisor(p["b"], p["d"], **extra)


def resolve_policy_path(path: str | Path) -> Path:
    """Resolve a PPO ``path`` as documented in the module docstring."""
    p = Path(path).expanduser()
    if p.is_absolute():
        return p
    if p.parts and p.parts[0] == "policies":
        return PACKAGE_DIR / p
    for base in (Path.cwd(), PACKAGE_DIR.parent):
        cand = base / p
        if cand.exists() or cand.with_name(cand.name + ".zip").exists():
            return cand.resolve()
    return (PACKAGE_DIR.parent / p).resolve()


def _build_ppo(p: dict[str, Any]) -> Supervisor:
    from .ppo import PPOSupervisor

    if "path" not in p:
        raise ValueError("ppo supervisor needs key 'path' (run directory or model .zip)")
    path = resolve_policy_path(p.pop("path"))
    if "gamma_min" in p:
        p["gamma_min"] = float(p["gamma_min"])
        if not math.isfinite(p["gamma_min"]):
            raise ValueError(f"gamma_min must be finite; got {p['gamma_min']!r}")
    if p.get("vecnormalize_path") is not None:
        p["vecnormalize_path"] = resolve_policy_path(p["vecnormalize_path"])
    if path.is_dir():
        return PPOSupervisor.from_dir(path, **p)
    prefer_best = p.pop("prefer_best", None)
    if prefer_best is not None:
        raise ValueError("'prefer_best' only applies when 'path' is a run directory")
    model = path if path.suffix == ".zip" else path.with_name(path.name + ".zip")
    if not model.is_file():
        raise FileNotFoundError(f"PPO policy not found at {path} (no directory, no {model.name}); "
                                "train it first or fix 'path'")
    return PPOSupervisor(model, **p)


_BUILDERS = {"fixed": _build_fixed, "fuzzy": _build_fuzzy, "ppo": _build_ppo}

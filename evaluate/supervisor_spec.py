"""Supervisor specs of the evaluation: what a supervisor is (its validated config) and which
files it loads (their SHA-256), so that a run's key changes when either does.

A spec is a name of ``configs/supervisors/``, ``fixed_<γ>``, a YAML file or a trained run
directory (:func:`flexbase.supervisors.registry.load_supervisor_config`); ``"baseline"`` is the fixed
γ = 0 applied in the baseline run (the baseline law ignores γ).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from flexbase_env.config import ConfigError

from .store import sha256_file

BASELINE = "baseline"
#: the γ applied in the baseline run (the baseline law ignores it)
BASELINE_GAMMA = 0.0


class SupervisorUnavailable(RuntimeError):
    """A supervisor cannot be run here (e.g. the PPO policy has not been trained/shipped yet)."""


@dataclass(frozen=True)
class ResolvedSupervisor:
    """A supervisor as the evaluation keys it: display ``name``, validated ``config`` (plain
    mapping, description and unset options dropped) and ``files`` (path → SHA-256) it loads."""

    name: str
    config: Mapping[str, Any]
    files: Mapping[str, str] = field(default_factory=dict)


def loaded_files(config: Mapping[str, Any]) -> list[str]:
    """The files a supervisor of this config loads (for PPO: model, its VecNormalize
    statistics, the run's config.yaml, :func:`flexbase.supervisors.registry.ppo_files`; for a
    residual policy its JSON)."""
    from flexbase.supervisors.registry import parse_supervisor_config, ppo_files, residual_file

    cfg = parse_supervisor_config(config)
    if cfg.type == "residual":
        return [str(residual_file(cfg))]
    if cfg.type != "ppo":
        return []
    return [str(f) for f in ppo_files(cfg) if f is not None]


def resolve_supervisor(spec: str) -> ResolvedSupervisor:
    """The :class:`ResolvedSupervisor` of a spec. Raises :class:`SupervisorUnavailable` for a
    PPO policy whose files do not exist, ConfigError for an unknown or invalid spec."""
    from flexbase.supervisors.registry import (
        config_dict,
        load_supervisor_config,
        parse_supervisor_config,
        supervisor_name,
    )

    if spec == BASELINE:
        return ResolvedSupervisor(BASELINE, {"type": "fixed", "gamma": BASELINE_GAMMA})
    if not isinstance(spec, str):
        raise ConfigError(f"supervisor spec must be a string, got {spec!r}")
    config = config_dict(parse_supervisor_config(load_supervisor_config(spec), spec))
    try:
        files = {f: sha256_file(f) for f in loaded_files(config)}
    except FileNotFoundError as exc:
        raise SupervisorUnavailable(str(exc)) from None
    return ResolvedSupervisor(supervisor_name(spec), config, files)

"""Run specs: one run of the evaluation as a typed, frozen, fully resolved record, and its key.

:func:`resolve_spec` turns a supervisor spec, a maneuver, a law, a weighting and env overrides
into a :class:`RunSpec` that holds everything that determines the result — the supervisor's
config and the SHA-256 of the files it loads, the maneuver's numbers, the complete env and model
configs. :attr:`RunSpec.key` hashes it: changing anything that enters it (a maneuver's numbers,
an env override, the env defaults, a retrained PPO policy, ...) gives a new key, hence a fresh
run. :attr:`RunSpec.group` hashes what a run shares with its baseline (maneuver, env settings
but law/weighting, model): rows are normalised by the baseline run of the same group.

Result files store :meth:`RunSpec.as_dict` (plain JSON) under ``"spec"``.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from flexbase_env.config import (
    EnvConfig,
    ManeuverConfig,
    ModelConfig,
    check_env_overrides,
    load_env_config,
    load_model_config,
    to_dict,
)
from flexbase_env.maneuver import resolve_maneuver

from .store import digest, plain
from .supervisor_spec import BASELINE, ResolvedSupervisor, resolve_supervisor

#: bump when the content or meaning of a result file changes (invalidates every cached run)
RESULT_VERSION = 2
#: env settings that are grid axes, not overrides
AXES = ("law", "weighting")


@dataclass(frozen=True)
class RunSpec:
    """One run, resolved (see the module docstring)."""

    supervisor: str
    supervisor_config: Mapping[str, Any]
    supervisor_files: Mapping[str, str]
    maneuver: ManeuverConfig
    law: str
    weighting: str
    env_overrides: Mapping[str, Any]
    env_config: EnvConfig
    model_config: ModelConfig
    version: int = RESULT_VERSION

    def _content(self) -> dict[str, Any]:
        return plain(
            {
                "version": self.version,
                "supervisor": self.supervisor,
                "supervisor_config": self.supervisor_config,
                "supervisor_files": self.supervisor_files,
                "maneuver": to_dict(self.maneuver),
                "law": self.law,
                "weighting": self.weighting,
                "env_overrides": self.env_overrides,
                "env_config": to_dict(self.env_config),
                "model_config": to_dict(self.model_config),
            }
        )

    @functools.cached_property
    def key(self) -> str:
        """Stable hash of everything that determines the result."""
        return digest(self._content())

    @functools.cached_property
    def group(self) -> str:
        """Hash of what the run shares with its baseline run."""
        c = self._content()
        env = {k: v for k, v in c["env_config"].items() if k not in AXES}
        return digest(
            {
                "version": c["version"],
                "maneuver": c["maneuver"],
                "env": env,
                "model": c["model_config"],
            },
            16,
        )

    @property
    def is_baseline(self) -> bool:
        return self.law == BASELINE

    def describe(self) -> str:
        return f"{self.maneuver.name}/{self.law}/{self.weighting}/{self.supervisor}"

    def as_dict(self) -> dict[str, Any]:
        """The plain JSON form (with ``group`` and ``key``), as stored in result files."""
        return {**self._content(), "group": self.group, "key": self.key}


def resolve_spec(
    supervisor: str | ResolvedSupervisor,
    maneuver: Any,
    law: str = "rw_de",
    weighting: str = "W1",
    env: Mapping[str, Any] | None = None,
) -> RunSpec:
    """The :class:`RunSpec` of one run: ``supervisor`` a spec or a
    :func:`~flexbase.evaluate.supervisor_spec.resolve_supervisor` result, ``maneuver`` ``"T"``, ``"Y"``, a
    mapping or a ManeuverConfig, ``env`` overrides (any env config key but law/weighting). The
    baseline (supervisor or law ``"baseline"``) is keyed with γ = 0 and W1 (the weighting does
    not enter the baseline law)."""
    env = check_env_overrides(
        "env", env, AXES, "they are grid axes, set them with 'laws'/'weightings'"
    )
    if supervisor == BASELINE or law == BASELINE:
        sup, law, weighting = resolve_supervisor(BASELINE), BASELINE, "W1"
    else:
        sup = (
            supervisor
            if isinstance(supervisor, ResolvedSupervisor)
            else resolve_supervisor(supervisor)
        )
    return RunSpec(
        supervisor=sup.name,
        supervisor_config=dict(sup.config),
        supervisor_files=dict(sup.files),
        maneuver=resolve_maneuver(maneuver),
        law=law,
        weighting=weighting,
        env_overrides=env,
        env_config=load_env_config(None, law=law, weighting=weighting, **env),
        model_config=load_model_config(),
    )

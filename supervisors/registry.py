"""Build supervisors from specs: a name of ``configs/supervisors/``, a YAML file, a trained run
directory, or a config mapping.

A supervisor config is one mapping tagged by ``type`` (validated by the config engine,
:mod:`flexbase_env.config`; errors are :class:`ConfigError` naming the key):

* ``{type: fixed, gamma: 0.01}`` → :class:`FixedGamma` (:class:`FixedConfig`);
* ``{type: fuzzy, case: case1, speed_limit_deg_s: 135}`` or ``{type: fuzzy, b: .., d: ..}``
  → :class:`FuzzySupervisor` (optional ``idle_gamma``; :class:`FuzzyConfig`);
* ``{type: ppo, path: policies/ppo_rw_de_W1}`` → :class:`PPOSupervisor` (optional
  ``vecnormalize_path``, ``gamma_mapping``, ``gamma_min``, ``prefer_best``; :class:`PPOConfig`);
* ``{type: residual, path: policies/residual_v1}`` → :class:`~flexbase.supervisors.residual.ResidualFuzzy`
  (a learned correction on a fuzzy case; optional ``prefer_best``; :class:`ResidualConfig`);
* ``{type: oracle, segments: 12, budget: 1200}`` → :class:`~flexbase.supervisors.oracle.OracleSupervisor`,
  the NON-CAUSAL best schedule of the maneuver known in advance (optional ``popsize``,
  ``sigma0``, ``seed``, ``cache_dir``; :class:`OracleConfig`).

An optional ``description`` is ignored. Fixed weights of the thesis set (§6) have files
``fixed_<value>.yaml``; any other ``fixed_<value>`` name (e.g. ``fixed_0.3``) is parsed
without a file. "baseline" is not a supervisor: it is the ``law="baseline"`` env option.

A *spec* (:func:`load_supervisor_config`) is a plain name (``configs/supervisors/<name>.yaml``
or ``fixed_<γ>``), a path to a YAML file holding such a mapping, or a trained run directory
(:class:`~flexbase.supervisors.policy_dir.PolicyDir`, loaded as ``{type: ppo, path: <dir>}``).

PPO ``path`` resolution (relative paths): ``policies/...`` → the ``supervisors`` package
directory (so it works for installed packages); otherwise the current directory, then the
repository root (parent of the package). A directory is loaded with
:meth:`PPOSupervisor.from_dir`, a ``.zip`` (or a stem whose ``.zip`` exists) as the model file.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from flexbase.configs import CONFIG_DIR

from flexbase_env.config import ConfigError, from_tagged, read_yaml, setting

from .base import Supervisor
from .fixed import FixedGamma
from .fuzzy import CASES, FuzzySupervisor
from .gamma_map import GAMMA_MAPPINGS
from .policy_dir import PolicyDir

SUPERVISOR_CONFIG_DIR = CONFIG_DIR / "supervisors"
PACKAGE_DIR = Path(__file__).resolve().parent


@dataclass(frozen=True, kw_only=True)
class FixedConfig:
    """A constant γ (thesis Chapter 6)."""

    type: Literal["fixed"] = "fixed"
    gamma: float = setting(lo=0.0, hi=1.0)
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class FuzzyConfig:
    """The fuzzy supervisor (§7.3): a Table V ``case`` or explicit ``b`` and ``d``."""

    type: Literal["fuzzy"] = "fuzzy"
    case: str | None = setting(None, choices=tuple(CASES))
    b: float | None = setting(None, 0.0, 1.0)
    d: float | None = setting(None, 0.0, 1.0)
    speed_limit_deg_s: float | None = setting(None, 0.0, lo_open=True)
    idle_gamma: float | None = setting(None, 0.0, 1.0)
    description: str = ""

    def _check(self, path: str) -> None:
        pre = f"{path}: " if path else ""
        if self.case is not None and (self.b is not None or self.d is not None):
            raise ConfigError(f"{pre}fuzzy supervisor: give either 'case' or 'b' and 'd', not both")
        if self.case is None and (self.b is None or self.d is None):
            raise ConfigError(
                f"{pre}fuzzy supervisor needs 'case' (one of {sorted(CASES)}) or both 'b' and 'd'"
            )


@dataclass(frozen=True, kw_only=True)
class PPOConfig:
    """A trained PPO policy: ``path`` is a run directory or a model ``.zip``."""

    type: Literal["ppo"] = "ppo"
    path: str = setting()
    vecnormalize_path: str | None = None
    gamma_mapping: str = setting("log", choices=GAMMA_MAPPINGS)
    gamma_min: float | None = setting(None, 0.0, 1.0, lo_open=True, hi_open=True)
    prefer_best: bool | None = None
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class OracleConfig:
    """The oracle (NOT causal: reads the maneuver): a piecewise-constant log-γ schedule of
    ``segments`` pieces optimised by CMA-ES with ``budget`` episodes (:mod:`flexbase.supervisors.oracle`);
    results cached in ``cache_dir`` (null: ``$FLEXBASE_ORACLE_CACHE`` or
    ``~/.cache/flexbase/oracle``)."""

    type: Literal["oracle"] = "oracle"
    segments: int = setting(12, 1, 200)
    budget: int = setting(1200, 0, 1_000_000)
    popsize: int = setting(16, 2, 10_000)
    sigma0: float = setting(0.5, 0.0, 5.0, lo_open=True)
    seed: int = setting(0, 0)
    cache_dir: str | None = None
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class ResidualConfig:
    """A learned correction on a fuzzy case (:mod:`flexbase.supervisors.residual`): ``path`` is
    a policy JSON or a training run directory (its ``policy.json``; ``best/policy.json`` with
    ``prefer_best``)."""

    type: Literal["residual"] = "residual"
    path: str = setting()
    prefer_best: bool | None = None
    description: str = ""


SupervisorConfig = FixedConfig | FuzzyConfig | PPOConfig | OracleConfig | ResidualConfig
SUPERVISOR_CONFIGS: tuple[type, ...] = (
    FixedConfig,
    FuzzyConfig,
    PPOConfig,
    OracleConfig,
    ResidualConfig,
)


def parse_supervisor_config(
    data: Mapping[str, Any] | SupervisorConfig, path: str = "supervisor"
) -> SupervisorConfig:
    """The validated config dataclass of a supervisor mapping (tagged union on ``type``)."""
    return from_tagged(SUPERVISOR_CONFIGS, data, path)


def available_supervisors() -> list[str]:
    """Names of the config files in ``configs/supervisors/``."""
    return sorted(p.stem for p in SUPERVISOR_CONFIG_DIR.glob("*.yaml"))


def _is_path_spec(spec: str) -> bool:
    """A path (a separator or a YAML suffix), or a bare name that is neither a registry name nor
    ``fixed_<γ>`` but an existing directory (a run directory in the current directory)."""
    if "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml")):
        return True
    named = (SUPERVISOR_CONFIG_DIR / f"{spec}.yaml").is_file() or spec.startswith("fixed_")
    return not named and Path(spec).is_dir()


def supervisor_name(spec: str) -> str:
    """The display name of a spec: the name itself, a YAML file's stem, a run directory's name."""
    if not _is_path_spec(spec):
        return spec
    p = Path(spec).expanduser()
    return p.stem if p.suffix in (".yaml", ".yml") else p.resolve().name


def load_supervisor_config(spec: str) -> dict[str, Any]:
    """The config mapping of a supervisor spec (see the module docstring): a name of
    ``configs/supervisors/<name>.yaml`` or the ``fixed_<value>`` rule, a YAML file, or a
    trained run directory (→ ``{"type": "ppo", "path": <absolute dir>}``)."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"supervisor spec must be a non-empty string; got {spec!r}")
    if spec == "baseline":
        raise ConfigError(
            "'baseline' is not a supervisor: it is a redundancy law, "
            "use the env option law='baseline'"
        )
    if _is_path_spec(spec):
        p = Path(spec).expanduser()
        if p.is_dir():
            if (p / RESIDUAL_POLICY).is_file() and not PolicyDir(p).is_run():
                return {"type": "residual", "path": str(p.resolve())}
            if not PolicyDir(p).is_run():
                raise ConfigError(
                    f"supervisor {spec!r}: directory holds no trained run "
                    f"(no {' or '.join(PolicyDir.MODELS)})"
                )
            return {"type": "ppo", "path": str(p.resolve())}
        if p.is_file() and p.suffix in (".yaml", ".yml"):
            return read_yaml(p, "supervisor config")
        raise ConfigError(
            f"supervisor {spec!r}: no such YAML file or run directory (expected "
            "a name of configs/supervisors/*.yaml, fixed_<gamma>, a YAML file or "
            "a trained run directory)"
        )
    path = SUPERVISOR_CONFIG_DIR / f"{spec}.yaml"
    if path.is_file():
        return read_yaml(path, "supervisor config")
    if spec.startswith("fixed_"):
        try:
            gamma = float(spec[len("fixed_") :])
        except ValueError:
            raise ConfigError(
                f"cannot parse gamma from supervisor name {spec!r} "
                "(expected fixed_<number>, e.g. fixed_0.3)"
            ) from None
        return {"type": "fixed", "gamma": gamma}
    raise ConfigError(
        f"unknown supervisor {spec!r}; available: {available_supervisors()}, "
        "fixed_<gamma>, a YAML file or a trained run directory"
    )


def make_supervisor(spec: str | Mapping[str, Any] | Supervisor, **overrides: Any) -> Supervisor:
    """Build a supervisor from a spec (name, YAML file, run directory), a config mapping, or
    pass an instance through.

    ``overrides`` update the config, e.g. ``make_supervisor("fuzzy_case1", speed_limit_deg_s=45)``.
    """
    if isinstance(spec, Supervisor):
        if overrides:
            raise ValueError("overrides cannot be applied to a Supervisor instance")
        return spec
    if isinstance(spec, str):
        data, where = load_supervisor_config(spec), supervisor_name(spec)
    elif isinstance(spec, Mapping):
        data, where = dict(spec), "supervisor"
    else:
        raise TypeError(
            f"supervisor spec must be a name, a mapping or a Supervisor; got {type(spec).__name__}"
        )
    data.update(overrides)
    return build_supervisor(parse_supervisor_config(data, where))


def oracle_settings(cfg: OracleConfig):
    """The :class:`~flexbase.supervisors.oracle.OracleSettings` of an oracle config."""
    from .oracle import OracleSettings

    return OracleSettings(
        segments=cfg.segments,
        budget=cfg.budget,
        popsize=cfg.popsize,
        sigma0=cfg.sigma0,
        seed=cfg.seed,
    )


def build_supervisor(cfg: SupervisorConfig) -> Supervisor:
    """The supervisor of a validated config."""
    if isinstance(cfg, FixedConfig):
        return FixedGamma(cfg.gamma)
    if isinstance(cfg, FuzzyConfig):
        extra = {
            k: getattr(cfg, k)
            for k in ("speed_limit_deg_s", "idle_gamma")
            if getattr(cfg, k) is not None
        }
        if cfg.case is not None:
            return FuzzySupervisor.from_case(cfg.case, **extra)
        return FuzzySupervisor(cfg.b, cfg.d, **extra)
    if isinstance(cfg, OracleConfig):
        from .oracle import OracleSupervisor

        return OracleSupervisor(oracle_settings(cfg), cfg.cache_dir)
    if isinstance(cfg, ResidualConfig):
        from .residual import ResidualFuzzy

        return ResidualFuzzy.from_file(residual_file(cfg))
    return _build_ppo(cfg)


RESIDUAL_POLICY = "policy.json"


def residual_file(cfg: ResidualConfig) -> Path:
    """The policy JSON a residual config loads (FileNotFoundError if missing)."""
    path = resolve_policy_path(cfg.path)
    if path.is_dir():
        best = path / "best" / RESIDUAL_POLICY
        path = best if cfg.prefer_best and best.is_file() else path / RESIDUAL_POLICY
    elif cfg.prefer_best is not None:
        raise ConfigError("'prefer_best' only applies when 'path' is a run directory")
    if not path.is_file():
        raise FileNotFoundError(f"residual policy not found: {path}")
    return path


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


def ppo_files(cfg: PPOConfig) -> tuple[Path, Path | None, Path | None]:
    """``(model, vecnormalize, config)``: the files a PPO config loads (None: not loaded).
    Raises FileNotFoundError if the model is missing."""
    path = resolve_policy_path(cfg.path)
    vn_override = resolve_policy_path(cfg.vecnormalize_path) if cfg.vecnormalize_path else None
    if path.is_dir():
        files = PolicyDir(path).select(bool(cfg.prefer_best))
        vn = vn_override if vn_override is not None else files.vecnormalize
        return files.model, vn, files.config
    if cfg.prefer_best is not None:
        raise ConfigError("'prefer_best' only applies when 'path' is a run directory")
    model = path if path.suffix == ".zip" else path.with_name(path.name + ".zip")
    if not model.is_file():
        raise FileNotFoundError(
            f"PPO policy not found at {path} (no directory, no {model.name}); "
            "train it first or fix 'path'"
        )
    if vn_override is not None and not vn_override.is_file():
        raise FileNotFoundError(f"VecNormalize file not found: {vn_override}")
    return model, vn_override, None


def _build_ppo(cfg: PPOConfig) -> Supervisor:
    from .ppo import PPOSupervisor

    kw = {"gamma_mapping": cfg.gamma_mapping}
    if cfg.gamma_min is not None:
        kw["gamma_min"] = cfg.gamma_min
    path = resolve_policy_path(cfg.path)
    if path.is_dir():
        if cfg.vecnormalize_path:
            kw["vecnormalize_path"] = resolve_policy_path(cfg.vecnormalize_path)
        return PPOSupervisor.from_dir(path, prefer_best=bool(cfg.prefer_best), **kw)
    model, vn, _ = ppo_files(cfg)
    return PPOSupervisor(model, vecnormalize_path=vn, **kw)


def config_dict(cfg: SupervisorConfig) -> dict[str, Any]:
    """The plain mapping of a config without its description and unset (None) options:
    what the evaluation keys a run on."""
    return {
        k: v for k, v in dataclasses.asdict(cfg).items() if k != "description" and v is not None
    }

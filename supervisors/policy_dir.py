"""The files of a trained PPO run directory, named in one place.

Training writes them (:mod:`flexbase.train.ppo`), :meth:`PPOSupervisor.from_dir` loads them and the
evaluation keys its cached runs on exactly the files loaded (:func:`flexbase.evaluate.spec`)::

    model.zip              final model            vecnormalize.pkl       its VecNormalize statistics
    best_model.zip         best on validation     best_vecnormalize.pkl  the statistics saved with it
    config.yaml            resolved training config (``env.gamma_min``)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from flexbase_env.config import ConfigError, read_yaml


@dataclass(frozen=True)
class PolicyFiles:
    """The files one supervisor loads from a run directory (None: absent, not loaded)."""

    model: Path
    vecnormalize: Path | None
    config: Path | None

    def paths(self) -> tuple[Path, ...]:
        return tuple(p for p in (self.model, self.vecnormalize, self.config) if p is not None)


@dataclass(frozen=True)
class PolicyDir:
    """A trained run directory (see the module docstring for its files)."""

    path: Path

    MODEL = "model.zip"
    VECNORMALIZE = "vecnormalize.pkl"
    BEST_MODEL = "best_model.zip"
    BEST_VECNORMALIZE = "best_vecnormalize.pkl"
    CONFIG = "config.yaml"
    MODELS = (MODEL, BEST_MODEL)

    def __init__(self, path: str | Path) -> None:
        object.__setattr__(self, "path", Path(path))

    @property
    def model(self) -> Path:
        return self.path / self.MODEL

    @property
    def vecnormalize(self) -> Path:
        return self.path / self.VECNORMALIZE

    @property
    def best_model(self) -> Path:
        return self.path / self.BEST_MODEL

    @property
    def best_vecnormalize(self) -> Path:
        return self.path / self.BEST_VECNORMALIZE

    @property
    def config(self) -> Path:
        return self.path / self.CONFIG

    def is_run(self) -> bool:
        """True if the directory holds a model (final or best)."""
        return self.model.is_file() or self.best_model.is_file()

    def select(self, prefer_best: bool = False) -> PolicyFiles:
        """The files to load: ``model.zip`` (or ``best_model.zip`` if there is no final
        model; ``prefer_best`` swaps the order) with the statistics saved with it
        (``best_vecnormalize.pkl`` for the best model, falling back to ``vecnormalize.pkl``)
        and ``config.yaml`` if present. Raises FileNotFoundError without a model."""
        if not self.path.is_dir():
            raise FileNotFoundError(f"PPO run directory not found: {self.path}")
        order = [self.model, self.best_model]
        if prefer_best:
            order.reverse()
        model = next((p for p in order if p.is_file()), None)
        if model is None:
            raise FileNotFoundError(f"no {' or '.join(p.name for p in order)} in {self.path}")
        stats = (
            [self.best_vecnormalize, self.vecnormalize]
            if model == self.best_model
            else [self.vecnormalize]
        )
        vn = next((p for p in stats if p.is_file()), None)
        return PolicyFiles(model, vn, self.config if self.config.is_file() else None)

    def training(self) -> dict:
        """What ``config.yaml`` says about the training env: ``law``, ``weighting`` (None if not
        given) and ``norm_obs`` (False if not given); all None/False without a config."""
        out = {"law": None, "weighting": None, "norm_obs": False, "sampling": None}
        if not self.config.is_file():
            return out
        cfg = read_yaml(self.config, "training config")
        env = cfg.get("env") if isinstance(cfg.get("env"), dict) else {}
        norm = cfg.get("normalize") if isinstance(cfg.get("normalize"), dict) else {}
        out["law"], out["weighting"] = env.get("law"), env.get("weighting")
        out["norm_obs"] = bool(norm.get("norm_obs", False))
        meta = cfg.get("meta") if isinstance(cfg.get("meta"), dict) else {}
        if isinstance(meta.get("env_config"), dict):
            out["sampling"] = training_sampling(meta["env_config"])
        return out

    def gamma_min(self) -> float | None:
        """``gamma_min`` of ``config.yaml`` (top level, or one level down as in
        ``env: {gamma_min: ...}``), None without a config or the key."""
        return gamma_min_from_config(self.config) if self.config.is_file() else None


def training_sampling(env_config: dict) -> dict:
    """``wrench_metric`` and the law's sampling time ``control_period`` (s) of a resolved
    training env config (``meta.env_config`` of ``config.yaml``). A config written before these
    options existed has neither key: it was trained with FlexBase-v0's joint metric and
    control_dt = dt (:data:`~flexbase_env.config.V0_ENV_SETTINGS`)."""
    from flexbase_env.config import V0_ENV_SETTINGS

    metric = env_config.get("wrench_metric", V0_ENV_SETTINGS["wrench_metric"])
    ctrl = env_config.get("control_dt", V0_ENV_SETTINGS["control_dt"])
    period = ctrl if ctrl is not None else env_config.get("dt")
    return {"wrench_metric": metric, "control_period": None if period is None else float(period)}


def gamma_min_from_config(path: Path) -> float | None:
    """``gamma_min`` of a training config file (see :meth:`PolicyDir.gamma_min`)."""
    cfg = read_yaml(path, "training config")
    if "gamma_min" in cfg:
        v = cfg["gamma_min"]
    else:
        v = next(
            (s["gamma_min"] for s in cfg.values() if isinstance(s, dict) and "gamma_min" in s), None
        )
    if v is None:
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: gamma_min: expected a number, got {v!r}") from None

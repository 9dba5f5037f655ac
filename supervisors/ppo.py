"""Supervisor driven by a trained stable-baselines3 PPO policy.

The policy acts in a ∈ [−1, 1]; γ is obtained through :func:`flexbase.supervisors.gamma_map.action_to_gamma`
(log scale, γ ∈ [γ_min, 1]) unless another ``gamma_mapping`` is given. Observations are
normalised with the saved ``VecNormalize`` statistics exactly as ``VecNormalize.normalize_obs``
does: clip((obs − mean) / sqrt(var + ε), −clip_obs, clip_obs).
"""

from __future__ import annotations

import pickle
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from flexbase_env.observation import OBS_DIM

from .base import Supervisor
from .gamma_map import GAMMA_MAPPINGS, GAMMA_MIN, action_to_gamma
from .obs_features import ObsFeatureState, feature_dim
from .policy_dir import PolicyDir

GammaMapping = str | Callable[[np.ndarray], np.ndarray]
#: the SB3 algorithms a policy may be trained with (``algo`` of the training config)
ALGOS = ("ppo", "sac")


def algo_class(algo: str) -> type:
    """The stable-baselines3 class of ``algo`` (``"ppo"`` or ``"sac"``)."""
    from stable_baselines3 import PPO, SAC

    classes = {"ppo": PPO, "sac": SAC}
    if algo not in classes:
        raise ValueError(f"algo: must be one of {ALGOS}, got {algo!r}")
    return classes[algo]


class PPOSupervisor(Supervisor):
    """γ from a PPO policy (deterministic action).

    Args:
        model_path: SB3 ``.zip`` saved by ``PPO.save``.
        vecnormalize_path: pickle saved by ``VecNormalize.save`` (only ``obs_rms``, ``clip_obs``,
            ``epsilon`` and ``norm_obs`` are used; no venv is needed). Only load trusted files:
            this is ``pickle``.
        gamma_mapping: ``"log"`` (default, γ = γ_min ** ((1 − a)/2)), ``"linear"``
            (γ = (a + 1)/2), ``"identity"`` (γ = a, for a policy that acts in [0, 1]), or a
            callable a → γ.
        gamma_min: γ_min of the ``"log"`` mapping.
        gamma_center: γ at a = 0 of the ``"log"`` mapping (None: sqrt(γ_min); see
            :mod:`flexbase.supervisors.gamma_map`).
        trained_on: ``(law, weighting)`` of the training env, if known (:meth:`from_dir` reads
            it from ``config.yaml``): running on another one warns (:meth:`check_env`).
        algo: ``"ppo"`` or ``"sac"`` (the class that loads ``model_path``; ``from_dir`` reads
            it from the run's ``config.yaml``).
        trained_sampling: ``{"wrench_metric", "control_period"}`` of the training env, if known
            (:meth:`from_dir` reads ``meta.env_config``; a config without the keys was trained
            on FlexBase-v0's joint metric and control_dt = dt): running on others warns.
        obs_features: the extra observation features the policy was trained with
            (:mod:`flexbase.supervisors.obs_features`; :meth:`from_dir` reads
            ``env.obs_features`` of ``config.yaml``), computed here from the env's observation.
    """

    def __init__(
        self,
        model_path: str | Path,
        vecnormalize_path: str | Path | None = None,
        gamma_mapping: GammaMapping = "log",
        gamma_min: float = GAMMA_MIN,
        gamma_center: float | None = None,
        trained_on: tuple[str | None, str | None] | None = None,
        algo: str = "ppo",
        trained_sampling: dict | None = None,
        obs_features: list[str] | tuple[str, ...] = (),
    ) -> None:
        model_path = Path(model_path)
        self._features = ObsFeatureState(list(obs_features)) if obs_features else None
        self.obs_features = list(obs_features)
        dim = feature_dim(self.obs_features)
        if not model_path.is_file():
            raise FileNotFoundError(f"PPO model file not found: {model_path}")
        self.algo = algo
        try:
            self.model = algo_class(algo).load(str(model_path), device="cpu")
        except Exception as exc:  # a truncated or foreign file: name it
            raise ValueError(
                f"{algo.upper()} model file {model_path} could not be loaded "
                f"({type(exc).__name__}: {exc})"
            ) from exc
        shape = self.model.observation_space.shape
        if shape != (dim,):
            raise ValueError(
                f"model observation space must have shape ({dim},) (OBS_DIM {OBS_DIM} + "
                f"obs_features {self.obs_features}); got {shape}"
            )
        if self.model.action_space.shape != (1,):
            raise ValueError(
                f"model action space must have shape (1,); got {self.model.action_space.shape}"
            )
        self.model_path = model_path
        self.vecnormalize_path = Path(vecnormalize_path) if vecnormalize_path is not None else None
        self._norm = (
            self._load_norm(self.vecnormalize_path, dim) if self.vecnormalize_path else None
        )
        self.gamma_min = float(gamma_min)
        self.gamma_center = None if gamma_center is None else float(gamma_center)
        self._map = self._make_mapping(gamma_mapping, self.gamma_min, self.gamma_center)
        self.gamma_mapping = gamma_mapping
        self.trained_on = trained_on
        self.trained_sampling = trained_sampling
        self._warned: set[tuple] = set()

    @staticmethod
    def _make_mapping(
        mapping: GammaMapping, gamma_min: float, gamma_center: float | None = None
    ) -> Callable[[np.ndarray], np.ndarray]:
        if callable(mapping):
            return mapping
        if mapping == "log":
            action_to_gamma(0.0, gamma_min, gamma_center)  # validates gamma_min, gamma_center
            return lambda a: action_to_gamma(a, gamma_min, gamma_center)
        if mapping == "linear":
            return lambda a: (np.clip(a, -1.0, 1.0) + 1.0) / 2.0
        if mapping == "identity":
            return lambda a: np.clip(a, 0.0, 1.0)
        raise ValueError(
            f"gamma_mapping must be one of {GAMMA_MAPPINGS} or a callable; got {mapping!r}"
        )

    @staticmethod
    def _load_norm(path: Path, dim: int = OBS_DIM) -> dict[str, Any] | None:
        if not path.is_file():
            raise FileNotFoundError(f"VecNormalize file not found: {path}")
        try:
            with open(path, "rb") as fh:
                vn = pickle.load(fh)
            if not getattr(vn, "norm_obs", True):
                return None
            rms = vn.obs_rms
            mean = np.asarray(rms.mean, dtype=np.float64)
            var = np.asarray(rms.var, dtype=np.float64)
            eps, clip = float(vn.epsilon), float(vn.clip_obs)
        except Exception as exc:  # truncated, corrupt or not a VecNormalize pickle
            raise ValueError(
                f"VecNormalize file {path} could not be read as VecNormalize "
                f"statistics ({type(exc).__name__}: {exc})"
            ) from exc
        if mean.shape != (dim,):
            raise ValueError(f"VecNormalize obs_rms must have shape ({dim},); got {mean.shape}")
        return {"mean": mean, "std": np.sqrt(var + eps), "clip": clip}

    @classmethod
    def from_dir(
        cls, run_dir: str | Path, prefer_best: bool = False, **kwargs: Any
    ) -> PPOSupervisor:
        """Load a trained run directory: the files :meth:`PolicyDir.select` names (the model,
        the VecNormalize statistics saved with it) and ``gamma_min`` from its ``config.yaml``.
        ``kwargs`` override these and go to ``__init__``. A config with ``norm_obs: true``
        whose statistics file is missing is an error (the policy would see raw observations);
        the config's law and weighting become ``trained_on``."""
        run = PolicyDir(run_dir)
        files = run.select(prefer_best)
        trained = run.training()
        if (
            trained["norm_obs"]
            and files.vecnormalize is None
            and kwargs.get("vecnormalize_path") is None
        ):
            want = run.best_vecnormalize if files.model == run.best_model else run.vecnormalize
            raise FileNotFoundError(
                f"VecNormalize file not found: {want} ({run.config} says normalize.norm_obs: "
                f"true, so {files.model.name} expects normalised observations)"
            )
        kwargs.setdefault("vecnormalize_path", files.vecnormalize)
        kwargs.setdefault("trained_on", (trained["law"], trained["weighting"]))
        kwargs.setdefault("trained_sampling", trained["sampling"])
        gmin = run.gamma_min()
        if gmin is not None:
            kwargs.setdefault("gamma_min", gmin)
        if files.config is not None:
            from flexbase_env.config import read_yaml

            cfg = read_yaml(files.config, "training config")
            kwargs.setdefault("algo", cfg.get("algo", "ppo"))
            env = cfg.get("env") if isinstance(cfg.get("env"), dict) else {}
            kwargs.setdefault("obs_features", env.get("obs_features") or ())
        return cls(files.model, **kwargs)

    def check_env(self, env: Any) -> None:
        """Warn (once per setting) if ``env`` runs another law or weighting, B⁺ metric
        (``wrench_metric``) or law sampling time (``control_dt``) than the policy was trained on;
        :func:`flexbase_env.rollout.rollout` calls it at every episode."""
        cfg = getattr(getattr(env, "unwrapped", env), "config", None)
        if cfg is None:
            return
        if self.trained_on:
            here = (cfg.law, cfg.weighting)
            law, wgt = self.trained_on
            if (law is not None and law != here[0]) or (wgt is not None and wgt != here[1]):
                self._warn_once(
                    here,
                    f"PPO policy {self.model_path} was trained on law/weighting "
                    f"{law}/{wgt} but runs on {here[0]}/{here[1]}",
                )
        ts = self.trained_sampling
        if ts:
            metric, period = ts.get("wrench_metric"), ts.get("control_period")
            if metric is not None and metric != cfg.wrench_metric:
                self._warn_once(
                    ("wrench_metric", cfg.wrench_metric),
                    f"PPO policy {self.model_path} was trained with wrench_metric "
                    f"{metric} but runs with {cfg.wrench_metric}",
                )
            if period is not None and abs(period - cfg.control_period) > 1e-12 * period:
                self._warn_once(
                    ("control_dt", cfg.control_period),
                    f"PPO policy {self.model_path} was trained with the law sampled "
                    f"every {period} s (control_dt) but runs with "
                    f"{cfg.control_period} s",
                )

    def _warn_once(self, key: tuple, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            warnings.warn(message, UserWarning, stacklevel=3)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the policy saw them in training (float32)."""
        obs = np.asarray(obs, dtype=np.float64)
        if self._norm is not None:
            n = self._norm
            obs = np.clip((obs - n["mean"]) / n["std"], -n["clip"], n["clip"])
        return obs.astype(np.float32)

    def reset(self) -> None:
        if self._features is not None:
            self._features.reset()

    def _reset_envs(self, indices: np.ndarray) -> None:
        if self._features is not None:
            self._features.reset(indices)

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        if self._features is not None:
            obs = self._features(obs)
        action, _ = self.model.predict(self.normalize(obs), deterministic=True)
        return np.asarray(self._map(np.asarray(action, dtype=np.float64).reshape(-1)))

    def __repr__(self) -> str:
        return (
            f"PPOSupervisor(model_path={str(self.model_path)!r}, vecnormalize_path="
            f"{str(self.vecnormalize_path) if self.vecnormalize_path else None!r}, "
            f"gamma_mapping={self.gamma_mapping!r}, gamma_min={self.gamma_min}, "
            f"gamma_center={self.gamma_center})"
        )

"""A learned correction on a thesis fuzzy supervisor (causal; trained by CMA-ES).

    γ = clip(γ_fuzzy(o) · 10^(s · tanh(wᵀ φ(o) + c)), γ_min, 1)

γ_fuzzy is one of the thesis' fuzzy cases (§7.3, Table V) evaluated on the same observation o,
φ(o) the standardised features of :func:`features` (the observation without γ_prev, plus the
logarithms of the normalised base energy and of the commanded end-effector acceleration, so
that low- and high-energy maneuvers are told apart early), and (w, c) a linear layer learned
by :mod:`flexbase.train.residual_es`: CMA-ES on the per-maneuver energy ratio to the best
qualified thesis competitor. With w = 0, c = 0 the supervisor *is* the fuzzy case, so training
starts from a thesis supervisor and the correction is bounded by ``scale`` decades.

The parameters live in one JSON file (``policy.json`` of a run directory), loaded by
:meth:`ResidualFuzzy.from_file` (registry type ``residual``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from flexbase_env import observation as O

from .base import Supervisor
from .fuzzy import CASES, FuzzySupervisor

FORMAT = "flexbase-residual-fuzzy/1"
#: the observation entries φ uses (everything but γ_prev), then log10 of E_f/Ē_f and of |ẍ_cmd|
N_FEATURES = O.GAMMA_PREV + 3
_LOG_FLOOR = 1e-6


def features(obs: np.ndarray) -> np.ndarray:
    """φ(o) before standardisation, shape (n_envs, :data:`N_FEATURES`)."""
    o = np.asarray(obs, np.float64)
    with np.errstate(invalid="ignore"):
        ef = np.log10(np.maximum(np.abs(o[:, O.BASE_ENERGY : O.BASE_ENERGY + 1]), _LOG_FLOOR))
        xdd = np.log10(np.maximum(np.abs(o[:, O.XDD_CMD]), _LOG_FLOOR))
    return np.concatenate([o[:, : O.GAMMA_PREV], ef, xdd], axis=1)


class ResidualFuzzy(Supervisor):
    """γ of the module docstring. Args: ``base_case`` (a Table V case), ``weights`` (w,
    :data:`N_FEATURES`), ``bias`` (c), ``mean``/``std`` (the standardisation of φ), ``scale``
    (s, decades, > 0), ``gamma_min`` (lower clip, in (0, 1)), ``speed_limit_deg_s`` of the
    fuzzy base (default the thesis' 135 °/s)."""

    def __init__(
        self,
        base_case: str,
        weights: Any,
        bias: float,
        mean: Any,
        std: Any,
        scale: float = 1.0,
        gamma_min: float = 1e-5,
        speed_limit_deg_s: float | None = None,
        info: dict | None = None,
    ) -> None:
        if base_case not in CASES:
            raise ValueError(f"base_case must be one of {sorted(CASES)}; got {base_case!r}")
        vecs = {}
        for name, v in (("weights", weights), ("mean", mean), ("std", std)):
            a = np.asarray(v, np.float64).reshape(-1)
            if a.shape != (N_FEATURES,) or not np.isfinite(a).all():
                raise ValueError(f"{name}: expected {N_FEATURES} finite numbers, got {np.shape(v)}")
            vecs[name] = a
        if not (vecs["std"] > 0).all():
            raise ValueError("std: every entry must be > 0")
        for name, v, lo, hi in (("bias", bias, -1e6, 1e6), ("scale", scale, 0.0, 10.0)):
            if not (math.isfinite(float(v)) and lo <= float(v) <= hi):
                raise ValueError(f"{name}: must be a finite number in [{lo}, {hi}], got {v!r}")
        if not (0.0 < float(gamma_min) < 1.0):
            raise ValueError(f"gamma_min: must be in (0, 1), got {gamma_min!r}")
        kw = {} if speed_limit_deg_s is None else {"speed_limit_deg_s": speed_limit_deg_s}
        self.base = FuzzySupervisor.from_case(base_case, **kw)
        self.base_case = base_case
        self.w, self.mean, self.std = vecs["weights"], vecs["mean"], vecs["std"]
        self.c, self.scale, self.gamma_min = float(bias), float(scale), float(gamma_min)
        self.info = dict(info or {})

    def correction(self, obs: np.ndarray) -> np.ndarray:
        """log10 of the factor on the fuzzy γ, in [-scale, scale]."""
        phi = (features(obs) - self.mean) / self.std
        phi = np.where(np.isfinite(phi), phi, 0.0)
        return self.scale * np.tanh(phi @ self.w + self.c)

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        base = np.asarray(self.base._gamma(obs), np.float64)
        return np.clip(base * 10.0 ** self.correction(obs), self.gamma_min, 1.0)

    # --- the policy file -------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "base_case": self.base_case,
            "speed_limit_deg_s": self.base.speed_limit_deg_s,
            "weights": self.w.tolist(),
            "bias": self.c,
            "mean": self.mean.tolist(),
            "std": self.std.tolist(),
            "scale": self.scale,
            "gamma_min": self.gamma_min,
            "info": self.info,
        }

    def save(self, path: str | Path) -> Path:
        """Write the policy JSON atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(self.to_dict(), indent=1), encoding="utf-8")
        tmp.replace(path)
        return path

    @classmethod
    def from_file(cls, path: str | Path) -> ResidualFuzzy:
        """Load a policy JSON (or ``policy.json`` of a directory), with errors naming the file."""
        path = Path(path)
        if path.is_dir():
            path = path / "policy.json"
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: not a readable residual-fuzzy policy ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"{path}: format must be {FORMAT!r}")
        keys = ("base_case", "weights", "bias", "mean", "std", "scale", "gamma_min")
        missing = [k for k in keys if k not in data]
        if missing:
            raise ValueError(f"{path}: missing keys {missing}")
        try:
            return cls(
                **{k: data[k] for k in keys},
                speed_limit_deg_s=data.get("speed_limit_deg_s"),
                info=data.get("info"),
            )
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    def __repr__(self) -> str:
        return f"ResidualFuzzy(base_case={self.base_case!r}, scale={self.scale})"

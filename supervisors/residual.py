"""A learned correction on a thesis fuzzy supervisor (causal; trained by CMA-ES).

    γ = clip(γ_base(o) · 10^(s · tanh(f(φ))), γ_min, 1),   f(φ) = wᵀφ + c [+ vᵀ tanh(Aφ + b)]

γ_base is one of the thesis' fuzzy cases (§7.3, Table V) evaluated on the same observation o
(``base: case``), or (``base: mixture``) a soft choice among the four cases and the fixed γ of
:data:`MIXTURE_FIXED`, log10 γ_base = Σ_k softmax(Bφ + β)_k log10 max(γ_k, γ_min) (at B = β =
0 the geometric mean of the six; ``gate_features: summary``: the gate reads only the summary
features of φ, those after the observation entries),
φ the standardised features of :func:`features` and f a linear layer (w, c), optionally plus a
hidden layer of ``hidden`` tanh units (A, b, v), learned by :mod:`flexbase.train.residual_es`:
CMA-ES on the per-maneuver energy ratio to the best qualified thesis competitor. With all
parameters 0 the supervisor *is* the fuzzy case, so training starts from a thesis supervisor and
the correction is bounded by ``scale`` decades.

Feature sets (:data:`FEATURE_SETS`):

* ``current`` (21): the observation without γ_prev, plus log10 of the normalised base energy
  E_f/Ē_f and of |ẍ_cmd| (per component), so that low- and high-energy maneuvers are told apart.
* ``stateful`` (25): ``current`` plus four causal summaries of the episode so far (only its past
  and present, the operator assumption of §4.2): the running maxima of log10 E_f/Ē_f, of
  log10 |ẍ_cmd| (both components) and of max_i |speed_ratio_i|, and the step index k of the
  episode (0 at the first observation). The running state lives in :class:`FeatureState`,
  reset at each env's episode start (``predict(..., episode_start=...)``).
* ``scale`` (29): ``stateful`` plus log10 ‖p‖ and log10 ‖ṗ‖ of the base deflection and its rate
  (rad, rad/s; current and running maxima). E_f/Ē_f is normalised per maneuver and ẍ_cmd does
  not depend on the payload, so neither tells a 3 kg payload from a 1 t one; the base's absolute
  response does: on the training maneuvers a linear fit on log max ‖ṗ‖ and log max ‖ẍ_cmd‖
  over the first 0.1 s has correlation 0.95 with log payload mass
  (``benchmarks/payload_observability.py``). Where round 2 loses depends on the payload: fixed
  γ = 1e-3 is best for the lightest, a fuzzy case for many of the heaviest (docs/RESIDUAL.md,
  "Round 3").

A ``speed_guard`` (on, full) adds a causal safety layer on the robot's joint speed: with
s = max_i |θ̇_i|/θ̇_max of the current observation and the ramp ρ = clip((s − on)/(full − on),
0, 1), γ ≥ γ_min^(1 − ρ), i.e. nothing below s = on, γ pushed up log-linearly towards 1 (the
speed-reducing law u_SRM alone) as s approaches ``full``. Speeds are what γ trades energy
against; a correction that lowers γ on a maneuver it did not see can run into the limit, which
the guard steers away from. The trainer applies it in the search or only to the saved policies
(``residual_es.speed_guard``, ``guard_in_training``).

The parameters live in one JSON file (``policy.json`` of a run directory), loaded by
:meth:`ResidualFuzzy.from_file` (registry type ``residual``). Format ``/2`` stores the feature
set, the hidden width and the flat parameter vector; format ``/1`` files (linear, ``current``,
the first shipped policy) load and behave as before.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from flexbase_env import observation as O
from flexbase_env.config import write_atomic

from .base import Supervisor
from .fuzzy import CASES, FuzzySupervisor

FORMAT = "flexbase-residual-fuzzy/2"
FORMAT_V1 = "flexbase-residual-fuzzy/1"
#: feature set → number of features (see the module docstring)
FEATURE_SETS: dict[str, int] = {
    "current": O.GAMMA_PREV + 3,
    "stateful": O.GAMMA_PREV + 7,
    "scale": O.GAMMA_PREV + 11,
}
#: the ``current`` features: the observation entries but γ_prev, log10 E_f/Ē_f and log10 |ẍ_cmd|
N_FEATURES = FEATURE_SETS["current"]
#: the largest hidden width accepted
MAX_HIDDEN = 64
_LOG_FLOOR = 1e-6
_BASE_FLOOR = 1e-10  # rad, rad/s: the floor of the base's logs (p = ṗ = 0 at the reset)
_EF, _XDD = O.GAMMA_PREV, slice(O.GAMMA_PREV + 1, O.GAMMA_PREV + 3)  # columns of the logs in φ


#: the bases: one fuzzy case, or a soft choice among the four cases and two fixed γ
BASES = ("case", "mixture")
#: the features of the mixture's gate: all of φ, or the summaries beyond the observation entries
#: (log10 E_f/Ē_f, log10 |ẍ_cmd| and, per feature set, the running maxima, the step index, the
#: base's log magnitudes): 3, 7 or 11 instead of 21, 25 or 29, a smaller search for CMA-ES
GATE_FEATURES = ("all", "summary")
#: the first summary column of φ (every feature set starts with the observation but γ_prev)
SUMMARY_START = O.GAMMA_PREV
#: the fixed γ among the components of the ``mixture`` base (after the four fuzzy cases)
MIXTURE_FIXED = (1e-3, 1e-2)
N_COMPONENTS = len(CASES) + len(MIXTURE_FIXED)


def n_params(n_features: int, hidden: int, base: str = "case", gate_features: str = "all") -> int:
    """Length of the parameter vector z = (w, c, A (row-major), b, v[, B (row-major), β])."""
    n_gate = n_features - SUMMARY_START if gate_features == "summary" else n_features
    gate = N_COMPONENTS * (n_gate + 1) if base == "mixture" else 0
    return n_features + 1 + hidden * (n_features + 2) + gate


class FeatureState:
    """The running state of the ``stateful`` and ``scale`` features for a batch of ``n`` envs:
    maxima of (log10 E_f/Ē_f, log10 |ẍ_cmd|, max |speed_ratio|, log10 ‖p‖, log10 ‖ṗ‖; the last
    two for ``scale`` only) and the step index of each episode."""

    def __init__(self, n: int) -> None:
        self.max = np.full((n, 5), -np.inf)
        self.step = np.zeros(n)

    @property
    def n(self) -> int:
        return self.step.shape[0]

    def reset(self, indices: np.ndarray | None = None) -> None:
        """Start new episodes in envs ``indices`` (all if None)."""
        idx = slice(None) if indices is None else np.asarray(indices, dtype=int)
        self.max[idx] = -np.inf
        self.step[idx] = 0.0


def features(
    obs: np.ndarray, state: FeatureState | None = None, feature_set: str = "current"
) -> np.ndarray:
    """φ(o) before standardisation, shape (n_envs, FEATURE_SETS[feature_set]). For ``stateful``
    and ``scale`` ``state`` (of n_envs rows) is advanced by this observation: call once per env
    step."""
    o = np.asarray(obs, np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        ef = np.log10(np.maximum(np.abs(o[:, O.BASE_ENERGY : O.BASE_ENERGY + 1]), _LOG_FLOOR))
        xdd = np.log10(np.maximum(np.abs(o[:, O.XDD_CMD]), _LOG_FLOOR))
    phi = np.concatenate([o[:, : O.GAMMA_PREV], ef, xdd], axis=1)
    if feature_set == "current":
        return phi
    if feature_set not in ("stateful", "scale"):
        raise ValueError(f"feature_set must be one of {list(FEATURE_SETS)}; got {feature_set!r}")
    if state is None or state.n != o.shape[0]:
        raise ValueError(f"the {feature_set} features need a FeatureState of {o.shape[0]} envs")
    now = [phi[:, _EF], phi[:, _XDD].max(axis=1), np.abs(o[:, O.SPEED_RATIO]).max(axis=1)]
    k = 3
    if feature_set == "scale":
        with np.errstate(invalid="ignore", divide="ignore"):
            base = [
                np.log10(np.maximum(np.linalg.norm(o[:, sl], axis=1), _BASE_FLOOR))
                for sl in (O.P, O.PD)
            ]
        now += base
        k = 5
    # NaN (never from the env) does not poison the maxima
    state.max[:, :k] = np.fmax(state.max[:, :k], np.stack(now, axis=1))
    cols = [phi, state.max[:, :3], state.step[:, None]]
    if feature_set == "scale":
        cols += [np.stack(base, axis=1), state.max[:, 3:5]]
    out = np.concatenate(cols, axis=1)
    state.step = state.step + 1.0
    return out


def correction(
    phi: np.ndarray, Z: np.ndarray, rows: np.ndarray, hidden: int, scale: float
) -> np.ndarray:
    """log10 of the factor on the fuzzy γ, s · tanh(f(φ)) in [-s, s], for standardised φ
    (n_envs, F, finite) and env i driven by the parameter row Z[rows[i]] (Z: (n_candidates,
    n_params))."""
    nf = phi.shape[1]
    Zr = Z[rows]
    f = np.einsum("ij,ij->i", phi, Zr[:, :nf]) + Zr[:, nf]
    if hidden:
        lo = nf + 1
        A = Zr[:, lo : lo + hidden * nf].reshape(-1, hidden, nf)
        b = Zr[:, lo + hidden * nf : lo + hidden * (nf + 1)]
        v = Zr[:, lo + hidden * (nf + 1) : lo + hidden * (nf + 2)]
        f = f + np.einsum("ik,ik->i", np.tanh(np.einsum("ikj,ij->ik", A, phi) + b), v)
    return scale * np.tanh(f)


class ResidualFuzzy(Supervisor):
    """γ of the module docstring. Args: ``base_case`` (a Table V case), ``params`` (z of
    :func:`n_params`), ``mean``/``std`` (the standardisation of φ), ``feature_set`` (a key of
    :data:`FEATURE_SETS`), ``hidden`` (0 … :data:`MAX_HIDDEN` tanh units), ``scale`` (s,
    decades, in (0, 10]), ``gamma_min`` (lower clip, in (0, 1)), ``base`` (a key of
    :data:`BASES`; ``mixture`` ignores ``base_case`` but for the record), ``speed_limit_deg_s``
    of the fuzzy cases (default the thesis' 135 °/s), ``speed_guard`` (None or (on, full), the
    module docstring), ``gate_features`` (a key of :data:`GATE_FEATURES`: what the ``mixture``
    gate reads). Stateful unless ``feature_set`` is ``current``."""

    def __init__(
        self,
        base_case: str,
        params: Any,
        mean: Any,
        std: Any,
        *,
        feature_set: str = "current",
        hidden: int = 0,
        base: str = "case",
        gate_features: str = "all",
        scale: float = 1.0,
        gamma_min: float = 1e-5,
        speed_limit_deg_s: float | None = None,
        speed_guard: Any = None,
        info: dict | None = None,
    ) -> None:
        if base_case not in CASES:
            raise ValueError(f"base_case must be one of {sorted(CASES)}; got {base_case!r}")
        if feature_set not in FEATURE_SETS:
            raise ValueError(
                f"feature_set must be one of {list(FEATURE_SETS)}; got {feature_set!r}"
            )
        if base not in BASES:
            raise ValueError(f"base must be one of {list(BASES)}; got {base!r}")
        if gate_features not in GATE_FEATURES:
            raise ValueError(
                f"gate_features must be one of {list(GATE_FEATURES)}; got {gate_features!r}"
            )
        if isinstance(hidden, bool) or not isinstance(hidden, int) or not 0 <= hidden <= MAX_HIDDEN:
            raise ValueError(f"hidden: must be an integer in [0, {MAX_HIDDEN}], got {hidden!r}")
        nf = FEATURE_SETS[feature_set]
        vecs = {}
        for name, v, size in (
            ("params", params, n_params(nf, hidden, base, gate_features)),
            ("mean", mean, nf),
            ("std", std, nf),
        ):
            a = np.asarray(v, np.float64).reshape(-1)
            if a.shape != (size,) or not np.isfinite(a).all():
                raise ValueError(f"{name}: expected {size} finite numbers, got {np.shape(v)}")
            vecs[name] = a
        if not (vecs["std"] > 0).all():
            raise ValueError("std: every entry must be > 0")
        if not (math.isfinite(float(scale)) and 0.0 < float(scale) <= 10.0):
            raise ValueError(f"scale: must be a finite number in (0, 10], got {scale!r}")
        if not (0.0 < float(gamma_min) < 1.0):
            raise ValueError(f"gamma_min: must be in (0, 1), got {gamma_min!r}")
        self.speed_guard = check_speed_guard(speed_guard)
        kw = {} if speed_limit_deg_s is None else {"speed_limit_deg_s": speed_limit_deg_s}
        self.base = FuzzySupervisor.from_case(base_case, **kw)
        self.base_case, self.feature_set, self.hidden = base_case, feature_set, hidden
        self.base_kind, self.gate_features = base, gate_features
        self.components = (
            [FuzzySupervisor.from_case(c, **kw) for c in sorted(CASES)] if base == "mixture" else []
        )
        self.params, self.mean, self.std = vecs["params"], vecs["mean"], vecs["std"]
        self.scale, self.gamma_min = float(scale), float(gamma_min)
        self.info = dict(info or {})
        self._state: FeatureState | None = None

    @property
    def n_features(self) -> int:
        return FEATURE_SETS[self.feature_set]

    @property
    def w(self) -> np.ndarray:
        """The linear weights w."""
        return self.params[: self.n_features]

    @property
    def c(self) -> float:
        """The bias c."""
        return float(self.params[self.n_features])

    @property
    def stateful(self) -> bool:
        return self.feature_set != "current"

    # --- the episode state ------------------------------------------------------------------
    def reset(self) -> None:
        self._state = None

    def _reset_envs(self, indices: np.ndarray) -> None:
        if self._state is not None and indices.size and int(indices.max()) < self._state.n:
            self._state.reset(indices)
        else:  # a batch of another size starts: fresh state at the next step
            self._state = None

    def _features(self, obs: np.ndarray) -> np.ndarray:
        if self.stateful and (self._state is None or self._state.n != obs.shape[0]):
            self._state = FeatureState(obs.shape[0])
        return features(obs, self._state, self.feature_set)

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        return gamma_batch(self, obs, self._features(obs), self.params[None, :], None)

    # --- the policy file -------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "base_case": self.base_case,
            "feature_set": self.feature_set,
            "hidden": self.hidden,
            "base": self.base_kind,
            "gate_features": self.gate_features,
            "speed_limit_deg_s": self.base.speed_limit_deg_s,
            "params": self.params.tolist(),
            "mean": self.mean.tolist(),
            "std": self.std.tolist(),
            "scale": self.scale,
            "gamma_min": self.gamma_min,
            "speed_guard": None if self.speed_guard is None else list(self.speed_guard),
            "info": self.info,
        }

    def save(self, path: str | Path) -> Path:
        """Write the policy JSON (format /2) atomically."""
        return write_atomic(path, json.dumps(self.to_dict(), indent=1))

    @classmethod
    def from_dict(cls, data: Any) -> ResidualFuzzy:
        """A policy from the JSON dict of either format (ValueError naming the bad key)."""
        if not isinstance(data, dict) or data.get("format") not in (FORMAT, FORMAT_V1):
            raise ValueError(f"format must be {FORMAT!r} or {FORMAT_V1!r}")
        v1 = data["format"] == FORMAT_V1
        keys = ("base_case", "mean", "std", "scale", "gamma_min")
        keys += ("weights", "bias") if v1 else ("params", "feature_set", "hidden")
        missing = [k for k in keys if k not in data]
        if missing:
            raise ValueError(f"missing keys {missing}")
        if v1:  # linear on the current features: z = (w, c)
            w = np.asarray(data["weights"], np.float64).reshape(-1)
            if w.shape != (N_FEATURES,):
                raise ValueError(f"weights: expected {N_FEATURES} finite numbers, got {w.shape}")
            arch = {"params": np.append(w, float(data["bias"]))}
        else:
            arch = {k: data[k] for k in ("params", "feature_set", "hidden")}
            arch["base"] = data.get("base", "case")
            arch["gate_features"] = data.get("gate_features", "all")
        return cls(
            data["base_case"],
            mean=data["mean"],
            std=data["std"],
            scale=data["scale"],
            gamma_min=data["gamma_min"],
            speed_limit_deg_s=data.get("speed_limit_deg_s"),
            speed_guard=None if v1 else data.get("speed_guard"),
            info=data.get("info"),
            **arch,
        )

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
        try:
            return cls.from_dict(data)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{path}: {exc}") from None

    def __repr__(self) -> str:
        return (
            f"ResidualFuzzy(base_case={self.base_case!r}, feature_set={self.feature_set!r}, "
            f"hidden={self.hidden}, base={self.base_kind!r}, scale={self.scale})"
        )


def gamma_batch(
    pol: ResidualFuzzy, obs: np.ndarray, phi: np.ndarray, Z: np.ndarray, rows: np.ndarray | None
) -> np.ndarray:
    """γ of ``pol``'s architecture (base, standardisation, hidden, scale, clip) for the raw
    features ``phi`` of ``obs`` with env i driven by parameter row Z[rows[i]] (rows None: all
    by row 0). The one formula of the supervisor and of the trainer's candidate batches."""
    rows = np.zeros(obs.shape[0], dtype=int) if rows is None else rows
    phi = (phi - pol.mean) / pol.std
    phi = np.where(np.isfinite(phi), phi, 0.0)  # a non-finite feature counts as its mean
    nc = n_params(phi.shape[1], pol.hidden)
    corr = correction(phi, Z[:, :nc], rows, pol.hidden, pol.scale)
    if pol.base_kind == "case":
        gamma = np.clip(np.asarray(pol.base._gamma(obs)) * 10.0**corr, pol.gamma_min, 1.0)
    else:
        if pol.gate_features == "summary":
            phi = phi[:, SUMMARY_START:]
        G = Z[rows, nc:].reshape(len(rows), N_COMPONENTS, phi.shape[1] + 1)
        logits = np.einsum("ikj,ij->ik", G[:, :, :-1], phi) + G[:, :, -1]
        wts = np.exp(logits - logits.max(axis=1, keepdims=True))
        g = [np.asarray(c._gamma(obs), np.float64) for c in pol.components]
        g += [np.full(obs.shape[0], v) for v in MIXTURE_FIXED]
        log_g = np.log10(np.maximum(np.stack(g, axis=1), pol.gamma_min))
        base = np.einsum("ik,ik->i", wts, log_g) / wts.sum(axis=1)
        gamma = np.clip(10.0 ** (base + corr), pol.gamma_min, 1.0)
    if pol.speed_guard is None:
        return gamma
    return speed_guard(gamma, obs, *pol.speed_guard, pol.gamma_min)


def check_speed_guard(value: Any) -> tuple[float, float] | None:
    """``speed_guard`` as (on, full) with 0 < on < full <= 2 (speed ratios), or None."""
    if value is None:
        return None
    try:
        on, full = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(
            f"speed_guard: expected null or [on, full] (two speed ratios), got {value!r}"
        ) from None
    if not (0.0 < on < full <= 2.0):
        raise ValueError(f"speed_guard: need 0 < on < full <= 2, got [{on}, {full}]")
    return on, full


def speed_guard(
    gamma: np.ndarray, obs: np.ndarray, on: float, full: float, gamma_min: float
) -> np.ndarray:
    """γ raised to at least γ_min^(1 − ρ), ρ = clip((s − on)/(full − on), 0, 1), s the largest
    |θ̇_i|/θ̇_max of each observation (the module docstring)."""
    s = np.abs(np.asarray(obs, np.float64)[:, O.SPEED_RATIO]).max(axis=1)
    rho = np.clip((np.where(np.isfinite(s), s, full) - on) / (full - on), 0.0, 1.0)
    return np.maximum(gamma, gamma_min ** (1.0 - rho))

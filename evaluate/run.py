"""One run: simulate a :class:`~flexbase.evaluate.spec.RunSpec` and store its result.

    gymnasium.make("FlexBase-v1", maneuver=..., law=..., weighting=..., config=<the spec's env
    config>, model=<its model config>) → flexbase_env.rollout.rollout(env, supervisor)
    → flexbase_env.metrics.episode_metrics

The result holds the metrics and the histories the plots need (t, E_f, γ, max_i |θ̇_i| in
deg/s, tracking error, rounded to :data:`HISTORY_DIGITS` significant digits).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from .spec import RunSpec
from .store import digest, plain, result_path, write_json_atomic

#: significant digits kept in the stored histories (metrics are stored at full precision)
HISTORY_DIGITS = 7

_SUPERVISOR_CACHE: dict[str, Any] = {}


def supervisor_for(spec: RunSpec):
    """The supervisor of a spec (cached per process by config and file hashes)."""
    from flexbase.supervisors import make_supervisor

    ck = digest(plain([spec.supervisor_config, spec.supervisor_files]))
    sup = _SUPERVISOR_CACHE.get(ck)
    if sup is None:
        sup = make_supervisor(dict(spec.supervisor_config))
        if len(_SUPERVISOR_CACHE) > 32:
            _SUPERVISOR_CACHE.clear()
        _SUPERVISOR_CACHE[ck] = sup
    return sup


def _round_list(a: np.ndarray) -> list:
    f = f"%.{HISTORY_DIGITS}g"
    out = [float(f % x) for x in a.tolist()]
    return out if all(map(math.isfinite, out)) else [x if math.isfinite(x) else None for x in out]


def simulate(spec: RunSpec) -> dict[str, Any]:
    """Run one spec and return its result dict (not written)."""
    import gymnasium as gym

    import flexbase_env  # noqa: F401  (registers FlexBase-v1)
    from flexbase_env.maneuver import load_random_config
    from flexbase_env.rollout import rollout

    t0 = time.perf_counter()
    sup = supervisor_for(spec)
    # the env gets exactly the configs the key was computed from
    env = gym.make(
        "FlexBase-v1",
        maneuver=spec.maneuver,
        law=spec.law,
        weighting=spec.weighting,
        config=spec.env_config,
        model=spec.model_config,
        random_maneuver=load_random_config(),
    )
    try:
        rec = rollout(env, sup)
    finally:
        env.close()
    return _result(spec, rec, time.perf_counter() - t0)


def _result(spec: RunSpec, rec, elapsed_s: float) -> dict[str, Any]:
    """The stored result of one run from its episode record."""
    from flexbase_env.metrics import episode_metrics

    m = episode_metrics(rec)
    a = rec.arrays()
    hist = {
        "t": _round_list(a["t"]),
        "E_f": _round_list(a["base_energy"]),
        "gamma": _round_list(a["gamma"]),
        "max_speed_deg_s": _round_list(np.rad2deg(np.max(np.abs(a["thetad"]), axis=1))),
        "tracking_error": _round_list(a["tracking_error"]),
    }
    return {
        "key": spec.key,
        "spec": spec.as_dict(),
        "metrics": plain(m.as_dict()),
        "history": hist,
        "elapsed_s": elapsed_s,
    }


#: supervisor types whose runs :func:`simulate_batch` steps together (stateless or per-row state,
#: float64 γ per row: the same γ alone or in a batch). PPO runs go one by one through
#: :func:`simulate` (a batched network forward pass need not round like a single one).
BATCHED_TYPES = ("fixed", "fuzzy")


def simulate_batch(specs: list[RunSpec]) -> list[dict[str, Any]]:
    """Simulate fixed-γ and fuzzy specs together on the batched kernel
    (:func:`flexbase_env.rollout.rollout_batch`); each result equals :func:`simulate` of its spec
    except ``elapsed_s`` (the batch's wall time shared out evenly)."""
    from flexbase_env.maneuver import load_random_config
    from flexbase_env.rollout import rollout_batch

    for s in specs:
        if s.supervisor_config.get("type") not in BATCHED_TYPES:
            raise ValueError(
                f"simulate_batch: supervisor type must be one of {BATCHED_TYPES}, "
                f"got {s.supervisor_config.get('type')!r} ({s.describe()})"
            )
    t0 = time.perf_counter()
    recs = rollout_batch(
        [supervisor_for(s) for s in specs],
        len(specs),
        maneuver=[s.maneuver for s in specs],
        law=[s.law for s in specs],
        weighting=[s.weighting for s in specs],
        config=[s.env_config for s in specs],
        model=[s.model_config for s in specs],
        random_maneuver=load_random_config(),
    )
    each = (time.perf_counter() - t0) / max(1, len(specs))
    return [_result(s, r, each) for s, r in zip(specs, recs, strict=True)]


def execute_batch(specs: list[RunSpec], runs_dir: str | Path) -> list[dict[str, Any]]:
    """:func:`simulate_batch` and store each result atomically under ``runs_dir``."""
    results = simulate_batch(specs)
    for spec, result in zip(specs, results, strict=True):
        write_json_atomic(result_path(runs_dir, spec.key), result)
    return results


def execute(spec: RunSpec, runs_dir: str | Path) -> dict[str, Any]:
    """Simulate one run and store its result atomically under ``runs_dir``."""
    result = simulate(spec)
    write_json_atomic(result_path(runs_dir, spec.key), result)
    return result

"""The oracle: the best γ(t) for a maneuver known in advance. NOT CAUSAL.

It answers "how much is there to win" on one maneuver, so that a causal supervisor can be
judged by the share of the oracle's reduction it reaches. The oracle reads the whole maneuver
(d_m, T_m, payload) before the episode starts — which no real supervisor can (the operator
assumption, thesis §7) — and plays a schedule optimised offline on the very same simulation.

Problem (per maneuver, env and model config). γ(t) is piecewise constant in log space:
``segments`` equal pieces of the episode [0, duration_factor·T_m], log10 γ_j ∈ [log10 γ_min, 0].
Minimise the time-integrated base energy ∫E_f dt (the harness' ``Ef_integral``) subject to
(a) a stable episode (no termination) and (b) peak robot joint speed ≤ the env's
``joint_speed_limit_deg_s`` (135 °/s by default; the harness disqualifies faster runs).
Infeasible schedules get a penalty above every feasible cost, graded by how far they miss.

Optimiser: CMA-ES (``cma``, N. Hansen's pycma): derivative-free (the cost of an episode has no
gradient here, and the penalty is non-smooth), invariant to the log-γ scaling, robust on
rugged landscapes with few tuning knobs, and its populations map onto one batched kernel
call (:func:`flexbase_env.schedule.run_schedules`, episodes spread over the cores). It starts
from the best fixed γ of a log grid (the hindsight best fixed γ, also reported), and the result
is the best feasible schedule of *every* evaluation (the fixed grid included), so the oracle is
never worse than the best fixed γ it evaluated.

Results are cached on disk (one JSON per problem, written atomically), keyed by the maneuver's
physics (not its name), the env and model configs and the oracle's settings.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexbase_env.config import to_dict
from flexbase_env.simulator import OK

from .base import Supervisor

#: bump when the problem or the result layout changes (invalidates the cache)
ORACLE_VERSION = 1
#: log10 γ grid of the fixed-γ scan (plus the thesis set of §6)
FIXED_GRID = np.unique(
    np.concatenate(
        [
            np.linspace(-5.0, 0.0, 41),
            np.log10([1e-5, 1e-3, 1e-2, 5e-2, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0]),
        ]
    )
)
GAMMA_MIN = 1e-5


def default_cache_dir() -> Path:
    """``$FLEXBASE_ORACLE_CACHE``, else ``~/.cache/flexbase/oracle``."""
    env = os.environ.get("FLEXBASE_ORACLE_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "flexbase" / "oracle"


@dataclass(frozen=True)
class OracleSettings:
    """Schedule resolution and search budget (see the module docstring)."""

    segments: int = 12
    budget: int = 1200  # CMA-ES episode evaluations (the fixed grid comes on top)
    popsize: int = 16
    sigma0: float = 0.5  # initial step size in log10 γ
    seed: int = 0

    def __post_init__(self) -> None:
        for name, lo in (("segments", 1), ("budget", 0), ("popsize", 2), ("seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"oracle {name}: must be an integer >= {lo}, got {v!r}")
        if not (np.isfinite(self.sigma0) and self.sigma0 > 0):
            raise ValueError(f"oracle sigma0: must be a number > 0, got {self.sigma0!r}")


class OracleProblem:
    """One maneuver's schedule problem: the kernel inputs of the episode the env would play."""

    def __init__(
        self,
        maneuver: Any,
        config: Any = None,
        model: Any = None,
        settings: OracleSettings | None = None,
    ) -> None:
        from flexbase_env.env import FlexBaseEnv

        env = FlexBaseEnv(maneuver=maneuver, config=config, model=model)
        env.reset()
        self.maneuver, self.config, self.model_config = env.maneuver, env.config, env.model_config
        self.settings = settings or OracleSettings()
        self.prm = env.prm.copy()
        self.x0 = env._x.copy()
        self.n_steps = env.n_steps
        self.dt = env.config.dt
        self.hard_limit = float(np.deg2rad(env.config.hard_speed_limit_deg_s))
        self.speed_limit = float(np.deg2rad(env.config.joint_speed_limit_deg_s))
        self.sigma_tol = env.config.sigma_min_tol
        self.baseline_integral = float(env._ef_ref * self.n_steps * self.dt)
        self.penalty = 100.0 * max(self.baseline_integral, 1e-12)
        seg = np.minimum(
            (np.arange(self.n_steps) * self.settings.segments) // self.n_steps,
            self.settings.segments - 1,
        )
        self._segment_of_step = seg

    def key(self) -> str:
        """Cache key: sha256 of the maneuver's physics (name dropped), the env and model
        configs, the oracle settings and :data:`ORACLE_VERSION`."""
        man = to_dict(self.maneuver)
        man.pop("name", None)
        blob = json.dumps(
            {
                "v": ORACLE_VERSION,
                "maneuver": man,
                "env": to_dict(self.config),
                "model": to_dict(self.model_config),
                "settings": to_dict(self.settings),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:32]

    def gammas(self, z: np.ndarray) -> np.ndarray:
        """Per-step γ of schedules z (n, segments) of log10 γ (clipped to [log10 γ_min, 0])."""
        z = np.clip(np.atleast_2d(z), np.log10(GAMMA_MIN), 0.0)
        return 10.0 ** z[:, self._segment_of_step]

    def evaluate(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """Episode figures of schedules z plus ``feasible`` and the penalised ``cost``."""
        from flexbase_env.schedule import evaluate_schedules

        r = evaluate_schedules(self.prm, self.x0, self.gammas(z), self.hard_limit, self.sigma_tol)
        stable = (r["status"] == OK) & (r["steps"] == self.n_steps)
        fast = r["peak_speed"] > self.speed_limit
        r["feasible"] = stable & ~fast & np.isfinite(r["Ef_integral"])
        excess = np.maximum(r["peak_speed"] / self.speed_limit - 1.0, 0.0)
        missing = 1.0 - r["steps"] / self.n_steps
        graded = self.penalty * (1.0 + np.minimum(excess, 10.0) + 10.0 * missing)
        r["cost"] = np.where(r["feasible"], r["Ef_integral"], graded)
        return r


def optimise(problem: OracleProblem) -> dict[str, Any]:
    """Fixed-γ scan, then CMA-ES from its best; the best feasible schedule of all evaluations."""
    import cma

    s = problem.settings
    t0 = time.perf_counter()
    grid = FIXED_GRID[:, None] * np.ones((1, s.segments))
    rf = problem.evaluate(grid)
    n_evals = len(grid)
    if rf["feasible"].any():
        i = int(np.argmin(np.where(rf["feasible"], rf["cost"], np.inf)))
        fixed = {
            "gamma": float(10 ** FIXED_GRID[i]),
            "Ef_integral": float(rf["Ef_integral"][i]),
            "peak_speed_deg_s": float(np.rad2deg(rf["peak_speed"][i])),
        }
    else:
        i = int(np.argmin(rf["cost"]))
        fixed = None
    best_z, best_cost = grid[i].copy(), float(rf["cost"][i])
    best_feasible = bool(rf["feasible"][i])
    if s.budget > 0:
        lo = np.log10(GAMMA_MIN)
        es = cma.CMAEvolutionStrategy(
            np.clip(grid[i], lo + 1e-9, -1e-9),
            s.sigma0,
            {
                "bounds": [lo, 0.0],
                "popsize": s.popsize,
                "seed": s.seed + 1,
                "verbose": -9,
                "maxfevals": s.budget,
                "tolfun": 1e-9,
                "tolx": 1e-6,
            },
        )
        while not es.stop():
            zs = np.asarray(es.ask())
            r = problem.evaluate(zs)
            n_evals += len(zs)
            es.tell(list(zs), r["cost"].tolist())
            j = int(np.argmin(r["cost"]))
            if r["cost"][j] < best_cost:
                best_z, best_cost, best_feasible = (
                    zs[j].copy(),
                    float(r["cost"][j]),
                    bool(r["feasible"][j]),
                )
    final = problem.evaluate(best_z[None])
    return {
        "version": ORACLE_VERSION,
        "key": problem.key(),
        "maneuver": to_dict(problem.maneuver),
        "settings": to_dict(s),
        "log10_gamma": np.clip(best_z, np.log10(GAMMA_MIN), 0.0).tolist(),
        "feasible": best_feasible,
        "Ef_integral": float(final["Ef_integral"][0]),
        "peak_speed_deg_s": float(np.rad2deg(final["peak_speed"][0])),
        "baseline_Ef_integral": problem.baseline_integral,
        "best_fixed": fixed,
        "n_evaluations": n_evals,
        "wall_time_s": round(time.perf_counter() - t0, 3),
    }


def _write_json_atomic(path: Path, obj: Any) -> None:
    from flexbase.evaluate.store import write_json_atomic

    write_json_atomic(path, obj)


def solve(
    problem: OracleProblem, cache_dir: str | Path | None = None, use_cache: bool = True
) -> dict[str, Any]:
    """The oracle result of ``problem``: read from ``cache_dir/<key>.json`` if present (and of
    this version and key), else optimised and written there atomically."""
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = cache / f"{problem.key()}.json"
    if use_cache and path.is_file():
        try:
            data = json.loads(path.read_text())
            if data.get("version") == ORACLE_VERSION and data.get("key") == problem.key():
                data["cached"] = True
                return data
        except (OSError, json.JSONDecodeError):
            pass  # unreadable entry: recompute and overwrite
    data = optimise(problem)
    cache.mkdir(parents=True, exist_ok=True)
    _write_json_atomic(path, data)
    data["cached"] = False
    return data


class OracleSupervisor(Supervisor):
    """Plays the cached optimal γ schedule of the current maneuver. NOT CAUSAL: it reads the
    maneuver before the episode (see the module docstring); a bound of what a supervisor can
    win, not a controller.

    Needs the episode's env: :func:`flexbase_env.rollout.rollout` (and so the harness) calls
    :meth:`begin_episode` after ``reset``; it then counts steps, one env at a time.
    """

    causal = False

    def __init__(
        self, settings: OracleSettings | None = None, cache_dir: str | Path | None = None
    ) -> None:
        self.settings = settings or OracleSettings()
        self.cache_dir = cache_dir
        self._gammas: np.ndarray | None = None
        self._k = 0
        self.result: dict[str, Any] | None = None

    def begin_episode(self, env: Any) -> None:
        """Read the maneuver and configs of ``env`` (reset already) and load or optimise its
        schedule."""
        env = getattr(env, "unwrapped", env)
        problem = OracleProblem(env.maneuver, env.config, env.model_config, self.settings)
        self.result = solve(problem, self.cache_dir)
        self._gammas = problem.gammas(np.asarray(self.result["log10_gamma"]))[0]
        self._k = 0

    def reset(self) -> None:
        self._k = 0

    def _reset_envs(self, indices: np.ndarray) -> None:
        self._k = 0

    def _gamma(self, obs: np.ndarray) -> np.ndarray:
        if self._gammas is None:
            raise RuntimeError(
                "OracleSupervisor needs the maneuver: run it through "
                "flexbase_env.rollout.rollout (the harness does) or call "
                "begin_episode(env) after env.reset()"
            )
        if obs.shape[0] != 1:
            raise ValueError(
                f"OracleSupervisor plays one episode at a time; got a batch of "
                f"{obs.shape[0]} observations"
            )
        g = self._gammas[min(self._k, len(self._gammas) - 1)]
        self._k += 1
        return np.array([g])

    def __repr__(self) -> str:
        return f"OracleSupervisor(settings={self.settings!r}, cache_dir={self.cache_dir!r})"

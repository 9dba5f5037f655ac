"""The evaluation grid: supervisors × maneuvers × laws × weightings, one result file per run.

A *run spec* names a supervisor, a maneuver, a redundancy law, a weighting and env overrides.
:func:`resolve_spec` turns it into a fully *resolved* spec — the supervisor's config (and, for a
PPO policy, the SHA-256 of its files), the maneuver's numbers, the complete env and model
configs — and :func:`spec_key` hashes that into a stable key. One run

    gymnasium.make("FlexBase-v0", maneuver=..., law=..., weighting=..., **env_overrides)
    → flexbase_env.rollout.rollout(env, supervisor) → flexbase_env.metrics.episode_metrics

is stored as ``<out>/runs/<key>.json`` (metrics + the histories the plots need: t, E_f, γ,
max_i |θ̇_i| in deg/s, tracking error), written atomically (temporary file in the same directory,
then ``os.replace``). :func:`run_grid` skips every run whose result file exists, so rerunning an
interrupted grid only does the missing runs; changing anything that enters the resolved spec
(a maneuver's numbers, an env override, the env defaults, a retrained PPO policy, ...) gives a
new key, hence a fresh run.

The baseline (``law="baseline"``, u = 0, γ irrelevant: a fixed γ = 0 is applied) of every
maneuver is always part of the grid, once per maneuver (the weighting does not enter the baseline
law; ``W1`` is used), so every row can be normalised by it (see :mod:`evaluate.report`).

Maneuvers: ``"T"``, ``"Y"``, ``"random:N"`` (N seeded random maneuvers, see
:func:`random_maneuvers`), or a mapping with the fields of
:class:`flexbase_env.config.ManeuverConfig`.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from flexbase_env.config import ConfigError, ManeuverConfig, from_dict, load_env_config, \
    load_model_config, to_dict
from flexbase_env.config import check_env_overrides as _check_env
from flexbase_env.maneuver import EVALUATION_SEED

#: bump when the content or meaning of a result file changes (invalidates every cached run)
RESULT_VERSION = 2
#: seed of the evaluation's random maneuvers. Training must use OTHER seeds (train/config.py
#: seeds its envs with seed + i, i < n_envs, default seed 0, and its validation set with 1000).
DEFAULT_RANDOM_SEED = EVALUATION_SEED
BASELINE = "baseline"
#: the γ applied in the baseline run (the baseline law ignores it)
BASELINE_GAMMA = 0.0
#: significant digits kept in the stored histories (metrics are stored at full precision)
HISTORY_DIGITS = 7
#: env settings that are grid axes, not overrides
_AXES = ("law", "weighting")


class SupervisorUnavailable(RuntimeError):
    """A supervisor cannot be run here (e.g. the PPO policy has not been trained/shipped yet)."""


# ------------------------------------------------------------------------------ maneuvers
def resolve_maneuvers(specs: Iterable[Any], seed: int = DEFAULT_RANDOM_SEED) -> list[ManeuverConfig]:
    """:func:`flexbase_env.maneuver.resolve_maneuvers` (``random:N`` with ``seed``)."""
    from flexbase_env.maneuver import resolve_maneuvers as resolve

    return resolve(specs, seed)


# ------------------------------------------------------------------------------ supervisors
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _policy_files(cfg: Mapping[str, Any]) -> dict[str, str]:
    """The files a PPO supervisor loads, with their SHA-256 (raises SupervisorUnavailable)."""
    from supervisors.registry import parse_supervisor_config, ppo_files

    try:
        files = ppo_files(parse_supervisor_config(cfg))
    except FileNotFoundError as exc:
        raise SupervisorUnavailable(str(exc)) from None
    return {str(f): _sha256(f) for f in files if f is not None}


def resolve_supervisor(name: str) -> dict[str, Any]:
    """``{"name", "config", "files"}`` of a supervisor: its config (``description`` dropped)
    and, for a PPO policy, the SHA-256 of the files it loads. ``"baseline"`` is the fixed γ = 0
    of the baseline run. Raises :class:`SupervisorUnavailable` for a PPO policy whose files do
    not exist, ``ValueError`` for an unknown name."""
    from supervisors.registry import (config_dict, load_supervisor_config, parse_supervisor_config,
                                      supervisor_name)

    if name == BASELINE:
        return {"name": BASELINE, "config": {"type": "fixed", "gamma": BASELINE_GAMMA}, "files": {}}
    cfg = config_dict(parse_supervisor_config(load_supervisor_config(name), name))
    files = _policy_files(cfg) if cfg.get("type") == "ppo" else {}
    return {"name": supervisor_name(name), "config": cfg, "files": files}


# ------------------------------------------------------------------------------ specs
@dataclass(frozen=True)
class RunSpec:
    """One run of the grid (unresolved: names and overrides)."""

    supervisor: str
    maneuver: Any  # "T", "Y", a mapping or a ManeuverConfig (random:N is expanded before)
    law: str = "rw_de"
    weighting: str = "W1"
    env: Mapping[str, Any] = field(default_factory=dict)


def _plain(x: Any) -> Any:
    """JSON-ready copy (tuples → lists, numpy scalars → Python, non-finite floats → None)."""
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def check_env_overrides(env: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validated env overrides (any EnvConfig key but the grid axes law/weighting)."""
    return _check_env("env", env, _AXES, "they are grid axes, set them with 'laws'/'weightings'")


def _config_stamp() -> tuple:
    """Modification times of the YAML defaults a resolved spec reads (cache key)."""
    from configs import CONFIG_DIR

    out = []
    for rel in ("env/default.yaml", "model/table2.yaml", "maneuvers/T.yaml", "maneuvers/Y.yaml"):
        try:
            out.append((rel, os.stat(CONFIG_DIR / rel).st_mtime_ns))
        except FileNotFoundError:
            out.append((rel, None))
    return tuple(out)


@functools.lru_cache(maxsize=256)
def _env_config_dict(law: str, weighting: str, overrides: str, stamp: tuple) -> str:
    return json.dumps(_plain(to_dict(load_env_config(None, law=law, weighting=weighting,
                                                     **json.loads(overrides)))))


@functools.lru_cache(maxsize=8)
def _model_config_dict(stamp: tuple) -> str:
    return json.dumps(_plain(to_dict(load_model_config())))


@functools.lru_cache(maxsize=8)
def _named(name: str, stamp: tuple) -> ManeuverConfig:
    from flexbase_env.maneuver import named_maneuver

    return named_maneuver(name)


def resolve_spec(spec: RunSpec, supervisor: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The resolved spec of a run: everything that determines its result (see module doc).
    ``supervisor`` is a :func:`resolve_supervisor` result (computed if not given)."""
    if spec.supervisor == BASELINE or spec.law == BASELINE:
        sup = resolve_supervisor(BASELINE)
        law, weighting = BASELINE, "W1"
    else:
        sup = dict(supervisor) if supervisor is not None else resolve_supervisor(spec.supervisor)
        law, weighting = spec.law, spec.weighting
    stamp = _config_stamp()
    if isinstance(spec.maneuver, str) and spec.maneuver in ("T", "Y"):
        man = _named(spec.maneuver, stamp)
    else:
        man = resolve_maneuvers([spec.maneuver])[0]
    env = _plain(check_env_overrides(spec.env))
    env_cfg = json.loads(_env_config_dict(law, weighting, json.dumps(env, sort_keys=True), stamp))
    resolved = {
        "version": RESULT_VERSION,
        "supervisor": sup["name"],
        "supervisor_config": sup["config"],
        "supervisor_files": sup["files"],
        "maneuver": to_dict(man),
        "law": law,
        "weighting": weighting,
        "env_overrides": env,
        "env_config": env_cfg,
        "model_config": json.loads(_model_config_dict(stamp)),
    }
    resolved = _plain(resolved)
    resolved["group"] = group_key(resolved)
    resolved["key"] = spec_key(resolved)
    return resolved


def _digest(obj: Any, n: int = 20) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:n]


def spec_key(resolved: Mapping[str, Any]) -> str:
    """Stable hash of a resolved spec (its ``key`` and ``group`` entries excluded)."""
    return _digest({k: v for k, v in resolved.items() if k not in ("key", "group")})


def group_key(resolved: Mapping[str, Any]) -> str:
    """Hash of what a run shares with its baseline: maneuver, env settings but law/weighting,
    model. Rows are normalised by the baseline run of the same group."""
    env = {k: v for k, v in resolved["env_config"].items() if k not in _AXES}
    return _digest({"version": resolved["version"], "maneuver": resolved["maneuver"], "env": env,
                    "model": resolved["model_config"]}, 16)


def build_grid(supervisors: Sequence[str], maneuvers: Sequence[Any], laws: Sequence[str] = ("rw_de",),
               weightings: Sequence[str] = ("W1",), env: Mapping[str, Any] | None = None,
               seed: int = DEFAULT_RANDOM_SEED, warn: Callable[[str], None] | None = None,
               ) -> tuple[list[dict[str, Any]], dict[str, str]]:
    """Resolved specs of the grid, in order maneuver → (baseline, law → weighting → supervisor),
    and ``{supervisor: reason}`` of the supervisors skipped as unavailable (a PPO policy not
    trained yet; ``warn`` is called with a message, default :func:`warnings.warn`)."""
    from flexbase_env.config import LAWS, WEIGHTINGS

    for law in laws:
        if law not in LAWS:
            raise ConfigError(f"laws: must be among {list(LAWS)}, got {law!r}")
    for w in weightings:
        if w not in WEIGHTINGS:
            raise ConfigError(f"weightings: must be among {list(WEIGHTINGS)}, got {w!r}")
    env = check_env_overrides(env)
    mans = resolve_maneuvers(maneuvers, seed)
    sups: list[dict[str, Any]] = []
    skipped: dict[str, str] = {}
    for name in dict.fromkeys(supervisors):  # ordered, de-duplicated
        if name == BASELINE:
            continue  # always run
        try:
            sups.append(resolve_supervisor(name))
        except SupervisorUnavailable as exc:
            msg = f"skipping supervisor {name!r}: {exc}"
            (warn or (lambda m: warnings.warn(m, stacklevel=3)))(msg)
            skipped[name] = str(exc)
    law_list = [law for law in dict.fromkeys(laws) if law != BASELINE]
    specs: list[dict[str, Any]] = []
    for m in mans:
        specs.append(resolve_spec(RunSpec(BASELINE, m, BASELINE, "W1", env)))
        for law in law_list:
            for w in dict.fromkeys(weightings):
                for sup in sups:
                    specs.append(resolve_spec(RunSpec(sup["name"], m, law, w, env), sup))
    return specs, skipped


# ------------------------------------------------------------------------------ one run
def write_json_atomic(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as JSON to ``path`` atomically: a temporary file in the same directory,
    then ``os.replace``; on any error the temporary file is removed and
    ``path`` is left untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # json.dumps (the C encoder; json.dump to a file uses the slow pure-Python one)
        text = json.dumps(obj, allow_nan=False, separators=(",", ":"))
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        # No fsync: atomic against an interrupted or failing writer (the case that matters for
        # resuming a grid); after a power loss a damaged file fails to parse and the run is
        # simply redone (see load_result).
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def result_path(runs_dir: str | Path, resolved: Mapping[str, Any]) -> Path:
    return Path(runs_dir) / f"{resolved['key']}.json"


def load_result(path: str | Path) -> dict[str, Any] | None:
    """A stored result, or None if the file is missing or unreadable."""
    try:
        with open(path) as fh:
            data = json.load(fh)
    except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or "metrics" not in data or "spec" not in data:
        return None
    return data


_SUPERVISOR_CACHE: dict[str, Any] = {}


def _supervisor_for(resolved: Mapping[str, Any]):
    from supervisors import make_supervisor

    ck = _digest([resolved["supervisor_config"], resolved["supervisor_files"]])
    sup = _SUPERVISOR_CACHE.get(ck)
    if sup is None:
        sup = make_supervisor(dict(resolved["supervisor_config"]))
        if len(_SUPERVISOR_CACHE) > 32:
            _SUPERVISOR_CACHE.clear()
        _SUPERVISOR_CACHE[ck] = sup
    return sup


def _configs_for(resolved: Mapping[str, Any]) -> tuple:
    """The env, model and random-maneuver configs a resolved spec was keyed on (≈ 0.7 ms)."""
    from flexbase_env.config import EnvConfig, ModelConfig
    from flexbase_env.maneuver import load_random_config

    return (from_dict(EnvConfig, resolved["env_config"], "env"),
            from_dict(ModelConfig, resolved["model_config"], "model"),
            load_random_config())


def _round_list(a: np.ndarray) -> list:
    f = f"%.{HISTORY_DIGITS}g"
    out = [float(f % x) for x in a.tolist()]
    return out if all(map(math.isfinite, out)) else [x if math.isfinite(x) else None for x in out]


def simulate(resolved: Mapping[str, Any]) -> dict[str, Any]:
    """Run one resolved spec and return its result dict (not written)."""
    import gymnasium as gym

    import flexbase_env  # noqa: F401  (registers FlexBase-v0)
    from flexbase_env.metrics import episode_metrics
    from flexbase_env.rollout import rollout

    t0 = time.perf_counter()
    sup = _supervisor_for(resolved)
    man = from_dict(ManeuverConfig, resolved["maneuver"], "maneuver")
    # The env gets exactly the configs the key was computed from (resolved objects: no YAML
    # parsing per run). Equivalent to gym.make(..., law=, weighting=, **env_overrides).
    env_cfg, model_cfg, random_cfg = _configs_for(resolved)
    env = gym.make("FlexBase-v0", maneuver=man, law=resolved["law"], weighting=resolved["weighting"],
                   config=env_cfg, model=model_cfg, random_maneuver=random_cfg)
    try:
        rec = rollout(env, sup)
    finally:
        env.close()
    m = episode_metrics(rec)
    a = rec.arrays()
    hist = {
        "t": _round_list(a["t"]),
        "E_f": _round_list(a["base_energy"]),
        "gamma": _round_list(a["gamma"]),
        "max_speed_deg_s": _round_list(np.rad2deg(np.max(np.abs(a["thetad"]), axis=1))),
        "tracking_error": _round_list(a["tracking_error"]),
    }
    return {"key": resolved["key"], "spec": dict(resolved), "metrics": _plain(m.as_dict()),
            "history": hist, "elapsed_s": time.perf_counter() - t0}


def execute(resolved: Mapping[str, Any], runs_dir: str | Path) -> dict[str, Any]:
    """Simulate one run and store its result atomically under ``runs_dir``."""
    result = simulate(resolved)
    write_json_atomic(result_path(runs_dir, resolved), result)
    return result


def _init_worker() -> None:
    # 2 shared cores: keep BLAS/torch single-threaded inside each worker process.
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    import flexbase_env  # noqa: F401  (import + load the cached numba kernels once)


def _pool_execute(resolved: Mapping[str, Any], runs_dir: str) -> dict[str, Any]:
    return execute(resolved, runs_dir)


# ------------------------------------------------------------------------------ the grid
@dataclass
class GridResult:
    """Results in spec order (None where a run failed), what was executed/reused/failed."""

    results: list[dict[str, Any] | None]
    executed: int = 0
    reused: int = 0
    failures: dict[str, str] = field(default_factory=dict)  # key -> error text
    wall_s: float = 0.0

    @property
    def ok(self) -> list[dict[str, Any]]:
        return [r for r in self.results if r is not None]


def _describe(resolved: Mapping[str, Any]) -> str:
    return (f"{resolved['maneuver']['name']}/{resolved['law']}/{resolved['weighting']}/"
            f"{resolved['supervisor']}")


def run_grid(specs: Sequence[Mapping[str, Any]], out_dir: str | Path, jobs: int | None = None,
             progress: bool = True, rerun: bool = False) -> GridResult:
    """Run the resolved ``specs`` (from :func:`build_grid` / :func:`resolve_spec`), storing each
    result in ``<out_dir>/runs/<key>.json``; runs whose file exists are reused (``rerun=True``
    recomputes them). ``jobs``: worker processes (default ``os.cpu_count()``); ``jobs=1`` runs
    in this process. A failing run is recorded in ``failures`` (its file is not written) and
    the others go on."""
    from tqdm.auto import tqdm

    t0 = time.perf_counter()
    runs_dir = Path(out_dir) / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    results: list[dict[str, Any] | None] = [None] * len(specs)
    pending: list[int] = []
    seen: dict[str, int] = {}
    dups: list[tuple[int, int]] = []
    for i, s in enumerate(specs):
        if s["key"] in seen:  # identical run listed twice: run once
            dups.append((i, seen[s["key"]]))
            continue
        seen[s["key"]] = i
        r = None if rerun else load_result(result_path(runs_dir, s))
        if r is not None:
            results[i] = r
        else:
            pending.append(i)
    out = GridResult(results, reused=len(seen) - len(pending))
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs: must be >= 1, got {jobs}")
    bar = tqdm(total=len(pending), desc="runs", unit="run", disable=not progress or not pending,
               file=sys.stderr, dynamic_ncols=True)

    def done(i: int, res: dict | None, err: BaseException | None) -> None:
        if err is not None:
            out.failures[specs[i]["key"]] = f"{_describe(specs[i])}: {type(err).__name__}: {err}"
        else:
            results[i] = res
            out.executed += 1
        bar.update(1)

    try:
        if jobs == 1 or len(pending) <= 1:
            _init_worker_local()
            for i in pending:
                try:
                    res = execute(specs[i], runs_dir)
                except Exception as exc:  # noqa: BLE001 (recorded, reported by the caller)
                    done(i, None, exc)
                else:
                    done(i, res, None)
        else:
            import multiprocessing as mp

            # spawn: fresh interpreters (no fork of a parent that may hold torch/OpenMP threads)
            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(max_workers=min(jobs, len(pending)), mp_context=ctx,
                                     initializer=_init_worker) as pool:
                futs = {pool.submit(_pool_execute, specs[i], str(runs_dir)): i for i in pending}
                try:
                    for f in as_completed(futs):
                        exc = f.exception()
                        done(futs[f], None if exc else f.result(), exc)
                except BaseException:
                    for f in futs:
                        f.cancel()
                    raise
    finally:
        bar.close()
    for i, j in dups:
        results[i] = results[j]
    out.wall_s = time.perf_counter() - t0
    return out


def _init_worker_local() -> None:
    import flexbase_env  # noqa: F401

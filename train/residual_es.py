"""Train a :class:`~flexbase.supervisors.residual.ResidualFuzzy` supervisor by CMA-ES
(``algo: residual_es`` in the training YAML, run by ``flexbase-train``).

The objective is the issue's goal itself, per maneuver: for every training maneuver m the
time-integrated base energy of the candidate, E(m), against the best *qualified* thesis
competitor, E*(m) (the fixed γ of the thesis set and the four fuzzy cases; a run qualifies when
stable and under the 135 °/s limit), as

    score(m) = log(E/E*) + hinge · max(log(E/E*) + margin, 0)
               + win_weight · σ((log(E/E*) + margin) / win_width)   if the candidate qualifies
    score(m) = 1 + 10 · max(peak/limit − speed_margin, 0) + win_weight
                                                           else (peak ≥ speed_margin·limit
                                                                 or unstable)

(σ the logistic function) and the fitness is the mean score: every maneuver weighs the same
whatever its energy (a ratio), losses weigh more than wins (the hinge), and the speed limit is a
constraint with a margin. With ``win_weight`` > 0 the mean also counts the lost maneuvers,
smoothed over ``win_width`` in log ratio: a near miss that can be turned into a win weighs
more than a hopeless loss, which the hinge alone weighs by its size.

CMA-ES (``cma``, the package's optimiser since the oracle) searches the parameter vector of
the supervisor (the linear layer (w, c), plus the hidden layer when ``residual_es.hidden`` > 0,
on the features ``residual_es.feature_set``), starting at 0, i.e. at the fuzzy base case.
Each generation runs all
``popsize`` candidates × training maneuvers as one batched vector env (one compiled kernel call
per step, blocks of envs over numba's threads).

``residual_es.speed_guard`` (see :mod:`flexbase.supervisors.residual`) is part of the candidates
during the search and the validation (``guard_in_training: true``) or only of the saved policies
(``false``: a deploy-time safety filter that neither the optimiser nor the model selection sees).

Maneuvers: training = T, Y and ``residual_es.n_random`` random maneuvers of
``residual_es.train_seed``; validation (model selection) = T, Y and ``eval.n_random`` of
``eval.seed``, as for PPO; both seeds must differ from each other and from the harness' test
seed (:data:`flexbase_env.maneuver.EVALUATION_SEED`). The CMA-ES seed is the config's ``seed``.

Output folder::

    config.yaml      resolved config (+ meta: command, result)
    progress.csv     per generation: best and mean fitness, wins of the best candidate; the
                     validation fitness and wins of the distribution mean every eval_every
    checkpoint.pkl   the CMA-ES state after the last finished generation (written atomically;
                     ``--resume <out>/checkpoint.pkl`` continues from it)
    policy.json      the distribution mean at the end
    best/policy.json the validation-best distribution mean (``prefer_best``)
"""

from __future__ import annotations

import csv
import pickle
import time
from pathlib import Path
from typing import Any

import numpy as np
from flexbase.evaluate.study import THESIS_GAMMAS
from flexbase.supervisors.fuzzy import CASES, FuzzySupervisor
from flexbase.supervisors.residual import (
    FEATURE_SETS,
    FeatureState,
    ResidualFuzzy,
    features,
    gamma_batch,
    n_params,
)
from scipy.special import expit

from flexbase_env.config import write_atomic
from flexbase_env.env import FlexBaseEnv
from flexbase_env.maneuver import EVALUATION_SEED, resolve_maneuvers
from flexbase_env.vector import FlexBaseVectorEnv

from .ppo import OptionsError, SetupError, check_out, env_kwargs, validation_maneuvers, write_config

#: the ``residual_es`` keys of the supervisor's architecture (fixed for a run; checked on resume)
ARCH_KEYS = ("feature_set", "hidden", "base", "gate_features")
#: the competitors of the goal: the thesis' fixed weights (§6, THESIS_GAMMAS) and fuzzy cases
FUZZY_CASES: tuple[str, ...] = tuple(sorted(CASES))


def speed_limit_deg_s(kw: dict) -> float:
    """The joint speed limit of the training env settings (the goal check's default limit)."""
    return float(FlexBaseEnv(maneuver="T", **kw).config.joint_speed_limit_deg_s)


def run_batch(envs: FlexBaseVectorEnv, gamma_fn) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One episode in every env of ``envs`` (all reset), γ = gamma_fn(obs) per step:
    (Σ E_f dt, peak |θ̇| in °/s, unstable) per env and the env steps taken in all; an ended env
    is no longer stepped."""
    n = envs.num_envs
    obs, _ = envs.reset(seed=0)
    running = np.ones(n, bool)
    ef = np.zeros(n)
    peak = np.zeros(n)
    bad = np.zeros(n, bool)
    steps = 0
    while running.any():
        steps += int(running.sum())
        g = np.asarray(gamma_fn(obs), np.float32).reshape(n, 1)
        obs, _r, term, trunc, info = envs._step(g, running)
        ef += np.where(running, info["base_energy"], 0.0) * envs._dt
        peak = np.maximum(peak, np.where(running, info["thetad_peak"], 0.0))
        bad |= running & term
        running &= ~(term | trunc)
    return ef, np.rad2deg(peak), bad, steps


def competitor_table(maneuvers: list, kw: dict, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """(E_f integrals, qualified) of the thesis competitors (rows: fixed γ, then fuzzy cases)
    on ``maneuvers`` (columns), from one batched run; qualified as in
    :mod:`flexbase.evaluate.goal`: stable and a peak under ``limit`` (°/s)."""
    m = len(maneuvers)
    k = len(THESIS_GAMMAS) + len(FUZZY_CASES)
    envs = FlexBaseVectorEnv(
        k * m, autoreset_mode="Disabled", maneuver=maneuvers * k, parallel=True, **kw
    )
    fuzzy = [FuzzySupervisor.from_case(c) for c in FUZZY_CASES]
    fixed = np.repeat(np.asarray(THESIS_GAMMAS), m)

    def gammas(obs):
        g = np.empty(k * m)
        g[: fixed.size] = fixed
        for j, f in enumerate(fuzzy):
            lo = fixed.size + j * m
            g[lo : lo + m] = f.predict(obs[lo : lo + m])[0].reshape(-1)
        return g

    try:
        ef, peak, bad, _ = run_batch(envs, gammas)
    finally:
        envs.close()
    ok = ~bad & (peak < limit)
    return ef.reshape(k, m), ok.reshape(k, m)


def score(ef, peak, bad, best, es: dict, limit: float) -> np.ndarray:
    """Per-maneuver score of the module docstring (arrays of the same shape; ``limit`` the joint
    speed limit in °/s)."""
    lr = np.log(np.maximum(ef, 1e-300) / best)
    viol = bad | (peak >= es["speed_margin"] * limit)
    ok_score = lr + es["hinge"] * np.maximum(lr + es["margin"], 0.0)
    bad_score = 1.0 + 10.0 * np.maximum(peak / limit - es["speed_margin"], 0.0)
    w = es.get("win_weight", 0.0)
    if w:  # expit: the logistic function without overflow
        ok_score = ok_score + w * expit((lr + es["margin"]) / es["win_width"])
        bad_score = bad_score + w
    return np.where(viol, bad_score, ok_score)


class _Problem:
    """The candidates' batch on one maneuver set: parameter rows in, per-maneuver figures out.
    ``pol`` fixes the architecture (base case, features, standardisation, hidden, scale)."""

    def __init__(self, maneuvers, kw, n_cand, pol: ResidualFuzzy):
        self.m = len(maneuvers)
        self.n_cand = n_cand
        self.envs = FlexBaseVectorEnv(
            n_cand * self.m,
            autoreset_mode="Disabled",
            maneuver=maneuvers * n_cand,
            parallel=True,
            **kw,
        )
        self.pol = pol
        self.env_steps = 0  # env steps taken by run() so far

    def run(self, Z: np.ndarray):
        """Z (n_cand, n_params): parameter rows → (E_f integral, peak °/s, unstable) with
        shape (n_cand, m)."""
        rows = np.repeat(np.arange(self.n_cand), self.m)
        state = FeatureState(self.envs.num_envs)  # every episode starts with the batch

        def gammas(obs):
            phi = features(obs, state, self.pol.feature_set)
            return gamma_batch(self.pol, obs, phi, Z, rows)

        ef, peak, bad, steps = run_batch(self.envs, gammas)
        self.env_steps += steps
        shape = (self.n_cand, self.m)
        return ef.reshape(shape), peak.reshape(shape), bad.reshape(shape)


def _feature_stats(maneuvers, kw, base_case, feature_set) -> tuple[np.ndarray, np.ndarray]:
    """Mean and std of φ along the base fuzzy case's episodes on the training maneuvers."""
    envs = FlexBaseVectorEnv(len(maneuvers), autoreset_mode="Disabled", maneuver=maneuvers, **kw)
    base = FuzzySupervisor.from_case(base_case)
    state = FeatureState(len(maneuvers))
    rows = []

    def gammas(obs):
        rows.append(features(obs, state, feature_set))
        return base.predict(obs)[0].reshape(-1)

    try:
        run_batch(envs, gammas)
    finally:
        envs.close()
    phi = np.concatenate(rows)
    phi = phi[np.isfinite(phi).all(axis=1)]
    return phi.mean(axis=0), phi.std(axis=0) + 1e-8


def _policy(z, state, es, info, guard: bool = True) -> ResidualFuzzy:
    """The supervisor of parameter vector z; ``guard``: with ``residual_es.speed_guard``."""
    return ResidualFuzzy(
        state["base_case"],
        z,
        state["mean"],
        state["std"],
        **{k: state[k] for k in ARCH_KEYS},
        scale=es["scale"],
        gamma_min=es["gamma_min"],
        speed_guard=es["speed_guard"] if guard else None,
        info=info,
    )


def optimizer(n_features: int, es: dict, seed: int):
    """The CMA-ES of a run: mean 0 (the base supervisor), step σ0 = ``sigma0``, times
    ``gate_sigma`` on the mixture gate's parameters (B, β), whose logits need larger steps than
    the correction to switch the base; CMA-ES seed ``seed + 1``."""
    import cma

    arch = (es["hidden"], es["base"], es["gate_features"])
    n = n_params(n_features, *arch)
    opts = {"popsize": es["popsize"], "seed": seed + 1, "verbose": -9}
    if es["base"] == "mixture" and es["gate_sigma"] != 1.0:
        stds = np.ones(n)
        stds[n_params(n_features, es["hidden"]) :] = es["gate_sigma"]
        opts["CMA_stds"] = stds
    return cma.CMAEvolutionStrategy(np.zeros(n), es["sigma0"], opts)


def train(
    cfg: dict,
    out: str | Path,
    *,
    resume: str | Path | None = None,
    progress: bool = True,
    command: str | None = None,
    overwrite: bool = False,
    **_: Any,
) -> dict[str, Any]:
    """Run (or continue) the CMA-ES training of the module docstring into ``out``."""

    es = cfg["residual_es"]
    out = Path(out)
    resume = Path(resume) if resume is not None else None
    seeds = {"residual_es.train_seed": es["train_seed"], "eval.seed": cfg["eval"]["seed"]}
    if es["train_seed"] == cfg["eval"]["seed"] or EVALUATION_SEED in seeds.values():
        raise OptionsError(
            f"residual_es.train_seed and eval.seed must differ from each other and from the "
            f"test seed {EVALUATION_SEED}; got {seeds}"
        )
    check_out(out, resume, overwrite)
    state = None
    if resume is not None:
        try:
            with open(resume, "rb") as fh:
                state = pickle.load(fh)
        except (OSError, pickle.UnpicklingError, EOFError) as exc:
            raise SetupError(f"--resume: cannot read {resume} ({exc})") from None
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    kw = env_kwargs(cfg)
    limit = speed_limit_deg_s(kw)
    train_set = resolve_maneuvers(["T", "Y", f"random:{es['n_random']}"], es["train_seed"])
    val_set = resolve_maneuvers(validation_maneuvers(cfg), cfg["eval"]["seed"])
    if state is None:
        ef_c, ok_c = competitor_table(train_set, kw, limit)
        best = np.where(ok_c, ef_c, np.inf).min(axis=0)
        if es["base_case"] == "auto":  # the fuzzy case closest to the best competitor on average
            lr = np.where(ok_c, np.log(ef_c / best), 1.0).mean(axis=1)[len(THESIS_GAMMAS) :]
            base_case = FUZZY_CASES[int(np.argmin(lr))]
        else:
            base_case = es["base_case"]
        ef_v, ok_v = competitor_table(val_set, kw, limit)
        best_val = np.where(ok_v, ef_v, np.inf).min(axis=0)
        mean, std = _feature_stats(train_set, kw, base_case, es["feature_set"])
        opt = optimizer(FEATURE_SETS[es["feature_set"]], es, cfg["seed"])
        state = dict(
            {k: es[k] for k in ARCH_KEYS},
            opt=opt,
            generation=0,
            base_case=base_case,
            mean=mean,
            std=std,
            best=best,
            best_val=best_val,
            best_val_fitness=np.inf,
            history=[],
        )
    opt, base_case = state["opt"], state["base_case"]
    state.setdefault("feature_set", "current")  # a checkpoint of the linear current recipe
    state.setdefault("hidden", 0)
    state.setdefault("base", "case")
    state.setdefault("gate_features", "all")
    state.setdefault("env_steps", 0)  # a checkpoint from before the count
    prior_steps = state["env_steps"]
    for key in ARCH_KEYS:
        if state[key] != es[key]:
            raise SetupError(
                f"--resume: the checkpoint has residual_es.{key} = {state[key]!r}, the config "
                f"{es[key]!r}"
            )
    if not np.isfinite(state["best"]).all() or not np.isfinite(state["best_val"]).all():
        raise SetupError("a training or validation maneuver has no qualified competitor")
    # the optimiser and the validation see the guard only with guard_in_training
    arch = _policy(np.zeros(opt.N), state, es, None, guard=es["guard_in_training"])
    train_pb = _Problem(train_set, kw, es["popsize"], arch)
    val_pb = _Problem(val_set, kw, 1, arch)
    meta = {"command": command, "algo": "residual_es", "base_case": base_case}
    meta.update({k: state[k] for k in ARCH_KEYS}, n_params=opt.N)
    write_config(out / "config.yaml", cfg, meta)
    fields = ["generation", "best_fitness", "mean_fitness", "best_wins", "val_fitness", "val_wins"]
    fields.append("env_steps")  # cumulative, the searches' and the validations' episodes
    csv_path = out / "progress.csv"
    if not csv_path.exists() or state["generation"] == 0:
        with open(csv_path, "w", newline="") as fh:
            csv.writer(fh).writerow(fields)
    info = {"trained_on": {k: kw[k] for k in kw if k in ("law", "weighting")}, "env": "FlexBase-v1"}
    info["env_overrides"] = {k: v for k, v in kw.items() if k not in ("law", "weighting")}
    while state["generation"] < es["generations"]:
        gen = state["generation"]
        Z = np.asarray(opt.ask())
        ef, peak, bad = train_pb.run(Z)
        s = score(ef, peak, bad, state["best"][None, :], es, limit)
        fit = s.mean(axis=1)
        opt.tell(list(Z), fit.tolist())
        j = int(np.argmin(fit))
        wins = float((s[j] < 0).mean())
        row = [gen + 1, float(fit[j]), float(fit.mean()), wins, "", "", 0]
        if (gen + 1) % es["eval_every"] == 0 or gen + 1 == es["generations"]:
            z = np.asarray(opt.result.xfavorite)
            ef_v, pk_v, bad_v = val_pb.run(z[None, :])
            sv = score(ef_v[0], pk_v[0], bad_v[0], state["best_val"], es, limit)
            row[4:6] = [float(sv.mean()), float((sv < 0).mean())]
            if sv.mean() < state["best_val_fitness"]:
                state["best_val_fitness"] = float(sv.mean())
                pol = _policy(z, state, es, {**info, "generation": gen + 1})
                pol.save(out / "best" / "policy.json")
        state["generation"] = gen + 1
        state["env_steps"] = prior_steps + train_pb.env_steps + val_pb.env_steps
        row[6] = state["env_steps"]
        state["history"].append(row)
        with open(csv_path, "a", newline="") as fh:
            csv.writer(fh).writerow(row)
        write_atomic(out / "checkpoint.pkl", pickle.dumps(state))
        if progress:
            print(
                f"generation {gen + 1}/{es['generations']}: best fitness {row[1]:.4f}, wins "
                f"{wins:.2f}" + (f", validation {row[4]:.4f}" if row[4] != "" else ""),
                flush=True,
            )
    z = np.asarray(opt.result.xfavorite)
    _policy(z, state, es, {**info, "generation": state["generation"]}).save(out / "policy.json")
    wall = time.perf_counter() - t0
    steps = state["env_steps"] - prior_steps  # this segment's (a resumed run's are its own)
    meta.update(wall_time_s=round(wall, 1), generations=state["generation"])
    meta.update(env_steps=state["env_steps"], env_steps_per_s=round(steps / wall))
    write_config(out / "config.yaml", cfg, meta)
    return {
        "status": "done",
        "num_timesteps": state["generation"],
        "env_steps": state["env_steps"],
        "wall_time_s": wall,
    }

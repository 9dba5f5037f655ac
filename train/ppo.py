"""Train SB3 PPO on ``FlexBase-v1`` (γ chosen on a log scale) from a validated config.

Output directory (``out``)::

    config.yaml          resolved config (+ ``meta``: command line, seed, versions, result)
    model.zip            final model (also written on Ctrl-C / an exception)
    vecnormalize.pkl     its VecNormalize statistics
    best_model.zip       best model on the validation set (EvalCallback)
    best_vecnormalize.pkl  the statistics that go with it
    checkpoints/         ppo_<N>_steps.zip + ppo_vecnormalize_<N>_steps.pkl
    eval/evaluations.npz EvalCallback log
    tb/                  TensorBoard logs

The names are those of :class:`flexbase.supervisors.policy_dir.PolicyDir`, which
``PPOSupervisor.from_dir(out)`` and the evaluation's run key use too.
See :mod:`flexbase.train.config` for the seeds and why the validation set is disjoint from training.

A folder holds one run: training into a non-empty ``out`` is refused unless it resumes
(``resume``: the evaluation history up to the checkpoint's step and the best score carry over,
later evaluations and TensorBoard events of the abandoned segment are dropped, so no step is
logged twice) or ``overwrite`` (the folder is emptied first).
"""

from __future__ import annotations

import copy
import io
import platform
import re
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from flexbase.supervisors.policy_dir import PolicyDir
from flexbase.supervisors.ppo import algo_class

import flexbase_env  # noqa: F401  (registers FlexBase-v0, -v1)
from flexbase_env.config import to_dict, write_atomic, write_yaml
from flexbase_env.env import FlexBaseEnv
from flexbase_env.maneuver import random_set

from .config import validate_config
from .wrappers import (
    LogGammaAction,
    LogGammaVecAction,
    ManeuverCycle,
    ManeuverMix,
    ObsFeatures,
    mix_allocation,
)

CHECKPOINT_PREFIX = "ppo"


# ------------------------------------------------------------------------ envs
def env_kwargs(cfg: dict) -> dict:
    """Keyword arguments of ``FlexBaseEnv`` from the config's env section."""
    e = cfg["env"]
    kw: dict[str, Any] = dict(copy.deepcopy(e.get("overrides") or {}))
    kw["law"] = e["law"]
    kw["weighting"] = e["weighting"]
    if e.get("random_maneuver") is not None:
        kw["random_maneuver"] = e["random_maneuver"]
    return kw


def validation_maneuvers(cfg: dict) -> list:
    """T, Y and ``eval.n_random`` random maneuvers drawn with ``eval.seed`` (``random:N`` of
    :func:`flexbase_env.maneuver.random_set`, as the evaluation draws them)."""
    ev = cfg["eval"]
    rnd = (
        random_set(ev["n_random"], ev["seed"], cfg["env"].get("random_maneuver"))
        if ev["n_random"]
        else []
    )
    return ["T", "Y"] + rnd


def validation_returns(supervisor, cfg: dict) -> list[float]:
    """The return of ``supervisor`` (deterministic) on each validation maneuver of ``cfg``
    (:func:`validation_maneuvers`), on the config's env and reward: what EvalCallback measures
    in training, for any supervisor (e.g. a policy trained on other env settings)."""
    env = FlexBaseEnv(maneuver="T", **env_kwargs(cfg))
    out = []
    for m in validation_maneuvers(cfg):
        obs, _ = env.reset(options={"maneuver": m})
        if hasattr(supervisor, "reset"):
            supervisor.reset()
        total, start, done = 0.0, True, False
        while not done:
            gamma, _ = supervisor.predict(obs, episode_start=np.array([start]))
            obs, r, terminated, truncated, _ = env.step(gamma)
            total, start, done = total + float(r), False, terminated or truncated
        out.append(total)
    return out


def make_train_env_fn(cfg: dict, rank: int) -> Callable[[], gym.Env]:
    from stable_baselines3.common.monitor import Monitor

    def _init() -> gym.Env:
        env = FlexBaseEnv(maneuver="T", **env_kwargs(cfg))
        env = ManeuverMix(env, cfg["env"]["maneuver_mix"], seed=cfg["seed"] + rank)
        if cfg["env"]["obs_features"]:
            env = ObsFeatures(env, cfg["env"]["obs_features"])
        env = LogGammaAction(env, cfg["env"]["gamma_min"])
        return Monitor(env)

    return _init


def make_train_vec_env(cfg: dict):
    """``n_envs`` training envs (Dummy- or SubprocVecEnv of single envs, or ``batched``: the
    native batched env through :class:`flexbase_env.sb3.FlexBaseSB3VecEnv`, one kernel call
    per step, the maneuver mix as a fixed share of the envs), env i seeded with ``seed + i``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if cfg["vec_env"] == "batched":
        from flexbase_env.sb3 import FlexBaseSB3VecEnv

        mans = mix_allocation(cfg["env"]["maneuver_mix"], cfg["n_envs"])
        venv = LogGammaVecAction(
            VecMonitor(FlexBaseSB3VecEnv(cfg["n_envs"], maneuver=mans, **env_kwargs(cfg))),
            cfg["env"]["gamma_min"],
        )
        venv.seed(cfg["seed"])
        venv.action_space.seed(cfg["seed"])
        return venv
    fns = [make_train_env_fn(cfg, i) for i in range(cfg["n_envs"])]
    if cfg["vec_env"] == "subproc" and cfg["n_envs"] > 1:
        venv = SubprocVecEnv(fns, start_method="spawn" if sys.platform == "darwin" else None)
    else:
        venv = DummyVecEnv(fns)
    venv.seed(cfg["seed"])
    venv.action_space.seed(cfg["seed"])
    return venv


def make_eval_vec_env(cfg: dict, maneuvers: list):
    """One env cycling through the validation maneuvers, normalised like training
    (``training=False``, ``norm_reward=False``; EvalCallback syncs the statistics)."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

    batched = cfg["vec_env"] == "batched"

    def _init():
        env = FlexBaseEnv(maneuver="T", **env_kwargs(cfg))
        env = ManeuverCycle(env, maneuvers)
        if batched:
            return env
        if cfg["env"]["obs_features"]:
            env = ObsFeatures(env, cfg["env"]["obs_features"])
        env = LogGammaAction(env, cfg["env"]["gamma_min"])
        return Monitor(env)

    venv = DummyVecEnv([_init])
    if batched:  # the training env's wrapper chain, so that EvalCallback can sync VecNormalize
        venv = LogGammaVecAction(VecMonitor(venv), cfg["env"]["gamma_min"])
    n = cfg["normalize"]
    if n["norm_obs"] or n["norm_reward"]:
        venv = VecNormalize(
            venv,
            training=False,
            norm_obs=n["norm_obs"],
            norm_reward=False,
            clip_obs=n["clip_obs"],
            gamma=cfg["gamma"],
        )
    return venv


# ------------------------------------------------------------------------ model
def _schedule(v):
    if isinstance(v, str) and v.startswith("lin_"):
        x0 = float(v[4:])
        return lambda progress_remaining: progress_remaining * x0
    return float(v)


def policy_kwargs(cfg: dict) -> dict:
    import torch.nn as nn

    acts = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}
    pk = copy.deepcopy(cfg["policy_kwargs"])
    if "activation_fn" in pk:
        pk["activation_fn"] = acts[pk["activation_fn"]]
    if isinstance(pk.get("net_arch"), dict):
        pk["net_arch"] = dict(pk["net_arch"])
    return pk


def matching_vecnormalize(checkpoint: str | Path) -> Path:
    """The VecNormalize pickle saved with a model file: ``<p>_<N>_steps.zip`` →
    ``<p>_vecnormalize_<N>_steps.pkl`` (CheckpointCallback), ``best_model.zip`` →
    ``best_vecnormalize.pkl``, otherwise ``vecnormalize.pkl`` beside it."""
    ckpt = Path(checkpoint)
    m = re.fullmatch(r"(.*)_(\d+)_steps\.zip", ckpt.name)
    if m:
        cand = ckpt.with_name(f"{m.group(1)}_vecnormalize_{m.group(2)}_steps.pkl")
    elif ckpt.name == PolicyDir.BEST_MODEL:
        cand = ckpt.with_name(PolicyDir.BEST_VECNORMALIZE)
    else:
        cand = ckpt.with_name(PolicyDir.VECNORMALIZE)
    return cand


def _versions() -> dict:
    import stable_baselines3
    import torch

    return {
        "python": platform.python_version(),
        "stable_baselines3": str(stable_baselines3.__version__),
        "torch": str(torch.__version__),
        "gymnasium": str(gym.__version__),
        "numpy": str(np.__version__),
    }


class SetupError(Exception):
    """A bad output folder or resume file, found before anything is written (the CLI prints
    it and exits with status 2)."""


class OutExistsError(SetupError, FileExistsError):
    pass


class ResumeNotFoundError(SetupError, FileNotFoundError):
    pass


class OptionsError(SetupError, ValueError):
    pass


def check_out(out: Path, resume: Path | None, overwrite: bool) -> None:
    """Refuse to mix two runs in one folder (module docstring); with ``overwrite`` empty it."""
    if resume is not None and overwrite:
        raise OptionsError(
            "--resume and --overwrite exclude each other (a resume continues the "
            "run in --out, --overwrite deletes it)"
        )
    if not out.exists():
        return
    if not out.is_dir():
        raise OutExistsError(f"--out {out} exists and is not a directory")
    content = sorted(p.name for p in out.iterdir())
    if not content or resume is not None:
        return
    if not overwrite:
        shown = ", ".join(content[:6]) + (", ..." if len(content) > 6 else "")
        raise OutExistsError(
            f"--out {out} already holds a run ({shown}); pass --resume "
            f"<checkpoint.zip> to continue it or --overwrite to replace it"
        )
    for p in out.iterdir():
        shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()


def check_resume(resume: Path, use_norm: bool) -> Path | None:
    """The checkpoint and its VecNormalize pickle must exist (checked before anything is
    written); returns the pickle (None without normalisation)."""
    if not resume.is_file():
        raise ResumeNotFoundError(f"--resume: checkpoint not found: {resume}")
    if not use_norm:
        return None
    vn_path = matching_vecnormalize(resume)
    if not vn_path.is_file():
        raise ResumeNotFoundError(f"--resume: no VecNormalize statistics {vn_path} for {resume}")
    return vn_path


def restore_evaluations(cb, npz: Path, up_to: int) -> None:
    """Continue an EvalCallback's history from a previous ``evaluations.npz``: the
    evaluations at steps <= ``up_to`` (the checkpoint) are kept and appended to; the best
    score is the best of *all* previous evaluations, i.e. that of ``best_model.zip``, which a
    later evaluation replaces only by beating it."""
    if not npz.is_file():
        return
    with np.load(npz) as ev:
        ts, res, lens = ev["timesteps"], ev["results"], ev["ep_lengths"]
        succ = ev["successes"] if "successes" in ev.files else None
    if len(ts):
        cb.best_mean_reward = float(np.max(np.mean(res, axis=1)))
    keep = ts <= up_to
    cb.evaluations_timesteps = [int(t) for t in ts[keep]]
    cb.evaluations_results = [list(r) for r in res[keep]]
    cb.evaluations_length = [list(n) for n in lens[keep]]
    if succ is not None:
        cb.evaluations_successes = [list(x) for x in succ[keep]]


def truncate_tensorboard(tb_dir: Path, up_to: int) -> None:
    """Drop TensorBoard events after step ``up_to`` (a resumed segment logs them again)."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
    from tensorboard.summary.writer.record_writer import RecordWriter

    for path in sorted(tb_dir.rglob("events.out.tfevents.*")):
        events = list(EventFileLoader(str(path)).Load())
        kept = [e for e in events if e.step <= up_to or e.HasField("file_version")]
        if len(kept) == len(events):
            continue
        buf = io.BytesIO()
        w = RecordWriter(buf)
        for e in kept:
            w.write(e.SerializeToString())
        w.flush()
        write_atomic(path, buf.getvalue())


def write_config(path: Path, cfg: dict, meta: dict) -> None:
    write_yaml(path, {**copy.deepcopy(cfg), "meta": meta})


def train(
    cfg: dict,
    out: str | Path,
    *,
    resume: str | Path | None = None,
    progress: bool = True,
    command: str | None = None,
    verbose: int = 0,
    overwrite: bool = False,
) -> dict:
    """Train PPO with the (validated) config ``cfg`` into ``out``; returns a summary dict.

    ``cfg["n_timesteps"]`` is the TOTAL step budget: on ``resume`` the run continues from the
    checkpoint's step count (``reset_num_timesteps=False``) up to it. A non-empty ``out`` is
    refused (``FileExistsError``) unless ``resume`` or ``overwrite`` (module docstring).
    """
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.vec_env import VecNormalize

    cfg = validate_config(cfg)
    out = Path(out)
    resume = Path(resume) if resume is not None else None
    norm = cfg["normalize"]
    use_norm = norm["norm_obs"] or norm["norm_reward"]
    vn_path = check_resume(resume, use_norm) if resume is not None else None
    check_out(out, resume, overwrite)
    out.mkdir(parents=True, exist_ok=True)
    if cfg["torch_threads"] > 0:
        torch.set_num_threads(cfg["torch_threads"])
    n_envs = cfg["n_envs"]

    meta = {
        "command": command or " ".join(sys.argv),
        "seed": cfg["seed"],
        "gamma_min": cfg["env"]["gamma_min"],
        "resume": str(resume) if resume else None,
        "out": str(out),
        "versions": _versions(),
        "env_config": to_dict(FlexBaseEnv(**env_kwargs(cfg)).config),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    run = PolicyDir(out)
    write_config(run.config, cfg, meta)

    venv = make_train_vec_env(cfg)
    if resume is not None:
        if vn_path is not None:
            venv = VecNormalize.load(str(vn_path), venv)
            venv.training = True
            venv.norm_reward = norm["norm_reward"]
        model = algo_class(cfg["algo"]).load(
            str(resume),
            env=venv,
            device=cfg["device"],
            tensorboard_log=str(out / "tb") if cfg["tensorboard"] else None,
        )
        model.set_random_seed(cfg["seed"])
    else:
        if use_norm:
            venv = VecNormalize(
                venv,
                norm_obs=norm["norm_obs"],
                norm_reward=norm["norm_reward"],
                clip_obs=norm["clip_obs"],
                clip_reward=norm["clip_reward"],
                gamma=cfg["gamma"],
            )
        tb = str(out / "tb") if cfg["tensorboard"] else None
        common = dict(  # the keywords PPO and SAC share
            policy=cfg["policy"],
            env=venv,
            learning_rate=_schedule(cfg["learning_rate"]),
            batch_size=cfg["batch_size"],
            gamma=cfg["gamma"],
            seed=cfg["seed"],
            device=cfg["device"],
            tensorboard_log=tb,
            verbose=verbose,
        )
        if cfg["algo"] == "sac":
            sc = cfg["sac"]
            pk = policy_kwargs(cfg)
            pk.pop("ortho_init", None)  # PPO's ActorCriticPolicy only
            model = SAC(
                **common,
                buffer_size=sc["buffer_size"],
                learning_starts=sc["learning_starts"],
                tau=sc["tau"],
                train_freq=sc["train_freq"],
                gradient_steps=sc["gradient_steps"],
                ent_coef=sc["ent_coef"],
                target_entropy=sc["target_entropy"],
                policy_kwargs=pk,
            )
        else:
            model = PPO(
                **common,
                n_steps=cfg["n_steps"],
                n_epochs=cfg["n_epochs"],
                gae_lambda=cfg["gae_lambda"],
                clip_range=_schedule(cfg["clip_range"]),
                ent_coef=cfg["ent_coef"],
                vf_coef=cfg["vf_coef"],
                max_grad_norm=cfg["max_grad_norm"],
                policy_kwargs=policy_kwargs(cfg),
            )
        if cfg["init_action"] is not None:
            # start the policy's mean action at init_action (a = 0 is γ = sqrt(γ_min), which
            # is unstable on T): the action layer's weights are small at init, so the initial
            # mean is ~ this bias (SAC squashes the mean by tanh: its bias is atanh(a0))
            with torch.no_grad():
                if cfg["algo"] == "sac":
                    model.actor.mu.bias.fill_(
                        float(np.arctanh(np.clip(cfg["init_action"], -0.999, 0.999)))
                    )
                else:
                    model.policy.action_net.bias.fill_(float(cfg["init_action"]))
    start_steps = int(model.num_timesteps)

    callbacks: list = []
    if cfg["checkpoint_freq"] > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(cfg["checkpoint_freq"] // n_envs, 1),
                save_path=str(out / "checkpoints"),
                name_prefix=CHECKPOINT_PREFIX,
                save_vecnormalize=True,
                verbose=verbose,
            )
        )
    eval_env = None
    if cfg["eval"]["freq"] > 0:

        class _SaveBestNorm(BaseCallback):
            def _on_step(self) -> bool:
                vn = self.model.get_vec_normalize_env()
                if vn is not None:
                    vn.save(str(run.best_vecnormalize))
                return True

        # EvalCallback saves <best_model_save_path>/best_model.zip: PolicyDir.BEST_MODEL
        assert PolicyDir.BEST_MODEL == "best_model.zip"
        val = validation_maneuvers(cfg)
        eval_env = make_eval_vec_env(cfg, val)
        eval_cb = EvalCallback(
            eval_env,
            n_eval_episodes=len(val),
            eval_freq=max(cfg["eval"]["freq"] // n_envs, 1),
            best_model_save_path=str(out),
            log_path=str(out / "eval"),
            deterministic=cfg["eval"]["deterministic"],
            callback_on_new_best=_SaveBestNorm(),
            verbose=verbose,
        )
        if resume is not None:
            restore_evaluations(eval_cb, out / "eval" / "evaluations.npz", start_steps)
        callbacks.append(eval_cb)
    if resume is not None and (out / "tb").is_dir():
        truncate_tensorboard(out / "tb", start_steps)

    remaining = max(cfg["n_timesteps"] - start_steps, 0)
    t0 = time.time()
    status = "completed"
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList(callbacks),
                reset_num_timesteps=resume is None,
                progress_bar=progress,
                tb_log_name=cfg["algo"].upper(),
            )
    except KeyboardInterrupt:
        status = "interrupted"
    except BaseException:
        status = "failed"
        raise
    finally:
        wall = time.time() - t0
        model.save(str(run.model))
        if use_norm:
            model.get_vec_normalize_env().save(str(run.vecnormalize))
        meta["result"] = {
            "status": status,
            "num_timesteps": int(model.num_timesteps),
            "start_timesteps": start_steps,
            "wall_time_s": round(wall, 1),
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
        write_config(run.config, cfg, meta)
        venv.close()
        if eval_env is not None:
            eval_env.close()
    return {"out": str(out), "model": model, **meta["result"]}

"""Why the raw action space is a trap for Gaussian policies (README "Train your own agent").

Trains SB3 PPO (default hyperparameters, MlpPolicy) on ``FlexBase-v0`` (T, RW-DE, W1) for
``--steps`` steps with several action maps / reward settings, then plays the deterministic
policy once on T and once on Y and prints the episode length, its end and the γ it chose.

    python benchmarks/rl_default_action.py --steps 4096 --seeds 0 1 2

Variants: ``raw`` (Box(0, 1): the Gaussian mean starts at 0, clipped to γ = 0), ``log`` (the
plain log map, a = 0 → γ = sqrt(1e-5) = 3e-3), ``center`` (log map centred at γ = 0.5), each
with/without the baseline-subtracted reward and VecNormalize(norm_reward).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from flexbase.train import SAFE_GAMMA_CENTER, LogGammaAction

import flexbase_env  # noqa: F401

VARIANTS = {  # name: (action map, baseline_subtract, VecNormalize(norm_reward))
    "raw": ("raw", False, False),
    "raw+bs+vn": ("raw", True, True),
    "log": ("log", False, False),
    "log+bs+vn": ("log", True, True),
    "center": ("center", False, False),
    "center+bs": ("center", True, False),
    "center+vn": ("center", False, True),
    "center+bs+vn": ("center", True, True),
}


def make(action_map: str, bs: bool, maneuver: str = "T"):
    env = gym.make("FlexBase-v0", maneuver=maneuver, reward={"baseline_subtract": bs})
    if action_map == "log":
        return LogGammaAction(env)
    if action_map == "center":
        return LogGammaAction(env, gamma_center=SAFE_GAMMA_CENTER)
    return env


def play(model, action_map: str, maneuver: str) -> str:
    env = make(action_map, False, maneuver)
    obs, _ = env.reset(seed=0)
    gammas = []
    while True:
        a, _ = model.predict(obs, deterministic=True)
        obs, _r, term, trunc, info = env.step(a)
        gammas.append(info["gamma"])
        if term or trunc:
            end = info["termination_reason"] or "completed"
            return f"{len(gammas)}/{env.unwrapped.n_steps} {end} γ≈{np.median(gammas):.3g}"


def main() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=4096)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    args = ap.parse_args()
    torch.set_num_threads(1)
    print(f"| variant | seed | T | Y |  ({args.steps} PPO steps)\n|---|---|---|---|")
    for name in args.variants:
        amap, bs, vn = VARIANTS[name]
        for seed in args.seeds:
            t0 = time.time()
            venv = DummyVecEnv([lambda amap=amap, bs=bs: make(amap, bs)])
            if vn:
                venv = VecNormalize(venv, norm_obs=False, norm_reward=True)
            model = PPO("MlpPolicy", venv, seed=seed, device="cpu").learn(args.steps)
            print(
                f"| {name} | {seed} | {play(model, amap, 'T')} | {play(model, amap, 'Y')} |"
                f"  ({time.time() - t0:.0f} s)",
                flush=True,
            )


if __name__ == "__main__":
    main()

"""Mean validation return of trained policies on a training config's validation set and env:
what EvalCallback measures during training (T, Y and ``eval.n_random`` random maneuvers of
``eval.seed``, the config's env and reward, deterministic actions), for any policy, e.g. one
trained on other env settings. Used to compare policies by validation, never by the test set.

    python benchmarks/validation_return.py --config configs/train/ppo_v1.yaml \\
        supervisors/policies/ppo_rw_de_W1 runs/ppo_v1_s0 [--prefer-best]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np
from flexbase.supervisors.ppo import PPOSupervisor
from flexbase.train.config import load_config
from flexbase.train.ppo import validation_maneuvers, validation_returns


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="trained run / policy directories")
    ap.add_argument("--config", required=True, help="training YAML (validation set, env, reward)")
    ap.add_argument("--prefer-best", action="store_true", help="load best_model.zip if present")
    args = ap.parse_args()
    cfg = load_config(args.config)
    n = len(validation_maneuvers(cfg))
    for run in args.runs:
        sup = PPOSupervisor.from_dir(run, prefer_best=args.prefer_best)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a policy trained on other settings warns
            rets = validation_returns(sup, cfg)
        print(
            f"{run}: mean validation return {np.mean(rets):.2f} over {n} maneuvers "
            f"(T {rets[0]:.2f}, Y {rets[1]:.2f}; {sup.model_path.name})"
        )


if __name__ == "__main__":
    main()

"""``flexbase-train`` / ``python -m flexbase.train``: train PPO on FlexBase-v1 from a YAML config.

Examples::

    flexbase-train --config configs/train/ppo_v1_intensity.yaml --out runs/ppo_v1_rw_de_W1
    python -m flexbase.train --config configs/train/ppo.yaml --out runs/x --seed 3 --total-timesteps 50000
    python -m flexbase.train --config configs/train/ppo.yaml --out runs/x \\
        --resume runs/x/checkpoints/ppo_100000_steps.zip --total-timesteps 200000

``--total-timesteps`` is the total budget; a resumed run continues the checkpoint's step count
up to it. Ctrl-C saves ``model.zip`` and ``vecnormalize.pkl`` before exiting (status 130).
"""

from __future__ import annotations

import argparse
import shlex
import sys

from flexbase_env.config import ConfigError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="flexbase-train",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--config",
        default="ppo_v1_intensity",
        help="training YAML (default: %(default)s, the configs/train/ppo_v1_intensity.yaml shipped "
        "with the package; a bare name is looked up under configs/train/)",
    )
    p.add_argument(
        "--out", default=None, help="output directory (default: runs/<config stem>_s<seed>)"
    )
    p.add_argument("--seed", type=int, default=None, help="override the config's seed")
    p.add_argument(
        "--total-timesteps", type=int, default=None, help="override n_timesteps (total budget)"
    )
    p.add_argument("--n-envs", type=int, default=None, help="override n_envs")
    p.add_argument(
        "--resume",
        default=None,
        metavar="CHECKPOINT.zip",
        help="continue from a saved model; its VecNormalize pickle is found beside it",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="delete the contents of an existing --out first (without it, or "
        "--resume, a non-empty --out is refused)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar (tests, CI)")
    p.add_argument("-v", "--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return p


def _resolve_config_path(name: str):
    from pathlib import Path

    from flexbase.configs import CONFIG_DIR

    p = Path(name)
    if p.is_file():
        return p
    for cand in (CONFIG_DIR / "train" / name, CONFIG_DIR / "train" / f"{name}.yaml"):
        if cand.is_file():
            return cand
    return p  # load_config reports "not found"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from pathlib import Path

    from .config import load_config
    from .ppo import SetupError, train

    cfg_path = _resolve_config_path(args.config)
    try:
        cfg = load_config(
            cfg_path, seed=args.seed, n_timesteps=args.total_timesteps, n_envs=args.n_envs
        )
    except ConfigError as exc:
        print(f"flexbase-train: config error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("runs") / f"{Path(cfg_path).stem}_s{cfg['seed']}"
    argv_list = sys.argv[1:] if argv is None else list(argv)
    command = "flexbase-train " + " ".join(shlex.quote(a) for a in argv_list)
    if cfg["algo"] == "residual_es":
        from .residual_es import train
    try:
        res = train(
            cfg,
            out,
            resume=args.resume,
            progress=not args.no_progress,
            command=command,
            verbose=args.verbose,
            overwrite=args.overwrite,
        )
    except SetupError as exc:
        print(f"flexbase-train: {exc}", file=sys.stderr)
        return 2
    if cfg["algo"] == "residual_es":
        print(
            f"flexbase-train: {res['status']} after {res['num_timesteps']} generations "
            f"({res['env_steps']} env steps) in {res['wall_time_s']:.0f} s; saved "
            f"{out}/policy.json, best/policy.json, config.yaml"
        )
        return 0
    print(
        f"flexbase-train: {res['status']} at {res['num_timesteps']} steps in "
        f"{res['wall_time_s']:.0f} s; saved {out}/model.zip, vecnormalize.pkl, config.yaml"
    )
    return 130 if res["status"] == "interrupted" else 0


if __name__ == "__main__":
    sys.exit(main())

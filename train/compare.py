"""Goal check of a trained policy (issue §2): time-integrated base energy ``Ef_integral`` of the
PPO policy vs every fixed γ of the thesis set and every fuzzy case, on T, on Y and on a seeded
set of random maneuvers not used in training. A run counts only if it is stable and its peak
robot joint speed is under the limit (default 135 °/s).

    python -m train.compare --policy supervisors/policies/ppo_rw_de_W1 [--seed 777 --n-random 20]

Random-set seeds: the test maneuvers are ``draw_random_maneuvers(seed, n)`` = the first ``n``
draws of ``default_rng(seed)``; training env i draws from ``default_rng(train_seed + i)`` and the
EvalCallback validation set from ``default_rng(eval.seed)``, so pick ``seed`` outside both
(the default 777 is, for the shipped config: train seeds 0–3, eval seed 1000).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from evaluate.study import THESIS_GAMMAS
from supervisors.fuzzy import CASES

FUZZY_CASES = tuple(f"fuzzy_{c}" for c in CASES)
TEST_SEED = 777


def run_grid(policy_dir: str | Path, seed: int = TEST_SEED, n_random: int = 20,
             law: str = "rw_de", weighting: str = "W1", speed_limit: float = 135.0,
             prefer_best: bool = False) -> dict:
    """{maneuver name: {supervisor name: metrics dict}} and the list of maneuver names."""
    from flexbase_env.env import FlexBaseEnv
    from flexbase_env.metrics import episode_metrics
    from flexbase_env.rollout import rollout
    from supervisors import FixedGamma, make_supervisor
    from supervisors.ppo import PPOSupervisor

    from flexbase_env.maneuver import random_set

    # from_dir pairs best_model.zip with best_vecnormalize.pkl itself
    sups = {"PPO": PPOSupervisor.from_dir(policy_dir, prefer_best=prefer_best)}
    for g in THESIS_GAMMAS:
        sups[f"fixed {g:g}"] = FixedGamma(g)
    for c in FUZZY_CASES:
        sups[c] = make_supervisor(c)
    maneuvers = ["T", "Y"] + random_set(n_random, seed)
    env = FlexBaseEnv(law=law, weighting=weighting)
    res: dict = {}
    names = []
    for m in maneuvers:
        name = m if isinstance(m, str) else m.name
        names.append(name)
        res[name] = {}
        for sname, sup in sups.items():
            met = episode_metrics(rollout(env, sup, options={"maneuver": m}))
            ok = (not met.unstable) and met.peak_speed < speed_limit
            res[name][sname] = {"Ef_integral": met.Ef_integral, "peak_speed": met.peak_speed,
                                "unstable": met.unstable, "ok": ok}
    return {"results": res, "maneuvers": names, "supervisors": list(sups)}


def _best(row: dict, prefix: tuple[str, ...]) -> tuple[str | None, float]:
    cands = [(v["Ef_integral"], k) for k, v in row.items() if k.startswith(prefix) and v["ok"]]
    if not cands:
        return None, math.nan
    e, k = min(cands)
    return k, e


def summarise(grid: dict) -> str:
    res, names = grid["results"], grid["maneuvers"]
    lines = ["| maneuver | PPO Ef_int (peak °/s) | best fixed γ | best fuzzy | PPO vs best other |",
             "|---|---|---|---|---|"]
    wins, ratios = 0, []
    randoms = [n for n in names if n not in ("T", "Y")]
    for n in names:
        row = res[n]
        p = row["PPO"]
        fk, fe = _best(row, ("fixed",))
        zk, ze = _best(row, ("fuzzy",))
        other = np.nanmin([fe, ze])
        ratio = p["Ef_integral"] / other if p["ok"] else math.nan
        win = p["ok"] and p["Ef_integral"] < other
        if n in randoms:
            wins += bool(win)
            ratios.append(ratio)
        if n in ("T", "Y") or len(randoms) <= 25:
            lines.append(f"| {n} | {p['Ef_integral']:.4g} ({p['peak_speed']:.0f}{'' if p['ok'] else ', DQ'}) | "
                         f"{fe:.4g} ({fk}) | {ze:.4g} ({zk}) | {ratio:.4f} {'win' if win else 'LOSS'} |")
    # the random set as a whole: sum over maneuvers; a supervisor qualifies if every run does
    tot = {}
    for s in grid["supervisors"]:
        runs = [res[n][s] for n in randoms]
        if runs and all(r["ok"] for r in runs):
            tot[s] = sum(r["Ef_integral"] for r in runs)
    lines.append("")
    if randoms:
        lines.append(f"random set ({len(randoms)} maneuvers): PPO beats the best qualified fixed γ "
                     f"and fuzzy on {wins}/{len(randoms)}; mean PPO/best-other Ef_int ratio "
                     f"{np.nanmean(ratios):.4f}")
        lines.append("sum of Ef_int over the random set (supervisors with every run stable and "
                     "under the limit): " + ", ".join(f"{k} {v:.4g}" for k, v in
                                                      sorted(tot.items(), key=lambda kv: kv[1])))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.compare", description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", default=str(Path(__file__).resolve().parent.parent / "supervisors"
                                           / "policies" / "ppo_rw_de_W1"))
    p.add_argument("--seed", type=int, default=TEST_SEED)
    p.add_argument("--n-random", type=int, default=20)
    p.add_argument("--speed-limit", type=float, default=135.0)
    p.add_argument("--best", action="store_true", help="use best_model.zip if present")
    p.add_argument("--full", action="store_true", help="also print every supervisor on T and Y")
    a = p.parse_args(argv)
    grid = run_grid(a.policy, a.seed, a.n_random, speed_limit=a.speed_limit, prefer_best=a.best)
    if a.full:
        for n in ("T", "Y"):
            for s, v in grid["results"][n].items():
                print(f"{n} {s:14s} Ef_int={v['Ef_integral']:.5g} peak={v['peak_speed']:.1f} ok={v['ok']}")
    print(summarise(grid))
    return 0


if __name__ == "__main__":
    sys.exit(main())

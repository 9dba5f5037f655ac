"""Validation figures of residual-fuzzy policies on a (possibly enlarged) validation set, as the
trainer scores them (:func:`flexbase.train.residual_es.score`, the default recipe's hinge and
margins): fitness (mean score, lower is better), wins against the best qualified thesis
competitor, mean energy ratio, the largest peak joint speed. For choosing a recipe or a seed
on more maneuvers than the trainer's 18; the harness' test seed is refused.

``--per-maneuver`` adds a table per maneuver: payload, distance, T_m, the best qualified
competitor, the best fixed γ's ratio to it, the spread of the energies of γ = 0.1 … 1, and each
policy's ratio to the best (``--n-random 96 --seed 3000``: the trainer's training maneuvers).

    python benchmarks/residual_validate.py RUN_OR_POLICY [...] --n-random 48 --seed 1000
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from flexbase.evaluate.study import THESIS_GAMMAS
from flexbase.supervisors.residual import ResidualFuzzy
from flexbase.train.config import DEFAULTS
from flexbase.train.residual_es import (
    FUZZY_CASES,
    _Problem,
    competitor_table,
    score,
    speed_limit_deg_s,
)

from flexbase_env.maneuver import EVALUATION_SEED, resolve_maneuvers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+", help="policy.json files or run folders (best/ first)")
    ap.add_argument("--n-random", type=int, default=48)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--per-maneuver", action="store_true", help="also a table per maneuver")
    args = ap.parse_args()
    if args.seed == EVALUATION_SEED:
        ap.error(f"--seed: the test seed {EVALUATION_SEED} is not a validation set")
    kw = {"law": "rw_de", "weighting": "W1"}
    es = DEFAULTS["residual_es"]
    limit = speed_limit_deg_s(kw)
    mans = resolve_maneuvers(["T", "Y", f"random:{args.n_random}"], args.seed)
    ef_c, ok_c = competitor_table(mans, kw, limit)
    E = np.where(ok_c, ef_c, np.inf)  # the qualified competitors' energies
    best, who = E.min(axis=0), E.argmin(axis=0)
    names = [f"fixed_{g:g}" for g in THESIS_GAMMAS] + list(FUZZY_CASES)
    ratios = []
    print(f"validation: T, Y + {args.n_random} random of seed {args.seed} ({len(mans)} maneuvers)")
    print("| policy | fitness | wins | mean ratio | max peak °/s | unstable |")
    print("|---|---:|---:|---:|---:|---:|")
    for spec in args.policies:
        p = Path(spec)
        if p.is_dir() and (p / "best" / "policy.json").is_file():
            p = p / "best"
        pol = ResidualFuzzy.from_file(p)
        pb = _Problem(mans, kw, 1, pol)
        try:
            ef, peak, bad = (a[0] for a in pb.run(pol.params[None, :]))
        finally:
            pb.envs.close()
        s = score(ef, peak, bad, best, es, limit)
        ratio = ef / best
        ratios.append(ratio)
        wins = (ratio < 1) & ~bad & (peak < limit)  # as the goal check: a qualified win
        print(
            f"| {spec} | {s.mean():.4f} | {int(wins.sum())}/{len(mans)} | "
            f"{ratio.mean():.3f} | {peak.max():.0f} | {int(bad.sum())} |",
            flush=True,
        )
    if args.per_maneuver:
        # the fixed γ's: the best one's ratio to the best competitor, and how much the energies
        # of γ = 0.1 ... 1 differ (max / min − 1: ~0 on a maneuver that γ hardly changes)
        nfix = len(THESIS_GAMMAS)
        hi = [i for i, g in enumerate(THESIS_GAMMAS) if g >= 0.1]
        fixed_best = E[:nfix].min(axis=0) / best
        spread = ef_c[hi].max(axis=0) / ef_c[hi].min(axis=0) - 1.0
        print(
            "\n| maneuver | payload kg | distance m | T_m s | best competitor | its Ef_int J·s | "
            "best fixed / best | spread γ 0.1–1 | "
            + " | ".join(f"ratio {i + 1}" for i in range(len(ratios)))
            + " |"
        )
        print("|---|---:|---:|---:|---|---:|---:|---:|" + "---:|" * len(ratios))
        for j in np.argsort([m.payload_mass for m in mans], kind="stable"):
            m = mans[j]
            cells = [f"{r[j]:.3f}" for r in ratios]
            print(
                f"| {m.name} | {m.payload_mass:.1f} | {np.hypot(*m.d_m):.2f} | {m.T_m:.2f} | "
                f"{names[who[j]]} | {best[j]:.4g} | {fixed_best[j]:.3f} | {spread[j]:.4f} | "
                + " | ".join(cells)
                + " |"
            )


if __name__ == "__main__":
    main()

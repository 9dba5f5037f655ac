"""The oracle (not causal) and the hindsight best fixed γ per maneuver: solve (or read from the
cache) and print a table. Runs with the env defaults (RW-DE, W1) and the settings of
configs/supervisors/oracle.yaml.

    python benchmarks/oracle.py --maneuvers T Y random:50 [--reverse] [--out oracle.md]
"""

from __future__ import annotations

import argparse
import time

from flexbase.supervisors import load_supervisor_config, parse_supervisor_config
from flexbase.supervisors.oracle import OracleProblem, solve
from flexbase.supervisors.registry import oracle_settings

import flexbase_env  # noqa: F401
from flexbase_env.maneuver import resolve_maneuvers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maneuvers", nargs="+", default=["T", "Y", "random:50"])
    ap.add_argument("--seed", type=int, default=2026, help="seed of random:N")
    ap.add_argument("--reverse", action="store_true", help="solve in reverse order")
    ap.add_argument("--out", default=None, help="also write the Markdown table here")
    args = ap.parse_args()
    cfg = parse_supervisor_config(load_supervisor_config("oracle"))
    settings = oracle_settings(cfg)
    mans = resolve_maneuvers(args.maneuvers, args.seed)
    order = list(reversed(mans)) if args.reverse else mans
    rows = {}
    for m in order:
        t0 = time.perf_counter()
        r = solve(OracleProblem(m, settings=settings), cfg.cache_dir)
        rows[m.name] = r
        bf = r["best_fixed"] or {}
        print(
            f"{m.name:10s} baseline {r['baseline_Ef_integral']:9.4g}  best fixed γ "
            f"{bf.get('gamma', float('nan')):8.3g} -> {bf.get('Ef_integral', float('nan')):9.4g}"
            f"  oracle {r['Ef_integral']:9.4g} (peak {r['peak_speed_deg_s']:5.1f} °/s)"
            f"{'' if r['feasible'] else ' INFEASIBLE'}  {'cached' if r['cached'] else ''}"
            f" {time.perf_counter() - t0:6.1f} s",
            flush=True,
        )
    lines = [
        "| maneuver | baseline Ef_int (J·s) | best fixed γ (hindsight) | its Ef_int | "
        "oracle Ef_int | oracle / best fixed | oracle peak °/s |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for m in mans:
        r = rows[m.name]
        bf = r["best_fixed"]
        lines.append(
            f"| {m.name} | {r['baseline_Ef_integral']:.4g} | {bf['gamma']:.3g} | "
            f"{bf['Ef_integral']:.4g} | {r['Ef_integral']:.4g} | "
            f"{r['Ef_integral'] / bf['Ef_integral']:.3f} | {r['peak_speed_deg_s']:.1f} |"
        )
    text = "\n".join(lines)
    print(text)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()

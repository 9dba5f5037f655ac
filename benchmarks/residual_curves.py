"""Learning curves of residual-fuzzy CMA-ES runs (their progress.csv): the best training fitness
per generation and the validation fitness of the distribution mean, one colour per run, the
validation-best point (the ``best/policy.json``) marked. Lower is better; below 0 the policy
beats the best qualified competitor on average (log energy ratio).

    python benchmarks/residual_curves.py RUN_DIR [RUN_DIR ...] --out curves.png
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(run: Path) -> dict[str, np.ndarray]:
    with open(run / "progress.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    num = lambda k: np.array([float(r[k]) if r[k] != "" else np.nan for r in rows])  # noqa: E731
    return {k: num(k) for k in ("generation", "best_fitness", "val_fitness")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--labels", nargs="*", default=None)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    labels = args.labels or [Path(r).name for r in args.runs]
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=80)
    for k, (run, label) in enumerate(zip(args.runs, labels, strict=True)):
        d = read(Path(run))
        col = f"C{k}"
        ax.plot(d["generation"], d["best_fitness"], color=col, alpha=0.45, lw=1)
        v = ~np.isnan(d["val_fitness"])
        ax.plot(d["generation"][v], d["val_fitness"][v], "o-", color=col, ms=3, label=label)
        i = int(np.nanargmin(d["val_fitness"]))
        ax.plot(d["generation"][i], d["val_fitness"][i], "*", color=col, ms=12)
        print(
            f"{label}: best validation fitness {d['val_fitness'][i]:.4f} at generation "
            f"{int(d['generation'][i])}"
        )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("CMA-ES generation")
    ax.set_ylabel("fitness (lower is better)")
    ax.set_title("residual-fuzzy: training (thin) and validation (dots)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

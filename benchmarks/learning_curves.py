"""Validation learning curves of training runs (EvalCallback's eval/evaluations.npz): mean
validation return against env steps, one line per run, the selected (best) point marked.

    python benchmarks/learning_curves.py RUN_DIR [RUN_DIR ...] --out curves.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--labels", nargs="*", default=None)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    labels = args.labels or [Path(r).name for r in args.runs]
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=80)
    for run, label in zip(args.runs, labels, strict=True):
        d = np.load(Path(run) / "eval" / "evaluations.npz")
        t, r = d["timesteps"], d["results"].mean(axis=1)
        i = int(np.argmax(r))
        (line,) = ax.plot(
            t / 1e3, r, marker=".", label=f"{label} (best {r[i]:.1f} at {t[i] // 1000}k)"
        )
        ax.plot(t[i] / 1e3, r[i], "o", mfc="none", ms=10, color=line.get_color())
        print(
            f"{label}: {len(t)} evaluations, best mean validation return {r[i]:.2f} at {t[i]} steps, "
            f"last {r[-1]:.2f} at {t[-1]}"
        )
    ax.set_xlabel("env steps (thousands)")
    ax.set_ylabel("mean validation return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

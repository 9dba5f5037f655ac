"""How well the ``scale`` features of the residual supervisor reveal the payload mass.

On the residual trainer's maneuvers (T, Y + 96 random of seed 3000), every env at fixed γ = 1e-2
for the first k steps; a least-squares fit of log(1 + payload kg) on (log max ‖ṗ‖, log max
‖ẍ_cmd‖, 1), resp. on ‖p‖, over those k steps. Prints the correlation of the fit with the
truth per k, and the same for the normalised base energy E_f/Ē_f, which the earlier feature sets
had (docs/RESIDUAL.md, "Round 3").

    python benchmarks/payload_observability.py
"""

from __future__ import annotations

import numpy as np

from flexbase_env import observation as O
from flexbase_env.maneuver import resolve_maneuvers
from flexbase_env.vector import FlexBaseVectorEnv


def fit_corr(x: np.ndarray, xdd: np.ndarray, y: np.ndarray) -> float:
    X = np.c_[np.log(x), np.log(xdd), np.ones(len(y))]
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    return float(np.corrcoef(X @ coef, y)[0, 1])


def main() -> None:
    mans = resolve_maneuvers(["T", "Y", "random:96"], 3000)
    n = len(mans)
    envs = FlexBaseVectorEnv(n, autoreset_mode="Disabled", maneuver=mans, law="rw_de")
    envs.reset(seed=0)
    y = np.log1p([m.payload_mass for m in mans])
    mx = {"p": np.zeros(n), "pd": np.zeros(n), "ef": np.zeros(n), "xdd": np.zeros(n)}
    print(f"{n} maneuvers; correlation of the fitted with the true log(1 + payload kg)")
    print("| steps k | time s | from ‖ṗ‖ | from ‖p‖ | from E_f/Ē_f |")
    print("|---:|---:|---:|---:|---:|")
    for k in range(1, 51):
        obs, *_ = envs.step(np.full((n, 1), 1e-2, np.float32))
        for key, v in (
            ("p", np.linalg.norm(obs[:, O.P], axis=1)),
            ("pd", np.linalg.norm(obs[:, O.PD], axis=1)),
            ("ef", np.abs(obs[:, O.BASE_ENERGY])),
            ("xdd", np.linalg.norm(obs[:, O.XDD_CMD], axis=1)),
        ):
            mx[key] = np.maximum(mx[key], v)
        if k in (5, 10, 25, 50):
            cols = [fit_corr(np.maximum(mx[c], 1e-300), mx["xdd"], y) for c in ("pd", "p", "ef")]
            print(
                f"| {k} | {k * float(envs._dt[0]):.2f} | "
                + " | ".join(f"{c:.3f}" for c in cols)
                + " |"
            )
    envs.close()


if __name__ == "__main__":
    main()

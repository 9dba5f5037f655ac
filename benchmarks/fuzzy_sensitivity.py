"""Fuzzy supervisor sensitivity (thesis §7.3, Table V × joint-speed limits), RW-DE with W1.

Prints, for T and Y, each case's time-integrated base energy normalised by the baseline and
its peak robot joint speed (deg/s); `U` marks an unstable run.

    python benchmarks/fuzzy_sensitivity.py
"""

import gymnasium as gym
from flexbase.supervisors import FixedGamma, make_supervisor

import flexbase_env  # noqa: F401
from flexbase_env.metrics import episode_metrics
from flexbase_env.rollout import rollout

LIMITS = (145, 135, 90, 45)

print("maneuver  limit  " + "  ".join(f"case{c}: Ef_int_norm/peak" for c in (1, 2, 3, 4)))
for man in ("T", "Y"):
    env = gym.make("FlexBase-v0", maneuver=man, law="rw_de", weighting="W1")
    base = episode_metrics(
        rollout(gym.make("FlexBase-v0", maneuver=man, law="baseline"), FixedGamma(1.0))
    )
    for lim in LIMITS:
        cells = []
        for c in (1, 2, 3, 4):
            m = episode_metrics(
                rollout(env, make_supervisor(f"fuzzy_case{c}", speed_limit_deg_s=lim))
            )
            cells.append(
                f"{m.Ef_integral / base.Ef_integral:.3f}/{m.peak_speed:5.1f}{'U' if m.unstable else ' '}"
            )
        print(f"{man:8s}  {lim:5d}  " + "  ".join(f"{x:>24s}" for x in cells))

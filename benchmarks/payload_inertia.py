"""Control effort at γ = 1 with a point-mass payload and with a payload of finite size.

Prints CE (eq. 125, over [0, T_m]) of RW-DE/W1 at γ = 1 normalised by the baseline, on T and Y,
for ``payload_inertia`` 0 (§5's concentrated mass) and m/6 (a 1 m cube about its centre at the
end-effector), with the package defaults otherwise.

    python benchmarks/payload_inertia.py
"""

import dataclasses

import gymnasium as gym
from flexbase.supervisors import FixedGamma

import flexbase_env  # noqa: F401
from flexbase_env.maneuver import named_maneuver
from flexbase_env.metrics import episode_metrics
from flexbase_env.rollout import rollout

for name in ("T", "Y"):
    for cube in (False, True):
        m = named_maneuver(name)
        m = dataclasses.replace(m, payload_inertia=m.payload_mass / 6.0 if cube else 0.0)
        base = episode_metrics(
            rollout(gym.make("FlexBase-v0", maneuver=m, law="baseline"), FixedGamma(0.0))
        )
        run = episode_metrics(
            rollout(gym.make("FlexBase-v0", maneuver=m, law="rw_de"), FixedGamma(1.0))
        )
        print(
            f"{name}: payload_inertia {m.payload_inertia:7.2f} kg m^2 -> CE_norm at gamma = 1: "
            f"{run.CE / base.CE:.3f}"
        )

"""flexbase: supervisors that choose the weight γ ∈ [0, 1] of the composite law (thesis eq. 149).

* :class:`FixedGamma` – constant γ (thesis Chapter 6);
* :class:`FuzzySupervisor` – two-rule fuzzy supervisor (thesis §7.3, eqs. 144–150, Table V);
* :class:`PPOSupervisor` – a trained stable-baselines3 PPO policy (imported lazily);
* :func:`make_supervisor` – build any of them from a spec: a name of ``configs/supervisors/``,
  a YAML file or a trained run directory (:class:`PolicyDir`).

All follow the SB3 ``predict`` interface so ``evaluate_policy`` accepts them.
"""

from __future__ import annotations

from typing import Any

from .base import Supervisor
from .fixed import FixedGamma
from .fuzzy import CASES, MU_MAX, SPEED_LIMITS_DEG_S, FuzzySupervisor, log_membership, membership
from .gamma_map import GAMMA_MIN, action_to_gamma, gamma_to_action
from .policy_dir import PolicyDir
from .registry import (
    available_supervisors,
    load_supervisor_config,
    make_supervisor,
    parse_supervisor_config,
    supervisor_name,
)

__all__ = [
    "Supervisor",
    "FixedGamma",
    "FuzzySupervisor",
    "PPOSupervisor",
    "membership",
    "log_membership",
    "CASES",
    "SPEED_LIMITS_DEG_S",
    "MU_MAX",
    "action_to_gamma",
    "gamma_to_action",
    "GAMMA_MIN",
    "make_supervisor",
    "load_supervisor_config",
    "available_supervisors",
    "parse_supervisor_config",
    "supervisor_name",
    "PolicyDir",
]


def __getattr__(name: str) -> Any:
    # PPOSupervisor pulls in stable_baselines3/torch; import it only when asked for.
    if name == "PPOSupervisor":
        from .ppo import PPOSupervisor

        return PPOSupervisor
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

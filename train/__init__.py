"""flexbase: train RL baselines (SB3 PPO) that choose γ on ``FlexBase-v0``.

* :mod:`train.wrappers` – :class:`LogGammaAction`, :class:`ManeuverMix`, :class:`ManeuverCycle`;
* :mod:`train.config` – the validated training YAML (``configs/train/*.yaml``);
* :mod:`train.ppo` – :func:`train` (vectorised envs, VecNormalize, EvalCallback on a fixed
  validation set, checkpoints, TensorBoard, resume);
* :mod:`train.cli` – the ``flexbase-train`` / ``python -m train`` entry point.

The goal check of a trained policy is a report of the evaluation harness:
``flexbase evaluate --supervisors <run dir> ... --goal <name>`` (:mod:`evaluate.goal`).
"""

from supervisors.gamma_map import SAFE_GAMMA_CENTER

from .wrappers import LogGammaAction, ManeuverCycle, ManeuverMix

__all__ = ["LogGammaAction", "ManeuverCycle", "ManeuverMix", "SAFE_GAMMA_CENTER"]

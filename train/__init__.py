"""flexbase: train RL baselines (SB3 PPO) that choose γ on ``FlexBase-v1``.

* :mod:`flexbase.train.wrappers` – :class:`LogGammaAction`, :class:`ManeuverMix`, :class:`ManeuverCycle`;
* :mod:`flexbase.train.config` – the validated training YAML (``configs/train/*.yaml``);
* :mod:`flexbase.train.ppo` – :func:`train` (vectorised envs, VecNormalize, EvalCallback on a fixed
  validation set, checkpoints, TensorBoard, resume);
* :mod:`flexbase.train.cli` – the ``flexbase-train`` / ``python -m flexbase.train`` entry point.

The goal check of a trained policy is a report of the evaluation harness:
``flexbase evaluate --supervisors <run dir> ... --goal <name>`` (:mod:`flexbase.evaluate.goal`).
"""

from flexbase.supervisors.gamma_map import SAFE_GAMMA_CENTER

from .wrappers import LogGammaAction, ManeuverCycle, ManeuverMix

__all__ = ["LogGammaAction", "ManeuverCycle", "ManeuverMix", "SAFE_GAMMA_CENTER"]

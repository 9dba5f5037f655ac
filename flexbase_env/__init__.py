"""flexbase_env: a kinematically redundant robot on a flexible base, as a Gymnasium benchmark.

``import flexbase_env`` registers ``FlexBase-v0``::

    import gymnasium as gym, flexbase_env
    env = gym.make("FlexBase-v0", maneuver="T", law="rw_de", weighting="W1")

Data flow: ``config`` → ``model`` (dynamics, kinematics) → ``laws`` → ``simulator`` (compiled
step) → ``env`` (+ ``task`` reward) → supervisors → rollout → ``metrics`` → report.
"""

from gymnasium.envs.registration import register, registry

from ._numba_cache import configure as _configure_numba_cache

#: numba's cache directory, named by a hash of the kernel sources (before any kernel import)
NUMBA_CACHE_DIR = _configure_numba_cache()

from .config import ConfigError, EnvConfig, ManeuverConfig, ModelConfig, RandomManeuverConfig  # noqa: E402
from .env import FlexBaseEnv  # noqa: E402
from .laws import LAWS, WEIGHTINGS  # noqa: E402
from .model import FlexBaseModel  # noqa: E402

__all__ = ["ConfigError", "EnvConfig", "FlexBaseEnv", "FlexBaseModel", "LAWS", "ManeuverConfig",
           "ModelConfig", "RandomManeuverConfig", "WEIGHTINGS"]
__version__ = "0.1.0"

if "FlexBase-v0" not in registry:
    # No registry TimeLimit: the episode length depends on the maneuver (duration_factor * T_m)
    # and the env truncates itself at the end of the settling period.
    register(id="FlexBase-v0", entry_point="flexbase_env.env:FlexBaseEnv",
             vector_entry_point="flexbase_env.vector:FlexBaseVectorEnv")

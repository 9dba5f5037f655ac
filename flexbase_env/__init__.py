"""flexbase_env: a kinematically redundant robot on a flexible base, as a Gymnasium benchmark.

``import flexbase_env`` registers ``FlexBase-v1`` (the defaults of :class:`EnvConfig`, the
thesis reading) and ``FlexBase-v0`` (the 0.1.0 settings, :data:`V0_ENV_SETTINGS`)::

    import gymnasium as gym, flexbase_env
    env = gym.make("FlexBase-v1", maneuver="T", law="rw_de", weighting="W1")

Data flow: ``config`` → ``model`` (dynamics, kinematics) → ``laws`` → ``simulator`` (compiled
step) → ``env`` (+ ``task`` reward) → supervisors → rollout → ``metrics`` → report.
"""

from gymnasium.envs.registration import register, registry

from ._numba_cache import configure as _configure_numba_cache

#: numba's cache directory, named by a hash of the kernel sources (before any kernel import)
NUMBA_CACHE_DIR = _configure_numba_cache()

from .config import (  # noqa: E402
    V0_ENV_SETTINGS,
    ConfigError,
    EnvConfig,
    ManeuverConfig,
    ModelConfig,
    RandomManeuverConfig,
)
from .env import FlexBaseEnv  # noqa: E402
from .laws import LAWS, WEIGHTINGS  # noqa: E402
from .model import FlexBaseModel  # noqa: E402

__all__ = [
    "ConfigError",
    "EnvConfig",
    "FlexBaseEnv",
    "FlexBaseModel",
    "LAWS",
    "ManeuverConfig",
    "ModelConfig",
    "RandomManeuverConfig",
    "V0_ENV_SETTINGS",
    "WEIGHTINGS",
]
__version__ = "0.1.0"

# No registry TimeLimit: the episode length depends on the maneuver (duration_factor * T_m) and
# the env truncates itself at the end of the settling period. v0's settings go in as `defaults`
# (under `config` and the keywords), so gym.make("FlexBase-v0", config=...) keeps what it is given.
_VERSIONS = {"FlexBase-v0": {"defaults": dict(V0_ENV_SETTINGS)}, "FlexBase-v1": {}}
for _id, _kwargs in _VERSIONS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="flexbase_env.env:FlexBaseEnv",
            vector_entry_point="flexbase_env.vector:FlexBaseVectorEnv",
            kwargs=_kwargs,
        )

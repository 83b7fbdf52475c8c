from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv

__all__ = ["EnvConfig", "LocomotionEnv"]

"""The simulated mixing task (thesis §3.3.3): ``trmbrl/Mixing-v0``."""

from trmbrl.envs.mixing.env import MixingEnv
from trmbrl.envs.mixing.model import MixingConfig, build_model, settled_state

__all__ = ["MixingConfig", "MixingEnv", "build_model", "settled_state"]

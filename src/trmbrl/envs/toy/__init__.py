"""The toy task: a 2-DoF horizontal arm tracking a circle (``trmbrl/ToyArm-v0``)."""

from trmbrl.envs.toy.toy_arm import ASSET, ToyArmEnv

__all__ = ["ASSET", "ToyArmEnv"]

"""Gymnasium environments, registered under ``trmbrl/...`` ids.

Registration is lazy (entry points are strings), so importing this module never imports
MuJoCo. Gymnasium also calls :func:`register_envs` through the ``gymnasium.envs`` entry
point, so ``gymnasium.make("trmbrl/...")`` works without importing trmbrl first.
"""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {
    "trmbrl/ToyArm-v0": "trmbrl.envs.toy:ToyArmEnv",
    "trmbrl/Mixing-v0": "trmbrl.envs.mixing:MixingEnv",
    "trmbrl/SpringBiped-v0": "trmbrl.envs.biped:SpringBipedEnv",
}


def register_envs() -> None:
    """Register every trmbrl environment id with Gymnasium (idempotent)."""
    for env_id, entry_point in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)


register_envs()

"""Gymnasium ids of the task environments, registered when ``trmbrl`` is imported.

Registration is lazy (entry points are strings), so it never imports MuJoCo: after
``import trmbrl``, ``gymnasium.make("trmbrl/ToyArm-v0")`` works (Gymnasium's
``gym.register_envs(trmbrl)`` idiom documents that import for linters).
"""

from __future__ import annotations

#: Gymnasium id -> "module:class" of each task's env.
ENV_IDS = {
    "trmbrl/ToyArm-v0": "trmbrl.tasks.toy.env:ToyArmEnv",
    "trmbrl/Mixing-v0": "trmbrl.tasks.mixing.env:MixingEnv",
    "trmbrl/SpringBiped-v0": "trmbrl.tasks.biped.env:SpringBipedEnv",
}


def register_envs() -> None:
    """Register every trmbrl environment id with Gymnasium (idempotent)."""
    import gymnasium as gym

    for env_id, entry_point in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)

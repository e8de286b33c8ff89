"""The simulated scooping task (thesis §3.3.4): ``trmbrl/Scooping-v0``.

A 4-DoF gravity-compensated, velocity-servoed arm scoops particles (straw cuts) with a
spoon from one container and pours them into another. Modules:

- :mod:`.kinematics`: forward/inverse kinematics of the arm (NumPy or JAX);
- :mod:`.model`: the MuJoCo scene (``scene.xml`` + containers + particles) and settling;
- :mod:`.env`: the Gymnasium env, which reports readings and computes no objective;
- :mod:`.reference`: the scoop-and-pour reference of spoon positions and orientations;
- :mod:`.replay`: the true-model replay controller that defines a successful scoop;
- :mod:`.metrics`: per-trial metrics (spread around the reference, mess, transfer, force).

Importing this package does not import MuJoCo; :func:`register` adds the env id.
"""

from __future__ import annotations

ENV_ID = "trmbrl/Scooping-v0"
ENTRY_POINT = "trmbrl.tasks.scooping.env:ScoopingEnv"


def register() -> None:
    """Register ``trmbrl/Scooping-v0`` with Gymnasium (idempotent)."""
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=ENTRY_POINT, max_episode_steps=None)


__all__ = ["ENV_ID", "ENTRY_POINT", "register"]

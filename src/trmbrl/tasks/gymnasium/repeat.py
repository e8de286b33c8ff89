"""An action repeat around an unmodified Gymnasium env: one control step = r env steps.

The env is not changed: the wrapper applies the same action r times (fewer if the episode
ends), sums the rewards and reports the env steps it took in ``info["interactions"]``, so
every one of them is counted (:mod:`trmbrl.tasks.gymnasium.interactions`).
"""

from __future__ import annotations

import gymnasium as gym

from trmbrl.errors import ConfigError


class ActionRepeat(gym.Wrapper):
    """Repeat each action ``repeat`` times (the peer uses 5 on MountainCarContinuous)."""

    def __init__(self, env: gym.Env, repeat: int):
        if not (isinstance(repeat, int) and repeat >= 1):
            raise ConfigError(f"repeat must be an int >= 1, got {repeat!r}")
        super().__init__(env)
        self.repeat = repeat

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, "interactions": 0}

    def step(self, action):
        total, taken = 0.0, 0
        while taken < self.repeat:
            obs, reward, terminated, truncated, info = self.env.step(action)
            total, taken = total + float(reward), taken + 1
            if terminated or truncated:
                break
        return obs, total, terminated, truncated, {**info, "interactions": taken}

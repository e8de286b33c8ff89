"""Walking speeds of Fig. 4.13: a fixed peak CoM speed v_p, or one that alternates.

v_p enters the task only through the target energy E* = m|g|L_stan + ½ m v_p² (Eq. 4.28),
which the DS loss (Eq. 4.30) and the DS theoretical kick u* (Eq. 4.33-4.34) read. A fixed
speed is a :class:`~trmbrl.tasks.biped.gait.GaitParams` with that ``v_peak``. In the
alternating mode (thesis line 1093: "alternating between these two velocities every five
meters") the target switches at the first double support that begins past each 5 m mark,
so that a DS never changes its target halfway through its energy injection.

:class:`SpeedSchedule` names the speeds; :class:`SpeedScheduleWrapper` tracks the walk and
writes the current ``info["v_peak"]`` and ``info["target_energy"]``, which the DS phase's
``loss_of`` and ``space_of`` read (:func:`trmbrl.tasks.biped.task.make_biped`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import gymnasium as gym

from trmbrl.errors import ConfigError
from trmbrl.tasks.biped.gait import GaitParams, target_energy
from trmbrl.tasks.biped.phases import DS

#: Fig. 4.13's speeds [m/s] and the alternating mode's segment length [m].
FIG4_13_SPEEDS = (0.3, 0.7)
ALTERNATE_EVERY_M = 5.0


@dataclass(frozen=True)
class SpeedSchedule:
    """Peak CoM speeds v_p [m/s], used in turn for ``every_m`` metres each.

    One speed is a fixed-speed walk; two or more alternate, starting with the first.
    """

    speeds: tuple[float, ...] = (GaitParams().v_peak,)
    every_m: float = ALTERNATE_EVERY_M

    def __post_init__(self):
        if not self.speeds or not all(math.isfinite(v) and v > 0 for v in self.speeds):
            raise ConfigError(f"speeds must be positive numbers [m/s], got {self.speeds!r}")
        if not self.every_m > 0:
            raise ConfigError(f"every_m must be > 0 [m], got {self.every_m!r}")

    @classmethod
    def parse(cls, text: str) -> SpeedSchedule:
        """``"0.3"``: a fixed v_p; ``"alternating"``: Fig. 4.13's 0.3 and 0.7 m/s every 5 m."""
        if text == "alternating":
            return cls(FIG4_13_SPEEDS)
        try:
            v = float(text)
        except ValueError:
            raise ConfigError(f"speed must be a v_p in m/s or 'alternating', got {text!r}") from None
        return cls((v,))

    @property
    def alternates(self) -> bool:
        return len(set(self.speeds)) > 1

    def speed(self, segment: int) -> float:
        """v_p of the ``segment``-th stretch of ``every_m`` metres."""
        return self.speeds[segment % len(self.speeds)]

    def gait(self, v_peak: float, base: GaitParams = GaitParams()) -> GaitParams:
        """``base`` with this v_p (its E*, Eq. 4.28)."""
        return dataclasses.replace(base, v_peak=float(v_peak))


class SpeedScheduleWrapper(gym.Wrapper):
    """Adds the current target speed and E* to every ``info`` of a biped env.

    The segment advances when a DS begins (the phase turns to DS) with the hip past the
    next mark; every reset starts again at the first speed.
    """

    def __init__(self, env: gym.Env, schedule: SpeedSchedule, base: GaitParams = GaitParams()):
        super().__init__(env)
        self.schedule, self.base = schedule, base
        self._segment, self._phase = 0, DS

    def _annotate(self, info: dict) -> dict:
        v = self.schedule.speed(self._segment)
        info["v_peak"] = v
        info["target_energy"] = target_energy(self.schedule.gait(v, self.base))
        info["speed_segment"] = self._segment
        return info

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._segment, self._phase = 0, info["phase"]
        return obs, self._annotate(info)

    def step(self, action):
        obs, reward, term, trunc, info = self.env.step(action)
        if info["phase"] == DS and self._phase != DS:
            reached = int(math.floor(info["distance"] / self.schedule.every_m))
            self._segment = max(self._segment, reached)
        self._phase = info["phase"]
        self._annotate(info)
        if "previous_roles" in info:  # the role-swap reading: the same target
            self._annotate(info["previous_roles"])
        return obs, reward, term, trunc, info


__all__ = ["ALTERNATE_EVERY_M", "FIG4_13_SPEEDS", "SpeedSchedule", "SpeedScheduleWrapper"]

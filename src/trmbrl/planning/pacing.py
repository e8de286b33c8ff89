"""Choose each real-time plan's iteration count from its deadline (thesis §4.3.3, Table 4.3).

At 40 Hz with ahead planning (n = 1, §2.3.2) the plan for u_{t+1} must be ready when tick
t+1 comes, 25 ms after it was asked for. The thesis fits 43 / 30 / 25 iterations into that
tick for its 9 / 13 / 16-dim states (Table 4.3's per-iteration times). On another machine,
or under load, the right count differs, so :class:`IterationPacer` measures it.

It models one plan job's duration as an affine function of its iteration count k,

    T(k) = overhead + k · per_iteration,

measured before the clock starts (:meth:`IterationPacer.calibrate`, two counts) and
tracked while it runs (:meth:`IterationPacer.observe`, an exponential average of each
job's per-iteration time with the overhead held). For a job that must finish within
``seconds`` it picks the largest k with ``overhead + k · per_iteration ≤ safety · seconds``,
clipped to [1, cap].

T(k) is a mean. On a shared or virtual CPU single jobs run well over it (measured on the
biped at 40 Hz: actual / predicted p90 1.1-1.4, p99 1.3-1.9), and each of those is a
deadline miss. With ``tail = q`` the pacer also keeps the last ``window`` ratios
actual / T(k) and fits ``T(k) · r_q ≤ safety · seconds``, where r_q is their q-quantile
(at least 1): about a fraction 1 - q of the jobs then overrun the safety margin.

The chosen k is passed to the compiled plan as a traced argument
(:func:`trmbrl.planning.budget.run`), so a new k neither recompiles nor reads a clock inside
the plan, and a logged plan can be replayed offline with the same k.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from trmbrl.errors import ConfigError


@dataclasses.dataclass
class IterationPacer:
    """Per-job iteration counts that fit a deadline (module docstring).

    Attributes:
        cap: the most iterations one job may run (the planner's iteration budget).
        safety: fraction of the time left that the predicted duration may fill, in (0, 1].
        smoothing: weight of a new observation in the per-iteration average, in (0, 1].
        overhead_s: the fixed part of a job [s] (set by :meth:`calibrate`).
        per_iteration_s: the time of one iteration [s] (set by :meth:`calibrate`).
        tail: quantile in (0, 1) of the observed actual / predicted job times that must
            fit (module docstring); None budgets for the mean.
        window: how many recent ratios the tail quantile is taken over.
        min_samples: ratios needed before the tail applies (before, it is 1).
    """

    cap: int
    safety: float = 0.85
    smoothing: float = 0.2
    overhead_s: float | None = None
    per_iteration_s: float | None = None
    tail: float | None = None
    window: int = 256
    min_samples: int = 16

    def __post_init__(self):
        if not (isinstance(self.cap, int) and self.cap >= 1):
            raise ConfigError(f"cap must be an int >= 1, got {self.cap!r}")
        if not 0 < self.safety <= 1:
            raise ConfigError(f"safety must be in (0, 1], got {self.safety!r}")
        if not 0 < self.smoothing <= 1:
            raise ConfigError(f"smoothing must be in (0, 1], got {self.smoothing!r}")
        if self.tail is not None and not 0 < self.tail < 1:
            raise ConfigError(f"tail must be None or in (0, 1), got {self.tail!r}")
        if not (isinstance(self.window, int) and self.window >= 1):
            raise ConfigError(f"window must be an int >= 1, got {self.window!r}")
        if not (isinstance(self.min_samples, int) and 1 <= self.min_samples <= self.window):
            raise ConfigError(
                f"min_samples must be an int in [1, window={self.window}], got {self.min_samples!r}"
            )
        self._ratios: collections.deque[float] = collections.deque(maxlen=self.window)

    @property
    def calibrated(self) -> bool:
        """Whether both coefficients are known."""
        return self.overhead_s is not None and self.per_iteration_s is not None

    def calibrate(self, k_small: int, t_small: float, k_large: int, t_large: float) -> None:
        """Fit T(k) through two measured jobs (k_small < k_large iterations, times in s)."""
        if not 1 <= k_small < k_large:
            raise ConfigError(f"need 1 <= k_small < k_large, got {k_small!r}, {k_large!r}")
        for name, t in (("t_small", t_small), ("t_large", t_large)):
            if not (math.isfinite(t) and t > 0):
                raise ConfigError(f"{name} must be a positive time in s, got {t!r}")
        slope = (t_large - t_small) / (k_large - k_small)
        if slope <= 0:  # timing noise; charge the whole larger job to its iterations
            self.per_iteration_s, self.overhead_s = t_large / k_large, 0.0
            return
        self.per_iteration_s = slope
        self.overhead_s = max(t_large - k_large * slope, 0.0)

    def observe(self, iterations: int, seconds: float) -> None:
        """Update the per-iteration time with one finished job of ``iterations``."""
        if not self.calibrated:
            raise ConfigError("observe() before calibrate(): the pacer has no overhead yet")
        if iterations < 1 or not math.isfinite(seconds):
            return
        self._ratios.append(seconds / max(self.predicted_s(iterations), 1e-9))
        sample = max(seconds - self.overhead_s, 0.0) / iterations
        a = self.smoothing
        self.per_iteration_s = (1 - a) * self.per_iteration_s + a * max(sample, 1e-7)

    def iterations_for(self, seconds: float) -> int:
        """The largest count in [1, cap] predicted to finish within ``seconds``."""
        if not self.calibrated:
            raise ConfigError("iterations_for() before calibrate()")
        room = self.safety * seconds / self.margin - self.overhead_s
        if not math.isfinite(room) or room <= 0:
            return 1
        return int(min(max(math.floor(room / self.per_iteration_s), 1), self.cap))

    @property
    def margin(self) -> float:
        """r_q, the factor T(k) is scaled by before it must fit (1 without ``tail``)."""
        if self.tail is None or len(self._ratios) < self.min_samples:
            return 1.0
        return max(float(np.quantile(np.fromiter(self._ratios, float), self.tail)), 1.0)

    def predicted_s(self, iterations: int) -> float:
        """T(k) for ``iterations`` [s]."""
        if not self.calibrated:
            raise ConfigError("predicted_s() before calibrate()")
        return self.overhead_s + iterations * self.per_iteration_s


__all__ = ["IterationPacer"]

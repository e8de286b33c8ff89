"""Settings of the MBRL loop (thesis §2.3.1, Algorithm 1).

One frozen dataclass, documented field by field, so that an experiment config can hold it
whole (``trmbrl run fig3_7 --loop.trials 6``) and a run's ``config.json`` records it.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

from trmbrl.errors import ConfigError


@dataclasses.dataclass(frozen=True)
class LoopConfig:
    """Settings of Algorithm 1's trials, model fits and exploration."""

    trials: int = 12
    """Learning trials, the first ``exploration_trials`` of them random (thesis: 12)."""
    max_steps: int = 100
    """Step limit per trial; the env or the task may end a trial earlier (thesis: 100)."""
    exploration_trials: int = 1
    """Initial trials with uniformly random controls, before any model (>= 1)."""
    num_frequencies: int = 32
    """n of the LGM-FF, M = 2n + 1 features (32 gives the thesis' M = 65)."""
    shared_features: bool = False
    """One Fourier feature set for all outputs (see ``LGMFF.fit``)."""
    delta_targets: bool = False
    """Learn x_{t+1} - x_t instead of x_{t+1}."""
    fit_restarts: int = 2
    """Hyperparameter initialisations per LGM-FF fit (evidence maximisation)."""
    seed: int = 0
    """Seeds env resets, exploration, model fits and the planner (a run's seed replaces it)."""
    exploration_steps: int = 0
    """Step limit of the exploration trials; 0 uses ``max_steps`` (a short first trial
    spends fewer interactions on random controls)."""
    online_every: int = 0
    """Beyond the thesis (which refits between trials only): every k steps within a trial,
    add the trial's newest samples to its phase's model with ``update`` (exact posterior
    update, no hyperparameter refit); 0 disables."""
    belief_noise: bool = False
    """Add the model's noise σ²_n to every propagated belief, the thesis' "+ε" of Eq. 4.12
    (lines 168-170, 776), so that the planner and the control space read aleatoric as
    well as epistemic variance; False propagates the epistemic variance of f only."""
    explore_in: Literal["standard", "control_space"] = "standard"
    """Where exploration controls are drawn: the standard space U, so the first trial is the
    same for every control space under a seed, or the state-dependent space itself."""

    def __post_init__(self):
        if self.explore_in not in ("standard", "control_space"):
            raise ConfigError(
                f"LoopConfig.explore_in must be 'standard' or 'control_space', got {self.explore_in!r}"
            )
        for name in ("trials", "max_steps", "exploration_trials", "num_frequencies", "fit_restarts"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ConfigError(f"LoopConfig.{name} must be an int >= 1, got {v!r}")
        for name in ("exploration_steps", "online_every"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 0):
                raise ConfigError(f"LoopConfig.{name} must be an int >= 0, got {v!r}")

    @classmethod
    def from_dict(cls, d: dict) -> LoopConfig:
        """Build from a mapping, rejecting unknown keys by name."""
        valid = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - valid)
        if unknown:
            raise ConfigError(f"unknown LoopConfig keys {unknown}; valid keys: {sorted(valid)}")
        return cls(**d)

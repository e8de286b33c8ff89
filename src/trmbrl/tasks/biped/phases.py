"""The double-support / single-support phase detector (thesis §4.2.4, §4.3.3).

Transitions use the feet's normal contact forces with hysteresis (different thresholds
in each direction, so that sensing noise cannot make the phase chatter):

* DS → SS when |F_sup| ≤ 5 N: the rear (support) leg has pushed off and left the ground.
* SS → DS when |F_swg| ≥ 20 N: the swing leg has touched down in front.

In DS the rear leg is the support leg (§4.2.4). The leg that pushes off at DS → SS is
the one that swings next, so the support and swing roles swap there, once per step;
the leg that touches down at SS → DS is the front leg, which keeps the swing role
through DS and takes over the support at the next push-off. (Swapping at touchdown
instead would make the *front* leg the DS support, whose force never drops below 5 N,
so the detector would stall; one swap per step is what the thresholds imply.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DS = 0
SS = 1
PHASE_NAMES = ("DS", "SS")


@dataclass(frozen=True)
class PhaseThresholds:
    """Contact-force thresholds of the detector [N].

    Attributes:
        lift_off: DS → SS when the support foot's |F| ≤ this.
        touch_down: SS → DS when the swing foot's |F| ≥ this.
    """

    lift_off: float = 5.0
    touch_down: float = 20.0


@dataclass(frozen=True)
class PhaseState:
    """Current phase and leg roles.

    Attributes:
        phase: ``DS`` (0) or ``SS`` (1).
        support: Index of the support leg (0 left, 1 right); the other leg swings.
        steps: Number of DS → SS transitions so far.
    """

    phase: int = DS
    support: int = 0
    steps: int = 0

    @property
    def swing(self) -> int:
        """Index of the swing leg."""
        return 1 - self.support


def update_phase(state: PhaseState, forces, thresholds: PhaseThresholds = PhaseThresholds()) -> PhaseState:
    """One detector update from the feet's contact forces.

    Args:
        state: Phase and roles before this reading.
        forces: Normal contact force of each foot, shape (2,) [N], indexed by leg.
        thresholds: Switching thresholds.

    Returns:
        The phase and roles after this reading.
    """
    f = np.abs(np.asarray(forces, dtype=np.float64))
    if f.shape != (2,):
        from trmbrl.errors import ShapeError

        raise ShapeError(f"forces must have shape (2,), got {f.shape}")
    if state.phase == DS:
        if f[state.support] <= thresholds.lift_off:
            return PhaseState(phase=SS, support=state.swing, steps=state.steps + 1)
        return state
    if f[state.swing] >= thresholds.touch_down:
        return PhaseState(phase=DS, support=state.support, steps=state.steps)
    return state

"""State reformulations: the task-relevant robot states of thesis §5.2 steps 1-3."""

from trmbrl.states.base import StateReformulation

__all__ = ["StateReformulation"]

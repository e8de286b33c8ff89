"""The state-reformulation interface (thesis §5.2, steps 1-3).

A state reformulation maps what a robot's driver reports (a Gymnasium observation, or
the env's ``info``) to the vector the dynamics model learns on. It documents its entry
order so that losses and control spaces can index entries by name.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class StateReformulation(Protocol):
    """Maps raw robot readings to a model state with a documented entry order.

    Attributes:
        names: one name per entry, in order; ``len(names)`` is the state dimension D.
    """

    names: tuple[str, ...]

    def __call__(self, observation: Any, info: dict | None = None) -> np.ndarray:
        """Return the reformulated state, shape (D,), float64."""
        ...


def index_of(state: StateReformulation, *entries: str) -> tuple[int, ...]:
    """Indices of named entries; raises a ConfigError that lists the valid names."""
    from trmbrl.errors import ConfigError

    out = []
    for e in entries:
        if e not in state.names:
            raise ConfigError(f"unknown state entry {e!r}; valid entries: {list(state.names)}")
        out.append(state.names.index(e))
    return tuple(out)

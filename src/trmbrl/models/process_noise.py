"""The planner's belief with the model's noise ε added (thesis Eq. 4.12's "+ε").

The thesis writes the predicted state as x̂_{t+1} = f(x̂_t, u_t) + ε with ε ~ N(0, Σ_n),
Σ_n the learnt noise (lines 168-170, 776), so the propagated variance holds aleatoric as
well as epistemic uncertainty. :meth:`LGMFF.propagate` by default returns the epistemic
variance of f alone; :class:`WithProcessNoise` wraps a model so that every propagation
(the pMPC rollout, the ahead prediction and the control space's Σ_p) adds σ²_n. The loop
applies it with ``LoopConfig.belief_noise``; saved models stay the plain model.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class WithProcessNoise:
    """A model whose ``propagate`` adds its noise variance σ²_n: N(μ', Σ' + Σ_n).

    Attributes:
        model: an :class:`~trmbrl.models.LGMFF` (anything whose ``propagate`` takes
            ``include_noise``).
    """

    model: Any

    def propagate(self, mean, var, u):
        """Moment matching plus ε: (mean', var' + σ²_n), each (D,)."""
        return self.model.propagate(mean, var, u, include_noise=True)

    def update(self, X, Y) -> WithProcessNoise:
        """The wrapped model's exact update (``LGMFF.update``), still with ε."""
        return WithProcessNoise(self.model.update(X, Y))

    @property
    def state_dim(self) -> int:
        return self.model.state_dim

    @property
    def control_dim(self) -> int:
        return self.model.control_dim

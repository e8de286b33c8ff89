"""State-dependent control spaces U'_k = g(U, ŝ_k) (thesis Eq. 3.4-3.7 and Eq. 4.32).

Each control space is a small frozen object, registered as a JAX pytree, that implements
the :class:`ControlSpace` protocol: ``bounds(s) -> Bounds`` maps a deterministic
reformulated state s = [μ, diag Σ] (Eq. 3.2, shape (2D,)) to per-entry control bounds
(lo, hi), shape (U,), together with the K_s and K_t they were built from (what the loop
logs, so nothing is recomputed); ``box`` is the standard space U; ``for_trial(N)`` is the
one per-trial update (the sample count of :class:`LinearChanging`). Numeric parameters are
pytree leaves, so a per-trial update never recompiles a jitted planner.

* :class:`Box` - the standard space U = [u_min, u_max].
* :class:`UncertaintyAware` - Eq. 3.5-3.7: U' = [K_s u_min - K_t, K_s u_max - K_t] with
  K_s = (1-β_s) exp(-α_s ‖Σ_p‖₂) + β_s and K_t = (1 - exp(-α_t ‖Σ_p‖₂)) γ_t μ_ṗ.
  Σ_p is the vector of position variances read from s; with a diagonal Σ, ‖Σ_p‖₂ is the
  Euclidean norm of that vector. ``α = 0`` gives the "fixed" baseline.
* :class:`LinearChanging` - the thesis' baseline: ‖Σ_p‖₂ replaced by 1/N.
* :class:`EnergyStateAware` - Eq. 4.32: [u* - δ, u* + δ] around a task-supplied theoretical
  control u*(s). u* is clipped into U before ±δ is applied, so the space is never empty.

Eq. 3.5 and Eq. 4.32 require U' ⊂ U; with ``clip=True`` (the default) the bounds are
clipped into [u_min, u_max], which keeps lo <= hi because K_s > 0.

The package holds one file per kind: :mod:`.base` (the protocol, :class:`Bounds`,
:class:`Box`), :mod:`.uncertainty` (Eq. 3.5-3.7 and the 1/N baseline) and :mod:`.energy`
(Eq. 4.32).
"""

from trmbrl.planning.control_spaces.base import Bounds, Box, ControlSpace
from trmbrl.planning.control_spaces.energy import EnergyStateAware
from trmbrl.planning.control_spaces.uncertainty import (
    SPACE_NAMES,
    LinearChanging,
    UncertaintyAware,
    space_from_name,
)

__all__ = [
    "SPACE_NAMES",
    "Bounds",
    "Box",
    "ControlSpace",
    "EnergyStateAware",
    "LinearChanging",
    "UncertaintyAware",
    "space_from_name",
]

"""Dynamics models: the LGM-FF (thesis §2.1) and exact moment matching (§2.2.1, App. A.1)."""

from trmbrl.models.evidence import HyperBounds
from trmbrl.models.hyperfit import FitOptions
from trmbrl.models.lgmff import LGMFF
from trmbrl.models.moments import Predictive, feature_moments, propagate, rollout

__all__ = ["LGMFF", "FitOptions", "HyperBounds", "Predictive", "feature_moments", "propagate", "rollout"]

"""The three biped robot states of thesis §4.3.2 and §4.3.5 (Eq. 4.25-4.27, 4.39-4.41).

Each is a :class:`~trmbrl.states.base.StateReformulation`: a pure function of the
``(observation, info)`` pair that ``trmbrl/SpringBiped-v0`` (or a hardware driver using
:func:`~trmbrl.tasks.biped.roles.role_readings`) returns, with a documented entry order in
``names``. The energies are read from ``info["energy"]``, computed once by
``role_readings`` with the robot's own mass, gravity and spring stiffness. Θ is
role-ordered (Eq. 4.26), so the support and swing legs swap entries at each step, as in
the thesis:

* Θ = [φ_swg, ψ_swg, φ_sup, ψ_sup] [rad] (task space, springs included, Appendix A.2),
* Θ̇ = [φ̇_swg, ψ̇_swg, φ̇_sup, ψ̇_sup] [rad/s],
* Θ_S = [θ^spr_1,swg, θ^spr_2,swg, θ^spr_1,sup, θ^spr_2,sup] [rad],
* P_z the CoM (hip) height above the support foot [m]; Ṗ_R, Ṗ_T the CoM velocity along
  and across the support leg [m/s] (Fig. 4.4),
* E = [E_g, E_R, sign(Ṗ_T)E_T, E_S] [J], Eq. (4.27), from those same readings.

=================  ====  ===========================================
state              dim   entries
=================  ====  ===========================================
StandardState      16    [Θ, θ_T, Θ̇, P_z, Ṗ_R, Ṗ_T, Θ_S]  Eq. 4.39
TDE2State          13    [Θ, θ_T, Θ̇, E]                   Eq. 4.40
EnergyState         9    [Θ, θ_T, E]                      Eq. 4.25, 4.41
=================  ====  ===========================================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from trmbrl.errors import ConfigError, check_finite

THETA_NAMES = ("phi_swg", "psi_swg", "phi_sup", "psi_sup")
THETA_DOT_NAMES = ("phi_dot_swg", "psi_dot_swg", "phi_dot_sup", "psi_dot_sup")
SPRING_NAMES = ("theta_spr1_swg", "theta_spr2_swg", "theta_spr1_sup", "theta_spr2_sup")
ENERGY_NAMES = ("E_g", "E_R", "E_T_signed", "E_S")


def _need(info: dict | None, keys) -> dict:
    if info is None:
        raise ConfigError("biped states need the env's info dict, got None")
    missing = [k for k in keys if k not in info]
    if missing:
        raise ConfigError(f"info lacks {missing}; it must come from trmbrl/SpringBiped-v0")
    return info


def _theta(info) -> np.ndarray:
    return np.array([info[k] for k in THETA_NAMES], dtype=np.float64)


def _theta_dot(info) -> np.ndarray:
    return np.array([info[k] for k in THETA_DOT_NAMES], dtype=np.float64)


_BASE_KEYS = (*THETA_NAMES, "torso_pitch")
_COM_KEYS = ("com_height", "pr_dot", "pt_dot", "spring_roles")
_ENERGY_KEYS = ("energy",)


@dataclass(frozen=True)
class StandardState:
    """Standard MBRL state, Eq. (4.39): [Θ, θ_T, Θ̇, P_z, Ṗ_R, Ṗ_T, Θ_S], shape (16,)."""

    names: ClassVar[tuple[str, ...]] = (
        *THETA_NAMES,
        "theta_T",
        *THETA_DOT_NAMES,
        "P_z",
        "Pdot_R",
        "Pdot_T",
        *SPRING_NAMES,
    )

    def __call__(self, observation: Any, info: dict | None = None) -> np.ndarray:
        info = _need(info, (*_BASE_KEYS, *THETA_DOT_NAMES, *_COM_KEYS))
        out = np.concatenate(
            [
                _theta(info),
                [info["torso_pitch"]],
                _theta_dot(info),
                [info["com_height"], info["pr_dot"], info["pt_dot"]],
                np.asarray(info["spring_roles"], dtype=np.float64),
            ]
        )
        return check_finite("StandardState", out)


@dataclass(frozen=True)
class TDE2State:
    """TDE2-MBRL state, Eq. (4.40): [Θ, θ_T, Θ̇, E], shape (13,)."""

    names: ClassVar[tuple[str, ...]] = (*THETA_NAMES, "theta_T", *THETA_DOT_NAMES, *ENERGY_NAMES)

    def __call__(self, observation: Any, info: dict | None = None) -> np.ndarray:
        info = _need(info, (*_BASE_KEYS, *THETA_DOT_NAMES, *_ENERGY_KEYS))
        out = np.concatenate(
            [
                _theta(info),
                [info["torso_pitch"]],
                _theta_dot(info),
                np.asarray(info["energy"], dtype=np.float64),
            ]
        )
        return check_finite("TDE2State", out)


@dataclass(frozen=True)
class TDE2ElasticState:
    """TDE2 read by line 1014 ("only the spring's elastic energy"), shape (13,).

    [Θ, θ_T, Θ̇, P_z, Ṗ_R, Ṗ_T, E_S]: the standard state of Eq. (4.39) with the four spring
    deflections replaced by their elastic energy E_S (Eq. 4.6). Also 13 entries, and 1ᵀE
    can still be formed from them (m|g|P_z + ½mṖ_R² + ½m sign(Ṗ_T)Ṗ_T² + E_S).
    """

    names: ClassVar[tuple[str, ...]] = (
        *THETA_NAMES,
        "theta_T",
        *THETA_DOT_NAMES,
        "P_z",
        "Pdot_R",
        "Pdot_T",
        "E_S",
    )

    def __call__(self, observation: Any, info: dict | None = None) -> np.ndarray:
        info = _need(info, (*_BASE_KEYS, *THETA_DOT_NAMES, "com_height", "pr_dot", "pt_dot", *_ENERGY_KEYS))
        out = np.concatenate(
            [
                _theta(info),
                [info["torso_pitch"]],
                _theta_dot(info),
                [info["com_height"], info["pr_dot"], info["pt_dot"]],
                np.asarray(info["energy"], dtype=np.float64)[3:],
            ]
        )
        return check_finite("TDE2ElasticState", out)


@dataclass(frozen=True)
class EnergyState:
    """Energy-state, Eq. (4.25)/(4.41): [Θ, θ_T, E], shape (9,)."""

    names: ClassVar[tuple[str, ...]] = (*THETA_NAMES, "theta_T", *ENERGY_NAMES)

    def __call__(self, observation: Any, info: dict | None = None) -> np.ndarray:
        info = _need(info, (*_BASE_KEYS, *_ENERGY_KEYS))
        out = np.concatenate(
            [_theta(info), [info["torso_pitch"]], np.asarray(info["energy"], dtype=np.float64)]
        )
        return check_finite("EnergyState", out)


__all__ = ["EnergyState", "StandardState", "TDE2ElasticState", "TDE2State", "THETA_NAMES", "ENERGY_NAMES"]

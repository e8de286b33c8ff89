"""Per-phase 1- and 3-step model errors of the three biped states on oracle data (issue 12).

From the oracle's transitions, each phase p ∈ {DS, SS} and each state (9-dim energy state
Eq. 4.41, 13-dim TDE2 Eq. 4.40, 16-dim standard Eq. 4.39) get one LGM-FF (Eq. 2.5, 4.13)
on inputs [z_t, u_t] (the phase's own pMPC control) and targets z_{t+1} in time t's roles.
Errors are measured on held-out episodes:

* 1-step: the predictive mean at logged inputs;
* 3-step: moment matching (Eq. 2.10-2.14) from z_t with zero variance through the logged
  u_t, u_{t+1}, u_{t+2} of chains that stay in one phase with unchanged roles.

Besides the standardised MSE over all entries (SMSE: MSE / variance of the target), the
errors are reported on what the planner's losses read, computed from each state's own
entries, so that the three states are compared on the same quantities:

* DS: the total energy 1ᵀE [J] (Eq. 4.30) and ℓ_DS;
* SS: φ_swg and ψ^w_swg = ψ_swg + θ_T [deg] against the references at the predicted
  ψ^w_sup, and ℓ_SS (Eq. 4.31).

For the 16-dim state, 1ᵀE = m|g|P_z + ½mṖ_R² + ½mṖ_T²·sign(Ṗ_T) + ½kΣΘ_S² (Eq. 4.4-4.6).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from trmbrl.errors import InsufficientDataError
from trmbrl.models import moments
from trmbrl.models.lgmff import LGMFF
from trmbrl.tasks.biped import energies
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped.phases import DS, SS
from trmbrl.tasks.biped.states import EnergyState, StandardState, TDE2State

STATES = {"energy-9": EnergyState(), "tde2-13": TDE2State(), "standard-16": StandardState()}


@dataclass(frozen=True)
class PhaseData:
    """Transitions of one phase and one state: z_t (N, D), u_t (N, U), z_{t+1} (N, D).

    ``episode`` and ``step`` (N,) locate each sample; ``support`` (N,) its support leg.
    """

    z: np.ndarray
    u: np.ndarray
    z_next: np.ndarray
    episode: np.ndarray
    step: np.ndarray
    support: np.ndarray


def phase_data(episodes, state: str, phase: int) -> PhaseData:
    """Stack the transitions of ``phase`` of the given episodes (lists of Transition)."""
    fn = STATES[state]
    rows = [
        (fn(None, t.info), t.u, fn(None, t.next_info), e, k, t.support)
        for e, log in enumerate(episodes)
        for k, t in enumerate(log)
        if t.phase == phase
    ]
    if not rows:
        raise InsufficientDataError(f"no {('DS', 'SS')[phase]} transitions in the episodes")
    z, u, zn, ep, st, sup = zip(*rows)
    return PhaseData(np.array(z), np.array(u), np.array(zn), np.array(ep), np.array(st), np.array(sup))


def total_energy(z: np.ndarray, state: str, p: gt.GaitParams = gt.GaitParams()) -> np.ndarray:
    """1ᵀE from a state's own entries, shape (...)."""
    if state == "standard-16":
        e_g = energies.gravitational(z[..., 9], p.mass, p.gravity)
        e_r = energies.kinetic(z[..., 10], p.mass)
        e_t = np.sign(z[..., 11]) * energies.kinetic(z[..., 11], p.mass)
        return e_g + e_r + e_t + energies.elastic(z[..., 12:16])
    return z[..., -4:].sum(axis=-1)


def swing_errors(z: np.ndarray, p: gt.GaitParams = gt.GaitParams()):
    """(φ_swg, ψ^w_swg, φ*, ψ^w*) from the shared first entries [Θ, θ_T] [rad]."""
    theta_t = z[..., 4]
    _, phi_ref, psi_ref = gt.swing_reference(z[..., 3] + theta_t, p)
    return z[..., 0], z[..., 1] + theta_t, phi_ref, psi_ref


def loss_of(z: np.ndarray, state: str, phase: int, p: gt.GaitParams = gt.GaitParams()):
    """ℓ_DS (Eq. 4.30) or ℓ_SS (Eq. 4.31) at the mean state, shape (...)."""
    if phase == DS:
        return -np.exp(-np.abs(gt.target_energy(p) - total_energy(z, state, p)))
    phi, psi, phi_ref, psi_ref = swing_errors(z, p)
    return -0.5 * np.exp(-np.abs(phi_ref - phi)) - 0.5 * np.exp(-np.abs(psi_ref - psi))


def chains(d: PhaseData, length: int = 3) -> np.ndarray:
    """Start indices i of ``length`` consecutive samples in one episode with one support."""
    ok = []
    for i in range(len(d.step) - length + 1):
        j = slice(i, i + length)
        if (
            np.all(d.episode[j] == d.episode[i])
            and np.all(d.support[j] == d.support[i])
            and np.all(np.diff(d.step[j]) == 1)
        ):
            ok.append(i)
    return np.array(ok, dtype=int)


@jax.jit
def _rollout(pred, z0, us):
    def step(carry, u):
        m, v = moments.propagate(pred, carry[0], carry[1], u)
        return (m, v), None

    (m, _), _ = jax.lax.scan(step, (z0, jnp.zeros_like(z0)), us)
    return m


def predict_chains(model: LGMFF, d: PhaseData, starts: np.ndarray, length: int = 3):
    """Moment-matched means after ``length`` steps from each chain start, (C, D)."""
    us = np.stack([d.u[starts + k] for k in range(length)], axis=1)  # (C, length, U)
    roll = jax.vmap(_rollout, in_axes=(None, 0, 0))
    return np.asarray(roll(model.predictive, jnp.asarray(d.z[starts]), jnp.asarray(us)))


def metrics(pred: np.ndarray, true: np.ndarray, state: str, phase: int, scale: np.ndarray) -> dict:
    """SMSE over entries and the loss-relevant errors (module docstring)."""
    out = {
        "smse": float(np.mean((pred - true) ** 2 / scale)),
        "loss_rmse": float(
            np.sqrt(np.mean((loss_of(pred, state, phase) - loss_of(true, state, phase)) ** 2))
        ),
    }
    if phase == DS:
        out["energy_rmse_J"] = float(
            np.sqrt(np.mean((total_energy(pred, state) - total_energy(true, state)) ** 2))
        )
    else:
        pp, pq, _, _ = swing_errors(pred)
        tp, tq, _, _ = swing_errors(true)
        out["phi_swg_rmse_deg"] = float(np.degrees(np.sqrt(np.mean((pp - tp) ** 2))))
        out["psi_w_swg_rmse_deg"] = float(np.degrees(np.sqrt(np.mean((pq - tq) ** 2))))
    return out


def evaluate(
    train_eps, test_eps, state: str, phase: int, *, num_frequencies: int = 32, seed: int = 0
) -> dict:
    """Fit on ``train_eps``, report 1- and 3-step errors on ``test_eps`` (M = 2n+1)."""
    tr, te = phase_data(train_eps, state, phase), phase_data(test_eps, state, phase)
    X = np.concatenate([tr.z, tr.u], axis=1)
    model = LGMFF.fit(X, tr.z_next, num_frequencies=num_frequencies, key=jax.random.key(seed))
    scale = np.maximum(te.z_next.var(axis=0), 1e-12)
    mean, _ = model.predict(np.concatenate([te.z, te.u], axis=1))
    one = metrics(np.asarray(mean), te.z_next, state, phase, scale)
    starts = chains(te, 3)
    three = {}
    if len(starts):
        pred3 = predict_chains(model, te, starts, 3)
        true3 = te.z_next[starts + 2]
        three = metrics(pred3, true3, state, phase, np.maximum(true3.var(axis=0), 1e-12))
    return {
        "state": state,
        "phase": ("DS", "SS")[phase],
        "n_train": len(tr.z),
        "n_test": len(te.z),
        "n_chains": int(len(starts)),
        "one": one,
        "three": three,
    }


__all__ = [
    "PhaseData",
    "STATES",
    "chains",
    "evaluate",
    "loss_of",
    "metrics",
    "phase_data",
    "predict_chains",
    "total_energy",
    "DS",
    "SS",
]

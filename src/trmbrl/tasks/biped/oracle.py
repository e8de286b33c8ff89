"""The oracle: pMPC with the true simulator as the model (issue 12, item 0; thesis §4.3.3).

Before anything is learnt, this planner answers "can the gait, the PD holds and the
references of ch. 4 walk at all, if the model were perfect?". It plans exactly as the
thesis' pMPC does (Eq. 4.24), but predicts with copies of the MuJoCo state
(``mujoco.mj_copyData``) instead of an LGM-FF:

* horizon H = 3; loss Σ_{k=2}^{H+1} ℓ(ẑ_k) over the states after each planned control;
* per-phase controls and losses: DS u = φ̇_sup with ℓ_DS = -exp(-|E* - 1ᵀE|) (Eq. 4.29-4.30);
  SS u = [φ̇_swg, ψ̇_swg] with ℓ_SS of Eq. 4.31, whose swing references S_L, S_ψ are
  evaluated at each *predicted* ψ^w_sup (Eq. 4.20-4.21);
* the energy-state-aware space u ∈ [u*(ŝ_k) - δ, u*(ŝ_k) + δ] ∩ [-6, 6] (Eq. 4.32-4.38),
  with u* re-evaluated at every predicted state ŝ_k (Eq. 4.24's U'_k);
* the joints pMPC does not drive are PD-held by a :class:`~trmbrl.tasks.biped.control.Holds`
  (default: the walking holds that the learning runs use): in DS the swing (front) leg's φ
  at L_stan and the hips (the thesis' line 945 names φ_sup as held, but φ̇_sup is the DS
  control, Eq. 4.29, so the swing leg's φ is the one held, SPEC §6); in SS the support leg
  at L_stan and ψ_sup for the -5° torso pitch (R^SS).

The phase and the leg roles of the planning time t are kept over the whole horizon, as a
learnt per-phase model would (Eq. 4.13): its predictions are in time t's roles. With a
perfect model, ahead planning (§2.3.2) equals planning from the observation, so the
oracle plans from the observation.

The optimiser is a sampling one over the small control spaces: a grid of offsets that are
constant over the horizon (in units of δ), then a few cross-entropy (CEM) rounds over the
per-step offsets, warm-started from the previous plan. It stands in for the thesis'
gradient optimiser; only the model and the spaces matter for the question asked here.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from trmbrl.errors import ConfigError
from trmbrl.tasks.biped import gait as gt
from trmbrl.tasks.biped.control import LITERAL, Holds, phase_action
from trmbrl.tasks.biped.env import SpringBipedEnv
from trmbrl.tasks.biped.phases import DS, SS, PhaseState
from trmbrl.tasks.biped.scripted import ScriptedConfig

#: pMPC control dimension per phase (Eq. 4.29, 4.31).
CONTROL_DIM = {DS: 1, SS: 2}


# ---------------------------------------------------------------- per-phase task pieces
def theoretical(info: dict, phase: int, p: gt.GaitParams, with_springs: bool = False) -> np.ndarray:
    """u* of Eq. 4.33-4.36 at the state in ``info`` (roles of ``info``), shape (U,).

    ``with_springs``: the DS deficit also counts E_S (:func:`gait.ds_kick_velocity`).
    """
    if phase == DS:
        phi_dot, _ = gt.ds_kick_velocity(info["energy"], info["phi_sup"], p, with_springs)
        return np.array([float(phi_dot)])
    _, phi_ref, psi_w_ref = gt.swing_reference(info["psi_w_sup"], p)
    return np.array(
        gt.ss_velocities(phi_ref, psi_w_ref, info["phi_swg"], info["psi_w_swg"], p), dtype=np.float64
    )


def stage_loss(info: dict, phase: int, p: gt.GaitParams) -> float:
    """ℓ_DS of Eq. 4.30 or ℓ_SS of Eq. 4.31 at the (predicted) state in ``info``."""
    if phase == DS:
        return -float(np.exp(-abs(gt.target_energy(p) - float(np.sum(info["energy"])))))
    _, phi_ref, psi_w_ref = gt.swing_reference(info["psi_w_sup"], p)
    return -0.5 * float(np.exp(-abs(phi_ref - info["phi_swg"]))) - 0.5 * float(
        np.exp(-abs(psi_w_ref - info["psi_w_swg"]))
    )


# ---------------------------------------------------------------- the true model
class TrueModel(SpringBipedEnv):
    """A scratch copy of the simulator that rolls a snapshot forward with frozen roles.

    It subclasses the env to reuse its physics stepping and its readings, but never
    updates the phase: predictions stay in the roles of the planning time.
    """

    def load(self, src: SpringBipedEnv, phase: PhaseState) -> None:
        """Copy ``src``'s MuJoCo state and force reading; freeze ``phase``."""
        mujoco.mj_copyData(self.data, self.model, src.data)
        self._force = src._force.copy()
        self._phase = phase

    def advance(self, action: np.ndarray) -> dict:
        """One control step of ``action`` (4,); returns the info in the frozen roles."""
        lim = self.config.model.motor_vel_limit
        self.data.ctrl[:] = np.clip(action, -lim, lim)
        self._substeps(self.config.substeps)
        return self._observe()[1]

    def observe_in(self, phase: PhaseState) -> dict:
        """The current reading expressed in the roles of ``phase`` (for role-swap targets)."""
        kept = self._phase
        self._phase = phase
        info = self._observe()[1]
        self._phase = kept
        return info


@dataclass(frozen=True)
class OracleConfig:
    """Settings of the oracle planner.

    Attributes:
        horizon: H (3, §4.3.4).
        delta: δ of Eq. 4.37-4.38 [rad/s] (1.2 in simulation).
        limit: the actuator box [rad/s] (±6, §4.3.1).
        grid: offsets per control dimension of the constant-offset grid (odd, so 0 is in).
        cem_rounds, cem_samples, cem_elites: cross-entropy refinement over per-step offsets.
        seed: seed of the CEM draws.
        holds: the PD holds (with their gains and gait) of the joints pMPC does not drive.
        space: "energy" (u* ± δ, ours) or "box" (the standard pMPC box, ±limit).
        kick_with_springs: u* of the DS kick counts E_S as provided (a diagnostic reading
            of Eq. 4.33, :func:`gait.ds_kick_velocity`).
    """

    horizon: int = 3
    delta: float = 1.2
    limit: float = 6.0
    grid: int = 5
    cem_rounds: int = 2
    cem_samples: int = 16
    cem_elites: int = 4
    seed: int = 0
    holds: Holds = field(default_factory=Holds)
    space: str = "energy"
    kick_with_springs: bool = False

    def __post_init__(self):
        if self.horizon < 1:
            raise ConfigError(f"horizon must be ≥ 1, got {self.horizon!r}")
        if self.grid < 1 or self.grid % 2 == 0:
            raise ConfigError(f"grid must be a positive odd count, got {self.grid!r}")
        if self.space not in ("energy", "box"):
            raise ConfigError(f"space must be 'energy' or 'box', got {self.space!r}")
        if not 0 < self.cem_elites <= self.cem_samples:
            raise ConfigError(
                f"need 0 < cem_elites ≤ cem_samples, got {self.cem_elites!r}, {self.cem_samples!r}"
            )


#: Named oracle settings (``scripts/biped_oracle.py --variants``); control.py documents
#: each switch of :class:`Holds`. The docs/results/biped/oracle.md tables use these names.
_FIXED = Holds(ScriptedConfig(), ds_hips="stride")  # session 8's holds: NAMED["stride"]
VARIANTS = {
    "thesis-literal": {"holds": LITERAL},
    "actuator-hold": {"holds": replace(LITERAL, length_hold="actuator")},
    "actuator+pitch-ff": {"holds": replace(LITERAL, length_hold="actuator", pitch_ff=True)},
    "fixed": {"holds": _FIXED},
    # diagnostics: does a longer horizon or the full box (standard pMPC) change the answer?
    "fixed-H6": {"holds": _FIXED, "horizon": 6},
    "fixed-springs": {"holds": _FIXED, "kick_with_springs": True},
    "fixed-box": {"holds": _FIXED, "space": "box"},
    # session 9: in DS each planted leg's hip follows its rotation over its foot
    "follow": {"holds": replace(_FIXED, ds_hips="follow")},
    "follow-box": {"holds": replace(_FIXED, ds_hips="follow"), "space": "box"},
    "follow-H6": {"holds": replace(_FIXED, ds_hips="follow"), "horizon": 6},
    # ... and the torso hold without its pitch-rate term: the default holds, Holds()
    "walk": {"holds": Holds()},
    "walk-box": {"holds": Holds(), "space": "box"},
}


class Oracle:
    """pMPC on the true simulator (module docstring). One instance per env config."""

    def __init__(self, env: SpringBipedEnv, config: OracleConfig = OracleConfig()):
        self.config = config
        self.model = TrueModel(env.config)
        self._rng = np.random.default_rng(config.seed)
        self._warm: dict[int, np.ndarray] = {}
        self.evaluations = 0
        self.gait = config.holds.scripted.gait

    # bounds of U'_k at a predicted state
    def _bounds(self, info: dict, phase: int) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        n = CONTROL_DIM[phase]
        if c.space == "box":
            return np.full(n, -c.limit), np.full(n, c.limit)
        u_star = np.clip(theoretical(info, phase, self.gait, c.kick_with_springs), -c.limit, c.limit)
        return np.clip(u_star - c.delta, -c.limit, c.limit), np.clip(u_star + c.delta, -c.limit, c.limit)

    def rollout(
        self, env: SpringBipedEnv, info: dict, offsets: np.ndarray
    ) -> tuple[float, np.ndarray, list[dict]]:
        """Loss, controls (H, U) and predicted infos of one offset sequence in [-1, 1].

        The control of step k is lo_k + (offset_k + 1)/2 (hi_k - lo_k), with U'_k's bounds
        evaluated at the predicted state ŝ_k.
        """
        c, phase = self.config, env.phase
        self.model.load(env, phase)
        g, cur = self.gait, info
        loss, us, preds = 0.0, [], []
        for k in range(c.horizon):
            lo, hi = self._bounds(cur, phase.phase)
            u = lo + 0.5 * (offsets[k] + 1.0) * (hi - lo)
            cur = self.model.advance(phase_action(u, cur, phase.phase, c.holds))
            loss += stage_loss(cur, phase.phase, g)
            us.append(u)
            preds.append(cur)
        self.evaluations += 1
        return loss, np.array(us), preds

    def plan(self, env: SpringBipedEnv, info: dict) -> tuple[np.ndarray, float]:
        """The first control û_1 (U,) of the best sequence found, and its loss."""
        c, ph = self.config, env.phase.phase
        n, h = CONTROL_DIM[ph], c.horizon
        levels = np.linspace(-1.0, 1.0, c.grid)
        cands = [np.tile(np.array(o), (h, 1)) for o in itertools.product(levels, repeat=n)]
        if ph in self._warm:  # the previous plan, shifted by one step
            w = self._warm[ph]
            cands.append(np.concatenate([w[1:], w[-1:]]))
        scored = [(self.rollout(env, info, o)[0], o) for o in cands]
        best_loss, best = min(scored, key=lambda s: s[0])
        mean, std = best, np.full((h, n), 0.5)
        for _ in range(c.cem_rounds):
            draws = np.clip(mean + std * self._rng.standard_normal((c.cem_samples, h, n)), -1, 1)
            round_ = [(self.rollout(env, info, o)[0], o) for o in draws]
            round_.append((best_loss, best))
            round_.sort(key=lambda s: s[0])
            elites = np.array([o for _, o in round_[: c.cem_elites]])
            if round_[0][0] < best_loss:
                best_loss, best = round_[0]
            mean, std = elites.mean(axis=0), elites.std(axis=0) + 0.05
        self._warm = {ph: best}
        _, us, _ = self.rollout(env, info, best)
        return us[0], best_loss


# ---------------------------------------------------------------- episodes and data
@dataclass
class Transition:
    """One logged control step: the phase, roles and states at t, and z_{t+1} in t's roles."""

    phase: int
    support: int
    u: np.ndarray
    info: dict
    next_info: dict  # reading at t+1 expressed in time t's roles
    loss: float


def target_energy_start(env: SpringBipedEnv, info: dict) -> dict:
    """Give the reset stance the forward hip speed at which 1ᵀE = E* (a diagnostic start).

    From rest the first DS must supply E* - 1ᵀE ≈ 2.7 J, and u* (Eq. 4.33-4.34) then asks
    for a kick of ≈ 5 rad/s; starting with the target energy separates "can it start?"
    from "can it keep walking?". The env's ``start="moving"`` does the same at reset.
    """
    return env.start_moving(info)[1]


def run_episode(
    env: SpringBipedEnv,
    oracle: Oracle | None = None,
    *,
    seed: int | None = 0,
    max_steps: int = 2400,
    policy=None,
    moving_start: bool = False,
    holds: Holds = LITERAL,
) -> tuple[list[Transition], dict]:
    """One trial with the oracle (or ``policy(env, info) -> u``, e.g. u* for No pMPC).

    ``moving_start`` starts at the target energy (:func:`target_energy_start`). ``holds``
    are the PD holds of a ``policy`` run; an oracle uses its own config's.
    Returns the transitions and the final info (termination, distance, steps).
    """
    if oracle is None and policy is None:
        raise ConfigError("give an oracle or a policy")
    if oracle is not None:
        holds = oracle.config.holds
    _, info = env.reset(seed=seed)
    if moving_start:
        info = target_energy_start(env, info)
    scratch = oracle.model if oracle is not None else TrueModel(env.config)
    log: list[Transition] = []
    for _ in range(max_steps):
        phase = env.phase
        if oracle is not None:
            u, loss = oracle.plan(env, info)
        else:
            u, loss = np.asarray(policy(env, info), dtype=np.float64), float("nan")
        _, _, term, trunc, new = env.step(phase_action(u, info, phase.phase, holds))
        if new.get("termination") == "unstable":
            info = new
            break
        if env.phase.support != phase.support:  # role swap: target in time t's roles
            scratch.load(env, env.phase)
            nxt = scratch.observe_in(phase)
        else:
            nxt = new
        log.append(Transition(phase.phase, phase.support, u, info, nxt, loss))
        info = new
        if term or trunc:
            break
    return log, info


def theoretical_policy(env: SpringBipedEnv, info: dict) -> np.ndarray:
    """u* itself (Eq. 4.33-4.36): the "No pMPC" controls in the per-phase spaces."""
    return theoretical(info, env.phase.phase, gt.GaitParams())


__all__ = [
    "CONTROL_DIM",
    "Oracle",
    "OracleConfig",
    "Transition",
    "TrueModel",
    "VARIANTS",
    "run_episode",
    "stage_loss",
    "theoretical",
    "theoretical_policy",
]

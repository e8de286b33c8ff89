"""Replay of the scoop-and-pour reference with the true model: a feed-forward + P controller.

This is the "expert" that defines what a successful scoop transfers (issue 14: a trial
is successful if it moves at least half as many particles as the reference replay). It
knows the arm exactly: the reference joint trajectory q*_k comes from the closed-form IK
(:mod:`.reference`), and it predicts the next joint angles with the env's own command
model, the velocity set-point ramping from q̇_k to v over the step,

    q_{k+1} = q_k + Δt (q̇_k + v) / 2.

It commands the reference velocity v*_{k+1} (central differences of q*) plus a
correction of the predicted position error, v = v*_{k+1} + λ e with
e = q*_{k+1} - q_k - Δt (q̇_k + v*_{k+1}) / 2 and λ = 1/Δt (half of the deadbeat gain
2/Δt, which would make the velocity oscillate), and sends u = v - q̇_k, clipped to the
env's ±0.2 rad/s bound.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from trmbrl.errors import ShapeError
from trmbrl.tasks.scooping.model import ScoopingConfig
from trmbrl.tasks.scooping.reference import ScoopReference, scoop_reference


def reference_velocities(ref: ScoopReference) -> np.ndarray:
    """v*_k (K + 1, 4), rad/s: central differences of q*_k, at rest at both ends."""
    q = ref.joints
    v = np.zeros_like(q)
    v[1:-1] = (q[2:] - q[:-2]) / (2.0 * ref.dt)
    return v


@dataclasses.dataclass
class ReplayController:
    """Tracks the reference in joint space; ``act(obs, k)`` gives the action for step k.

    Attributes:
        reference: the sampled reference (default :func:`scoop_reference`).
        gain: λ·Δt, the share of the predicted position error corrected per step (0.5).
        u_max: action bound, rad/s per step (0.2).
    """

    reference: ScoopReference = dataclasses.field(default_factory=scoop_reference)
    gain: float = 0.5
    u_max: float = 0.2

    def __post_init__(self):
        self._v_ref = reference_velocities(self.reference)

    def act(self, obs, k: int) -> np.ndarray:
        """Action (4,) at step ``k`` from the observation [q (4,), q̇ (4,)]."""
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape != (8,):
            raise ShapeError(f"obs must have shape (8,) = [q, dq], got {obs.shape}")
        q, dq = obs[:4], obs[4:]
        k1 = min(k + 1, self.reference.num_steps)
        dt = self.reference.dt
        v_ff = self._v_ref[k1]
        error = self.reference.joints[k1] - q - dt * (dq + v_ff) / 2.0
        v = v_ff + 2.0 * self.gain * error / dt
        return np.clip(v - dq, -self.u_max, self.u_max)


def run_replay(
    env,
    controller: ReplayController | None = None,
    *,
    seed: int | None = None,
    reset_options: dict | None = None,
    frames: bool = False,
) -> dict:
    """Run one trial of the replay controller in a ScoopingEnv.

    Returns:
        ``{"infos": [info_0, ..., info_K], "obs": (K + 1, 8), "actions": (K, 4),
        "frames": list of RGB arrays (only with ``frames=True``)}``.
    """
    controller = ReplayController() if controller is None else controller
    obs, info = env.reset(seed=seed, options=reset_options)
    infos, observations, actions = [info], [obs], []
    images = [env.render()] if frames else []
    for k in range(env.max_steps):
        u = controller.act(obs, k)
        obs, _, terminated, truncated, info = env.step(u)
        infos.append(info)
        observations.append(obs)
        actions.append(u)
        if frames:
            images.append(env.render())
        if terminated or truncated:
            break
    out = {"infos": infos, "obs": np.stack(observations), "actions": np.stack(actions)}
    if frames:
        out["frames"] = images
    return out


@functools.lru_cache(maxsize=8)
def reference_transfer(
    config: ScoopingConfig = ScoopingConfig(), seeds: tuple[int, ...] = (0, 1, 2)
) -> float:
    """Mean particles the replay transfers from a fresh pile (each seed sets the pile's
    settling jitter and the replay's reset seed); half of it is a successful scoop."""
    from trmbrl.tasks.scooping.env import ScoopingEnv

    moved = []
    for seed in seeds:
        env = ScoopingEnv(config=dataclasses.replace(config, settle_seed=int(seed)))
        infos = run_replay(env, seed=int(seed))["infos"]
        moved.append(infos[-1]["particles_target"] - infos[0]["particles_target"])
    return float(np.mean(moved))

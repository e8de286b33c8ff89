"""Biped walking as a two-phase :class:`~trmbrl.learning.Task` (thesis §4.2.4, §4.3.3).

=====  =========================  ===================  =======================================
phase  pMPC control u             loss                 held by PD (``Phase.act``)
=====  =========================  ===================  =======================================
DS     [φ̇_sup] (Eq. 4.29)        Eq. 4.30 (energy)    ψ_sup, ψ_swg (stride, torso), φ_swg
SS     [φ̇_swg, ψ̇_swg]           Eq. 4.31 (swing)     φ_sup (L_stan), ψ_sup (torso at -5°)
=====  =========================  ===================  =======================================

Each phase maps its u to the env's 4 actuator commands through its PD holds
(:func:`~trmbrl.tasks.biped.scripted.ds_action` / ``ss_action``), has its own model
(Eq. 4.13: the loop fits each on that phase's samples) and its own control space. The
phase and the leg roles come from the env's detector (``info["phase"]``, ``info["support"]``).
A sample taken across a phase switch keeps the roles of time t for its target
(``target_info``, via :func:`~trmbrl.tasks.biped.roles.role_readings`), so the support
leg of x_t is the support leg of its target even though the roles swap at DS → SS.

The state is the energy state of Eq. 4.25 (:class:`EnergyState`). The control spaces
default to the actuator box, u ∈ [-6, 6] rad/s per entry; the energy-state-aware space of
Eq. 4.32 (:class:`~trmbrl.planning.EnergyStateAware`) plugs in per phase (``spaces=``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from trmbrl.learning import LoopConfig, Phase, Task
from trmbrl.planning import Box
from trmbrl.tasks.biped.objective import DSLoss, SSLoss
from trmbrl.tasks.biped.phases import PHASE_NAMES
from trmbrl.tasks.biped.roles import role_readings
from trmbrl.tasks.biped.scripted import ScriptedConfig, ds_action, ss_action
from trmbrl.tasks.biped.states import EnergyState

#: Algorithm 1 settings of the biped (40 Hz, 2400 steps = the 60 s episode limit).
BIPED_LOOP = LoopConfig(trials=10, max_steps=2400, num_frequencies=32)
LOG_KEYS = ("distance", "com_height", "support")


def phase_of(x, info: dict) -> str:
    """"DS" or "SS" from the env's contact-force detector."""
    del x
    return PHASE_NAMES[int(info["phase"])]


def make_biped(*, spaces: dict[str, Any] | None = None, scripted: ScriptedConfig = ScriptedConfig(),
               horizon: int = 3, optimizer: Any = None, loop: LoopConfig = BIPED_LOOP,
               **env_options) -> Task:
    """Build the two-phase biped task.

    Args:
        spaces: phase -> control space (default: the ±6 rad/s box, 1-dim DS, 2-dim SS).
        scripted: PD gains and gait parameters of the holds (§4.3.3).
        horizon: pMPC horizon H of both phases.
        optimizer: pMPC optimiser (default: gradient, 20 iterations).
        loop: loop settings.
        **env_options: :class:`~trmbrl.tasks.biped.env.SpringBipedEnv` overrides.
    """
    from trmbrl.tasks.biped.config import make_config

    cfg = make_config(None, **env_options)
    limit = scripted.limit
    spaces = {"DS": Box.create(-limit, limit, 1), "SS": Box.create(-limit, limit, 2),
              **(spaces or {})}
    model = cfg.model

    def act(action_fn):
        return lambda u, obs, info: action_fn(u, info, scripted)[0]

    phases = {
        "DS": Phase.create(DSLoss(scripted.gait), spaces["DS"], horizon=horizon,
                           optimizer=optimizer, act=act(ds_action)),
        "SS": Phase.create(SSLoss(scripted.gait), spaces["SS"], horizon=horizon,
                           optimizer=optimizer, act=act(ss_action)),
    }

    def env():
        from trmbrl.tasks.biped.env import SpringBipedEnv

        return SpringBipedEnv(cfg)

    def target_info(info_next: dict, info_t: dict) -> dict:
        # Eq. 4.13: the target keeps the phase and leg roles of time t
        roles = role_readings(info_next, info_t["support"], model.mass, model.gravity,
                              model.spring_stiffness)
        return {**info_next, **roles, "phase": info_t["phase"]}

    return Task(env, EnergyState(), phases, phase_of=phase_of, loop=loop, log_keys=LOG_KEYS,
                target_info=target_info)


def with_loop(task: Task, **changes) -> Task:
    """``task`` with some loop settings changed."""
    return dataclasses.replace(task, loop=dataclasses.replace(task.loop, **changes))

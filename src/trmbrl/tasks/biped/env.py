"""``trmbrl/SpringBiped-v0``: the spring-loaded planar biped as a Gymnasium env (ch. 4).

* **Action** (4,): actuator velocity commands [θ̇1_left, θ̇2_left, θ̇1_right, θ̇2_right]
  [rad/s], clipped to ±6 rad/s, held for one 25 ms control step (40 Hz) of
  ``config.substeps`` physics steps.
* **Observation** (20,), float64, what the robot's sensors read (names in ``OBS_NAMES``):
  actuator angles θ^act and spring deflections θ^spr of each leg, link rates θ̇ (spring
  included), torso pitch θ_T and its rate (IMU), hip position and velocity (boom), and
  the feet's normal contact forces.
* **Info**: everything derived from the readings that a state reformulation, the phase
  detector or a controller needs (A.2 task-space angles per leg and per role, CoM
  height above the support foot, radial/tangential CoM velocity, the energy vector of
  Eq. 4.27, phase and roles, termination reason). States are pure functions of
  ``(observation, info)``; see :mod:`trmbrl.tasks.biped.states`.
* **Termination** (§4.3.4): "fall" when P_z ≤ 0.35 m, "backward" when Ṗ_x ≤ -0.75 m/s,
  "goal" (success) when P_x ≥ 20 m, "unstable" if the physics produces non-finite
  values; truncation after ``max_episode_time``.
* **Reward**: forward progress of the hip over the step [m] (learning uses its own losses).
"""

from __future__ import annotations

import dataclasses
import math

from trmbrl.gl import choose_backend

choose_backend()  # before MuJoCo is imported: headless render()

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from trmbrl.errors import ConfigError, ShapeError, check_action, check_finite  # noqa: E402
from trmbrl.tasks.biped import kinematics as kin  # noqa: E402
from trmbrl.tasks.biped import terrain as ter  # noqa: E402
from trmbrl.tasks.biped.config import SpringBipedConfig, make_config  # noqa: E402
from trmbrl.tasks.biped.gait import target_energy  # noqa: E402
from trmbrl.tasks.biped.model import LEGS, build_mjcf  # noqa: E402
from trmbrl.tasks.biped.phases import DS, PHASE_NAMES, PhaseState, update_phase  # noqa: E402
from trmbrl.tasks.biped.roles import role_readings  # noqa: E402

OBS_NAMES = (
    *(f"{a}_{leg}" for leg in LEGS for a in ("theta1_act", "theta2_act", "theta1_spr", "theta2_spr")),
    *(f"{a}_{leg}" for leg in LEGS for a in ("theta1_dot", "theta2_dot")),
    "torso_pitch",
    "torso_pitch_rate",
    "hip_x",
    "hip_z",
    "hip_vx",
    "hip_vz",
    "force_left",
    "force_right",
)
ACTION_NAMES = tuple(f"theta{a}_dot_cmd_{leg}" for leg in LEGS for a in ("1", "2"))


def termination(hip_x: float, hip_z: float, hip_vx: float, cfg: SpringBipedConfig) -> str | None:
    """Termination reason of §4.3.4 for a hip state, or None.

    "fall" if P_z ≤ fall_height, else "backward" if Ṗ_x ≤ backward_velocity, else "goal"
    if P_x ≥ goal_distance.
    """
    if hip_z <= cfg.fall_height:
        return "fall"
    if hip_vx <= cfg.backward_velocity:
        return "backward"
    if hip_x >= cfg.goal_distance:
        return "goal"
    return None


class SpringBipedEnv(gym.Env):
    """The spring-loaded planar biped of thesis Table 4.1 in MuJoCo.

    Args:
        config: Full configuration; None uses the defaults.
        render_mode: None or "rgb_array".
        **overrides: Top-level config fields to replace (nested sections as dicts),
            e.g. ``SpringBipedEnv(terrain={"kind": "uneven", "max_height": 0.015})``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(self, config: SpringBipedConfig | None = None, render_mode: str | None = None, **overrides):
        self.config = cfg = make_config(config, **overrides)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        if cfg.model.fixed_torso or cfg.model.lock_motors:
            raise ConfigError(
                "the env needs a free torso and driven motors; build fixed_torso / "
                "lock_motors models with trmbrl.tasks.biped.build_mjcf"
            )
        spec = ter.hfield_spec(cfg.terrain)
        mcfg = dataclasses.replace(cfg.model, hfield=spec)
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(mcfg))
        self.data = mujoco.MjData(self.model)
        self._set_terrain(cfg.terrain_seed)
        m = self.model
        self._qadr = {m.joint(j).name: int(m.jnt_qposadr[j]) for j in range(m.njnt)}
        self._vadr = {m.joint(j).name: int(m.jnt_dofadr[j]) for j in range(m.njnt)}
        self._foot_site = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"foot_{s}") for s in LEGS]
        self._touch_adr = np.array(
            [int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"touch_{s}")]) for s in LEGS]
        )
        self._physical = cfg.model.linkage == "equality"
        lim = cfg.model.motor_vel_limit
        self.action_space = gym.spaces.Box(-lim, lim, shape=(4,), dtype=np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(len(OBS_NAMES),), dtype=np.float64)
        self._phase = PhaseState(DS, cfg.initial_support, 0)
        self._renderer = None
        self._bad_count = 0
        self._force = np.zeros(2)

    # ---- terrain -------------------------------------------------------------------
    def _set_terrain(self, seed: int) -> None:
        self.terrain_seed = int(seed)
        self.terrain_heights = ter.heights(self.config.terrain, self.terrain_seed)
        if self.model.nhfield:
            self.model.hfield_data[:] = ter.hfield_data(self.config.terrain, self.terrain_seed)

    def ground_height(self, x):
        """Terrain height below world x [m]."""
        return ter.ground_height(self.config.terrain, self.terrain_heights, x)

    # ---- state ---------------------------------------------------------------------
    def standing_qpos(self, support: int | None = None, noise: np.ndarray | None = None) -> np.ndarray:
        """qpos of the DS stance pose: both legs at L_stan, θ_stride apart, θ_T = -5°.

        The support (rear) leg is at ψ^w = -θ_stride/2, springs unloaded, feet on the ground.
        ``noise`` (4,) is added to the actuator angles [θ1_l, θ2_l, θ1_r, θ2_r] [rad].
        """
        cfg, g = self.config, self.config.gait
        support = cfg.initial_support if support is None else support
        q = np.zeros(self.model.nq)
        theta_t = g.torso_pitch
        for leg, side in enumerate(LEGS):
            psi_w = -0.5 * g.theta_stride if leg == support else 0.5 * g.theta_stride
            t1, t2 = kin.task_to_joints(g.phi_stance, psi_w - theta_t)
            if noise is not None:
                t1, t2 = t1 + noise[2 * leg], t2 + noise[2 * leg + 1]
            self._set_leg(q, side, t1, t2, 0.0, 0.0)
        r = cfg.model.foot_radius
        feet_z = []
        for side in LEGS:
            phi, psi = kin.joints_to_task(q[self._qadr[f"act1_{side}"]], q[self._qadr[f"act2_{side}"]])
            feet_z.append(-kin.foot_offset(phi, psi + theta_t)[1])
        q[self._qadr["root_pitch"]] = theta_t
        q[self._qadr["root_z"]] = max(feet_z) + r + float(self.ground_height(0.0)) + 1e-4
        return q

    def _set_leg(self, q, side, theta1, theta2, spr1, spr2) -> None:
        """Write a closed-linkage leg configuration into ``q`` (link angles include springs)."""
        a = self._qadr
        q[a[f"act1_{side}"]], q[a[f"spr1_{side}"]] = theta1 - spr1, spr1
        q[a[f"act2_{side}"]] = theta2 - spr2
        q[a[f"knee_{side}"]] = kin.knee_angle(theta1, theta2)
        if self._physical:
            q[a[f"spr2_{side}"]] = spr2
            q[a[f"rod_{side}"]] = theta1 - theta2

    def set_state(self, qpos, qvel, phase: PhaseState | None = None):
        """Set the simulator state (and optionally the phase); returns (observation, info)."""
        qpos = check_finite("qpos", qpos)
        qvel = check_finite("qvel", qvel)
        if qpos.shape != (self.model.nq,) or qvel.shape != (self.model.nv,):
            raise ShapeError(
                f"qpos/qvel must have shapes ({self.model.nq},)/({self.model.nv},), "
                f"got {qpos.shape}/{qvel.shape}"
            )
        self.data.qpos[:], self.data.qvel[:] = qpos, qvel
        mujoco.mj_forward(self.model, self.data)
        self._force = self.data.sensordata[self._touch_adr].copy()
        if phase is not None:
            self._phase = phase
        return self._observe()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Reset to the DS stance pose; ``options={"terrain_seed": s}`` regenerates the terrain
        (as does every reset with ``config.new_terrain_each_reset``)."""
        super().reset(seed=seed)
        if options and "terrain_seed" in options:
            self._set_terrain(options["terrain_seed"])
        elif self.config.new_terrain_each_reset and self.model.nhfield:
            self._set_terrain(int(self.np_random.integers(2**31)))
            if self._renderer is not None:  # the renderer keeps its own copy of the height field
                self._renderer.close()
                self._renderer = None
        mujoco.mj_resetData(self.model, self.data)
        noise = None
        if self.config.reset_noise > 0:
            noise = self.np_random.uniform(-self.config.reset_noise, self.config.reset_noise, 4)
        self.data.qpos[:] = self.standing_qpos(noise=noise)
        self.data.ctrl[:] = 0.0
        # let the feet load and the springs take the weight, then restart the clock
        settle = int(round(self.config.settle_time / self.config.model.timestep))
        mujoco.mj_forward(self.model, self.data)
        self._force = self.data.sensordata[self._touch_adr].copy()
        if settle:
            if settle > self.config.substeps:
                mujoco.mj_step(self.model, self.data, nstep=settle - self.config.substeps)
            self._substeps(min(settle, self.config.substeps))
            self.data.time = 0.0
        self._phase = PhaseState(DS, self.config.initial_support, 0)
        self._bad_count = 0
        obs, info = self._observe()
        if self.config.start == "moving":
            obs, info = self.start_moving(info)
        return obs, info

    def start_moving(self, info: dict):
        """Add the forward hip speed at which 1ᵀE = E* (``config.start="moving"``)."""
        g = self.config.gait
        deficit = target_energy(g) - float(np.sum(info["energy"]))
        qvel = self.data.qvel.copy()
        qvel[self.model.joint("root_x").dofadr[0]] = math.sqrt(max(2.0 * deficit / g.mass, 0.0))
        return self.set_state(self.data.qpos.copy(), qvel, self._phase)

    def step(self, action):
        a = check_action(action, 4)  # order: ACTION_NAMES
        lim = self.config.model.motor_vel_limit
        self.data.ctrl[:] = np.clip(a, -lim, lim)
        x0 = float(self.data.qpos[self._qadr["root_x"]])
        self._substeps(self.config.substeps)
        # MuJoCo resets the data itself when it detects a blow-up; its warning counter tells
        bad = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > self._bad_count
        if bad or not np.isfinite(self.data.qpos).all():
            self._bad_count = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
            obs = np.zeros(len(OBS_NAMES))
            # the last good reading, so that a state can still be formed from (obs, info)
            return obs, 0.0, True, False, {**self._last_info, "termination": "unstable", "success": False}
        forces = self._forces()
        before = self._phase
        self._phase = update_phase(self._phase, forces, self.config.thresholds)
        obs, info = self._observe()
        if self._phase.support != before.support:
            # the same reading in the roles of the step before the swap: a learnt model's
            # target x_{t+1} is expressed in time t's roles (Eq. 4.13)
            self._phase, after = before, self._phase
            info["previous_roles"] = self._observe()[1]
            self._phase = after
            self._last_info = info
        reward = float(self.data.qpos[self._qadr["root_x"]]) - x0
        terminated = info["termination"] is not None
        truncated = (not terminated) and self.data.time >= self.config.max_episode_time - 1e-9
        return obs, reward, terminated, truncated, info

    def _substeps(self, n: int) -> None:
        """Advance ``n`` physics steps; the force reading becomes their mean.

        The force sensor reports its mean over the control period (an anti-aliased 40 Hz
        reading); an instantaneous sample would alias the feet's contact chatter.
        """
        force_sum = np.zeros(2)
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)
            force_sum += self.data.sensordata[self._touch_adr]
        self._force = force_sum / n
        # mj_step leaves positions computed before its last integration; refresh them
        mujoco.mj_kinematics(self.model, self.data)

    @property
    def phase(self) -> PhaseState:
        """Current phase and leg roles."""
        return self._phase

    # ---- readings ------------------------------------------------------------------
    def _forces(self) -> np.ndarray:
        return self._force.copy()

    def _observe(self):
        d, a, v, cfg = self.data, self._qadr, self._vadr, self.config
        act = np.array([[d.qpos[a[f"act{i}_{s}"]] for i in "12"] for s in LEGS])
        act_rate = np.array([[d.qvel[v[f"act{i}_{s}"]] for i in "12"] for s in LEGS])
        if self._physical:
            spr = np.array([[d.qpos[a[f"spr{i}_{s}"]] for i in "12"] for s in LEGS])
            spr_rate = np.array([[d.qvel[v[f"spr{i}_{s}"]] for i in "12"] for s in LEGS])
        else:
            # θ2^spr = θ1 + knee - θ_knee - θ2^act (the spring tendon), from qpos directly
            # because ten_length is computed before the last integration step
            spr = np.array(
                [
                    [
                        d.qpos[a[f"spr1_{s}"]],
                        d.qpos[a[f"act1_{s}"]]
                        + d.qpos[a[f"spr1_{s}"]]
                        + d.qpos[a[f"knee_{s}"]]
                        - kin.THETA_KNEE
                        - d.qpos[a[f"act2_{s}"]],
                    ]
                    for s in LEGS
                ]
            )
            spr_rate = np.array(
                [
                    [
                        d.qvel[v[f"spr1_{s}"]],
                        d.qvel[v[f"act1_{s}"]]
                        + d.qvel[v[f"spr1_{s}"]]
                        + d.qvel[v[f"knee_{s}"]]
                        - d.qvel[v[f"act2_{s}"]],
                    ]
                    for s in LEGS
                ]
            )
        rate = act_rate + spr_rate
        theta = act + spr
        pitch, pitch_rate = d.qpos[a["root_pitch"]], d.qvel[v["root_pitch"]]
        hip = np.array([d.qpos[a["root_x"]], d.qpos[a["root_z"]]])
        hip_vel = np.array([d.qvel[v["root_x"]], d.qvel[v["root_z"]]])
        forces = self._forces()
        obs = np.concatenate(
            [
                np.concatenate([act, spr], axis=1).ravel(),
                rate.ravel(),
                [pitch, pitch_rate],
                hip,
                hip_vel,
                forces,
            ]
        )
        phi, psi = kin.joints_to_task(theta[:, 0], theta[:, 1])
        phi_dot, psi_dot = kin.joint_to_task_rates(rate[:, 0], rate[:, 1])
        psi_w = kin.world_orientation(psi, pitch)
        feet = np.array([d.site_xpos[s][[0, 2]] for s in self._foot_site])
        reason = termination(float(hip[0]), float(hip[1]), float(hip_vel[0]), cfg)
        info = {
            "time": float(d.time),
            "phase": self._phase.phase,
            "phase_name": PHASE_NAMES[self._phase.phase],
            "steps": self._phase.steps,
            "theta_act": act,
            "theta_spr": spr,
            "theta": theta,
            "theta_dot": rate,
            "phi": phi,
            "psi": psi,
            "psi_w": psi_w,
            "phi_dot": phi_dot,
            "psi_dot": psi_dot,
            "torso_pitch": float(pitch),
            "torso_pitch_rate": float(pitch_rate),
            "com_pos": hip,
            "com_vel": hip_vel,
            "foot_pos": feet,
            # height of each foot site over the ground below it (uneven terrain) [m]
            "foot_clearance": feet[:, 1] - self.ground_height(feet[:, 0]),
            "foot_force": forces,
            "terrain_seed": self.terrain_seed,
            "termination": reason,
            "success": reason == "goal",
            "distance": float(hip[0]),
            "qpos": d.qpos.copy(),  # 11 numbers: what `trmbrl video` replays
        }
        m = cfg.model
        info.update(role_readings(info, self._phase.support, m.mass, m.gravity, m.spring_stiffness))
        self._last_info = info
        return obs, info

    # ---- rendering -----------------------------------------------------------------
    def render(self):
        """An RGB frame (H, W, 3) uint8 from the tracking side camera ("rgb_array" mode)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.config.render_height, self.config.render_width)
        self._renderer.update_scene(self.data, camera="side")
        if not self._physical:
            self._draw_linkage(self._renderer.scene)
        return self._renderer.render()

    def _draw_linkage(self, scene) -> None:
        """Draw lever and rod (not bodies in the tendon construction) as scene capsules."""
        d = self.data
        for side in LEGS:
            hip = d.xpos[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"hip_{side}")]
            theta2 = sum(d.qpos[self._qadr[f"{n}_{side}"]] for n in ("act1", "spr1", "knee")) - kin.THETA_KNEE
            pitch = d.qpos[self._qadr["root_pitch"]]
            # θ2 is measured in the torso frame about +y; the torso pitches about -y
            ang = theta2 - pitch
            tip = hip + kin.L_LEVER * np.array([np.cos(ang), 0.0, -np.sin(ang)])
            crank = d.site_xpos[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, f"crank_tip_{side}")]
            for p0, p1, width in ((hip, tip, 0.012), (tip, crank, 0.007)):
                if scene.ngeom >= scene.maxgeom:
                    return
                g = scene.geoms[scene.ngeom]
                mujoco.mjv_initGeom(
                    g,
                    mujoco.mjtGeom.mjGEOM_CAPSULE,
                    np.zeros(3),
                    np.zeros(3),
                    np.eye(3).ravel(),
                    np.array([0.9, 0.6, 0.1, 1.0], np.float32),
                )
                mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, width, p0, p1)
                scene.ngeom += 1

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


__all__ = ["SpringBipedEnv", "OBS_NAMES", "ACTION_NAMES", "termination"]
